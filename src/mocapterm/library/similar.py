"""Similar clips and near-duplicate takes, by matching descriptor windows (brute force numpy).

Every catalogued clip's windows are laid end to end in one float32 array (``Index``), with
``PAD`` empty windows between clips so a query may overhang a clip's start or end. A query
is the query clip's windows at all 15 phases (``descriptors.all_phases``).

1. **Coarse**: up to ``COARSE_WINDOWS`` of the query's windows (evenly spread) against every
   position of the array at once: one matrix product gives every window-to-window dot
   product, shifted sums give the distance of the query placed at every offset. Offsets
   whose windows fall in two clips, or cover less than ``MIN_COVER`` of the query, are out.
   The best offset of each clip is kept, and the best ``REFINE`` clips go on.
2. **Refine**: all the query's windows, at every phase, at the coarse offset and the
   windows around it: the best (phase, offset) places the match to the 30 Hz frame.

The distance is the root mean square difference of the ten features over the windows
that overlap, in hundredths of a limb length (int8 steps); the score is ``1 / (1 + d /
SCORE_SCALE)``: 1 for the same motion, 0.5 at ``SCORE_SCALE``. Brute force is enough:
10,000 clips of a minute are 1.2 million windows, one 10 x 16 matrix product (see
docs/benchmarks.md); an approximate nearest-neighbour index would add a dependency and
lose the frame-exact placement.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import descriptors as _d

PAD = 16                  # empty windows between clips (8 s of overhang)
COARSE_WINDOWS = 16       # query windows the coarse pass uses (half as many in a large index)
MIN_COVER = 0.5           # share of the query a match must overlap
REFINE = 16               # clips the refinement looks at
COARSE_STRIDE = 2         # offsets the coarse pass tries in a large index: every other window
SMALL_INDEX = 1 << 18     # windows (36 h of motion): below this, every offset is tried
REFINE_REACH = 2          # windows either side of a coarse offset
CANDIDATES = 3            # coarse offsets (local minima) refined for each clip
MISSING_COST = 20.0       # int8 steps a query pays for the share of it that overhangs the clip
SCORE_SCALE = 6.0         # int8 steps (6% of a limb length) where the score is 0.5
DUPLICATE_DISTANCE = 9.0  # at most this distance once each feature's constant offset is taken out ...
DUPLICATE_SHAPE = 0.85    # ... the features moving alike (see _shape_agreement) ...
DUPLICATE_COVER = 0.6     # ... over at least this share of the shorter clip ...
DUPLICATE_MIN_WINDOWS = 6 # ... and at least 3 s (a shorter overlap says too little): a duplicate
FRAME_DISTANCE_FACTOR = 1.5  # frames vary more than window means: the distance allowed is this much larger
CANDIDATE_DISTANCE = 20.0 # the looser first stage, on stored windows only
CANDIDATE_SHAPE = 0.5


@dataclass
class Match:
    """A clip like the query: its catalogue path, the matching frames [start, end) in the
    clip's own frame numbers, the distance and the score (higher is more alike)."""

    path: str
    start: int
    end: int
    distance: float
    score: float
    query_start: int = 0        # 30 Hz frame of the query where the match starts (duplicates)

    def to_json(self) -> dict:
        return {"file": self.path, "start": int(self.start), "end": int(self.end),
                "score": round(float(self.score), 4)}


SHAPE_MIN_SPREAD = 4.0    # int8 steps: a feature that moves less than this says nothing of shape


def _shape_agreement(a: np.ndarray, b: np.ndarray, valid: np.ndarray) -> float:
    """How alike two window sequences move over the windows both have: for each feature,
    1 - |da - db|^2 / (|da|^2 + |db|^2), with d the deviations from each one's own mean
    (1 the same movement, 0 unrelated, below 0 opposite), averaged over the features that
    move (spread at least SHAPE_MIN_SPREAD). A retarget keeps every feature near 1;
    another take of the same move differs in some (an arm's swing, a stride)."""
    a, b = a[valid].astype(np.float64), b[valid].astype(np.float64)
    if len(a) < 2:
        return 0.0
    da, db = a - a.mean(0), b - b.mean(0)
    den = (da ** 2).sum(0) + (db ** 2).sum(0)
    per = 1.0 - ((da - db) ** 2).sum(0) / np.maximum(den, 1e-9)
    moving = np.sqrt(den / (2 * len(a))) >= SHAPE_MIN_SPREAD
    if moving.sum() < 3:
        return float(per[den > 0].mean()) if (den > 0).any() else 1.0
    return float(per[moving].mean())


def score_of(distance: float) -> float:
    return 1.0 / (1.0 + distance / SCORE_SCALE)


class Index:
    """All catalogued descriptors in one array. ``paths``, ``fps`` and ``frames`` per clip;
    ``offsets[c]`` is where clip c's windows start in ``windows``."""

    def __init__(self, rows):
        self.paths, self.fps, self.frames, self.frames30, parts = [], [], [], [], []
        for path, fps, frames, frames30, blob in rows:
            w = _d.decode_windows(blob)
            if len(w) == 0:
                continue
            self.paths.append(path)
            self.fps.append(float(fps or _d.RATE))
            self.frames.append(int(frames or 0))
            self.frames30.append(int(frames30 or len(w) * _d.WINDOW))
            parts.append(w)
        self._lay_out(parts)
        self._coarse_arrays()

    def _lay_out(self, parts: list[np.ndarray]) -> None:
        """The clips' windows end to end, PAD empty windows before, between and after."""
        lengths = np.array([len(w) for w in parts], np.int64)
        self.lengths = lengths
        self.offsets = PAD + np.concatenate([[0], np.cumsum(lengths + PAD)[:-1]]).astype(np.int64) \
            if len(parts) else np.zeros(0, np.int64)
        total = int(lengths.sum() + PAD * (len(parts) + 1))
        self.windows = np.zeros((total, _d.FEATURES), np.float32)
        self.owner = np.full(total, -1, np.int32)
        for c, w in enumerate(parts):                    # a loop over clips, not windows
            o = self.offsets[c]
            self.windows[o:o + len(w)] = w
            self.owner[o:o + len(w)] = c

    def _coarse_arrays(self) -> None:
        """What the coarse pass reads: squared norms, real-window flags, each offset's clip
        (``segment``) and the clip of the last real window at or before it (``last_owner``),
        and every stride-th window kept contiguous."""
        total = len(self.windows)
        self.norms = np.einsum("ij,ij->i", self.windows, self.windows)
        self.real = (self.owner >= 0).astype(np.float32)
        # segment[o]: the clip whose offsets o belongs to (its leading pad and its windows);
        # last_owner[o]: the clip of the last real window at or before o.
        starts = np.zeros(total, np.int32)
        if len(self.offsets):
            starts[self.offsets - PAD] = 1
        self.segment = np.maximum(np.cumsum(starts) - 1, 0).astype(np.int32)
        self.last_owner = np.maximum.accumulate(self.owner) if total else self.owner
        self.stride = COARSE_STRIDE if total > SMALL_INDEX else 1
        self.coarse_windows = np.ascontiguousarray(self.windows[::self.stride])
        self.coarse_norms = np.ascontiguousarray(self.norms[::self.stride])
        self.coarse_real = np.ascontiguousarray(self.real[::self.stride])

    def __len__(self) -> int:
        return len(self.paths)

    @classmethod
    def from_catalog(cls, cat) -> "Index":
        return cls(cat.descriptor_rows())

    def clip_windows(self, c: int) -> np.ndarray:
        o = self.offsets[c]
        return self.windows[o:o + self.lengths[c]]

    # --- the coarse pass ------------------------------------------------------------------

    def coarse(self, query: np.ndarray, exclude: int | None = None) -> list[tuple[int, list[int]]]:
        """The best ``REFINE`` clips for ``query`` [W, FEATURES] (int8 steps), best first,
        each with up to ``CANDIDATES`` window offsets of the query's first window (the
        lowest local minima: a walk matches a cycle away too); ``exclude`` leaves one out.

        Offsets go by ``COARSE_STRIDE`` windows in a large index (the refinement looks
        either side; a small index tries every one, so short walk cycles are not skipped). Clip
        c's offsets are the array positions from PAD before its first window to its last
        window, so the clips' ranges tile the array and one ``minimum.reduceat`` gives each
        clip's best; an offset whose last sampled window lies in the next clip is out."""
        n_q = len(query)
        if n_q == 0 or len(self) == 0:
            return []
        step = self.stride
        # Sampled query windows a multiple of the stride apart: every offset tried then meets
        # only the windows of ``coarse_windows`` (every stride-th one, kept contiguous).
        sampled = COARSE_WINDOWS if step == 1 else COARSE_WINDOWS // 2
        pos = np.unique((np.linspace(0, n_q - 1, min(sampled, n_q)) // step).astype(np.int64)) * step
        q = query[pos].astype(np.float32)
        n = len(self.windows) - int(pos[-1])
        if n <= 0:
            return []
        n_c = len(range(0, n, step))
        dots = q @ self.coarse_windows.T                            # [S, N / stride]
        q2 = np.einsum("ij,ij->i", q, q)
        total = np.zeros(n_c, np.float32)
        count = np.zeros(n_c, np.float32)
        term = np.empty(n_c, np.float32)
        for i, p in enumerate(pos // step):                         # a loop over <= 16 windows
            sl = slice(p, p + n_c)
            np.multiply(dots[i, sl], -2.0, out=term)
            term += self.coarse_norms[sl]
            total += term
            np.multiply(self.coarse_real[sl], q2[i], out=term)
            total += term
            count += self.coarse_real[sl]
        at = np.arange(0, n, step)
        segment = self.segment[0:n:step]                            # views, not gathers
        good = self.last_owner[pos[-1]:pos[-1] + n:step] == segment
        good &= count >= np.float32(MIN_COVER * len(pos))
        if exclude is not None:
            good &= segment != exclude
        missing = np.float32(MISSING_COST) * (1.0 - count / np.float32(len(pos)))
        count *= np.float32(_d.FEATURES)
        np.maximum(count, 1.0, out=count)
        total /= count
        total += missing * missing
        dist = np.where(good, total, np.float32(np.inf))
        firsts = np.searchsorted(at, self.offsets - PAD)
        firsts = np.minimum(firsts, len(at) - 1)
        per_clip = np.minimum.reduceat(dist, firsts)
        per_clip[np.diff(np.concatenate([firsts, [len(at)]])) <= 0] = np.inf
        best = np.argsort(per_clip)[:REFINE]
        best = best[np.isfinite(per_clip[best])]
        return [(int(c), self._minima(dist, at, int(c))) for c in best]

    def _minima(self, dist: np.ndarray, at: np.ndarray, c: int) -> list[int]:
        """Clip c's lowest local minima of the coarse distance (window offsets into the clip)."""
        lo, hi = np.searchsorted(at, [self.offsets[c] - PAD, self.offsets[c] + self.lengths[c]])
        d = dist[lo:hi]
        left = np.concatenate([[np.inf], d[:-1]])
        right = np.concatenate([d[1:], [np.inf]])
        minima = np.flatnonzero((d <= left) & (d <= right) & np.isfinite(d))
        best = minima[np.argsort(d[minima])][:CANDIDATES]
        return [int(at[lo + m] - self.offsets[c]) for m in best]

    # --- refinement -------------------------------------------------------------------------

    def refine(self, phases: np.ndarray, c: int, offset: int, shift30: np.ndarray,
               centred: bool = False) -> tuple[float, int, int]:
        """(distance, 30 Hz frame of clip c where the query starts, overlap in windows) of
        the best placement of ``phases`` [P, W, FEATURES] near window ``offset``;
        ``shift30[p]`` is how many 30 Hz frames phase p starts after the query's start."""
        cw = self.clip_windows(c).astype(np.float32)
        n_q = phases.shape[1]
        padded = np.full((len(cw) + 2 * (n_q + REFINE_REACH), _d.FEATURES), np.nan, np.float32)
        base = n_q + REFINE_REACH
        padded[base:base + len(cw)] = cw
        starts = np.arange(offset - REFINE_REACH, offset + REFINE_REACH + 1)
        starts = starts[(starts + base >= 0) & (starts + base + n_q <= len(padded))]
        views = np.stack([padded[s + base:s + base + n_q] for s in starts])       # [S, W, F]
        diff = phases[:, None] - views[None]                                         # [P, S, W, F]
        valid = np.isfinite(diff[..., 0])
        diff = np.where(valid[..., None], diff, 0.0)
        if centred:   # a constant offset a feature has all along (a retarget's posture) is forgiven
            diff = diff - diff.sum(-2, keepdims=True) / np.maximum(valid.sum(-1), 1)[..., None, None]
            diff = np.where(valid[..., None], diff, 0.0)
        sq = diff ** 2
        cover = valid.sum(-1)
        dist = np.where(cover >= max(1, MIN_COVER * n_q), sq.sum((-1, -2)) / np.maximum(cover * _d.FEATURES, 1), np.inf)
        ranked = dist + (MISSING_COST * (1.0 - cover / n_q)) ** 2     # more overlap wins a near tie
        p, s = np.unravel_index(np.argmin(ranked), dist.shape)
        start30 = int(starts[s]) * _d.WINDOW - int(shift30[p])
        shape = _shape_agreement(phases[p], views[s], valid[p, s]) if centred else 1.0
        return float(np.sqrt(dist[p, s])), start30, int(cover[p, s]), shape

    def best_placement(self, phases, c: int, offsets: list[int], shift30, centred: bool = False
                       ) -> tuple[float, int, int, float]:
        """The best ``refine`` result over the coarse candidate offsets."""
        tried = [self.refine(phases, c, o, shift30, centred) for o in offsets]
        return min(tried, key=lambda r: r[0]) if tried else (float("inf"), 0, 0, 0.0)

    def search(self, phases: np.ndarray, shift30: np.ndarray, query_frames30: int, limit: int = 10,
               exclude: int | None = None) -> list[Match]:
        """The clips most like a query (its windows at each phase, see ``refine``), best
        first, with the frames that match in each clip's own numbering."""
        out = []
        for c, offsets in self.coarse(phases[0], exclude):
            dist, start30, cover, _ = self.best_placement(phases, c, offsets, shift30)
            if not np.isfinite(dist):
                continue
            out.append(self._match(c, dist, start30, query_frames30))
        out.sort(key=lambda m: m.distance)
        return out[:limit]

    def _match(self, c: int, dist: float, start30: int, length30: int) -> Match:
        lo = max(0, start30)
        hi = min(self.frames30[c], start30 + length30)
        scale = self.fps[c] / _d.RATE
        frames = self.frames[c] or int(round(self.frames30[c] * scale))
        start = min(int(round(lo * scale)), max(frames - 1, 0))
        end = max(start + 1, min(frames, int(round(hi * scale))))
        return Match(self.paths[c], start, end, dist, score_of(dist), query_start=lo - start30)


def query_phases(body) -> tuple[np.ndarray, np.ndarray, int]:
    """A loaded query's windows at all 15 phases (int8 steps, quantised as stored), each
    phase's start in 30 Hz frames, and the query's 30 Hz length."""
    features = _d.frame_features(body)
    phases = np.clip(np.rint(_d.all_phases(features)), -127, 127).astype(np.float32)
    return phases, np.arange(_d.WINDOW), body.n_frames


def stored_phases(windows: np.ndarray, steps: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """Sub-window phases of stored windows (a catalogued clip has only phase 0):
    [steps, W-1, FEATURES] and their 30 Hz starts. A window shifted by a fraction f is
    the difference of the features' running sum at k + 1 + f and k + f; the running sum is
    known at whole windows and interpolated between them by a Catmull-Rom cubic, which is
    exact for motion that is locally quadratic (a linear blend of the means is not)."""
    w = windows.astype(np.float64)
    if len(w) < 2:
        return w[None].astype(np.float32), np.zeros(1, np.int64)
    total = np.concatenate([np.zeros((1, w.shape[1])), np.cumsum(w, axis=0)])     # [W+1, F]
    frac = np.arange(steps) / steps
    k = np.arange(len(w))                                                           # knots 0..W-1
    out = []
    for f in frac:                                              # a loop over the few phases
        at = lambda x: _catmull_rom(total, x)   # noqa: E731
        out.append(at(k[:-1] + 1 + f) - at(k[:-1] + f))
    return np.stack(out).astype(np.float32), np.rint(frac * _d.WINDOW).astype(np.int64)


def _catmull_rom(knots: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Values [len(x), F] of the Catmull-Rom spline through ``knots`` [K, F] at positions x."""
    n = len(knots)
    i = np.clip(np.floor(x).astype(np.int64), 0, n - 2)
    t = (x - i)[:, None]
    p0, p1 = knots[np.maximum(i - 1, 0)], knots[i]
    p2, p3 = knots[i + 1], knots[np.minimum(i + 2, n - 1)]
    return 0.5 * (2 * p1 + (p2 - p0) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t ** 2
                  + (3 * p1 - p0 - 3 * p2 + p3) * t ** 3)


# --- duplicates -------------------------------------------------------------------------------

@dataclass
class Pair:
    a: int
    b: int
    distance: float
    a_start: int      # frames of a and b that overlap, each in its own numbering
    a_end: int
    b_start: int
    b_end: int


def duplicate_pairs(index: Index, exact=None, progress=None) -> list[Pair]:
    """Pairs of clips whose motion is the same over most of the shorter one. Each clip is
    a query against all the others, in two stages:

    1. its stored windows, shifted by fractions of a window (``stored_phases``), find the
       candidates with loose thresholds (``CANDIDATE_*``);
    2. the clips of a candidate pair are read again: ``exact(c)`` gives a clip's 30 Hz
       frame features (``descriptors.frame_features`` in int8 steps) or None when it
       cannot be read (stage 1 decides then). The query's windows at all 15 phases place
       the pair to the frame, and the frames are compared (``compare_frames``): a stored
       window is half a second, and fast motion changes too much within one for stage 1
       alone to tell a retarget from another take.
    """
    pairs: dict[tuple[int, int], Pair] = {}
    cache: dict[int, np.ndarray | None] = {}

    def features(c):
        if c not in cache:
            cache[c] = exact(c) if exact is not None else None
        return cache[c]

    for a in range(len(index)):                      # a loop over clips: one query each
        phases, shift = stored_phases(index.clip_windows(a))
        found = [(c, offsets) for c, offsets in index.coarse(phases[0], exclude=a)
                 if _passes(index, a, c, index.best_placement(phases, c, offsets, shift, centred=True),
                            CANDIDATE_DISTANCE, CANDIDATE_SHAPE)]
        fa = features(a) if found else None
        if fa is not None:
            phases = _d.all_phases(fa / np.float32(_d.SCALE))
            shift = np.arange(_d.WINDOW)
        for c, offsets in found:
            placed = index.best_placement(phases, c, offsets, shift, centred=True)
            fc = features(c) if fa is not None else None
            if fc is not None:
                placed = compare_frames(fa, fc, placed[1])
                if not _passes(index, a, c, placed, DUPLICATE_DISTANCE, DUPLICATE_SHAPE, frames=True):
                    continue
            _keep(pairs, index, a, c, placed)
        if progress:
            progress(a + 1, len(index))
    return sorted(pairs.values(), key=lambda p: (p.a, p.b))


def compare_frames(fa: np.ndarray, fc: np.ndarray, start30: int, reach: int = 2) -> tuple:
    """(distance, start30, overlap in windows, shape) of a's frames placed at ``start30``
    of c (within ``reach`` frames): the centred distance and the shape agreement of
    ``_shape_agreement``, frame by frame."""
    best = (float("inf"), start30, 0, 0.0)
    for s in range(start30 - reach, start30 + reach + 1):    # a loop over five placements
        lo_a, lo_c = max(0, -s), max(0, s)
        n = min(len(fa) - lo_a, len(fc) - lo_c)
        if n < _d.WINDOW:
            continue
        a, c = fa[lo_a:lo_a + n].astype(np.float64), fc[lo_c:lo_c + n].astype(np.float64)
        d = (a - a.mean(0)) - (c - c.mean(0))
        dist = float(np.sqrt((d ** 2).mean()))
        if dist < best[0]:
            best = (dist, s, n // _d.WINDOW, _shape_agreement(a, c, np.ones(n, bool)))
    return best


def _passes(index: Index, a: int, c: int, placed, max_distance: float, min_shape: float,
            frames: bool = False) -> bool:
    """Whether a placement makes a duplicate (``frames``: compared frame by frame) or, with
    the CANDIDATE_* thresholds, a candidate (whose overlap stage 2 measures again)."""
    dist, _, cover, shape = placed
    shorter = min(index.lengths[a], index.lengths[c])
    if frames:
        max_distance = max_distance * FRAME_DISTANCE_FACTOR
        need = max(DUPLICATE_MIN_WINDOWS, DUPLICATE_COVER * shorter - 1)
    else:
        need = min(DUPLICATE_MIN_WINDOWS, shorter) // 2
    return dist <= max_distance and shape >= min_shape and cover >= need


def _keep(pairs: dict, index: Index, a: int, c: int, placed) -> None:
    """Record the pair (a, c) with the frames that overlap, unless a better one is there."""
    dist, start30, _, _ = placed
    key = (min(a, c), max(a, c))
    if key in pairs and pairs[key].distance <= dist:
        return
    m = index._match(c, dist, start30, index.frames30[a])
    a_len30 = int(round((m.end - m.start) * _d.RATE / index.fps[c]))
    a_scale = index.fps[a] / _d.RATE
    a_range = (int(round(m.query_start * a_scale)), int(round((m.query_start + a_len30) * a_scale)))
    pairs[key] = Pair(a, c, dist, *a_range, m.start, m.end) if a < c else \
        Pair(c, a, dist, m.start, m.end, *a_range)


def groups(index: Index, pairs: list[Pair]) -> list[dict]:
    """Connected groups of duplicate pairs, as JSON-ready dicts (docs/cli.md): ``files``
    longest first, ``score`` the weakest pair's, ``pairs`` each pair with its frames."""
    parent = list(range(len(index)))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for p in pairs:
        parent[find(p.a)] = find(p.b)
    members: dict[int, list[int]] = {}
    for p in pairs:
        for x in (p.a, p.b):
            members.setdefault(find(x), [])
            if x not in members[find(x)]:
                members[find(x)].append(x)
    out = []
    for root, clips in members.items():
        mine = [p for p in pairs if find(p.a) == root]
        clips.sort(key=lambda c: (-index.frames30[c], index.paths[c]))
        out.append({
            "files": [index.paths[c] for c in clips],
            "score": round(min(score_of(p.distance) for p in mine), 4),
            "pairs": [{"a": index.paths[p.a], "b": index.paths[p.b], "score": round(score_of(p.distance), 4),
                       "a_frames": [p.a_start, p.a_end], "b_frames": [p.b_start, p.b_end]} for p in mine],
        })
    out.sort(key=lambda g: (-g["score"], g["files"]))
    return out
