"""The vbr search's incremental error probe agrees with the full metric."""

from __future__ import annotations

import numpy as np

import mocapterm
from mocapterm.codecs import metrics
from mocapterm.codecs.vbr_probe import Probe, vertices
from mocapterm.codecs.vbr_tracks import ROTATION, SCALE, TRANSLATION
from mocapterm.core import quat


def _clip(corpus, name="09_02_with_scale"):
    return mocapterm.load(corpus / "acl" / f"{name}.acl.sjson").slice(0, 20)


def test_vertices_match_the_metric(corpus):
    m = _clip(corpus)
    shell = metrics.shell_distances(m.skeleton)
    world = metrics.object_transforms(m.skeleton.parents, m.rotations, m.translations, m.scales)
    assert np.allclose(vertices(*world, shell), metrics.vertex_positions(*world, shell), atol=1e-9)


def test_a_trial_measures_the_subtree_as_a_full_decode_would(corpus):
    """Kept changes leave the probe's world transforms as a fresh FK gives them; a change
    past the bound (measured by the metric itself) is refused and leaves nothing behind."""
    m = _clip(corpus)
    shell = metrics.shell_distances(m.skeleton)
    rng = np.random.default_rng(5)
    probe = Probe.of(m, shell, 0.01)
    outcomes = set()
    for joint in (3, 0, 12, m.n_joints - 1):
        for kind, size in ((ROTATION, 2e-5), (TRANSLATION, 2e-3), (SCALE, 2e-5), (ROTATION, 0.05)):
            noise = rng.normal(0, size, (m.n_frames, 3))
            values = probe.local[kind][:, joint].copy()
            values = quat.mul(values, quat.exp(noise)) if kind == ROTATION else values + noise
            candidate = m.copy()
            arrays = {ROTATION: candidate.rotations, TRANSLATION: candidate.translations, SCALE: candidate.scales}
            for k, a in probe.local.items():
                arrays[k][:] = a
            arrays[kind][:, joint] = values
            expect = metrics.object_space_error(m, candidate, None).max() <= 0.01 * (1 - 1e-7)
            before = probe.pos.copy()
            assert probe.try_track(kind, joint, values) == expect
            outcomes.add(expect)
            if not expect:
                assert np.array_equal(probe.pos, before)
    assert outcomes == {True, False}
    kept = (probe.pos.copy(), probe.rot.copy(), probe.wscale.copy())
    probe.refresh()
    for a, b in zip(kept, (probe.pos, probe.rot, probe.wscale)):
        assert np.allclose(a, b, atol=1e-12)


def _breadth_first_motion(n_frames=40, with_scales=False):
    """A skeleton listed breadth first, so subtrees are not runs of consecutive joints."""
    from mocapterm.core import Motion, Skeleton
    parents = [-1, 0, 0, 1, 2, 1, 3, 4]
    offsets = np.array([[0, 0, 0], [0, 10, 0], [5, 0, 0], [0, 12, 0], [0, 0, 9], [3, 4, 0],
                        [0, 8, 0], [0, 0, 7]], float)
    sk = Skeleton([f"j{i}" for i in range(8)], parents, offsets, units="cm")
    rng = np.random.default_rng(3)
    t = np.linspace(0, 2, n_frames)[:, None, None]
    rot = quat.exp(0.4 * np.sin(t * rng.uniform(1, 3, (1, 8, 3)) + rng.uniform(0, 3, (1, 8, 3))))
    trans = np.broadcast_to(offsets, (n_frames, 8, 3)).copy()
    trans[:, 0] += np.sin(t[:, 0] * np.array([1.0, 2.0, 0.5])) * 20
    scales = 1 + 0.05 * np.sin(t * rng.uniform(1, 3, (1, 8, 3))) if with_scales else None
    return Motion(sk, 30, rot, trans, scales=scales)


def test_non_consecutive_subtrees_encode_within_the_bound():
    from mocapterm.codecs import ClipHeader, get_codec
    from mocapterm.codecs.vbr_probe import _subtrees
    assert isinstance(_subtrees(np.array([-1, 0, 0, 1, 2, 1, 3, 4]))[1], np.ndarray)
    codec = get_codec("vbr")
    for scales in (False, True):
        m = _breadth_first_motion(with_scales=scales)
        p = codec.resolve({"chunk_frames": 16})
        dec = codec.decode(ClipHeader.of(m), p, codec.encode(m, p))
        assert metrics.object_space_error(m, dec).max() <= 0.01


def test_chunked_trials_agree_with_the_metric_chunk_by_chunk():
    """Per-chunk verdicts on a skeleton with non-consecutive subtrees and scales."""
    m = _breadth_first_motion(with_scales=True)
    shell = metrics.shell_distances(m.skeleton)
    probe = Probe.of(m, shell, 0.01)
    starts = np.array([0, 16, 32])
    rng = np.random.default_rng(9)
    outcomes = set()
    for joint in (1, 2, 5, 0):
        for kind, size in ((ROTATION, 3e-4), (TRANSLATION, 4e-3), (SCALE, 3e-4)):
            noise = rng.normal(0, size, (m.n_frames, 3)) * rng.uniform(0, 2, (m.n_frames, 1))
            values = probe.local[kind][:, joint].copy()
            values = quat.mul(values, quat.exp(noise)) if kind == ROTATION else values + noise
            candidate = m.copy()
            arrays = {ROTATION: candidate.rotations, TRANSLATION: candidate.translations, SCALE: candidate.scales}
            for k, a in probe.local.items():
                arrays[k][:] = a
            arrays[kind][:, joint] = values
            err = metrics.object_space_error(m, candidate, None).max(axis=1)
            expect = np.maximum.reduceat(err, starts) <= 0.01 * (1 - 1e-7)
            wanted = np.array([True, False, True])
            kept = probe.try_track_in_chunks(kind, joint, values, starts, wanted)
            assert np.array_equal(kept, expect & wanted)
            outcomes.update(kept[wanted].tolist())
    assert outcomes == {True, False}
    kept_state = (probe.pos.copy(), probe.rot.copy(), probe.wscale.copy())
    probe.refresh()
    for a, b in zip(kept_state, (probe.pos, probe.rot, probe.wscale)):
        assert np.allclose(a, b, atol=1e-12)
