"""The vbr encoder's C helpers (bit counts, rotation rebuilds, the probe's rigid trials and
refreshes) make the same choices as numpy: the streams are byte for byte the same either way."""

from __future__ import annotations

import warnings

import pytest

import mocapterm
from mocapterm.codecs import get_codec, vbr_probe, vbr_stream, vbr_tracks

from .conftest import corpus_files

CLIPS = [p for p in corpus_files("acl", "*.acl.sjson") if p.name != "format_reference.acl.sjson"]
CLIPS += corpus_files("bvh", "131_01.bvh", "Brekel_03_11_2016_15_47_42_body1.bvh", "bandai_kick_normal_001.bvh")
BVH_FRAMES = 200

built = vbr_probe._c_rigid_trial is not None and vbr_stream._c_chunk_bits is not None \
    and vbr_tracks._c_rebuild_rotations is not None and vbr_stream._c_write_chunks is not None


@pytest.mark.corpus
@pytest.mark.skipif(not built, reason="the C accelerator is not built")
@pytest.mark.parametrize("path", CLIPS, ids=lambda p: p.name)
def test_c_helpers_write_the_numpy_encoders_bytes(path, monkeypatch):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = mocapterm.load(path)
    m = m.slice(0, min(m.n_frames, BVH_FRAMES)) if path.suffix == ".bvh" else m
    codec = get_codec("vbr")
    p = codec.resolve({})
    fast = codec.encode(m, p)
    monkeypatch.setattr(vbr_probe, "_c_rigid_trial", None)
    monkeypatch.setattr(vbr_probe, "_c_vertex_errors", None)
    monkeypatch.setattr(vbr_stream, "_c_chunk_bits", None)
    monkeypatch.setattr(vbr_stream, "_c_write_chunks", None)
    monkeypatch.setattr(vbr_tracks, "_c_rebuild_rotations", None)
    slow = codec.encode(m, p)
    assert (fast.codec_data, fast.chunks, fast.chunk_frames) == (slow.codec_data, slow.chunks, slow.chunk_frames)


@pytest.mark.skipif(vbr_probe._c_vertex_errors is None, reason="the C accelerator is not built")
@pytest.mark.parametrize("name", ["acl/09_02_with_scale.acl.sjson", "bvh/131_01.bvh"])
def test_the_probes_refresh_in_c_equals_numpys(corpus, name):
    import numpy as np
    from mocapterm.codecs.metrics import shell_distances
    m = mocapterm.load(corpus / name)
    shell = shell_distances(m.skeleton, None)
    fast = vbr_probe.Probe.of(m, shell, 0.01)
    slow = vbr_probe.Probe(m.skeleton.parents, shell, fast.target, fast.origin,
                           {k: None if v is None else v.copy() for k, v in fast.local.items()}, 0.01,
                           accelerated=False)
    assert np.array_equal(fast.verts, slow.verts) and np.array_equal(fast.errors, slow.errors)


# SHA-256 of codec data plus chunks, as main at d025c69 (before the C encoder loops) wrote them.
MAIN_D025C69 = {
    ("13_07", 100): "3d84222c8602415ef6179318eef623ada10ff858eb97aed3f06782fd0d7d8468",
    ("09_02_with_scale", None): "ab6b20230b9454fd2b9c1098f75211722f579b777ffa416aed0ef593f26b68da",
    ("27_06", None): "7fdcce66982c06a1984bb36b8a96362733ff2a71f1f559588f2a28973810d61f",
}


@pytest.mark.parametrize("name,frames", sorted(MAIN_D025C69, key=str))
def test_the_encoder_writes_what_it_wrote_before_it_was_made_fast(corpus, name, frames):
    """Same bytes, so the same ratio: the speed-ups changed no choice."""
    import hashlib
    m = mocapterm.load(corpus / "acl" / f"{name}.acl.sjson")
    m = m.slice(0, frames) if frames else m
    codec = get_codec("vbr")
    e = codec.encode(m, codec.resolve({}))
    assert hashlib.sha256(e.codec_data + b"".join(e.chunks)).hexdigest() == MAIN_D025C69[(name, frames)]
