"""Foot contacts: which frames each foot is planted, from its height and its speed.

A foot is planted where it is within ``height_cm`` of its own low level (the 5th
percentile of its height over the clip: an ankle joint never reaches the floor itself) and
moves slower than ``speed_cm_s``. Thresholds are physical: lengths are converted from the
skeleton's unit (mocapterm.core.units), so the same defaults work for clips in metres,
centimetres or CMU units. Contacts shorter than ``min_s`` are dropped as noise and gaps
shorter than ``max_gap_s`` between contacts filled.

Feet are found by name (``foot`` or ``ankle``, not ``toe``), else as the lowest joints of
the rest pose that are not below one another; pass joint names to override.
"""

from __future__ import annotations

import re

import numpy as np

from ..core import units as _units
from ..core.motion import Motion
from ..errors import UsageError
from .features import floor_axes, velocities

DEFAULT_HEIGHT_CM = 6.0
DEFAULT_SPEED_CM_S = 30.0
DEFAULT_MIN_S = 0.1
DEFAULT_MAX_GAP_S = 0.1
_FOOT = re.compile(r"foot|ankle", re.IGNORECASE)
_TOE = re.compile(r"toe", re.IGNORECASE)


def cm_per_unit(skeleton) -> float:
    return _units.scale(skeleton.units, "cm")


def foot_joints(skeleton, names: list[str] | None = None) -> list[int]:
    """Indices of the feet (each with a parent and grandparent, for leg IK)."""
    if names:
        unknown = [n for n in names if n not in skeleton.names]
        if unknown:
            raise UsageError(f"feet: no joint named {unknown[0]!r} (joints: {', '.join(skeleton.names[:8])}, ...)")
        feet = [skeleton.index(n) for n in names]
    else:
        feet = [j for j, n in enumerate(skeleton.names) if _FOOT.search(n) and not _TOE.search(n)]
        if not feet:
            feet = _lowest_joints(skeleton)
    depth = skeleton.depths()
    return [j for j in feet if depth[j] >= 2]


def _lowest_joints(skeleton) -> list[int]:
    """The two lowest rest-pose joints that are not descendants of one another."""
    pos = skeleton.rest_positions()
    up = floor_axes(skeleton.up_axis)[2]
    order = np.argsort(-pos[:, up] + 1e-9 * np.arange(len(pos)))[::-1]     # lowest first
    chosen: list[int] = []
    for j in order:
        if any(_related(skeleton, int(j), c) for c in chosen):
            continue
        chosen.append(int(j))
        if len(chosen) == 2:
            break
    return chosen


def _related(skeleton, a: int, b: int) -> bool:
    def ancestors(j):
        out = set()
        while j >= 0:
            out.add(j)
            j = int(skeleton.parents[j])
        return out
    return a in ancestors(b) or b in ancestors(a)


def runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Starts and stops (exclusive) of the True runs of a 1-D boolean array."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)


def _runs_of(column: np.ndarray, value: bool, longest: int, interior: bool = False) -> np.ndarray:
    """Frames [F] inside runs of `value` at most `longest` long (not touching the ends, if
    `interior`): run-length encoding with numpy, no loop."""
    n = len(column)
    change = np.flatnonzero(column[1:] != column[:-1]) + 1
    starts = np.concatenate([[0], change])
    lengths = np.diff(np.concatenate([starts, [n]]))
    chosen = (column[starts] == value) & (lengths <= longest)
    if interior:
        chosen &= (starts > 0) & (starts + lengths < n)
    return np.repeat(chosen, lengths)


def clean_flags(mask: np.ndarray, fps: float, min_s: float = DEFAULT_MIN_S,
                max_gap_s: float = DEFAULT_MAX_GAP_S) -> np.ndarray:
    """Contact flags [F, N] with runs shorter than min_s dropped, then gaps shorter than
    max_gap_s between the remaining contacts filled, foot by foot (the hysteresis every
    flag set goes through; dropping first keeps a flicker from bridging a real lift-off)."""
    out = mask.copy()
    if out.shape[0] == 0:
        return out
    min_run = max(1, int(round(min_s * fps)))
    max_gap = int(round(max_gap_s * fps))
    for n in range(mask.shape[1]):          # over feet, not frames
        out[_runs_of(out[:, n], True, min_run - 1), n] = False
        out[_runs_of(out[:, n], False, max_gap, interior=True), n] = True
    return out


def foot_positions_cm(motion: Motion, feet: list[int], positions: np.ndarray | None = None) -> np.ndarray:
    pos = motion.world_positions() if positions is None else positions
    return pos[:, feet] * cm_per_unit(motion.skeleton)


def detect_contacts(motion: Motion, feet: list[int], *, height_cm: float = DEFAULT_HEIGHT_CM,
                    speed_cm_s: float = DEFAULT_SPEED_CM_S, min_s: float = DEFAULT_MIN_S,
                    max_gap_s: float = DEFAULT_MAX_GAP_S, positions: np.ndarray | None = None) -> np.ndarray:
    """Contact flags [F, len(feet)]."""
    if not feet or motion.n_frames == 0:
        return np.zeros((motion.n_frames, len(feet)), bool)
    p = foot_positions_cm(motion, feet, positions)
    up = floor_axes(motion.skeleton.up_axis)[2]
    low = np.percentile(p[..., up], 5, axis=0)
    speed = np.linalg.norm(velocities(p, motion.fps), axis=-1)
    planted = (p[..., up] - low <= height_cm) & (speed <= speed_cm_s)
    return clean_flags(planted, motion.fps, min_s, max_gap_s)
