"""Batched forward kinematics: world transforms of every joint for all frames at once.

Joints are processed a depth level at a time (all joints at depth d in one numpy call), so
the Python loop runs over the skeleton's depth, never over frames or single joints.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import quat

try:
    from .._speedups import forward_kinematics as _c_fk
except ImportError:  # not built: the numpy path
    _c_fk = None


@lru_cache(maxsize=256)
def _levels(parents: tuple[int, ...]) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    depth = np.zeros(len(parents), np.intp)
    for j, p in enumerate(parents):
        if p >= 0:
            depth[j] = depth[p] + 1
    out = []
    for d in range(1, int(depth.max(initial=0)) + 1):
        idx = np.flatnonzero(depth == d)
        out.append((idx, np.asarray(parents, np.intp)[idx]))
    return tuple(out)


def forward_arrays(parents: np.ndarray, rotations: np.ndarray, translations: np.ndarray,
                   scales: np.ndarray | None = None, *, use_c: bool | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """World positions [..., J, 3] and rotations [..., J, 4] from local transforms.

    A child's world transform is parent * (T R S) with the parent's scale applied to the
    child's translation (ACL's qvv convention: no shear is carried down the chain).
    Runs in the optional C accelerator when it is built (use_c=False forces numpy).
    """
    if _c_fk is not None and use_c is not False:
        return _forward_c(parents, rotations, translations, scales)
    return _forward_numpy(parents, rotations, translations, scales)


def _forward_c(parents, rotations, translations, scales):
    n_joints = rotations.shape[-2]
    lead = rotations.shape[:-2]
    flat = lambda a, c: np.ascontiguousarray(a, dtype=np.float64).reshape(-1, n_joints, c)  # noqa: E731
    rot = flat(rotations, 4)
    frames = rot.shape[0]
    trans = flat(np.broadcast_to(translations, rotations.shape[:-1] + (3,)), 3)
    sc = None if scales is None else flat(np.broadcast_to(scales, trans.shape), 3)
    pos = np.empty((frames, n_joints, 3))
    wrot = np.empty((frames, n_joints, 4))
    _c_fk(frames, np.ascontiguousarray(parents, dtype=np.int64), rot, trans, sc, pos, wrot)
    return pos.reshape(lead + (n_joints, 3)), wrot.reshape(lead + (n_joints, 4))


def _forward_numpy(parents, rotations, translations, scales):
    """The numpy path: joint-major ([J, component, frames]) so each call streams over
    contiguous frames, one depth level of the tree at a time."""
    lead = rotations.shape[:-2]
    n_joints = rotations.shape[-2]
    q = _joint_major(rotations, n_joints, 4)
    p = _joint_major(translations, n_joints, 3)
    s = None if scales is None else _joint_major(scales, n_joints, 3)
    for idx, par in _levels(tuple(int(x) for x in parents)):
        pq = q[par]
        local = p[idx] if s is None else p[idx] * s[par]
        p[idx] = p[par] + _rotate_jm(pq, local)
        q[idx] = _mul_jm(pq, q[idx])
        if s is not None:
            s[idx] *= s[par]
    back = lambda a, c: a.transpose(2, 0, 1).reshape(lead + (n_joints, c))  # noqa: E731
    return back(p, 3), back(q, 4)


def _joint_major(a: np.ndarray, n_joints: int, c: int) -> np.ndarray:
    """A joint-major copy, always a copy: the numpy path writes into it level by level, and
    ascontiguousarray would hand back the caller's own array where it is already laid out
    so (one frame), which the pass would then overwrite."""
    return np.asarray(a, dtype=np.float64).reshape(-1, n_joints, c).transpose(1, 2, 0).copy()


def _mul_jm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Quaternion products of joint-major arrays [n, 4, N]."""
    aw, ax, ay, az = a[:, 0], a[:, 1], a[:, 2], a[:, 3]
    bw, bx, by, bz = b[:, 0], b[:, 1], b[:, 2], b[:, 3]
    out = np.empty_like(b)
    out[:, 0] = aw * bw - ax * bx - ay * by - az * bz
    out[:, 1] = aw * bx + ax * bw + ay * bz - az * by
    out[:, 2] = aw * by - ax * bz + ay * bw + az * bx
    out[:, 3] = aw * bz + ax * by - ay * bx + az * bw
    return out


def _rotate_jm(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectors [n, 3, N] rotated by quaternions [n, 4, N]: v + w t + u x t, t = 2 u x v."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    vx, vy, vz = v[:, 0], v[:, 1], v[:, 2]
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    out = np.empty_like(v)
    out[:, 0] = vx + w * tx + (y * tz - z * ty)
    out[:, 1] = vy + w * ty + (z * tx - x * tz)
    out[:, 2] = vz + w * tz + (x * ty - y * tx)
    return out


def forward(motion) -> tuple[np.ndarray, np.ndarray]:
    """World positions [F, J, 3] and rotations [F, J, 4] of a Motion."""
    return forward_arrays(motion.skeleton.parents, motion.rotations, motion.translations, motion.scales)


def end_site_positions(motion, world_pos: np.ndarray, world_rot: np.ndarray) -> np.ndarray:
    """World positions [F, E, 3] of the skeleton's end sites (in end_sites order)."""
    ends = motion.skeleton.end_sites
    if not ends:
        return np.zeros(world_pos.shape[:-2] + (0, 3))
    js = np.fromiter(ends.keys(), np.intp)
    offs = np.stack(list(ends.values()))
    local = offs if motion.scales is None else offs * _world_scale(motion)[..., js, :]
    return world_pos[..., js, :] + quat.rotate(world_rot[..., js, :], local)


def _world_scale(motion) -> np.ndarray:
    s = np.array(motion.scales, copy=True)
    for idx, par in _levels(tuple(int(p) for p in motion.skeleton.parents)):
        s[..., idx, :] *= s[..., par, :]
    return s


def bones(skeleton) -> np.ndarray:
    """Pairs (parent, child) of the skeleton's bones, end sites numbered after the joints."""
    pairs = [(int(p), j) for j, p in enumerate(skeleton.parents) if p >= 0]
    n = skeleton.n_joints
    pairs += [(j, n + k) for k, j in enumerate(skeleton.end_sites)]
    return np.array(pairs, dtype=np.intp).reshape(-1, 2)
