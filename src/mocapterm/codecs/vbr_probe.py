"""The vbr search's error probe: ACL's virtual-vertex error of a candidate decode against
the original, measured incrementally.

A track of joint j moves only the vertices of j's subtree, and the candidate as a whole is
known to be within the bound before the change (the search only keeps feasible states). So
a trial measures the subtree alone: forward kinematics from j's parent (its cached world
transform stands in as the root) down the subtree, then the vertices of the subtree's
joints. A leaf's trial costs one joint, not the skeleton.

Vertices are the joint's position plus its rotation matrix columns times shell x world
scale (the same points as ``metrics.vertex_positions``, without a quaternion rotation per
vertex).
"""

from __future__ import annotations

import numpy as np

from . import metrics
from .vbr_tracks import ROTATION, SCALE, TRANSLATION


def _axes(q: np.ndarray) -> np.ndarray:
    """Columns of the rotation matrices of unit quaternions [..., 4]: [..., 3 (axis), 3 (xyz)]."""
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


def _subtrees(parents: np.ndarray) -> list[np.ndarray]:
    """Each joint's subtree (itself first, ascending: parents come before children)."""
    below = [[j] for j in range(len(parents))]
    for j in range(len(parents) - 1, -1, -1):
        p = int(parents[j])
        if p >= 0:
            below[p].extend(below[j])
    return [np.array(sorted(b), np.intp) for b in below]


class Probe:
    """The candidate's local tracks, their world transforms, and the test of one changed track."""

    def __init__(self, parents, shell, target, local: dict, eps: float):
        self.parents = np.asarray(parents, np.int64)
        self.shell = shell
        self.target = target                      # [F, J, 3, 3] the original's vertices
        self.local = local                        # kind -> [F, J, C] (SCALE may be None)
        self.bound = eps
        self._limit = eps * (1 - 1e-9)            # a hair under: rounding never tips a decode over
        self._subtree = _subtrees(self.parents)
        self._sub_parents: dict[int, np.ndarray] = {}
        self.refresh()

    @classmethod
    def of(cls, motion, shell, eps: float) -> "Probe":
        parents = motion.skeleton.parents
        target = vertices(*metrics.object_transforms(parents, motion.rotations, motion.translations,
                                                     motion.scales), shell)
        local = {ROTATION: motion.rotations.astype(np.float64, copy=True),
                 TRANSLATION: motion.translations.astype(np.float64, copy=True),
                 SCALE: None if motion.scales is None else motion.scales.astype(np.float64, copy=True)}
        return cls(parents, shell, target, local, eps)

    def part(self, rows: slice) -> "Probe":
        """The same probe over frames ``rows`` alone (frames are measured independently)."""
        local = {k: None if a is None else a[rows].copy() for k, a in self.local.items()}
        return Probe(self.parents, self.shell, self.target[rows], local, self.bound)

    # --- the whole candidate ----------------------------------------------------------------
    def set(self, kind: int, joint: int, values: np.ndarray) -> None:
        """Change a track without measuring (call ``refresh`` before the next trial)."""
        self.local[kind][:, joint] = values

    def refresh(self) -> None:
        l = self.local
        self.pos, self.rot, self.wscale = metrics.object_transforms(
            self.parents, l[ROTATION], l[TRANSLATION], l[SCALE])

    def feasible(self) -> bool:
        return self._error(vertices(self.pos, self.rot, self.wscale, self.shell), self.target) <= self._limit

    # --- one track changed ------------------------------------------------------------------
    def try_track(self, kind: int, joint: int, values: np.ndarray) -> bool:
        """Whether the candidate with this track changed stays within the bound; if so the
        change is kept."""
        sub = self._subtree[joint]
        p = int(self.parents[joint])
        rows = sub if p < 0 else np.concatenate([[p], sub])
        local = {}
        for k, a in self.local.items():
            local[k] = None if a is None else a[:, rows]
        local[kind] = local[kind].copy()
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
        got = vertices(pos[:, s], rot[:, s], None if ws is None else ws[:, s], self.shell[sub])
        if self._error(got, self.target[:, sub]) > self._limit:
            return False
        self.local[kind][:, joint] = values
        self.pos[:, sub], self.rot[:, sub] = pos[:, s], rot[:, s]
        if ws is not None:
            self.wscale[:, sub] = ws[:, s]
        return True

    def _parents_of(self, joint: int, rows: np.ndarray) -> np.ndarray:
        if joint not in self._sub_parents:
            where = {int(r): i for i, r in enumerate(rows)}
            self._sub_parents[joint] = np.array(
                [where.get(int(self.parents[r]), -1) if i else -1 for i, r in enumerate(rows)], np.int64)
        return self._sub_parents[joint]

    @staticmethod
    def _error(got: np.ndarray, target: np.ndarray) -> float:
        d = got - target
        return float(np.sqrt(np.einsum("...k,...k->...", d, d).max(initial=0.0)))
