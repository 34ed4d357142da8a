"""Transitions on real dance clips: seam metrics, foot contacts and clean-up."""

from __future__ import annotations

import numpy as np
import pytest

import mocapterm
from mocapterm.synthesis import compare_methods, find_transitions, make_transition
from mocapterm.synthesis import contacts as C
from mocapterm.synthesis import metrics as M
from mocapterm.synthesis.cleanup import pin_feet
from mocapterm.synthesis.pairing import in_units
from mocapterm.synthesis.cleanup import within_reach
from mocapterm.synthesis.judge import Judge
from mocapterm.synthesis.transition import choose_transition, resized, trial_metrics


def load(corpus, name):
    return mocapterm.load(corpus / "bvh" / f"{name}.bvh")


@pytest.fixture(scope="module")
def salsa(corpus):
    return load(corpus, "60_01_scaled"), load(corpus, "61_01_scaled")


# --- the done-when figures, on the corpus ----------------------------------------

@pytest.mark.parametrize("names", [("60_01_scaled", "61_01_scaled"), ("61_01_scaled", "60_01_scaled"),
                                   ("bandai_kick_normal_001", "bandai_bow_musical_001"),
                                   ("bandai_bow_musical_001", "bandai_kick_normal_001")])
def test_dance_transitions_are_smooth_and_do_not_skate(corpus, names):
    a, b = (load(corpus, n) for n in names)
    cand = find_transitions(a, b, n=1)[0]
    motion, reports = compare_methods(a, b, cand, "crossfade", window_s="auto")
    ours, cut, linear = reports
    assert (cut.method, linear.method) == ("cut", "linear")
    assert ours.metrics["seam_jerk_ratio"] <= 1.0
    assert ours.metrics["foot_skating_cm_s"] <= ours.metrics["source_foot_skating_cm_s"]
    assert ours.metrics["pose_jump_cm"] <= ours.metrics["source_pose_jump_p99_cm"]
    # The naive cut is the rough one the report shows beside it.
    assert cut.metrics["seam_jerk_ratio"] > 1.0 and cut.metrics["pose_jump_cm"] > ours.metrics["pose_jump_cm"]
    assert motion.n_frames == cand.frame_a + ours.candidate.window + (b.n_frames - ours.candidate.frame_b
                                                                       - ours.candidate.window) \
        + (ours.candidate.frame_a - cand.frame_a)


def test_inertialized_transition_keeps_the_frames_around_it(salsa):
    a, b = salsa
    cand = find_transitions(a, b, n=1)[0]
    motion, report = make_transition(a, b, cand, "inertialize", window_s=0.3, cleanup=False)
    t = report.candidate
    assert np.allclose(motion.rotations[:t.frame_a], a.rotations[:t.frame_a])
    tail = motion.n_frames - (b.n_frames - t.frame_b - t.window)
    pb = b.world_positions()[t.frame_b + t.window:]
    po = motion.world_positions()[tail:]
    # B after the window is B itself, moved rigidly: pairwise joint distances agree.
    assert np.allclose(np.linalg.norm(po[:, 0] - po[:, 5], axis=-1), np.linalg.norm(pb[:, 0] - pb[:, 5], axis=-1))
    assert 0 <= report.metrics["seam_jerk_ratio"] < 10


def test_auto_window_reports_what_it_tried(salsa):
    a, b = salsa
    cand = find_transitions(a, b, n=1)[0]
    _, report = make_transition(a, b, cand, "crossfade", window_s="auto")
    assert report.windows_tried and report.windows_tried[0][0] == 0.2
    chosen = report.candidate.window / a.fps
    assert any(abs(w - chosen) < 1e-9 for w, _ in report.windows_tried)
    assert report.to_json(a.fps)["windows_tried"]


@pytest.fixture(scope="module")
def walks(corpus):
    return load(corpus, "bandai_walk-turn-left_masculine_001"), load(corpus, "bandai_walk_happy_001")


@pytest.mark.parametrize("method", ["crossfade", "inertialize"])
def test_trial_seams_measure_what_the_whole_stitch_does(walks, method):
    a, b = walks
    judge = Judge([a, b], C.foot_joints(a.skeleton))
    for cand in find_transitions(a, b, n=3):
        c = resized(cand, 0.5, a.fps, a.n_frames, b.n_frames)
        trial = trial_metrics(a, b, c, method, judge)
        _, full = make_transition(a, b, c, method, judge=judge)
        assert trial["seam_jerk_ratio"] == pytest.approx(full.metrics["seam_jerk_ratio"], rel=1e-6)
        assert trial["foot_skating_cm_s"] == pytest.approx(full.metrics["foot_skating_cm_s"], abs=1e-6)


def test_candidate_and_window_are_chosen_together(walks):
    a, b = walks
    cands = find_transitions(a, b, n=5)
    judge = Judge([a, b], C.foot_joints(a.skeleton))
    # A candidate that cannot be smooth in front: it is passed over for a smooth one.
    bad = resized(cands[0], 0.2, a.fps, a.n_frames, b.n_frames)
    bad = type(bad)(bad.frame_a, bad.frame_b + 20, bad.cost, bad.window, bad.rotation + 2.0, bad.offset)
    n, chosen, tried = choose_transition(a, b, [bad] + cands, "crossfade", judge, choices=(0.2, 0.3))
    assert n > 0 and chosen.frame_b != bad.frame_b and min(r for _, r in tried) <= 1.0
    _, report = make_transition(a, b, [bad] + cands, "crossfade", window_s="auto", judge=judge)
    assert report.picked > 0 and report.metrics["seam_jerk_ratio"] <= 1.0
    assert report.to_json(a.fps)["picked"] == report.picked + 1
    # With a fixed window the first candidate is used as it is.
    _, fixed = make_transition(a, b, [bad] + cands, "crossfade", window_s=0.2, judge=judge)
    assert fixed.picked == 0 and fixed.candidate.frame_b == bad.frame_b


def test_the_bandai_walks_meet_smoothly_with_every_method(walks):
    """The issue's pair that ended at 1.01: with the candidate and window chosen together."""
    a, b = walks
    cands = find_transitions(a, b, n=5)
    for method in ("crossfade", "inertialize"):
        _, reports = compare_methods(a, b, cands, method, window_s="auto")
        ours = reports[0].metrics
        assert ours["seam_jerk_ratio"] <= 1.0
        assert ours["foot_skating_cm_s"] <= ours["source_foot_skating_cm_s"]


def test_the_windows_of_a_stitch_are_chosen_together(corpus, monkeypatch):
    """Two seams 8 frames apart in the middle clip: if the first takes its smooth 0.3 s
    window the second only fits 0.2 s (ratio 3.0); chosen together, the first takes
    0.2 s (1.5) and the second its smooth 0.3 s (0.8): fewer, milder rough seams."""
    from mocapterm.synthesis import Candidate
    from mocapterm.synthesis import transition as T
    clip = load(corpus, "bandai_kick_normal_001")
    ratios = {(0, 6): 1.5, (0, 9): 0.9, (1, 6): 3.0, (1, 9): 0.8}
    monkeypatch.setattr(T, "trial_metrics", lambda a, b, c, method, judge, k, **kw:
                        {"seam_jerk_ratio": ratios.get((k, c.window), 5.0)})
    seams = [Candidate(50, 40, 1.0, 9), Candidate(48, 60, 1.0, 9)]       # B's seam 44, A's 52
    out = T.auto_windows([clip, clip, clip], seams, 0, clip.n_frames, "crossfade", None)
    assert [c.window for c in out] == [6, 9]
    assert [c.seam_b for c in out[:1]] == [44] and [c.seam_a for c in out[1:]] == [52]
    assert out[1].frame_a >= out[0].frame_b + out[0].window


def test_straight_legs_give_way_along_the_leg_not_at_the_knee():
    hip = np.zeros(3)
    straight = np.array([hip, [0, -0.5, 0], [0, -1.0, 0]])          # fully extended, 1 m
    bent = np.array([hip, [0.2, -0.45, 0], [0, -0.9, 0]])
    target = np.array([[0.02, -0.98, 0.0]])                         # 2 cm aside, 2 cm up
    out = within_reach(straight[None], target)[0]
    assert np.linalg.norm(out - hip) == pytest.approx(1.0)          # keeps its extension
    assert np.allclose(out / np.linalg.norm(out), target[0] / np.linalg.norm(target[0]))
    near = np.array([[0.02, -0.88, 0.0]])
    assert np.allclose(within_reach(bent[None], near), near)         # a bent leg reaches it
    # Between the two the rule blends: the reach changes smoothly with the leg's extension.
    legs = np.array([np.array([hip, [0.5 * np.sin(a), -0.5 * np.cos(a), 0], [0, -np.cos(a), 0]])
                     for a in np.linspace(0.0, 0.4, 200)])
    reach = np.linalg.norm(within_reach(legs, np.repeat(target, 200, axis=0)), axis=-1)
    assert np.abs(np.diff(reach)).max() < 0.002


def test_resized_windows_keep_the_seam(salsa):
    a, b = salsa
    cand = find_transitions(a, b, n=1)[0]
    longer = resized(cand, 0.8, a.fps, a.n_frames, b.n_frames)
    assert longer.window == 96 and abs(longer.seam_a - cand.seam_a) <= 1 and abs(longer.seam_b - cand.seam_b) <= 1


# --- contacts, clean-up, metrics -----------------------------------------------------------

def test_feet_are_found_by_name_and_by_shape(salsa, corpus):
    sk = salsa[0].skeleton
    assert [sk.names[j] for j in C.foot_joints(sk)] == ["rFoot", "lFoot"]
    renamed = sk.copy()
    renamed.names = [f"j{i}" for i in range(renamed.n_joints)]
    lowest = {renamed.names[j] for j in C.foot_joints(renamed)}
    assert len(lowest) == 2 and all(C.foot_joints(renamed))


def test_contacts_do_not_depend_on_the_length_unit(salsa):
    a = salsa[0].slice(0, 900)
    feet = C.foot_joints(a.skeleton)
    in_m = C.detect_contacts(a, feet)
    in_cm = C.detect_contacts(in_units(a, "cm"), feet)
    assert in_m.any() and np.array_equal(in_m, in_cm)
    assert 0.05 < in_m.mean() < 0.95


def test_clean_flags_drops_flickers_then_fills_gaps():
    mask = np.zeros((40, 1), bool)
    mask[2:12] = True          # a contact
    mask[14:16] = True         # a flicker, dropped (it must not bridge to the next)
    mask[20:30] = True
    mask[31:38] = True         # a one-frame gap, filled
    out = C.clean_flags(mask, fps=30.0, min_s=0.1, max_gap_s=0.1)
    assert not out[12:20].any() and out[20:38].all() and out[2:12].all()


def test_pinning_holds_a_planted_foot_still(salsa):
    a = salsa[0].slice(0, 600)
    feet = C.foot_joints(a.skeleton)
    contacts = C.detect_contacts(a, feet)
    out, info = pin_feet(a, contacts, feet, [(0, a.n_frames)])
    steps = M.planted_steps_cm_s(out, feet, contacts)
    before = M.planted_steps_cm_s(a, feet, contacts)
    # Pinned feet stand still (well under a mm/s), except where a leg would have to stretch
    # past its reach or bend a near-straight knee (there the foot gives way along the leg).
    assert np.median(steps) < 0.05 and np.percentile(steps, 90) < 0.5 and steps.max() < 5.0
    assert steps.mean() < 0.05 * before.mean()
    assert all(v["frames"] > 0 for v in info.values())


def test_seam_metrics_of_a_clip_against_itself(salsa):
    a = salsa[0]
    feet = C.foot_joints(a.skeleton)
    stats = M.SourceStats.of(a, feet)
    ref = M.pooled([stats])
    m = M.seam_metrics(a, (0, a.n_frames), stats.contacts, feet, ref)
    assert m["max_acceleration_cm_s2"] >= ref["acceleration_p99_cm_s2"]      # the max is over all
    assert np.isclose(m["foot_skating_cm_s"], ref["foot_skating_cm_s"])


def test_acceleration_of_a_constant_velocity_is_zero():
    pos = np.cumsum(np.ones((20, 3, 3)), axis=0)
    assert np.allclose(M.accelerations_cm(pos, 30.0), 0.0)
    assert np.allclose(M.jumps_cm(pos), np.sqrt(3))
