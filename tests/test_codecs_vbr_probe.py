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
