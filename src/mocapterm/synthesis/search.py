"""Transition search: where clip A can flow into clip B.

The distance between A's window of k frames starting at i and B's starting at j is Kovar,
Gleicher and Pighin's (2002): the weighted squared distance of the two point clouds (joint
positions, plus velocities; see features.py) after the rotation of B about the up axis and
the floor translation that fit it best. With floor coordinates as complex numbers the best
rotation has a closed form, and the minimum over it is

    D(i, j) = E_A(i) + E_B(j) - 2 Y(i, j) - 2 |H(i, j)|

where E are per-window energies (1-D sums), Y the weighted dot product of heights and
H = sum w conj(p) q - conj(mean p) mean q the floor-plane cross term. Y and H are window
sums along the diagonals of two frame-by-frame matrix products, so every pair of frames is
scored with two GEMMs and a few array passes: no Python loop over pairs or frames.

The search samples each window at up to ``samples`` frames, in float32, on the joints that
weigh at least a quarter of the mean (features.main_joints); the best candidates are then
moved to the exact cost's local minimum (every joint on every frame of the window, in
float64: :func:`exact_patches`, the same closed form on 5 x 5 patches of cells around
each) and scored by :func:`window_costs`, which computes the aligned distance directly,
pair by pair, the way the paper writes it (it is also the naive baseline of the benchmark).
Local minima of D are the candidates (Motion Graphs' choice); the best N are returned,
each at least a window apart from a better one, with the cost as an RMS distance in cm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from ..core.motion import Motion
from .features import (DEFAULT_VELOCITY_WEIGHT_S, PoseFeatures, floor_axes, metres_per_unit,
                       pose_features, window_frames, window_offsets)
from .pairing import prepare_pair

DEFAULT_WINDOW_S = 0.3
DEFAULT_SAMPLES = 6
DEFAULT_MIN_PLAY_S = 0.5


@dataclass(frozen=True)
class Candidate:
    """A transition from A's window [frame_a, frame_a + window) to B's [frame_b, ...).

    ``rotation`` (radians about the up axis) and ``offset`` (floor translation, A's length
    unit) place B in A's frame: p_A = R(rotation) p_B + offset. ``cost`` is the RMS distance
    of the aligned windows in cm.
    """

    frame_a: int
    frame_b: int
    cost: float
    window: int
    rotation: float = 0.0
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def seam_a(self) -> int:
        """A's frame at the middle of the window (where a cut would go)."""
        return self.frame_a + self.window // 2

    @property
    def seam_b(self) -> int:
        return self.frame_b + self.window // 2

    def to_json(self, fps: float | None = None) -> dict:
        out = {"frame_a": self.frame_a, "frame_b": self.frame_b, "window": self.window,
               "cost_cm": round(self.cost, 4), "rotation_deg": round(float(np.degrees(self.rotation)), 3),
               "offset": [round(v, 6) for v in self.offset]}
        if fps:
            out["time_a_s"] = round(self.frame_a / fps, 6)
            out["time_b_s"] = round(self.frame_b / fps, 6)
        return out


# --- all pairs at once -----------------------------------------------------------------------

def _window_sum(g: np.ndarray, offsets: np.ndarray, rows: int, cols: int,
                out: np.ndarray | None = None) -> np.ndarray:
    """S[i, j] = sum over f in offsets of g[i + f, j + f]: diagonal window sums (into `out`)."""
    f0 = int(offsets[0])
    if out is None:
        out = np.empty((rows, cols), g.dtype)
    np.copyto(out, g[f0:f0 + rows, f0:f0 + cols])
    for f in offsets[1:]:
        out += g[f:f + rows, f:f + cols]
    return out


def _window_mean(x: np.ndarray, offsets: np.ndarray, count: int) -> np.ndarray:
    return sum(x[f:f + count] for f in offsets) / len(offsets)


BLOCK_ROWS = 128     # rows of D made together: their temporaries stay in cache


def cost_blocks(fa: PoseFeatures, fb: PoseFeatures, a_start: int, a_stop: int, b_start: int,
                b_stop: int, offsets: np.ndarray, dtype=np.float32, halo: int = 0):
    """D in m^2 for A's windows starting at [a_start, a_stop) against B's at [b_start, b_stop),
    a block of rows at a time: yields (r0, r1, lo, block) where block holds rows
    [lo, r1 + halo) (relative to a_start; `halo` rows of each neighbour block included).

    One GEMM a block for each of H and Y, then diagonal window sums, all in buffers made
    once (fresh megabyte arrays a block would cost more in page faults than the maths), so
    a yielded block is only valid until the next one is asked for.
    """
    span = int(offsets[-1]) + 1
    rows, cols = a_stop - a_start, b_stop - b_start
    ra, rb = slice(a_start, a_stop + span - 1), slice(b_start, b_stop + span - 1)
    ctype = np.complex64 if dtype == np.float32 else np.complex128
    za = np.concatenate([fa.floor[ra], fa.floor_vel[ra]], axis=1).conj().astype(ctype)
    zb = np.asfortranarray(np.concatenate([fb.floor[rb], fb.floor_vel[rb]], axis=1).T.astype(ctype))
    ya = np.concatenate([fa.up[ra], fa.up_vel[ra]], axis=1).astype(dtype)
    yb = np.asfortranarray(np.concatenate([fb.up[rb], fb.up_vel[rb]], axis=1).T.astype(dtype))
    n = len(offsets)
    ca = _window_mean(fa.centroids()[ra], offsets, rows)
    cb = _window_mean(fb.centroids()[rb], offsets, cols).astype(ctype)
    ea = (_window_mean(fa.energy()[ra], offsets, rows) - np.abs(ca) ** 2).astype(dtype)
    eb = (_window_mean(fb.energy()[rb], offsets, cols) - np.abs(cb) ** 2).astype(dtype)
    ca = (ca.conj() * n).astype(ctype)
    most = min(rows, BLOCK_ROWS + 2 * halo)
    g = np.empty((most + span - 1, zb.shape[1]), ctype)
    gy = np.empty((most + span - 1, yb.shape[1]), dtype)
    h = np.empty((most, cols), ctype)
    d, y = np.empty((most, cols), dtype), np.empty((most, cols), dtype)
    for r0 in range(0, rows, BLOCK_ROWS):
        r1 = min(rows, r0 + BLOCK_ROWS)
        lo, hi = max(0, r0 - halo), min(rows, r1 + halo)
        m, mg = hi - lo, hi - lo + span - 1
        hb = _window_sum(np.matmul(za[lo:hi + span - 1], zb, out=g[:mg]), offsets, m, cols, h[:m])
        hb -= ca[lo:hi, None] * cb[None, :]
        db = np.abs(hb, out=d[:m])
        db *= -2.0 / n
        yb_ = _window_sum(np.matmul(ya[lo:hi + span - 1], yb, out=gy[:mg]), offsets, m, cols, y[:m])
        yb_ *= 2.0 / n
        db -= yb_
        db += ea[lo:hi, None]
        db += eb[None, :]
        yield r0, r1, lo, db


def cost_matrix(fa: PoseFeatures, fb: PoseFeatures, a_start: int, a_stop: int, b_start: int,
                b_stop: int, offsets: np.ndarray, dtype=np.float32) -> np.ndarray:
    """The whole D [a_stop - a_start, b_stop - b_start] (m^2); see cost_blocks."""
    out = np.empty((a_stop - a_start, b_stop - b_start), dtype)
    for r0, r1, _, block in cost_blocks(fa, fb, a_start, a_stop, b_start, b_stop, offsets, dtype):
        out[r0:r1] = block
    return out


def matrix_blocks(d: np.ndarray, halo: int = 1):
    """A full matrix in the (r0, r1, lo, block) blocks that best_minima takes."""
    for r0 in range(0, d.shape[0], BLOCK_ROWS):
        r1 = min(d.shape[0], r0 + BLOCK_ROWS)
        lo = max(0, r0 - halo)
        yield r0, r1, lo, d[lo:r1 + halo]


def local_minima(d: np.ndarray) -> np.ndarray:
    """Cells no greater than any of their 8 neighbours (inf cells never count)."""
    p = np.pad(d, 1, constant_values=np.inf)
    row_min = np.minimum(np.minimum(p[:, :-2], p[:, 1:-1]), p[:, 2:])
    around = np.minimum(np.minimum(row_min[:-2], row_min[1:-1]), row_min[2:])
    return (d <= around) & np.isfinite(d)


_NEIGHBOURS = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]


def minima_among(block: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Which of the cells (rows, cols) of block are no greater than their 8 neighbours
    (the sparse form of local_minima, for a few cells of a large block)."""
    value = block[rows, cols]
    ok = np.isfinite(value)
    for dr, dc in _NEIGHBOURS:
        r, c = rows + dr, cols + dc
        inside = (r >= 0) & (r < block.shape[0]) & (c >= 0) & (c < block.shape[1])
        ok[inside] &= value[inside] <= block[r[inside], c[inside]]
    return ok


def best_minima(blocks, limit: int, max_value: float = np.inf, *, row_ids: np.ndarray,
                col_ids: np.ndarray, band: int = 0):
    """(rows, cols, values) of the `limit` smallest local minima <= max_value, from blocks
    with one halo row. Cells with |row_ids[r] - col_ids[c]| < band are not transitions (a
    clip against itself). Once `limit` minima are known, a block is only searched below
    the worst of them (few cells, checked sparsely)."""
    found_r, found_c, found_v = [], [], []
    bound = max_value
    for r0, r1, lo, block in blocks:
        if band:
            near = np.abs(row_ids[lo:lo + block.shape[0], None] - col_ids[None, :]) < band
            block = np.where(near, np.inf, block)
        inner = slice(r0 - lo, r1 - lo)
        values = block[inner]
        if np.isinf(bound):
            r, c = np.nonzero(local_minima(block)[inner])
        else:
            r, c = np.nonzero(values <= bound)
            keep = minima_among(block, r + (r0 - lo), c)
            r, c = r[keep], c[keep]
        v = values[r, c]
        below = v <= max_value
        r, c, v = r[below], c[below], v[below]
        found_r.append(r + r0)
        found_c.append(c)
        found_v.append(v)
        if sum(len(x) for x in found_v) >= limit:
            all_v = np.concatenate(found_v)
            bound = min(bound, float(np.partition(all_v, limit - 1)[limit - 1]))
    if not found_v:
        return np.zeros(0, np.intp), np.zeros(0, np.intp), np.zeros(0)
    r, c, v = (np.concatenate(x) for x in (found_r, found_c, found_v))
    order = np.argsort(v, kind="stable")[:limit]
    return r[order], c[order], v[order]


def pick_separated(cells_i: np.ndarray, cells_j: np.ndarray, costs: np.ndarray, n: int,
                   separation: int) -> np.ndarray:
    """Indices of up to n cells, best first, each more than `separation` frames (in i or j)
    from every better one taken."""
    order = np.argsort(costs, kind="stable")
    taken: list[int] = []
    for k in order:            # a loop over candidates (a few hundred), not frames
        if all(abs(int(cells_i[k]) - int(cells_i[t])) > separation
               or abs(int(cells_j[k]) - int(cells_j[t])) > separation for t in taken):
            taken.append(int(k))
            if len(taken) == n:
                break
    return np.array(taken, dtype=np.intp)


# --- pair by pair (exact re-scoring, and the naive baseline) --------------------------------

def window_costs(fa: PoseFeatures, fb: PoseFeatures, ia, jb, offsets: np.ndarray):
    """Aligned distance (m^2), best rotation (rad) and floor translation (metres, complex, in
    the centred coordinates) for each pair (ia[m], jb[m]), written out as in the paper:
    fit, move B's cloud, sum the squared distances."""
    ia = np.atleast_1d(np.asarray(ia, np.intp))[:, None] + offsets
    jb = np.atleast_1d(np.asarray(jb, np.intp))[:, None] + offsets
    w = fa.sqrt_w
    pa, pb = fa.floor[ia], fb.floor[jb]                     # [M, K, J], scaled by sqrt w
    va, vb = fa.floor_vel[ia], fb.floor_vel[jb]
    n = len(offsets)
    ca = (pa @ w).mean(axis=1)                              # weighted centroids [M]
    cb = (pb @ w).mean(axis=1)
    h = ((pa.conj() * pb).sum(axis=(1, 2)) + (va.conj() * vb).sum(axis=(1, 2))) / n - ca.conj() * cb
    turn = np.exp(-1j * np.angle(h))                        # e^(i phi) maximising Re(e^(i phi) H)
    shift = ca - turn * cb
    floor = np.abs(pa - turn[:, None, None] * pb - shift[:, None, None] * w) ** 2
    vel = np.abs(va - turn[:, None, None] * vb) ** 2
    vert = (fa.up[ia] - fb.up[jb]) ** 2 + (fa.up_vel[ia] - fb.up_vel[jb]) ** 2
    d = (floor + vel + vert).sum(axis=(1, 2)) / n
    return d, np.angle(turn), shift


def to_cm(d: np.ndarray) -> np.ndarray:
    return 100.0 * np.sqrt(np.maximum(d, 0.0))


# --- the search ------------------------------------------------------------------------------

COARSE_RATE_HZ = 60.0   # the all-pairs grid: window starts at most this often (the refinement
                        # then works at the clip's own rate)


def grid_step(fps: float) -> int:
    """Frames between the all-pairs grid's window starts: 2 at 120 fps, 1 at 60 fps or less."""
    return max(1, int(fps // COARSE_RATE_HZ))


def _starts(n_frames: int, k: int, frame_range) -> tuple[int, int]:
    lo, hi = (0, n_frames) if frame_range is None else frame_range
    lo, hi = max(0, int(lo)), min(n_frames, int(hi))
    return lo, hi - k + 1


def search_features(fa: PoseFeatures, fb: PoseFeatures, k: int, *, n: int = 5,
                    a_range=None, b_range=None, a_starts=None, same_clip: bool = False,
                    samples: int = DEFAULT_SAMPLES, max_cost_cm: float | None = None,
                    separation: int | None = None) -> list[tuple[int, int, float, float, complex]]:
    """Best transitions between two feature sets: (i, j, cost_cm, rotation, shift) tuples.

    Windows lie inside a_range/b_range (frame [start, stop), default the whole clip);
    `a_starts` instead lists the only window starts allowed in A (e.g. frames on a beat).
    With `same_clip`, pairs less than a window apart are not transitions.
    """
    a0, a1 = _starts(fa.n_frames, k, a_range)
    b0, b1 = _starts(fb.n_frames, k, b_range)
    if a_starts is not None:
        a_starts = np.asarray(a_starts, np.intp)
        a_starts = a_starts[(a_starts >= a0) & (a_starts < a1)]
        if len(a_starts) == 0:
            return []
        a0, a1 = int(a_starts.min()), int(a_starts.max()) + 1
    if a1 <= a0 or b1 <= b0:
        return []
    sa, sb = fa.main_joints(), fb.main_joints()
    if a_starts is None:
        # Every `step`-th window start of each clip (a grid of at most COARSE_RATE_HZ), the
        # windows sampled on frames of the same grid: the GEMMs shrink by step^2, and the
        # refinement below finds the exact minimum between grid cells.
        step = grid_step(fa.fps)
        offsets = window_offsets((k - 1) // step + 1, samples)
        row_ids, col_ids = np.arange(a0, a1, step), np.arange(b0, b1, step)
        blocks = cost_blocks(sa.every(step, a0), sb.every(step, b0), 0, len(row_ids), 0,
                             len(col_ids), offsets, halo=1)
    else:   # sparse rows (beats): the bounding block of rows, then only those rows
        row_ids, col_ids = a_starts, np.arange(b0, b1)
        offsets = window_offsets(k, samples)
        blocks = matrix_blocks(cost_matrix(sa, sb, a0, a1, b0, b1, offsets)[a_starts - a0])
    limit = max(256, 64 * n)
    max_d = np.inf if max_cost_cm is None else (max_cost_cm / 100.0) ** 2
    # The block GEMMs are small: one BLAS thread does them as fast as two on an idle machine
    # and much faster on a busy one (no threads spinning for a core).
    with threadpool_limits(limits=1, user_api="blas"):
        r, c, v = best_minima(blocks, limit, max_d, row_ids=row_ids, col_ids=col_ids,
                              band=k if same_clip else 0)
        if len(r) == 0:
            return []
        # Re-score the best few dozen exactly (every frame of the window, float64).
        sep = k if separation is None else separation
        ia, jb = row_ids[r], col_ids[c]
        keep = pick_separated(ia, jb, v, 2 * n + 8, sep)
        ia, jb = ia[keep], jb[keep]
        if a_starts is None:
            ia, jb = _refine(fa, fb, ia, jb, k, (a0, a1), (b0, b1), same_clip)
        exact, turn, shift = window_costs(fa, fb, ia, jb, np.arange(k))
    cost = to_cm(exact)
    if max_cost_cm is not None:
        ok = cost <= max_cost_cm
        ia, jb, cost, turn, shift = ia[ok], jb[ok], cost[ok], turn[ok], shift[ok]
    best = pick_separated(ia, jb, cost, n, sep)
    return [(int(ia[m]), int(jb[m]), float(cost[m]), float(turn[m]), complex(shift[m])) for m in best]


def _window_means(x: np.ndarray, k: int, count: int) -> np.ndarray:
    """Means over k consecutive samples along axis 1: [C, count] from [C, count + k - 1]."""
    c = np.cumsum(x, axis=1)
    c = np.concatenate([np.zeros_like(c[:, :1]), c], axis=1)
    return (c[:, k:k + count] - c[:, :count]) / k


def exact_patches(fa: PoseFeatures, fb: PoseFeatures, ia: np.ndarray, jb: np.ndarray, k: int,
                  radius: int) -> np.ndarray:
    """The exact D (m^2: every joint, every frame of the window, float64) of the cells
    (ia + di, jb + dj), |di|, |dj| <= radius, around each (ia, jb): [C, P, P], P = 2 radius + 1.

    The same closed form as cost_blocks, on each centre's small frame-by-frame products (one
    batched GEMM for all centres); frames past a clip's end are clamped to it, so the
    caller masks the cells whose windows leave the clip."""
    size = 2 * radius + 1
    span = np.arange(size + k - 1) - radius
    fr_a = np.clip(ia[:, None] + span, 0, fa.n_frames - 1)
    fr_b = np.clip(jb[:, None] + span, 0, fb.n_frames - 1)

    def stacked(f, frames):
        floor = f.floor[frames]
        z = np.concatenate([floor, f.floor_vel[frames]], axis=-1)
        y = np.concatenate([f.up[frames], f.up_vel[frames]], axis=-1)
        energy = (z.real ** 2 + z.imag ** 2).sum(axis=-1) + (y * y).sum(axis=-1)
        return z, y, floor @ f.sqrt_w, energy
    za, ya, ca, ea = stacked(fa, fr_a)
    zb, yb, cb, eb = stacked(fb, fr_b)
    g = np.matmul(za.conj(), zb.transpose(0, 2, 1))          # [C, L, L]
    gy = np.matmul(ya, yb.transpose(0, 2, 1))
    h = np.zeros((len(ia), size, size), complex)
    y = np.zeros((len(ia), size, size))
    for f in range(k):      # a loop over the window's frames (a few dozen), not over pairs
        h += g[:, f:f + size, f:f + size]
        y += gy[:, f:f + size, f:f + size]
    ma, mb = _window_means(ca, k, size), _window_means(cb, k, size)
    h = h / k - ma.conj()[:, :, None] * mb[:, None, :]
    e_a = _window_means(ea, k, size) - np.abs(ma) ** 2
    e_b = _window_means(eb, k, size) - np.abs(mb) ** 2
    return e_a[:, :, None] + e_b[:, None, :] - 2.0 * y / k - 2.0 * np.abs(h)


REFINE_RADIUS = 2
TIE_M2 = 1e-12       # costs closer than this (m^2, i.e. 1e-8 cm^2) are equal: rounding only


def _refine(fa, fb, ia, jb, k, a_lim, b_lim, same_clip, radius: int = REFINE_RADIUS,
            steps: int = 16):
    """Move each (i, j) to the exact cost's minimum over the patch of cells within
    `radius` of it, again from there while that minimum lies on the patch's border (so
    each ends on a local minimum of the exact cost): the search's sampled, float32
    minimum can sit a frame or two off it. Only the cells still moving are recomputed."""
    ia, jb = ia.copy(), jb.copy()
    steps_d = np.arange(-radius, radius + 1)
    size = len(steps_d)
    active = np.ones(len(ia), bool)
    for _ in range(steps):
        idx = np.flatnonzero(active)
        if len(idx) == 0:
            break
        d = exact_patches(fa, fb, ia[idx], jb[idx], k, radius)
        ci, cj = ia[idx, None] + steps_d, jb[idx, None] + steps_d
        bad = (((ci < a_lim[0]) | (ci >= a_lim[1]))[:, :, None]
               | ((cj < b_lim[0]) | (cj >= b_lim[1]))[:, None, :])
        if same_clip:
            bad |= np.abs(ci[:, :, None] - cj[:, None, :]) < k
        d[bad] = np.inf
        flat = d.reshape(len(idx), -1)
        best = np.argmin(flat, axis=1)
        rows = np.arange(len(idx))
        # Stay on ties (a valley of equal costs, e.g. a clip against a copy of itself).
        best[flat[rows, best] >= flat[rows, (size * size) // 2] - TIE_M2] = (size * size) // 2
        p, q = np.unravel_index(best, (size, size))
        ni, nj = ci[rows, p], cj[rows, q]
        moved = (ni != ia[idx]) | (nj != jb[idx])
        border = (p == 0) | (p == size - 1) | (q == 0) | (q == size - 1)
        ia[idx], jb[idx] = ni, nj
        active[idx] = moved & border
    return ia, jb


def candidate_from(fa: PoseFeatures, fb: PoseFeatures, a: Motion, i: int, j: int, cost: float,
                   turn: float, shift: complex, k: int) -> Candidate:
    """A Candidate with its alignment in A's units (undoing the features' centring)."""
    t = (shift + fa.floor_mean - np.exp(1j * turn) * fb.floor_mean) / metres_per_unit(a.skeleton)
    h1, h2, _ = floor_axes(a.skeleton.up_axis)
    offset = [0.0, 0.0, 0.0]
    offset[h1], offset[h2] = float(t.real), float(t.imag)
    return Candidate(i, j, cost, k, turn, tuple(offset))


def find_transitions(a: Motion, b: Motion, n: int = 5, window_s: float = DEFAULT_WINDOW_S, *,
                     a_range: tuple[int, int] | None = None, b_range: tuple[int, int] | None = None,
                     min_play_s: float = DEFAULT_MIN_PLAY_S,
                     velocity_weight_s: float = DEFAULT_VELOCITY_WEIGHT_S,
                     samples: int = DEFAULT_SAMPLES, max_cost_cm: float | None = None) -> list[Candidate]:
    """The best n transitions from A into B, best first.

    B must share A's skeleton (else SynthesisError naming the joints that differ); it is
    resampled to A's rate and scaled to A's unit where they differ. Ranges are frames
    [start, stop) the transition window must lie in; by default A plays at least
    `min_play_s` before the window and B at least that long after it (less where a clip
    is too short for it). If A is B (or holds the same frames), pairs less than a window
    apart are skipped.
    """
    same = a is b or _same_frames(a, b)
    a, b = prepare_pair(a, b)
    k = window_frames(window_s, a.fps)
    if a_range is None:
        a_range = (_lead(a.n_frames, k, min_play_s * a.fps), a.n_frames)
    if b_range is None:
        b_range = (0, b.n_frames - _lead(b.n_frames, k, min_play_s * a.fps))
    fa, fb = pair_features(a, b, velocity_weight_s)
    found = search_features(fa, fb, k, n=n, a_range=a_range, b_range=b_range, same_clip=same,
                            samples=samples, max_cost_cm=max_cost_cm)
    return [candidate_from(fa, fb, a, *f, k) for f in found]


def _same_frames(a: Motion, b: Motion) -> bool:
    """The same take (e.g. one file loaded twice): then the diagonal is no transition."""
    return (a.n_frames == b.n_frames and a.skeleton.same_topology(b.skeleton)
            and np.array_equal(a.rotations, b.rotations) and np.array_equal(a.translations, b.translations))


def _lead(n_frames: int, k: int, wanted: float) -> int:
    """Frames kept clear at a clip's end: `wanted`, or what leaves room for a window."""
    return int(max(0, min(round(wanted), (n_frames - k) // 2)))


def pair_features(a: Motion, b: Motion, velocity_weight_s: float = DEFAULT_VELOCITY_WEIGHT_S):
    """Features of two clips with one shared height reference."""
    from .features import world_metres
    pa, pb = world_metres(a), world_metres(b)
    up = floor_axes(a.skeleton.up_axis)[2]
    ref = float(pa[..., up].mean()) if pa.size else 0.0
    return (pose_features(a, velocity_weight_s=velocity_weight_s, up_reference=ref, positions=pa),
            pose_features(b, velocity_weight_s=velocity_weight_s, up_reference=ref, positions=pb))
