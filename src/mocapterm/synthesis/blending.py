"""The built-in synthesizers: crossfade (smooth or linear weights), inertialization, cut.

All of them mix poses in blend space (alignment.py): local transforms, except the joints
from the root to the one that carries the trajectory, which are mixed as world transforms.

- crossfade: slerp of rotations and lerp of translations over the window with weights
  w = 6t^5 - 15t^4 + 10t^3 (flat at both ends, so velocities do not jump), or w = t for the
  plain linear crossfade the reports compare against.
- inertialize (Bollo, GDC 2018): the output switches to B at the window's first frame and
  carries the offset between A's pose there and B's, which decays to zero over the window
  with a quintic that starts at the offset, its velocity and its acceleration (central
  differences of A - B around the switch, so the output keeps A's velocity and
  acceleration: the switch adds no acceleration step) and ends with zero value, velocity
  and acceleration; or with Bollo's own quintic (velocity only), or a critically damped
  spring. Offsets of rotations are rotation vectors; each component decays alone.
- cut: A up to the window's middle frame, B (aligned) from there: the naive baseline.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..core import quat
from ..core.motion import Motion
from ..errors import UsageError
from .alignment import from_blend_space, root_chain, to_blend_space, trajectory_joint

SPRING_RATE = 9.0     # spring damping x window: (1 + 9) e^-9 ~ 0.1 % of the offset is left


def smooth_weights(k: int) -> np.ndarray:
    """Quintic smoothstep weights of B at the window's k frames (strictly between 0 and 1)."""
    t = np.arange(1, k + 1) / (k + 1)
    return t * t * t * (t * (6.0 * t - 15.0) + 10.0)


def linear_weights(k: int) -> np.ndarray:
    return np.arange(1, k + 1) / (k + 1)


def _frames(motion: Motion, rot: np.ndarray, pos: np.ndarray, chain, scales=None) -> Motion:
    rot, pos = from_blend_space(rot, pos, chain)
    return replace(motion, rotations=quat.normalize(rot), translations=pos, scales=scales,
                   euler_hint=None, meta=dict(motion.meta))


def _chain(a: Motion) -> list[int]:
    return root_chain(a.skeleton, trajectory_joint(a))


def _window(m: Motion, start: int, k: int) -> Motion:
    if start < 0 or start + k > m.n_frames:
        raise UsageError(f"transition window [{start}, {start + k}) is outside the clip's "
                         f"{m.n_frames} frames")
    return m.slice(start, start + k)


class Crossfade:
    """Slerp/lerp crossfade over the window."""

    parameters = {}

    def __init__(self, name: str, weights, description: str):
        self.name = name
        self.weights = weights
        self.description = description

    def blend(self, a: Motion, b: Motion, transition, **options) -> Motion:
        k = transition.window
        wa, wb = _window(a, transition.frame_a, k), _window(b, transition.frame_b, k)
        chain = _chain(a)
        ra, pa = to_blend_space(wa, chain)
        rb, pb = to_blend_space(wb, chain)
        w = self.weights(k)[:, None]
        rot = quat.slerp(ra, rb, np.broadcast_to(w, ra.shape[:2]))
        pos = pa + (pb - pa) * w[..., None]
        scales = None
        if wa.scales is not None or wb.scales is not None:
            sa = np.ones_like(pa) if wa.scales is None else wa.scales
            sb = np.ones_like(pb) if wb.scales is None else wb.scales
            scales = sa + (sb - sa) * w[..., None]
        return _frames(wa, rot, pos, chain, scales)


def quintic_decay(x0: np.ndarray, v0: np.ndarray, t: np.ndarray, t1: float,
                  a0: np.ndarray | None = None) -> np.ndarray:
    """The offset's decay for each component: x(0) = x0, x'(0) = v0, x''(0) = a0 and
    x = x' = x'' = 0 from t1 on (the quintic these six conditions fix). Returns
    [len(t), *x0.shape].

    With `a0` (the two clips' difference of acceleration at the switch) the output keeps
    A's acceleration too, so the switch adds no acceleration step: B's own acceleration
    is blended in over the decay instead of arriving at once. Without it, Bollo's rule:
    a0 = (-8 v0 t1 - 20 x0) / t1^2, clamped to the offset's sign, and the decay
    shortened to -5 x0 / v0 where the offset already shrinks (so it does not overshoot).
    """
    x0, v0 = np.asarray(x0, float), np.asarray(v0, float)
    t1c = np.full(x0.shape, float(t1))
    if a0 is None:
        shrinking = x0 * v0 < 0
        t1c[shrinking] = np.minimum(t1, -5.0 * x0[shrinking] / v0[shrinking])
        t1c = np.maximum(t1c, 1e-9)
        a0 = (-8.0 * v0 * t1c - 20.0 * x0) / t1c ** 2
        a0 = np.where(a0 * x0 < 0, 0.0, a0)
    a0 = np.broadcast_to(np.asarray(a0, float), x0.shape)
    ca = -(a0 * t1c ** 2 + 6.0 * v0 * t1c + 12.0 * x0) / (2.0 * t1c ** 5)
    cb = (3.0 * a0 * t1c ** 2 + 16.0 * v0 * t1c + 30.0 * x0) / (2.0 * t1c ** 4)
    cc = -(3.0 * a0 * t1c ** 2 + 12.0 * v0 * t1c + 20.0 * x0) / (2.0 * t1c ** 3)
    tt = np.asarray(t, float).reshape((-1,) + (1,) * x0.ndim)
    x = ((((ca * tt + cb) * tt + cc) * tt + 0.5 * a0) * tt + v0) * tt + x0
    return np.where(tt < t1c, x, 0.0)


def spring_decay(x0: np.ndarray, v0: np.ndarray, t: np.ndarray, t1: float) -> np.ndarray:
    """A critically damped spring from (x0, v0), rate SPRING_RATE / t1; zero from t1 on."""
    lam = SPRING_RATE / t1
    tt = np.asarray(t, float).reshape((-1,) + (1,) * np.ndim(x0))
    x = (x0 + (v0 + lam * x0) * tt) * np.exp(-lam * tt)
    return np.where(tt < t1, x, 0.0)


DECAYS = {"quintic": quintic_decay, "bollo": quintic_decay, "spring": spring_decay}


def _rotation_vectors(q: np.ndarray) -> np.ndarray:
    """Rotation vectors (axis * angle) of quaternions, the short way round."""
    q = np.where(q[..., :1] < 0, -q, q)
    return 2.0 * quat.log(q)


PRECEDING = 1   # frames the stitch passes before each window: the offset's derivatives there


def _offsets(a: Motion, b: Motion, fa: int, fb: int, chain) -> tuple[np.ndarray, np.ndarray]:
    """Blend-space offsets of A from B (rotation vectors [3, J, 3], positions [3, J, 3]) at
    the switch's previous, own and next frames (a clip's first frame is extended
    linearly backwards)."""
    lo_a, lo_b = (1, 1) if fa > 0 and fb > 0 else (0, 0)
    ra, pa = to_blend_space(a.slice(fa - lo_a, fa + 2), chain)
    rb, pb = to_blend_space(b.slice(fb - lo_b, fb + 2), chain)
    d_rot = _rotation_vectors(quat.mul(ra, quat.conj(rb)))
    d_pos = pa - pb
    if not lo_a:
        d_rot, d_pos = (np.concatenate([2 * d[:1] - d[1:2], d]) for d in (d_rot, d_pos))
    return d_rot, d_pos


def _derivatives(d: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Value, velocity and acceleration at the middle of three samples (central differences)."""
    return d[1], (d[2] - d[0]) * 0.5 * fps, (d[2] - 2.0 * d[1] + d[0]) * fps * fps


class Inertialize:
    name = "inertialize"
    description = ("switch to B at the window's start; the offset from A decays over the "
                   "window, keeping A's velocity and acceleration (Bollo, GDC 2018)")
    parameters = {"decay": "quintic (default: keeps A's velocity and acceleration), "
                           "bollo (Bollo's quintic: velocity only) or spring (critically damped)"}

    def blend(self, a: Motion, b: Motion, transition, decay: str = "quintic", **options) -> Motion:
        if decay not in DECAYS:
            raise UsageError(f"unknown decay {decay!r} (expected one of {', '.join(DECAYS)})")
        k = transition.window
        wb = _window(b, transition.frame_b, k)
        _window(a, transition.frame_a, k)
        chain = _chain(a)
        rb, pb = to_blend_space(wb, chain)
        t = np.arange(k) / a.fps
        t1 = k / a.fps
        offsets = []
        for d in _offsets(a, b, transition.frame_a, transition.frame_b, chain):
            x0, v0, a0 = _derivatives(d, a.fps)
            if decay == "quintic":
                offsets.append(quintic_decay(x0, v0, t, t1, a0))
            else:
                offsets.append(DECAYS[decay](x0, v0, t, t1))
        x_rot, x_pos = offsets
        rot = quat.mul(quat.exp(0.5 * x_rot), rb)
        return _frames(wb, rot, pb + x_pos, chain, wb.scales)


class Cut:
    name = "cut"
    description = "A until the window's middle frame, then B: the naive baseline"
    parameters = {}

    def blend(self, a: Motion, b: Motion, transition, **options) -> Motion:
        k, h = transition.window, transition.window // 2
        wa, wb = _window(a, transition.frame_a, k), _window(b, transition.frame_b, k)
        return Motion.concatenate([wa.slice(0, h), wb.slice(h, k)])


BUILTIN_SYNTHESIZERS = (
    Crossfade("crossfade", smooth_weights, "slerp crossfade over the window with smooth "
              "(quintic smoothstep) weights, the root blended in A's frame"),
    Crossfade("linear", linear_weights, "slerp crossfade with linear weights: the plain baseline"),
    Inertialize(),
    Cut(),
)
