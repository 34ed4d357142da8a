"""The vbr decoders: the C accelerator and the numpy fallback give the same numbers bit for
bit, on every corpus clip, for whole clips and for any rows alone; damaged data is refused
by both."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import mocapterm
from mocapterm.codecs import ClipHeader, get_codec
from mocapterm.codecs import vbr_decode
from mocapterm.errors import CodecError

from .conftest import corpus_files

ACL_CLIPS = [p for p in corpus_files("acl", "*.acl.sjson") if p.name != "format_reference.acl.sjson"]
BVH_CLIPS = [p for p in corpus_files("bvh", "*.bvh")]
BVH_FRAMES = 150                 # three chunks, the last one short: enough for every branch

needs_c = pytest.mark.skipif(not vbr_decode.has_accelerator(), reason="the C accelerator is not built")


def _encoded(path, frames=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = mocapterm.load(path)
    if frames is not None:
        m = m.slice(0, min(frames, m.n_frames))
    codec = get_codec("vbr")
    enc = codec.encode(m, codec.resolve({}))
    parts = [(int(a), n, c) for a, n, c in zip(enc.chunk_starts(), enc.chunk_frames, enc.chunks)]
    return m, enc, parts


def _same(a, b) -> bool:
    return all((x is None and y is None) or (x is not None and y is not None and x.shape == y.shape
                                             and np.array_equal(x, y)) for x, y in zip(a, b))


def _check_clip(m, enc, parts, rng):
    j = m.n_joints
    whole = vbr_decode.decode(enc.codec_data, j, parts, accelerated=False)
    assert _same(vbr_decode.decode(enc.codec_data, j, parts), whole)
    # single poses and short runs, within a chunk and across chunk ends
    n = m.n_frames
    starts = {0, n - 1, *rng.integers(0, n, 6).tolist()}
    for start in sorted(starts):
        for length in (1, 3, 70):
            stop = min(n, start + length)
            got = vbr_decode.decode(enc.codec_data, j, parts, start, stop)
            assert _same(got, tuple(None if a is None else a[start:stop] for a in whole)), (start, stop)


@needs_c
@pytest.mark.corpus
@pytest.mark.parametrize("path", ACL_CLIPS, ids=lambda p: p.name)
def test_c_and_numpy_decoders_equal_on_acl_clips(path):
    _check_clip(*_encoded(path), np.random.default_rng(len(path.name)))


@needs_c
@pytest.mark.corpus
@pytest.mark.parametrize("path", BVH_CLIPS, ids=lambda p: p.name)
def test_c_and_numpy_decoders_equal_on_bvh_clips(path):
    _check_clip(*_encoded(path, BVH_FRAMES), np.random.default_rng(len(path.name)))


@needs_c
def test_one_pose_equals_its_row_of_the_chunk_through_the_codec(corpus):
    m, enc, parts = _encoded(corpus / "acl" / "27_06.acl.sjson")
    codec, header = get_codec("vbr"), ClipHeader.of(m)
    p = codec.resolve({})
    whole = codec.decode_chunks(header, p, enc.codec_data, parts)
    for f in (0, 1, 2, 63, 64, 100, 573):
        i = f // 64
        rot, trans, _ = codec.decode_frames(header, p, enc.codec_data, [parts[i]], f - 64 * i, f - 64 * i + 1)
        assert np.array_equal(rot[0], whole[0][f]) and np.array_equal(trans[0], whole[1][f])


@needs_c
@pytest.mark.parametrize("name,frames", [("09_02_with_scale", None), ("13_07", 200)])
def test_damaged_chunks_and_clip_data_are_refused_by_both_decoders(corpus, name, frames):
    m, enc, parts = _encoded(corpus / "acl" / f"{name}.acl.sjson", frames)
    rng = np.random.default_rng(7)
    refused = 0
    for trial in range(400):
        i = int(rng.integers(len(parts)))
        clip = trial % 4 == 3                                          # the clip data, else a chunk
        data = bytearray(enc.codec_data if clip else parts[i][2])
        if trial % 3 == 0:
            data = data[:int(rng.integers(len(data)))]                  # truncated
        else:
            for at in rng.integers(0, len(data), 1 + trial % 4):      # bytes changed
                data[at] = int(rng.integers(256))
        bad = parts if clip else parts[:i] + [(parts[i][0], parts[i][1], bytes(data))] + parts[i + 1:]
        codec_data = bytes(data) if clip else enc.codec_data
        outcomes = []
        for accelerated in (False, True):
            try:
                outcomes.append(vbr_decode.decode(codec_data, m.n_joints, bad, accelerated=accelerated))
            except CodecError:
                outcomes.append(None)
        if outcomes[0] is None:
            refused += 1
            assert outcomes[1] is None, trial
        else:
            assert outcomes[1] is not None and _same(*outcomes), trial
    assert refused > 100
