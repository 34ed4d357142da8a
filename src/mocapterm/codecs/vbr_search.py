"""Choosing the vbr grid of every track: the coarsest steps whose object-space error stays
under the bound, measured on the decoded motion itself (not estimated).

1. Each joint's leverage R_j: the farthest virtual vertex it moves (its own shell distance,
   or a descendant's distance from it plus that descendant's shell, over all frames). A
   rotation error of a radians at j moves vertices by at most a R_j, so rotations start at
   a step proportional to max_error / R_j; translations at max_error (they move a subtree
   rigidly); scales like rotations.
2. One common offset (in eighths of an octave) is searched, galloping then bisecting: the
   largest that keeps the measured error under the bound.
3. Coordinate ascent: each track in turn, the most expensive first, tries coarser steps (2x,
   then 1.41x, 1.19x, 1.09x: one pass each) and keeps one when the measured error still
   holds and bits fall.
4. ``ChunkRefiner``: the same ascent within each chunk, over a coarser offset of each
   animated track's grid for that chunk alone.
Every trial decodes exactly as the decoder will (one track changed at a time) and measures
the virtual-vertex error over all frames (``vbr_probe``: only the changed joint's subtree,
from its parent's cached world transform); bit costs are computed only when compared.
"""

from __future__ import annotations

import numpy as np

from ..core import units as _units
from .vbr_probe import Probe
from .vbr_stream import MAX_OFFSET, chunk_bits
from .vbr_tracks import ANIMATED, DEFAULT, TRANSLATION, Quantized, Track, code_for_step

_ASCENT_DELTAS = (8, 4, 2, 1)


def leverage(motion, shell: np.ndarray) -> np.ndarray:
    """R_j [J]: the largest distance from joint j to a virtual vertex its rotation moves."""
    sk = motion.skeleton
    pos, _ = motion.world()
    lev = shell.astype(np.float64).copy()
    pairs = [(k, a) for k in range(sk.n_joints) for a in _ancestors(sk.parents, k)]
    if pairs:                                     # every (joint, ancestor) pair at once
        k, a = np.array(pairs).T
        d = np.linalg.norm(pos[:, k] - pos[:, a], axis=-1).max(axis=0, initial=0.0) + shell[k]
        np.maximum.at(lev, a, d)
    return lev


def _ancestors(parents, k: int) -> list[int]:
    out, a = [], int(parents[k])
    while a >= 0:
        out.append(a)
        a = int(parents[a])
    return out


class Search:
    def __init__(self, motion, tracks: list[Track], max_error_cm: float, shell: np.ndarray,
                 chunks: list[tuple[int, int]]):
        self.motion = motion
        self.tracks = tracks
        self.chunks = chunks
        self.eps = max_error_cm * _units.scale("cm", motion.skeleton.units)
        self.probe = Probe.of(motion, shell, self.eps)
        self._cache: dict[tuple[int, int], Quantized] = {}
        self._bits_cache: dict[tuple[int, int], int] = {}

    # --- one track on one grid ------------------------------------------------------------
    def quantized(self, i: int, code: int) -> Quantized:
        key = (i, code)
        if key not in self._cache:
            self._cache[key] = self.tracks[i].quantize(code)
        return self._cache[key]

    def cost(self, i: int, code: int) -> int:
        """Bits of track i on grid `code` (computed only when the ascent asks)."""
        key = (i, code)
        if key not in self._bits_cache:
            self._bits_cache[key] = self._bits(self.quantized(i, code))
        return self._bits_cache[key]

    def _bits(self, q: Quantized) -> int:
        if q.kind == DEFAULT:
            return 2
        if q.kind != ANIMATED:
            w = max(abs(int(v)) for v in q.constant).bit_length() + 1
            return 2 + 8 + 6 + 3 * w
        bits = 2 + 8 + (30 if q.ref is not None else 0)
        return bits + int(chunk_bits(q.indices, self.chunks).sum())

    # --- the search -----------------------------------------------------------------------
    def feasible(self) -> bool:
        return self.probe.feasible()

    def start_codes(self, lev: np.ndarray) -> np.ndarray:
        out = []
        for t in self.tracks:
            tol = self.eps if t.kind == TRANSLATION else self.eps / lev[t.joint]
            out.append(code_for_step(2.0 * tol / np.sqrt(3.0)))
        return np.array(out, np.int64)

    def apply(self, codes: np.ndarray) -> None:
        for i, c in enumerate(codes):
            t = self.tracks[i]
            self.probe.set(t.kind, t.joint, self.quantized(i, int(c)).decoded)
        self.probe.refresh()

    def run(self, lev: np.ndarray) -> list[Quantized]:
        base = self.start_codes(lev)
        codes = np.clip(base + self._common_offset(base), 0, 255)
        self.apply(codes)
        for delta in _ASCENT_DELTAS:
            codes = self._ascend(codes, delta)
        return [self.quantized(i, int(c)) for i, c in enumerate(codes)]

    def _common_offset(self, base: np.ndarray, lowest: int = -64, highest: int = 40) -> int:
        """The largest offset of all start codes that keeps the bound: galloping from a first
        guess (finer than the start: the errors of a chain's joints add up), then bisection.
        ``lowest`` (tiny steps) is taken as good."""
        def good(offset: int) -> bool:
            self.apply(base + offset)
            return self.feasible()

        step = 8
        if good(-16):
            lo, hi = -16, -16 + step
            while hi <= highest and good(hi):
                lo, hi, step = hi, hi + step, 2 * step
            if hi > highest:
                return lo
        else:
            lo, hi = -16 - step, -16
            while lo > lowest and not good(lo):
                lo, hi, step = lo - step, lo, 2 * step
            lo = max(lo, lowest)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if good(mid):
                lo = mid
            else:
                hi = mid
        return lo

    def _ascend(self, codes: np.ndarray, delta: int) -> np.ndarray:
        self.probe.refresh()                      # rounding of kept moves: one pass at most
        cost = np.array([self.cost(i, int(c)) for i, c in enumerate(codes)])
        for i in np.argsort(-cost, kind="stable"):
            if cost[i] <= 2 or codes[i] + delta > 255:
                continue
            b_new = self.cost(i, int(codes[i]) + delta)
            if b_new >= cost[i]:
                continue
            if self._try(i, int(codes[i]) + delta):
                codes[i] += delta
                cost[i] = b_new
        return codes

    def _try(self, i: int, code: int) -> bool:
        """Put track i on grid `code` if the bound holds."""
        t = self.tracks[i]
        return self.probe.try_track(t.kind, t.joint, self.quantized(i, code).decoded)


class ChunkRefiner:
    """4. Per chunk: each animated track may take a coarser grid than the clip's (an offset of
    0-15 eighths of an octave), where that chunk's frames leave error to spare. Frames are
    measured independently, so one trial serves every chunk: a track is put on a coarser
    grid in each chunk where that saves bits, and kept in the chunks that stay in bounds."""

    def __init__(self, search: Search, chosen: list[Quantized]):
        self.search = search
        self.animated = [i for i, q in enumerate(chosen) if q.kind == ANIMATED]
        self.codes = np.array([chosen[i].code for i in self.animated], np.int64)
        self.starts = np.array([a for a, _ in search.chunks], np.int64)
        self.lengths = np.array([b - a for a, b in search.chunks], np.int64)

    def _try(self, k: int, offsets: np.ndarray):
        """Grid indices, decoded samples and bits per chunk of animated track k on its
        chunks' offsets."""
        t = self.search.tracks[self.animated[k]]
        n, decoded = t.on_grids(np.repeat(self.codes[k] + offsets, self.lengths))
        return n, decoded, chunk_bits(n, self.search.chunks)

    def run(self) -> tuple[list[np.ndarray], np.ndarray]:
        """Each animated track's grid indices [F, 3] (every chunk on its own grid) and the
        offsets [C, tracks] of the chunks' grids."""
        n_chunks = len(self.starts)
        offsets = np.zeros((len(self.animated), n_chunks), np.int64)
        best = [self._try(k, offsets[k]) for k in range(len(self.animated))]
        probe = self.search.probe
        for delta in _ASCENT_DELTAS:
            probe.refresh()
            for k in np.argsort([-b[2].sum() for b in best], kind="stable"):
                new = offsets[k] + delta
                allowed = (new <= MAX_OFFSET) & (self.codes[k] + new <= 255)
                if not allowed.any():
                    continue
                n, decoded, bits = self._try(k, np.where(allowed, new, offsets[k]))
                wanted = allowed & (bits < best[k][2])
                if not wanted.any():
                    continue
                t = self.search.tracks[self.animated[k]]
                kept = probe.try_track_in_chunks(t.kind, t.joint, decoded, self.starts, wanted)
                if kept.any():
                    frames = np.repeat(kept, self.lengths)
                    old_n, _, old_bits = best[k]
                    offsets[k] = np.where(kept, new, offsets[k])
                    best[k] = (np.where(frames[:, None], n, old_n), None, np.where(kept, bits, old_bits))
        return [b[0] for b in best], offsets.T
