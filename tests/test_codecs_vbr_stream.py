"""The vbr search's batched bit count agrees with what the chunk writer spends."""

from __future__ import annotations

import numpy as np
import pytest

from mocapterm.codecs.base import split_frames
from mocapterm.codecs import vbr_stream
from mocapterm.codecs.vbr_stream import chunk_bits, chunk_plans, plan, write_chunks


@pytest.mark.parametrize("frames,chunk", [(574, 64), (10, 64), (1, 64), (2, 64), (130, 4), (300, 7)])
def test_chunk_bits_equal_the_plans_bits(frames, chunk):
    rng = np.random.default_rng(frames)
    chunks = split_frames(frames, chunk)
    for scale in (0.01, 0.3, 10.0, 1e4, 1e9):
        walk = (rng.normal(0, 1, (frames, 3)).cumsum(0) * scale).astype(np.int64)
        noise = rng.laplace(0, scale, (frames, 3)).astype(np.int64)
        for n in (walk, noise):
            expect = [plan(n[a:b]) for a, b in chunks]
            assert list(chunk_bits(n, chunks)) == [p.bits for p in expect]
            for got, want in zip(chunk_plans(n, chunks), expect):
                assert (got.order, got.bits) == (want.order, want.bits)
                for field in ("ks", "widths", "heads", "rest"):
                    assert np.array_equal(getattr(got, field), getattr(want, field)), field


@pytest.mark.skipif(vbr_stream._c_write_chunks is None, reason="the C accelerator is not built")
@pytest.mark.parametrize("frames,chunk", [(574, 64), (10, 64), (1, 64), (2, 64), (130, 4), (300, 7)])
def test_the_c_bit_counts_and_chunk_writer_equal_numpys(frames, chunk):
    rng = np.random.default_rng(frames + chunk)
    chunks = split_frames(frames, chunk)
    for scale in (0.01, 0.3, 10.0, 1e4, 1e9):
        tracks = [(rng.normal(0, 1, (frames, 3)).cumsum(0) * scale).astype(np.int64),
                  rng.laplace(0, scale, (frames, 3)).astype(np.int64)]
        offsets = rng.integers(0, 16, (len(chunks), len(tracks)))
        for n in tracks:
            assert np.array_equal(chunk_bits(n, chunks), chunk_bits(n, chunks, accelerated=False))
        for version in (1, 2):
            assert write_chunks(tracks, offsets, chunks, version) == \
                write_chunks(tracks, offsets, chunks, version, accelerated=False)
    none = np.zeros((len(chunks), 0), np.int64)
    assert write_chunks([], none, chunks) == write_chunks([], none, chunks, accelerated=False)


def test_version_1_streams_still_decode_and_unknown_versions_are_named(corpus):
    import mocapterm
    from mocapterm.codecs import ClipHeader, get_codec
    from mocapterm.codecs.base import Encoded
    from mocapterm.codecs.vbr_clip import write_clip as _write_clip
    from mocapterm.errors import CodecError
    m = mocapterm.load(corpus / "acl" / "13_07.acl.sjson").slice(0, 100)
    codec = get_codec("vbr")
    p = codec.resolve({})
    old, new = codec.encode(m, p, version=1), codec.encode(m, p)
    assert new.payload_bytes < old.payload_bytes
    header = ClipHeader.of(m)
    a, b = codec.decode(header, p, old), codec.decode(header, p, new)
    assert np.array_equal(a.rotations, b.rotations) and np.array_equal(a.translations, b.translations)
    from mocapterm.codecs.vbr_tracks import tracks_of
    tracks = tracks_of(m)
    future = Encoded(_write_clip(tracks, [t.quantize(255) for t in tracks], False, version=3),
                     new.chunks, new.chunk_frames)
    with pytest.raises(CodecError, match="version 3"):
        codec.decode(header, p, future)
