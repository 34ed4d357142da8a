"""The vbr search's error probe: ACL's virtual-vertex error of a candidate decode against
the original, measured incrementally.

A track of joint j moves only the vertices of j's subtree, and the candidate as a whole is
known to be within the bound before the change (the search keeps only feasible states), so
a trial measures the subtree alone:
- a rotation or translation of j moves its whole subtree rigidly (every vertex below j is
  j's world position plus j's world rotation applied to a vector that j's own rotation and
  translation do not change, scale included in ACL's qvv chain). The trial rotates and
  shifts the cached vertices of the subtree by that one per-frame rigid motion: no FK.
- a scale of j changes the subtree's shape: FK from j's parent (its cached world transform
  stands in as the root) down the subtree.
Frames need no measuring where the vertex's current error plus a bound on how far the rigid
move can carry it (shift + 2 sin(angle / 2) x its distance from j) stays under the limit:
most frames of a large subtree, where most trials are refused.
Kept changes update the cached vertices and world transforms; ``refresh`` recomputes them
from scratch (the search calls it between passes, so rounding does not accumulate).

Vertices are the joint's position plus its rotation matrix columns times shell x world
scale (the points of ``metrics.vertex_positions``, without a quaternion rotation per vertex).

The rigid trial, the keeping of its move and the refresh run in C when the accelerator is
built (``_vbr_speedups.rigid_trial``, ``rigid_keep``, ``vertex_errors``): the same
arithmetic frame by frame, without numpy's temporaries, and a trial stops measuring once its
verdict is known; tests check that the encoder writes the same bytes either way.
"""

from __future__ import annotations

import numpy as np

from ..core import quat
from . import metrics
from .vbr_tracks import ROTATION, SCALE, TRANSLATION

try:
    from .._vbr_speedups import rigid_keep as _c_rigid_keep, rigid_trial as _c_rigid_trial
    from .._vbr_speedups import vertex_errors as _c_vertex_errors
except ImportError:  # not built: the numpy path
    _c_rigid_keep = _c_rigid_trial = _c_vertex_errors = None


_FIRST = 8                                    # frames a trial measures before the rest


def _axes(q: np.ndarray) -> np.ndarray:
    """Columns of the rotation matrices of unit quaternions [..., 4]: [..., 3 (axis), 3 (xyz)]
    (so a row vector v times it is the rotated v)."""
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[..., 0, 1] = 2.0 * (x * y + w * z)
    out[..., 0, 2] = 2.0 * (x * z - w * y)
    out[..., 1, 0] = 2.0 * (x * y - w * z)
    out[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[..., 1, 2] = 2.0 * (y * z + w * x)
    out[..., 2, 0] = 2.0 * (x * z + w * y)
    out[..., 2, 1] = 2.0 * (y * z - w * x)
    out[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return out


def vertices(pos, rot, wscale, shell: np.ndarray) -> np.ndarray:
    """The three virtual vertices of every joint, [..., J, 3 (axis), 3 (xyz)]."""
    arm = _axes(rot) * shell[:, None, None]
    if wscale is not None:
        arm = arm * wscale[..., :, :, None]
    return pos[..., :, None, :] + arm


def _subtrees(parents: np.ndarray) -> list[np.ndarray | slice]:
    """Each joint's subtree (itself first, ascending: parents come before children), as a
    slice where the joints are consecutive (cheaper to index)."""
    below = [[j] for j in range(len(parents))]
    for j in range(len(parents) - 1, -1, -1):
        p = int(parents[j])
        if p >= 0:
            below[p].extend(below[j])
    out = []
    for b in below:
        b = sorted(b)
        out.append(slice(b[0], b[-1] + 1) if b[-1] - b[0] + 1 == len(b) else np.array(b, np.intp))
    return out


def _joint_errors(got: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Largest vertex distance of each frame and joint, [F, S] (got, target [F, S, 3, 3]).
    (einsum and elementwise maxima: numpy's reductions over axes of 3 are several times
    slower.)"""
    d = got - target
    e = np.einsum("...k,...k->...", d, d)
    return np.sqrt(np.maximum(np.maximum(e[..., 0], e[..., 1]), e[..., 2]))


class _Rigid:
    """A trial's rigid motion of a subtree: x -> p1 + D (x - p0), D as matrix rows m."""

    def __init__(self, p0, p1, d):
        self.p0, self.p1, self.d = p0, p1, d
        self.m = _axes(d)

    def apply(self, x: np.ndarray, frames=slice(None)) -> np.ndarray:
        """x [n, ..., 3] moved (frames: which frames of the motion x holds)."""
        shape = x.shape
        rel = (x - self.p0[frames].reshape((-1,) + (1,) * (x.ndim - 2) + (3,))).reshape(shape[0], -1, 3)
        out = rel @ self.m[frames]
        out += self.p1[frames][:, None]
        return out.reshape(shape)

    def largest_move(self, reach: np.ndarray) -> np.ndarray:
        """Bound [F] on how far a point within ``reach`` of p0 moves: |p1 - p0| + chord."""
        chord = 2.0 * np.sqrt(np.einsum("fk,fk->f", self.d[:, 1:], self.d[:, 1:]))   # 2 sin(angle/2)
        shift = self.p1 - self.p0
        return np.sqrt(np.einsum("fk,fk->f", shift, shift)) + chord * reach


class Probe:
    """The candidate's local tracks, their world transforms, vertices and errors, and the
    test of one changed track."""

    def __init__(self, parents, shell, target, origin, local: dict, eps: float, accelerated: bool = True):
        self.parents = np.asarray(parents, np.int64)
        self.shell = shell
        self.target = np.ascontiguousarray(target, np.float64)   # [F, J, 3, 3] the original's vertices
        self.origin = np.ascontiguousarray(origin, np.float64)   # [F, J, 3] the original's joint positions
        self.local = local                        # kind -> [F, J, C] (SCALE may be None)
        # A hair under the bound: the rounding of cached transforms (kept rigid moves add up
        # to ~1e-11 cm between refreshes on metre-scale takes) never tips a decode over.
        self._limit = eps * (1 - 1e-7)
        self._subtree = _subtrees(self.parents)
        self._members = [np.arange(len(self.parents), dtype=np.int64)[s] for s in self._subtree]
        self._accelerated = accelerated
        self.errors_shape = self.target.shape[:2]
        self._sub_parents: dict[int, np.ndarray] = {}
        self._reach = np.ascontiguousarray(self._reaches())
        self.refresh()

    @classmethod
    def of(cls, motion, shell, eps: float) -> "Probe":
        parents = motion.skeleton.parents
        world = metrics.object_transforms(parents, motion.rotations, motion.translations, motion.scales)
        target = metrics.vertex_positions(*world, shell)          # as the metric sees it
        local = {ROTATION: motion.rotations.astype(np.float64, copy=True),
                 TRANSLATION: motion.translations.astype(np.float64, copy=True),
                 SCALE: None if motion.scales is None else motion.scales.astype(np.float64, copy=True)}
        return cls(parents, shell, target, world[0], local, eps)

    def _reaches(self) -> np.ndarray:
        """[F, J]: a bound on the distance from each joint to the farthest original vertex
        of its subtree (its own vertices, else a child's distance plus the child's reach),
        built from the leaves up."""
        d = self.target - self.origin[:, :, None, :]
        e = np.einsum("...k,...k->...", d, d)
        out = np.sqrt(np.maximum(np.maximum(e[..., 0], e[..., 1]), e[..., 2]))     # own vertices
        for j in range(len(self.parents) - 1, 0, -1):                  # children after parents
            p = int(self.parents[j])
            if p >= 0:
                step = self.origin[:, j] - self.origin[:, p]
                np.maximum(out[:, p], out[:, j] + np.sqrt(np.einsum("fk,fk->f", step, step)), out=out[:, p])
        return out

    # --- the whole candidate ----------------------------------------------------------------
    def set(self, kind: int, joint: int, values: np.ndarray) -> None:
        """Change a track without measuring (call ``refresh`` before the next trial); values
        [F, C], or one value [C] for every frame."""
        self.local[kind][:, joint] = values

    def refresh(self) -> None:
        """World transforms, vertices and errors of the candidate, computed afresh."""
        l = self.local
        self.pos, self.rot, self.wscale = metrics.object_transforms(
            self.parents, l[ROTATION], l[TRANSLATION], l[SCALE])
        # contiguous: the C trial reads and writes them in place
        self.pos, self.rot = np.ascontiguousarray(self.pos), np.ascontiguousarray(self.rot)
        self.wscale = None if self.wscale is None else np.ascontiguousarray(self.wscale)
        if self._accelerated and _c_vertex_errors is not None:
            f, j = self.errors_shape
            verts, errors = _c_vertex_errors(f, j, self.pos, self.rot, self.wscale,
                                             np.ascontiguousarray(self.shell, np.float64), self.target)
            self.verts = np.frombuffer(verts, np.float64).reshape(f, j, 3, 3)
            self.errors = np.frombuffer(errors, np.float64).reshape(f, j)
            return
        self.verts = np.ascontiguousarray(vertices(self.pos, self.rot, self.wscale, self.shell))
        self.errors = np.ascontiguousarray(_joint_errors(self.verts, self.target))          # [F, J]

    def feasible(self) -> bool:
        return self.errors.max(initial=0.0) <= self._limit

    # --- one track changed ------------------------------------------------------------------
    def try_track(self, kind: int, joint: int, values: np.ndarray) -> bool:
        """Whether the candidate with this track changed stays within the bound; if so the
        change is kept."""
        err, keep = self._trial(kind, joint, values, slice(None))
        if err.max(initial=0.0) > self._limit:
            return False
        keep(slice(None))
        return True

    def try_track_in_chunks(self, kind: int, joint: int, values: np.ndarray, starts: np.ndarray,
                            wanted: np.ndarray) -> np.ndarray:
        """The same test chunk by chunk (frames [starts[c], starts[c + 1])): the change is
        kept in the wanted chunks whose frames stay within the bound; returns those [C]."""
        lengths = np.diff(np.append(starts, len(values)))
        err, keep = self._trial(kind, joint, values, np.flatnonzero(np.repeat(wanted, lengths)), starts)
        kept = wanted & (np.maximum.reduceat(err, starts) <= self._limit)
        frames = np.flatnonzero(np.repeat(kept, lengths))
        if frames.size:
            keep(frames)
        return kept

    def _trial(self, kind: int, joint: int, values: np.ndarray, frames, starts=None):
        """Error [F] of the subtree with the track changed on ``frames`` (0 elsewhere, where
        it is proven within the bound, and, for all frames at once, past a first frame
        over the bound), and a function that keeps the change on some frames. ``values``: the
        track's samples [F, C], or one value [C] for every frame (a constant)."""
        if values.ndim == 1:
            values = np.broadcast_to(values, (len(self.target), len(values)))
        if kind == SCALE:
            return self._fk_trial(kind, joint, values)
        if self._accelerated and _c_rigid_trial is not None:
            return self._rigid_trial_c(kind, joint, values, frames, starts)
        return self._rigid_trial(kind, joint, values, frames)

    def _rigid_trial_c(self, kind: int, joint: int, values: np.ndarray, frames, starts):
        """``_rigid_trial`` in C: the same move, bound and measurement, which stops where the
        verdict is known (for every frame, or chunk by chunk from ``starts``)."""
        r = values if kind == ROTATION else self.local[ROTATION][:, joint]
        t = values if kind == TRANSLATION else self.local[TRANSLATION][:, joint]
        sub = self._members[joint]
        err, d, p0, p1 = _c_rigid_trial(
            len(self.parents), self.pos, self.rot, self.wscale, self.errors, self._reach, self.origin,
            self.verts, self.target, np.ascontiguousarray(r, np.float64), np.ascontiguousarray(t, np.float64),
            joint, int(self.parents[joint]), sub, None if isinstance(frames, slice) else frames.astype(np.int64),
            self._limit, None if starts is None else np.asarray(starts, np.int64))

        def keep(frames):
            self.local[kind][frames, joint] = values[frames]
            _c_rigid_keep(len(self.parents), self.verts, self.target, self.errors, self.pos, self.rot, d, p0, p1,
                          sub, None if isinstance(frames, slice) else np.asarray(frames, np.int64))
        return np.frombuffer(err, np.float64), keep

    def _rigid_trial(self, kind: int, joint: int, values: np.ndarray, frames):
        sub, p = self._subtree[joint], int(self.parents[joint])
        r = values if kind == ROTATION else self.local[ROTATION][:, joint]
        t = values if kind == TRANSLATION else self.local[TRANSLATION][:, joint]
        if p < 0:
            r1, p1 = r, t
        else:
            if self.wscale is not None:
                t = t * self.wscale[:, p]
            r1 = quat.mul(self.rot[:, p], r)
            p1 = self.pos[:, p] + np.einsum("fk,fkl->fl", t, _axes(self.rot[:, p]))
        p0 = self.pos[:, joint].copy()
        move = _Rigid(p0, p1, quat.mul(r1, quat.conj(self.rot[:, joint])))
        # |new - target| <= |now - target| + how far the vertex moves; a vertex lies within
        # the original's reach plus its error plus the joint's own displacement of p0.
        now = self.errors[:, sub].max(axis=1)
        off = self.origin[:, joint] - p0
        reach = self._reach[:, joint] + now + np.sqrt(np.einsum("fk,fk->f", off, off))
        risk = now + move.largest_move(reach)
        unsure = risk > self._limit * (1 - 1e-9)                            # rounding, again
        whole = isinstance(frames, slice)                 # one verdict for all frames
        check = np.flatnonzero(unsure) if whole else frames[unsure[frames]]
        err = np.zeros(len(values))
        if whole and check.size > 4 * _FIRST:
            # Most trials are refused, mostly on their riskiest frames: measure those first.
            first = np.argpartition(-risk[check], _FIRST)[:_FIRST]
            err[check[first]] = self._moved_errors(move, check[first], sub)
            if err.max() > self._limit:
                return err, None
            check = np.delete(check, first)
        if check.size:
            err[check] = self._moved_errors(move, check, sub)

        def keep(frames):
            self.local[kind][frames, joint] = values[frames]
            at = _at(frames, sub)
            self.verts[at] = move.apply(self.verts[at], frames)
            self.errors[at] = _joint_errors(self.verts[at], self.target[at])
            self.pos[at] = move.apply(self.pos[at], frames)
            self.rot[at] = quat.mul(move.d[frames][:, None], self.rot[at])
        return err, keep

    def _moved_errors(self, move: _Rigid, frames: np.ndarray, sub) -> np.ndarray:
        """Error [len(frames)] of the subtree's vertices moved, on those frames."""
        at = _at(frames, sub)
        return _joint_errors(move.apply(self.verts[at], frames), self.target[at]).max(axis=1)

    def _fk_trial(self, kind: int, joint: int, values: np.ndarray):
        sub, p = self._subtree[joint], int(self.parents[joint])
        members = np.arange(len(self.parents))[sub]
        rows = members if p < 0 else np.concatenate([[p], members])
        local = {k: None if a is None else a[:, rows] for k, a in self.local.items()}
        at = 0 if p < 0 else 1
        local[kind][:, at] = values
        if p >= 0:                                # the parent's world transform as the root
            local[ROTATION][:, 0] = self.rot[:, p]
            local[TRANSLATION][:, 0] = self.pos[:, p]
            if local[SCALE] is not None:
                local[SCALE][:, 0] = self.wscale[:, p]
        pos, rot, ws = metrics.object_transforms(self._parents_of(joint, rows), local[ROTATION],
                                                 local[TRANSLATION], local[SCALE])
        s = slice(at, None)
        pos, rot, ws = pos[:, s], rot[:, s], None if ws is None else ws[:, s]
        got = vertices(pos, rot, ws, self.shell[sub])
        errors = _joint_errors(got, self.target[:, sub])

        def keep(frames):
            self.local[kind][frames, joint] = values[frames]
            at = _at(frames, sub)
            self.verts[at], self.pos[at], self.rot[at] = got[frames], pos[frames], rot[frames]
            self.errors[at] = errors[frames]
            if ws is not None:
                self.wscale[at] = ws[frames]
        return errors.max(axis=1, initial=0.0), keep

    def _parents_of(self, joint: int, rows: np.ndarray) -> np.ndarray:
        if joint not in self._sub_parents:
            where = {int(r): i for i, r in enumerate(rows)}
            self._sub_parents[joint] = np.array(
                [where.get(int(self.parents[r]), -1) if i else -1 for i, r in enumerate(rows)], np.int64)
        return self._sub_parents[joint]


def _at(frames, sub):
    """The index of frames x subtree joints in a [F, J, ...] array."""
    if isinstance(frames, slice) or isinstance(sub, slice):
        return frames, sub
    return np.ix_(frames, sub)
