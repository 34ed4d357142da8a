"""The tracks of the vbr codec: how one joint's rotation, translation or scale is quantized.

Every track is a [F, 3] series of vectors on a uniform grid of step ``step_of(code)``:
- rotations as rotation vectors (2 log q): of q itself for a constant track, of
  ``ref^-1 q`` for an animated one, where ``ref`` is the first sample on a coarse 10-bit grid
  (so the vectors stay small and continuous; the ref's precision costs no accuracy, the
  samples are measured from the ref as decoded);
- translations as they are, scales as s - 1 (so the identity is 0 either way).
A track whose samples all fall in one grid cell is *constant* (one vector); a constant of 0
is *default* (nothing stored: identity rotation, zero translation, unit scale).

The grid step is a power of two in eighths of an octave: one byte names it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import quat

try:
    from .._vbr_speedups import rebuild_rotations as _c_rebuild_rotations
except ImportError:  # not built: the numpy path
    _c_rebuild_rotations = None

ROTATION, TRANSLATION, SCALE = 0, 1, 2
DEFAULT, CONSTANT, ANIMATED = 0, 1, 2
STEP_BASE = 2.0 ** -30
STEPS_PER_OCTAVE = 8
MAX_CODE = 255
REF_BITS = 10
_REF_MAX = (1 << (REF_BITS - 1)) - 1
MAX_INDEX = 2.0 ** 40          # grid indices stay far inside int64


def step_of(code) -> np.ndarray | float:
    return STEP_BASE * 2.0 ** (np.asarray(code, dtype=np.float64) / STEPS_PER_OCTAVE)


# step_of(code) of every code as Python floats (equal to numpy's: the quantizer's scalar steps)
_STEP_LIST = [float(s) for s in STEP_BASE * 2.0 ** (np.arange(MAX_CODE + 1, dtype=np.float64) / STEPS_PER_OCTAVE)]


def code_for_step(step: float) -> int:
    """The largest code whose step is at most `step`, clamped to the byte."""
    if not np.isfinite(step) or step <= 0:
        return 0
    return min(max(int(np.floor(STEPS_PER_OCTAVE * np.log2(step / STEP_BASE))), 0), MAX_CODE)


def ref_to_quat(ref_codes: np.ndarray) -> np.ndarray:
    """Reference rotations from their coarse codes (rotation vectors over [-pi, pi])."""
    return quat.exp(np.asarray(ref_codes, dtype=np.float64) * (np.pi / _REF_MAX) / 2.0)


@dataclass
class Quantized:
    """One track on one grid: what is stored and what the decoder will rebuild."""

    kind: int
    code: int
    constant: np.ndarray | None = None     # [3] grid indices
    ref: np.ndarray | None = None          # [3] coarse codes (animated rotations)
    indices: np.ndarray | None = None      # [F, 3] grid indices (animated)
    decoded: np.ndarray | None = None      # [F, 4] quaternions or [F, 3] vectors ([4] or [3]: constant)


class Track:
    """One joint's rotation, translation or scale, ready to quantize on any grid."""

    def __init__(self, kind: int, joint: int, values: np.ndarray, parts=None):
        """``parts``: (vectors, ref, relative) of a rotation, when computed for many joints
        at once (``rotation_parts``)."""
        self.kind = kind
        self.joint = joint
        if kind == ROTATION:
            self.vectors, self.ref, self.relative = parts if parts is not None else rotation_parts(values)
        else:
            self.vectors = np.asarray(values, dtype=np.float64) - (1.0 if kind == SCALE else 0.0)
            self.relative = self.vectors
        lo, hi = (self.vectors.min(axis=0), self.vectors.max(axis=0)) if len(self.vectors) else (np.zeros(3), np.zeros(3))
        self._cell = float((hi - lo).max())                 # a grid step at least this is one cell
        self._mid = [float(m) for m in (lo + hi) / 2.0]   # Python floats: the constant test is scalar
        self._ref_q = ref_to_quat(self.ref) if kind == ROTATION else None
        span = np.abs(self.relative).max() if self.relative.size else 0.0
        span = max(span, np.abs(self.vectors).max() if self.vectors.size else 0.0)
        self.min_code = code_for_step(span / MAX_INDEX) + 1 if span > 0 else 0

    def quantize(self, code: int) -> Quantized:
        code = min(max(int(code), self.min_code, 0), MAX_CODE)
        step = _STEP_LIST[code]
        if self._cell <= step:                                # one grid cell: constant
            cell = [round(m / step) for m in self._mid]      # half to even, as np.round
            kind = CONSTANT if any(cell) else DEFAULT
            return Quantized(kind, code, constant=np.array(cell, np.int64),
                             decoded=rebuild_constant(self.kind, cell, step))
        n, decoded = self._on_grid(step)
        return Quantized(ANIMATED, code, ref=self.ref if self.kind == ROTATION else None, indices=n,
                         decoded=decoded)

    def on_grids(self, codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grid indices [F, 3] and decoded samples of the animated representation with
        frame f on grid ``codes[f]`` (each chunk on its own grid)."""
        codes = np.clip(np.maximum(codes, self.min_code), 0, MAX_CODE)
        return self._on_grid(step_of(codes)[:, None])

    def _on_grid(self, step) -> tuple[np.ndarray, np.ndarray]:
        """Grid indices and decoded samples for a step (a number, or one a frame [F, 1]);
        the decoder's arithmetic (``rebuild_animated``)."""
        n = np.round(self.relative / step).astype(np.int64)
        if self.kind == ROTATION:
            return n, rebuild_rotations(n, step, self._ref_q)
        return n, n * step + (1.0 if self.kind == SCALE else 0.0)


def rebuild_constant(kind: int, c: np.ndarray, step: float) -> np.ndarray:
    """The decoded value of a constant track: a quaternion [4] or a vector [3]."""
    if kind == ROTATION:                  # quat.exp(c step / 2), its arithmetic in scalars
        h0, h1, h2 = (float(x) * step / 2.0 for x in c)
        a = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
        sinc = 1.0 if a < quat._EPS else math.sin(a) / a
        return np.array([math.cos(a), h0 * sinc, h1 * sinc, h2 * sinc])
    v = np.asarray(c, dtype=np.float64) * step
    return v + (1.0 if kind == SCALE else 0.0)


def rebuild_rotations(n: np.ndarray, step, ref_q: np.ndarray, accelerated: bool = True) -> np.ndarray:
    """ref_q exp(n step / 2) of one track's indices n [F, 3] (step: a number or one a frame
    [F, 1]): ``rebuild_animated``'s arithmetic, in C when the accelerator is built."""
    if accelerated and _c_rebuild_rotations is not None and len(n):
        steps = np.ascontiguousarray(step, np.float64).reshape(-1)         # one, or one a frame
        out = _c_rebuild_rotations(np.ascontiguousarray(n, np.int64), steps, np.ascontiguousarray(ref_q, np.float64))
        return np.frombuffer(out, np.float64).reshape(len(n), 4)
    return quat.mul(ref_q[None], quat.exp(n * np.asarray(step, np.float64) / 2.0))


def rebuild_animated(kind: int, n: np.ndarray, step, ref: np.ndarray | None) -> np.ndarray:
    """Decoded samples of animated tracks from grid indices [..., F, 3] (vectorized over
    leading axes: step and ref broadcast per track)."""
    v = np.asarray(n, dtype=np.float64) * np.asarray(step, dtype=np.float64)[..., None, None]
    if kind == ROTATION:
        r = ref_to_quat(ref)[..., None, :]
        return quat.mul(np.broadcast_to(r, v.shape[:-1] + (4,)), quat.exp(v / 2.0))
    return v + (1.0 if kind == SCALE else 0.0)


def rotation_parts(values: np.ndarray):
    """Of rotations [F, ..., 4] (frames first, any joints after): continuous rotation
    vectors, the coarse reference codes [..., 3] (of the first sample) and the rotation
    vectors relative to the reference."""
    q = quat.make_continuous(quat.normalize(values))
    vectors = 2.0 * quat.log(q)
    if not len(q):
        return vectors, np.zeros(q.shape[1:-1] + (3,), np.int64), vectors
    first = q[0] * np.where(q[0, ..., :1] >= 0, 1.0, -1.0)
    r0 = 2.0 * quat.log(first)
    ref = np.clip(np.round(r0 / np.pi * _REF_MAX), -_REF_MAX, _REF_MAX).astype(np.int64)
    rel = quat.mul(quat.conj(ref_to_quat(ref))[None], q)
    rel = rel * np.where(rel[:1, ..., :1] < 0, -1.0, 1.0)
    return vectors, ref, 2.0 * quat.log(quat.make_continuous(rel))


def tracks_of(motion) -> list[Track]:
    """The tracks of a motion in stored order: all rotations, all translations, then all
    scales (when the motion has them)."""
    j = motion.n_joints
    vectors, ref, relative = rotation_parts(motion.rotations)
    out = [Track(ROTATION, i, None, (vectors[:, i], ref[i], relative[:, i])) for i in range(j)]
    out += [Track(TRANSLATION, i, motion.translations[:, i]) for i in range(j)]
    if motion.scales is not None:
        out += [Track(SCALE, i, motion.scales[:, i]) for i in range(j)]
    return out
