"""Transition search: two 4,000-frame clips, all frame pairs, against the naive per-pair loop.

    python benchmarks/bench_synthesis.py          # prints a Markdown table with ratios

Target (issue 6): the search for two 4,000-frame clips under 1 s on the 2-core machine.
The baseline is the same distance computed pair by pair in a Python loop (the paper's
formula: fit the rotation and floor translation, move B's cloud, sum the squared
distances; search.window_costs called for one pair at a time). Ratios are of CPU times
(both on one BLAS thread): wall times on the shared 2-core VM swing with the other jobs. A loop over all 16 million
pairs would take hours, so it is timed on a random sample of pairs and extrapolated to
every pair; the table says so.
"""

from __future__ import annotations

import os
import time

import numpy as np
from threadpoolctl import threadpool_limits
from common import CORPUS, best_of, machine, ms, table

import mocapterm
from mocapterm.core.motion import Motion
from mocapterm.synthesis import find_transitions
from mocapterm.synthesis import search as S

FRAMES = 4000
SAMPLE_PAIRS = 2000


def tiled(motion: Motion, frames: int) -> Motion:
    reps = -(-frames // motion.n_frames)
    return Motion.concatenate([motion] * reps).slice(0, frames)


def clips():
    """(label, A, B): 4,000 frames each, on one skeleton."""
    cmu_a = mocapterm.load(CORPUS / "bvh" / "01_03.bvh").slice(0, FRAMES)
    cmu_b = tiled(Motion.concatenate([mocapterm.load(CORPUS / "bvh" / "01_01.bvh"),
                                      mocapterm.load(CORPUS / "bvh" / "01_03.bvh")]), FRAMES)
    salsa_a = tiled(mocapterm.load(CORPUS / "bvh" / "60_01_scaled.bvh"), FRAMES)
    salsa_b = tiled(mocapterm.load(CORPUS / "bvh" / "61_01_scaled.bvh"), FRAMES)
    return [
        ("CMU 01_03 vs 01_01+01_03, 31 joints, 120 fps", cmu_a, cmu_b),
        ("CMU salsa 60_01 vs 61_01 (tiled), 43 joints, 120 fps", salsa_a, salsa_b),
        ("CMU 01_03 vs 01_01+01_03 at 30 fps (tiled), 31 joints", tiled(cmu_a.resample(30.0), FRAMES),
         tiled(cmu_b.resample(30.0), FRAMES)),
    ]


def best_cpu(fn, repeat: int = 5) -> float:
    """Best CPU time (all threads) of `repeat` runs: what the work costs whatever else the
    machine is running (wall times on a shared VM vary with the load)."""
    times = []

    def timed():
        t = time.process_time()
        fn()
        times.append(time.process_time() - t)
    best_of(timed, repeat=repeat)
    return min(times)


def naive_seconds_per_pair(fa, fb, k: int, offsets: np.ndarray, rng) -> float:
    """CPU seconds per pair of the pair-by-pair loop (one BLAS thread, like the search)."""
    rows, cols = fa.n_frames - k + 1, fb.n_frames - k + 1
    ii, jj = rng.integers(0, rows, SAMPLE_PAIRS), rng.integers(0, cols, SAMPLE_PAIRS)
    with threadpool_limits(limits=1, user_api="blas"):
        t = time.process_time()
        for i, j in zip(ii, jj):
            S.window_costs(fa, fb, [i], [j], offsets)
        return (time.process_time() - t) / SAMPLE_PAIRS


def main():
    rng = np.random.default_rng(0)
    rows = []
    for label, a, b in clips():
        k = S.window_frames(S.DEFAULT_WINDOW_S, a.fps)
        offsets = S.window_offsets(k, S.DEFAULT_SAMPLES)
        run = lambda: find_transitions(a, b, n=5, min_play_s=0.0)  # noqa: E731
        total = best_of(run, repeat=7)
        cpu = best_cpu(run)
        fa, fb = S.pair_features(a, b)
        search = best_cpu(lambda: S.search_features(fa, fb, k, n=5))
        pairs = (a.n_frames - k + 1) * (b.n_frames - k + 1)
        naive = naive_seconds_per_pair(fa, fb, k, offsets, rng) * pairs
        rows.append({"clips": label, "pairs": f"{pairs / 1e6:.1f} M", "window": f"{k} frames, {len(offsets)} sampled",
                     "find_transitions wall": ms(total),
                     "CPU time": ms(cpu),
                     "search only, CPU": ms(search),
                     "naive per-pair loop, CPU (extrapolated)": f"{naive:.0f} s",
                     "ratio (CPU)": f"{naive / cpu:,.0f}x"})
    print(f"Machine: {machine()}; naive loop timed on {SAMPLE_PAIRS} random pairs and "
          f"extrapolated to all pairs; mocapterm: best wall time of 7, best CPU time of 5 "
          f"(find_transitions: FK + features + search); load average {os.getloadavg()[0]:.1f}.\n")
    print(table(rows, ["clips", "pairs", "window", "find_transitions wall", "CPU time",
                       "search only, CPU", "naive per-pair loop, CPU (extrapolated)", "ratio (CPU)"]))


if __name__ == "__main__":
    main()
