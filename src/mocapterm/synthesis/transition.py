"""One transition from clip A into clip B, and the report that judges it.

``make_transition(a, b, candidate, method=...)`` stitches A into B through a candidate
(from search.find_transitions), pins planted feet through the seam (cleanup.py) and
measures the seam (metrics.py). ``compare_methods`` does it for several methods on the
same candidate, so a report shows a crossfade beside a naive cut and a linear crossfade.

``window_s="auto"`` tries the windows of AUTO_WINDOWS_S, shortest first, on excerpts
around the seam (feet cleaned, as in the output) and keeps the first whose seam jerk ratio
is at most 1: a short blend where the clips meet well, a longer one where they do not.
Given several candidates it tries them cheapest first and takes the first that some
window makes smooth (else the smoothest seam of all): the pose distance ranks the
candidates, the seam metric accepts one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..core.motion import Motion
from .blending import PRECEDING
from .contacts import foot_joints
from .features import window_frames
from .judge import Judge, SeamReport
from .metrics import DEFAULT_MARGIN_S
from .pairing import SynthesisError, prepare_pair
from .search import Candidate
from .stitching import stitch

BASELINES = ("cut", "linear")
AUTO_WINDOWS_S = (0.2, 0.3, 0.5, 0.8, 1.2)


def resized(candidate: Candidate, window_s: float | None, fps: float, n_a: int, n_b: int) -> Candidate:
    """The candidate with another window length, centred on the same seam frames."""
    if window_s is None:
        return candidate
    k = min(window_frames(window_s, fps), n_a, n_b)
    if k == candidate.window:
        return candidate
    fa = int(np.clip(candidate.seam_a - k // 2, 0, n_a - k))
    fb = int(np.clip(candidate.seam_b - k // 2, 0, n_b - k))
    return replace(candidate, frame_a=fa, frame_b=fb, window=k)


EXCERPT_PAD_S = 1.0    # clip time kept beyond a seam region in trials: room for the feet's fades


def _run_start(contacts: np.ndarray, frame: int) -> int:
    """The first frame of the contact runs (any foot) that hold `frame`, else `frame`."""
    held = contacts[frame] if 0 <= frame < len(contacts) else np.zeros(contacts.shape[1:], bool)
    start = frame
    for foot in np.flatnonzero(held):
        free = np.flatnonzero(~contacts[:frame, foot])
        start = min(start, int(free[-1]) + 1 if len(free) else 0)
    return start


def trial_metrics(a: Motion, b: Motion, candidate: Candidate, method: str, judge: Judge, k: int = 0, *,
                  cleanup: bool = True, options: dict | None = None) -> dict:
    """The seam metrics of a transition from clip k (a) into clip k + 1 (b) made on
    excerpts around it, feet cleaned as in the full stitch: cheap enough to try many.

    The excerpts keep EXCERPT_PAD_S beyond the seam region, and A's reaches back to the
    start of any contact under way there, so a pinned foot lands where it does in the
    whole stitch."""
    pad = int(round((judge.margin_s + EXCERPT_PAD_S) * a.fps)) + 2
    lo_a = _run_start(judge.stats[k].contacts, max(0, candidate.frame_a - pad))
    hi_a = candidate.frame_a + candidate.window
    lo_b = max(0, candidate.frame_b - PRECEDING)
    hi_b = min(b.n_frames, candidate.frame_b + candidate.window + pad)
    local = replace(candidate, frame_a=candidate.frame_a - lo_a, frame_b=candidate.frame_b - lo_b)
    ex_b = b.slice(lo_b, hi_b)
    st = stitch([a.slice(lo_a, hi_a), ex_b], [local], 0, ex_b.n_frames, method, options)
    sub = judge.excerpt(k, (lo_a, hi_a), (lo_b, hi_b))
    return sub.finish(st, [local], method, cleanup=cleanup)[1][0].metrics


def choose_window(a: Motion, b: Motion, candidate: Candidate, method: str, judge: Judge, k: int = 0, *,
                  choices=AUTO_WINDOWS_S, cleanup: bool = True,
                  options: dict | None = None) -> tuple[Candidate, list]:
    """The shortest window of `choices` whose seam jerk ratio (feet cleaned) is <= 1, else
    the smoothest, and every (seconds, ratio) tried."""
    tried, best = [], None
    for seconds in sorted(choices):
        c = resized(candidate, seconds, a.fps, a.n_frames, b.n_frames)
        ratio = trial_metrics(a, b, c, method, judge, k, cleanup=cleanup, options=options)["seam_jerk_ratio"]
        tried.append((seconds, ratio))
        if best is None or ratio < best[1]:
            best = (c, ratio)
        if ratio <= 1.0:
            return c, tried
    return best[0], tried


def choose_transition(a: Motion, b: Motion, candidates: list[Candidate], method: str, judge: Judge,
                      k: int = 0, **kwargs) -> tuple[int, Candidate, list]:
    """The window and the candidate chosen together: the cheapest candidate (by pose
    distance) that some window of choose_window makes smooth (jerk ratio <= 1), else the
    smoothest of all. Returns (index, resized candidate, its windows tried)."""
    best = None
    for n, cand in enumerate(candidates):
        c, tried = choose_window(a, b, cand, method, judge, k, **kwargs)
        ratio = min(r for _, r in tried)
        if ratio <= 1.0:
            return n, c, tried
        if best is None or ratio < best[0]:
            best = (ratio, n, c, tried)
    return best[1:]


WINDOW_COST_PER_S = 1e-3   # in auto_windows: among smooth seams, shorter windows win


def auto_windows(clips: list[Motion], transitions: list[Candidate], start: int, stop: int,
                 method: str, judge: Judge, *, min_segment: int = 0, options: dict | None = None,
                 choices=AUTO_WINDOWS_S, cleanup: bool = True) -> list[Candidate]:
    """The windows of every seam of a stitch, chosen together.

    Each seam is tried (trial_metrics) with the windows of `choices`, shortest first, up to
    the first smooth one (a longer window is never better: no smoother by the rule, and it
    leaves its neighbours less room), and as it stands. Then one window per seam is picked
    by dynamic programming over the chain of seams: every segment keeps `min_segment`
    frames between its two windows, and the sum of the seams' costs is least, a seam
    costing 1 + its jerk ratio where that is over 1 and WINDOW_COST_PER_S a second of
    window where it is smooth (so: as few rough seams as possible, then as smooth, then
    as short). Choosing seam by seam instead let a long window eat the room its
    neighbour needed, on a graph walk's short nodes.
    """
    if not transitions:
        return []
    options_of = [_window_options(clips[n], clips[n + 1], t, method, judge, n, choices, cleanup, options)
                  for n, t in enumerate(transitions)]

    def cost(ratio, c):
        return 1.0 + ratio if ratio > 1.0 else WINDOW_COST_PER_S * c.window / clips[0].fps

    # best[n][m]: least cost of seams 0..n with seam n at its option m; back[n][m]: the choice before.
    best, back = [], []
    for n, opts in enumerate(options_of):
        row, links = [], []
        for c, ratio in opts:
            if n == 0:
                prev = (0.0, -1) if c.frame_a - start >= min_segment else (np.inf, -1)
            else:
                prev = min(((best[-1][i], i) for i, (p, _) in enumerate(options_of[n - 1])
                            if c.frame_a - (p.frame_b + p.window) >= min_segment), default=(np.inf, -1))
            fits_end = n + 1 < len(options_of) or stop - (c.frame_b + c.window) >= min_segment
            row.append(prev[0] + cost(ratio, c) if fits_end else np.inf)
            links.append(prev[1])
        best.append(row)
        back.append(links)
    m = int(np.argmin(best[-1]))
    if not np.isfinite(best[-1][m]):
        return list(transitions)        # nothing fits better than the windows as they stand
    out = []
    for n in range(len(options_of) - 1, -1, -1):
        out.append(options_of[n][m][0])
        m = back[n][m]
    return out[::-1]


def _window_options(a, b, t, method, judge, k, choices, cleanup, options) -> list[tuple[Candidate, float]]:
    """(candidate, seam jerk ratio) for the transition as it stands and resized to each of
    `choices`, shortest first, up to the first smooth one."""
    tried = {}

    def trial(c):
        if c.window not in tried:
            tried[c.window] = (c, trial_metrics(a, b, c, method, judge, k, cleanup=cleanup,
                                                options=options)["seam_jerk_ratio"])
        return tried[c.window][1]
    trial(t)
    for seconds in sorted(choices):
        if trial(resized(t, seconds, a.fps, a.n_frames, b.n_frames)) <= 1.0:
            break
    return list(tried.values())


def make_transition(a: Motion, b: Motion, candidate: Candidate | Sequence[Candidate],
                    method: str = "crossfade", *, window_s: float | str | None = None,
                    cleanup: bool = True, feet: list[str] | None = None,
                    options: dict | None = None, judge: Judge | None = None,
                    margin_s: float = DEFAULT_MARGIN_S) -> tuple[Motion, SeamReport]:
    """A[:frame_a] + transition + B[frame_b + window:] as one motion, and its seam report.

    `method` names a registered synthesizer (crossfade, linear, inertialize, cut, or a
    plugin's); `options` go to it (e.g. {"decay": "spring"}); `window_s` (seconds, or
    "auto") changes the window length around the same seam. `candidate` may be a list
    (best first, as find_transitions returns them): with an auto window the candidate and
    the window are chosen together (choose_transition), else the first is used; the
    report's `picked` says which. With `cleanup`, planted feet are pinned with IK.
    """
    a, b = prepare_pair(a, b)
    candidates = [candidate] if isinstance(candidate, Candidate) else list(candidate)
    if not candidates:
        raise SynthesisError("make_transition needs at least one candidate transition")
    if judge is None:
        judge = Judge([a, b], foot_joints(a.skeleton, feet), margin_s)
    tried, picked = None, 0
    if window_s == "auto":
        picked, chosen, tried = choose_transition(a, b, candidates, method, judge, cleanup=cleanup,
                                                  options=options)
    else:
        chosen = resized(candidates[0], window_s, a.fps, a.n_frames, b.n_frames)
    stitched = stitch([a, b], [chosen], 0, b.n_frames, method, options)
    motion, reports = judge.finish(stitched, [chosen], method, cleanup=cleanup)
    reports[0].windows_tried = tried
    reports[0].picked = picked
    return motion, reports[0]


def compare_methods(a: Motion, b: Motion, candidate: Candidate | Sequence[Candidate],
                    method: str = "crossfade", *, baselines=BASELINES, feet: list[str] | None = None,
                    margin_s: float = DEFAULT_MARGIN_S, **kwargs) -> tuple[Motion, list[SeamReport]]:
    """The transition by `method` (cleaned up), then the baselines on the same candidate
    and window (not cleaned: a naive cut and a plain linear crossfade as they are)."""
    a, b = prepare_pair(a, b)
    judge = Judge([a, b], foot_joints(a.skeleton, feet), margin_s)
    motion, report = make_transition(a, b, candidate, method, judge=judge, **kwargs)
    reports = [report]
    for name in baselines:
        if name != method:
            base = make_transition(a, b, report.candidate, name, cleanup=False, judge=judge)[1]
            base.picked = report.picked
            reports.append(base)
    return motion, reports
