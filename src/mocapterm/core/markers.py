"""Markers: labelled 3D point trajectories with NaN gaps (TRC, C3D)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from . import units as _units
from .skeleton import UP_AXES
from .timebase import Timed, resample_grid


def infer_up_axis(positions: np.ndarray) -> str:
    """The up axis of marker data whose file does not say it (TRC; C3D without Y_SCREEN).

    Capture volumes put the floor at zero and a body is taller than it is wide or deep:
    of the axes whose coordinates stay above the floor (their 2nd percentile at least -2%
    of the spread), the up axis is the one with the largest median over frames of the
    markers' spread (all axes compete when none stays above). Without a sample: "y".
    """
    pos = _frames_sample(positions)
    return "y" if pos is None else _most_spread(*_axis_stats(pos))


def contradicted_up_axis(positions: np.ndarray, declared: str) -> str | None:
    """The axis the markers stand on when they plainly contradict a declared up axis (the
    PhoeniX C3Ds keep the default Y_SCREEN +Z for X-up data): the body goes below the
    floor along the declared axis, stays above it along another, and is taller along that
    one. None when the data agree or do not tell."""
    pos = _frames_sample(positions)
    if pos is None or declared not in UP_AXES:
        return None
    d = UP_AXES.index(declared)
    if _axis_stats(pos[..., d:d + 1])[1][0]:      # the usual case, one axis: it agrees
        return None
    spread, above = _axis_stats(pos)
    i = UP_AXES.index(_most_spread(spread, above))
    if not above[i] or spread[i] <= spread[d]:
        return None
    return UP_AXES[i]


def _most_spread(spread: np.ndarray, above: np.ndarray) -> str:
    score = np.where(above, spread, -1.0) if above.any() else spread
    return UP_AXES[int(np.argmax(score))]


def _frames_sample(positions: np.ndarray) -> np.ndarray | None:
    """About 256 frames spread over the take (a heuristic: they tell enough) that have a
    marker."""
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 3:
        return None
    pos = pos[::max(1, pos.shape[0] // 256)]
    pos = np.where(np.isnan(pos).any(axis=-1, keepdims=True), np.nan, pos)   # a partial sample is a gap
    pos = pos[(~np.isnan(pos[..., 0])).any(axis=1)]
    return pos if len(pos) else None


def _axis_stats(pos: np.ndarray):
    """(median per-frame spread of the markers, whether the axis stays above the floor)
    for each axis of pos [F, M, axes]."""
    seen = ~np.isnan(pos[..., :1])
    # (numpy's nan-aware reductions loop in Python over columns: mask once instead)
    high = np.where(seen, pos, -np.inf).max(axis=1)
    low = np.where(seen, pos, np.inf).min(axis=1)
    spread = np.median(high - low, axis=0)
    floor = np.percentile(pos[seen[..., 0]], 2, axis=0)
    return spread, floor >= -0.02 * np.maximum(spread, 1e-12)


@dataclass
class Markers(Timed):
    """positions [F, M, 3] in `units`; a missing sample is NaN in all three coordinates."""

    names: list[str]
    fps: float
    positions: np.ndarray
    units: str = "unknown"
    up_axis: str = "y"
    name: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self.names = [str(n) for n in self.names]
        self.positions = np.asarray(self.positions, dtype=np.float64)
        m = len(self.names)
        if self.positions.ndim != 3 or self.positions.shape[1:] != (m, 3):
            raise ValueError(f"marker positions must be [F, {m}, 3], got {self.positions.shape}")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise ValueError(f"fps must be positive, got {self.fps}")
        self.fps = float(self.fps)
        self.units = _units.canonical(self.units)
        if self.up_axis not in UP_AXES:
            raise ValueError(f"up axis must be one of {UP_AXES}, got {self.up_axis!r}")
        p = self.positions      # three strided passes: 15x faster than any(axis=-1) of 3
        gap = np.isnan(p[..., 0]) | np.isnan(p[..., 1]) | np.isnan(p[..., 2])
        self.positions[gap] = np.nan

    @property
    def n_frames(self) -> int:
        return self.positions.shape[0]

    @property
    def n_markers(self) -> int:
        return len(self.names)

    def gaps(self) -> np.ndarray:
        """[F, M] True where a marker has no sample."""
        return np.isnan(self.positions[..., 0])

    def copy(self) -> "Markers":
        return replace(self, names=list(self.names), positions=self.positions.copy(), meta=dict(self.meta))

    def take(self, frames) -> "Markers":
        return replace(self, positions=self.positions[frames], meta=dict(self.meta))

    def slice(self, start: int = 0, stop: int | None = None, step: int = 1) -> "Markers":
        return self.take(slice(start, stop, step))

    def height(self) -> float:
        """Median over frames of the markers' extent along the up axis (file units)."""
        if self.n_frames == 0 or self.n_markers == 0:
            return 0.0
        up = self.positions[..., UP_AXES.index(self.up_axis)]
        valid = ~np.isnan(up)
        rows = valid.any(axis=1)
        if not rows.any():
            return 0.0
        ext = np.nanmax(up[rows], axis=1) - np.nanmin(up[rows], axis=1)
        return float(np.median(ext))

    @classmethod
    def from_motion(cls, motion, include_end_sites: bool = True) -> "Markers":
        """The motion's world joint positions (and end sites, named after their joint with
        "_end") as markers."""
        pos = motion.world_positions(include_end_sites=include_end_sites)
        names = list(motion.skeleton.names)
        if include_end_sites:
            names += [f"{motion.skeleton.names[j]}_end" for j in motion.skeleton.end_sites]
        return cls(names, motion.fps, pos, motion.skeleton.units, motion.skeleton.up_axis,
                   motion.name, {"source": "joint positions"})

    def resample(self, fps: float) -> "Markers":
        """Linear resampling; a new sample next to a gap is a gap."""
        if self.n_frames < 2:
            resample_grid(2, self.fps, fps)   # validates fps
            return replace(self.copy(), fps=float(fps))
        i0, t = resample_grid(self.n_frames, self.fps, fps)
        t = t[:, None, None]
        p = self.positions[i0] * (1 - t) + self.positions[i0 + 1] * t
        return replace(self, fps=float(fps), positions=p, meta=dict(self.meta))
