"""What is particular to the half codec: the widths it picks, and its bound under stress."""

from pathlib import Path

import numpy as np
import pytest

import mocapterm
from mocapterm.codecs import ClipHeader
from mocapterm.codecs.metrics import object_space_error
from mocapterm.errors import CodecError
from mocapterm.testing import synthetic_motion

from mocapterm_half import HalfCodec

WALK = Path(__file__).parent / "data" / "xia_angry_walk_60.bvh"


def round_trip(motion, **params):
    codec = HalfCodec()
    params = codec.resolve(params)
    encoded = codec.encode(motion, params)
    return encoded, codec.decode(ClipHeader.of(motion), params, encoded)


def widths(encoded):
    return {tuple(chunk[:2]) for chunk in encoded.chunks}


def test_a_real_walk_is_float16_at_the_default_bound_and_wider_when_asked():
    walk = mocapterm.load(WALK)
    loose, decoded = round_trip(walk)
    assert widths(loose) == {(2, 2)}
    assert object_space_error(walk, decoded).max() <= 0.1
    tight, decoded = round_trip(walk, max_error=0.001)
    assert widths(tight) != {(2, 2)} and object_space_error(walk, decoded).max() <= 0.001
    assert sum(map(len, tight.chunks)) > sum(map(len, loose.chunks))


def test_zero_error_is_exact():
    walk = mocapterm.load(WALK)
    encoded, decoded = round_trip(walk, max_error=0.0)
    assert widths(encoded) == {(8, 8)}
    np.testing.assert_array_equal(decoded.translations, walk.translations)
    np.testing.assert_allclose(decoded.rotations, walk.rotations, rtol=0, atol=1e-15)


def test_a_root_far_from_the_origin_overflows_float16_and_keeps_the_bound():
    motion = synthetic_motion(frames=40, seed=2)
    motion.translations[:, 0] += 1e5          # float16 stops at 65504
    encoded, decoded = round_trip(motion)
    assert all(w[1] > 2 for w in widths(encoded))
    assert np.isfinite(decoded.translations).all()
    assert object_space_error(motion, decoded).max() <= 0.1


@pytest.mark.parametrize("damage", [lambda c: b"\x03" + c[1:], lambda c: c[:-1], lambda c: c + b"\0\0"])
def test_a_damaged_chunk_names_its_frame(damage):
    motion = synthetic_motion(frames=100, seed=1)
    codec = HalfCodec()
    params = codec.resolve({"chunk_frames": 32})
    encoded = codec.encode(motion, params)
    with pytest.raises(CodecError, match="chunk at frame 32"):
        codec.decode_chunks(ClipHeader.of(motion), params, b"", [(32, 32, damage(encoded.chunks[1]))])
