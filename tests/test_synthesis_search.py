"""Transition search: the all-pairs matrix equals the pair-by-pair formula, candidates are
local minima, alignment is recovered, and bad pairs give clear errors."""

from __future__ import annotations

import numpy as np
import pytest

import mocapterm
from mocapterm.synthesis import SynthesisError, find_transitions
from mocapterm.synthesis import search as S
from mocapterm.synthesis.alignment import align
from mocapterm.synthesis.pairing import in_units


@pytest.fixture(scope="module")
def salsa(corpus):
    a = mocapterm.load(corpus / "bvh" / "60_01_scaled.bvh")
    b = mocapterm.load(corpus / "bvh" / "61_01_scaled.bvh")
    return a, b


def test_matrix_equals_the_pair_by_pair_distance(salsa):
    a, b = salsa
    a, b = a.slice(300, 420), b.slice(900, 1000)
    fa, fb = S.pair_features(a, b)
    k = 20
    offsets = S.window_offsets(k, 6)
    rows, cols = a.n_frames - k + 1, b.n_frames - k + 1
    d64 = S.cost_matrix(fa, fb, 0, rows, 0, cols, offsets, dtype=np.float64)
    d32 = S.cost_matrix(fa, fb, 0, rows, 0, cols, offsets)
    ii, jj = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    explicit = S.window_costs(fa, fb, ii.ravel(), jj.ravel(), offsets)[0].reshape(rows, cols)
    assert np.allclose(d64, explicit, rtol=1e-9, atol=1e-12)
    assert np.abs(d32 - explicit).max() < 1e-5 * explicit.max()


def test_exact_patches_equal_the_pair_by_pair_distance(salsa):
    a, b = salsa
    fa, fb = S.pair_features(a.slice(0, 400), b.slice(0, 400))
    k, radius = 30, 3
    ia, jb = np.array([10, 200, 350]), np.array([300, 5, 180])
    patches = S.exact_patches(fa, fb, ia, jb, k, radius)
    d = np.arange(-radius, radius + 1)
    for c in range(len(ia)):
        ii, jj = np.meshgrid(ia[c] + d, jb[c] + d, indexing="ij")
        explicit = S.window_costs(fa, fb, ii.ravel(), jj.ravel(), np.arange(k))[0].reshape(ii.shape)
        assert np.allclose(patches[c], explicit, rtol=1e-9, atol=1e-12)


def test_refining_stays_put_in_a_valley_of_equal_costs(salsa):
    """A clip against a copy of itself: every cell of the diagonal costs 0, and a refined
    candidate stays where it is instead of walking along the valley."""
    a = salsa[0].slice(0, 500)
    fa, fb = S.pair_features(a, a.copy())
    ia, jb = np.array([100, 250]), np.array([100, 250])
    ri, rj = S._refine(fa, fb, ia, jb, 36, (0, 465), (0, 465), False)
    assert ri.tolist() == [100, 250] and rj.tolist() == [100, 250]


def test_a_rigidly_moved_copy_is_found_with_its_alignment(salsa):
    a = salsa[0].slice(0, 900)
    turn, shift = 0.7, (1.5, 0.0, -2.0)
    b = align(a, turn, shift)                       # p_B = R(0.7) p_A + shift
    cands = find_transitions(a, b, n=3, window_s=0.3, min_play_s=0.0)
    best = cands[0]
    assert best.cost < 1e-6
    assert best.frame_a == best.frame_b
    # Placing B in A's frame undoes the move.
    back = align(b, best.rotation, best.offset)
    assert np.allclose(back.world_positions(), a.world_positions(), atol=1e-6)


def test_candidates_are_sorted_separated_and_inside_ranges(salsa):
    a, b = salsa
    cands = find_transitions(a, b, n=5, window_s=0.3, a_range=(500, 1500), b_range=(200, 1200))
    assert 1 <= len(cands) <= 5
    assert [c.cost for c in cands] == sorted(c.cost for c in cands)
    for c in cands:
        assert 500 <= c.frame_a and c.frame_a + c.window <= 1500
        assert 200 <= c.frame_b and c.frame_b + c.window <= 1200
    for x in range(len(cands)):
        for y in range(x):
            assert (abs(cands[x].frame_a - cands[y].frame_a) > cands[x].window
                    or abs(cands[x].frame_b - cands[y].frame_b) > cands[x].window)


def test_min_play_keeps_the_clip_ends_free(salsa):
    a, b = salsa
    for c in find_transitions(a, b, n=5, min_play_s=2.0):
        assert c.frame_a >= 240 and c.frame_b + c.window <= b.n_frames - 240


def test_candidates_are_local_minima_of_the_exact_cost(salsa):
    a, b = salsa
    a, b = a.slice(0, 600), b.slice(0, 600)
    fa, fb = S.pair_features(a, b)
    for c in find_transitions(a, b, n=3, min_play_s=0.0):
        i, j, k = c.frame_a, c.frame_b, c.window
        di, dj = np.meshgrid(np.arange(-1, 2), np.arange(-1, 2), indexing="ij")
        ci = np.clip(i + di.ravel(), 0, a.n_frames - k)
        cj = np.clip(j + dj.ravel(), 0, b.n_frames - k)
        around = S.to_cm(S.window_costs(fa, fb, ci, cj, np.arange(k))[0])
        assert c.cost <= around.min() + 1e-9


def test_self_transitions_skip_the_diagonal(salsa):
    a = salsa[0].slice(0, 800)
    for b in (a, a.copy()):                    # the same object, or the same take loaded twice
        for c in find_transitions(a, b, n=5, min_play_s=0.0):
            assert abs(c.frame_a - c.frame_b) >= c.window


def test_clips_shorter_than_a_window_have_no_transitions(salsa):
    assert find_transitions(salsa[0].slice(0, 20), salsa[1].slice(0, 20), window_s=0.3) == []


def test_local_minima_match_brute_force():
    rng = np.random.default_rng(5)
    d = rng.random((30, 40)).astype(np.float32)
    mask = S.local_minima(d)
    for i in range(30):
        for j in range(40):
            block = d[max(0, i - 1):i + 2, max(0, j - 1):j + 2]
            assert mask[i, j] == (d[i, j] <= block.min())


def test_other_units_and_rates_give_the_same_costs(salsa):
    a, b = salsa[0].slice(0, 600), salsa[1].slice(0, 600)
    base = find_transitions(a, b, n=1, min_play_s=0.0)[0]
    in_cm = find_transitions(a, in_units(b, "cm"), n=1, min_play_s=0.0)[0]
    assert in_cm.frame_a == base.frame_a and in_cm.frame_b == base.frame_b
    assert np.isclose(in_cm.cost, base.cost, rtol=1e-6)
    slower = find_transitions(a, b.resample(60.0), n=1, min_play_s=0.0)[0]   # resampled back to 120
    assert abs(slower.frame_a - base.frame_a) <= 40 or slower.cost <= base.cost + 2.0


def test_different_skeletons_name_the_joints(corpus, salsa):
    bandai = mocapterm.load(corpus / "bvh" / "bandai_walk_happy_001.bvh")
    with pytest.raises(SynthesisError, match=r"joints differ: hip \(only in the first\)"):
        find_transitions(salsa[0], bandai)


def test_one_renamed_joint_is_named(salsa):
    a = salsa[0].slice(0, 300)
    b = a.copy()
    b.skeleton.names[b.skeleton.index("lFoot")] = "leftFoot"
    with pytest.raises(SynthesisError) as err:
        find_transitions(a, b)
    assert "lFoot (only in the first)" in str(err.value) and "leftFoot (only in the second)" in str(err.value)


def test_search_work_grows_by_blocks_not_by_frames(salsa, monkeypatch):
    """Window sums run once per block of BLOCK_ROWS grid rows (two a block), and the exact
    pair-by-pair scoring only for a bounded number of candidates, whatever the length."""
    calls = {"sum": 0, "pairs": 0}
    real_sum, real_costs = S._window_sum, S.window_costs

    def count_sum(*args):
        calls["sum"] += 1
        return real_sum(*args)

    def count_costs(fa, fb, ia, jb, offsets):
        calls["pairs"] += np.size(ia)
        return real_costs(fa, fb, ia, jb, offsets)
    monkeypatch.setattr(S, "_window_sum", count_sum)
    monkeypatch.setattr(S, "window_costs", count_costs)
    a, b = salsa
    for frames in (600, 2200):
        calls.update(sum=0, pairs=0)
        find_transitions(a.slice(0, frames), b.slice(0, frames), n=5, min_play_s=0.0)
        rows = len(range(0, frames - 35, S.grid_step(a.fps)))     # window starts on the grid
        blocks = -(-rows // S.BLOCK_ROWS)
        assert calls["sum"] == 2 * blocks
        assert calls["pairs"] <= 16 * 9 * (2 * 5 + 8) + 2 * 5 + 8


def test_the_coarse_grid_finds_the_full_rate_candidates(salsa, monkeypatch):
    """At 120 fps the all-pairs grid takes every second window start; the refinement then
    finds the same transitions as a search over every frame pair (costs within 0.05 cm)."""
    a, b = salsa
    assert S.grid_step(120.0) == 2 and S.grid_step(30.0) == 1 and S.grid_step(60.0) == 1
    coarse = find_transitions(a, b, n=5)
    monkeypatch.setattr(S, "COARSE_RATE_HZ", 1e9)
    full = find_transitions(a, b, n=5)
    assert np.allclose([c.cost for c in coarse], [c.cost for c in full], atol=0.05)
