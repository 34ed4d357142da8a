"""Foot clean-up: pin planted feet through a seam with leg IK.

Every contact (a run of planted frames, carried over from the source clips) that touches a
seam region is pinned: the foot stays, in the floor plane, where it landed (its position at
the run's first frame; its height follows the motion), the leg reaching it with the
analytic two-bone solver (or CCD / FABRIK) from mocapterm.core.ik; a straight knee bends
about the hinge learnt from the motion's bent frames. After the run the
correction fades out with a smooth curve while the foot is in the air.
The fade lasts longer for larger corrections (at most ~1 g of added acceleration) but ends
before the foot's next pinned contact. The foot keeps its world orientation, so a flat
foot stays flat.
"""

from __future__ import annotations

import numpy as np

from ..core import ik
from ..core.motion import Motion
from .contacts import cm_per_unit, runs
from .features import floor_axes

DEFAULT_RAMP_S = 0.15
FADE_ACCEL_CM_S2 = 1000.0   # a fading correction accelerates the foot by at most ~1 g
REACH = 0.97                # a pin never stretches a leg past 97 % of its length (or its own)


def _fade(n: int) -> np.ndarray:
    """1 -> 0 over n frames with zero slope at both ends."""
    t = np.arange(1, n + 1) / (n + 1)
    return 1.0 - t * t * (3.0 - 2.0 * t)


def fade_frames(offset: float, fps: float, ramp_s: float, accel: float) -> int:
    """Frames to fade out a correction of `offset` (length units) so that it accelerates
    the foot by at most `accel` (same units per s^2): a smoothstep of length T peaks at
    6 offset / T^2. Never shorter than ramp_s."""
    return max(1, int(np.ceil(max(ramp_s, np.sqrt(6.0 * abs(offset) / accel)) * fps)))


def pin_targets(foot_pos: np.ndarray, planted: np.ndarray, regions, fade, floor: tuple[int, int]
                ) -> tuple[np.ndarray, np.ndarray]:
    """Frames and world targets [N, 3] for one foot: contacts touching any region pinned to
    their landing point, then the offset faded out over fade(offset) frames (cut short by
    the next pinned contact)."""
    n_frames = len(foot_pos)
    target = np.full((n_frames, 3), np.nan)
    starts, stops = runs(planted)
    touch = np.zeros(len(starts), bool)
    for r0, r1 in regions:
        touch |= (stops > r0) & (starts < r1)
    h = list(floor)
    pinned = list(zip(starts[touch], stops[touch]))
    next_starts = [s for s, _ in pinned[1:]] + [n_frames]
    for (s, e), following in zip(pinned, next_starts):
        target[s:e] = foot_pos[s:e]
        target[s:e][:, h] = foot_pos[s, h]
        # The fade ends before the next pinned contact lands (it starts from no offset).
        offset = foot_pos[s, h] - foot_pos[e - 1, h]
        end = min(e + fade(float(np.linalg.norm(offset))), following, n_frames)
        if end > e:
            target[e:end] = foot_pos[e:end]
            target[e:end][:, h] += _fade(end - e)[:, None] * offset
    frames = np.flatnonzero(~np.isnan(target[:, 0]))
    return frames, target[frames]


def within_reach(points: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Targets moved along the hip-foot line where reaching them would bend a leg that
    is near full extension: there the knee moves many times as far as the foot (a 1 cm
    shorter reach bends a straight leg's knee out by several cm), so the foot gives way
    along the leg instead (mostly vertically for a standing leg, so the floor-plane pin
    still holds). A leg past REACH of its length keeps its extension, one below it may
    not be stretched past REACH, and between them the two rules blend, so nothing jumps."""
    hip = points[:, 0]
    length = ik.bone_lengths(points).sum(axis=-1)
    now = np.linalg.norm(points[:, -1] - hip, axis=-1)
    offset = targets - hip
    dist = np.linalg.norm(offset, axis=-1)
    allowed = np.where(dist > REACH * length, np.maximum(now, REACH * length), dist)
    allowed = np.minimum(dist, allowed)
    straight = np.clip((now / np.maximum(length, 1e-12) - REACH) / (1.0 - REACH), 0.0, 1.0)
    want = allowed + straight * (now - allowed)
    return hip + offset * (want / np.maximum(dist, 1e-12))[:, None]


def pin_feet(motion: Motion, contacts: np.ndarray, feet: list[int], regions, *,
             ramp_s: float = DEFAULT_RAMP_S, method: str = "two_bone") -> tuple[Motion, dict]:
    """The motion with feet pinned on contacts that touch `regions` ([start, stop) frames).

    Returns (motion, info) where info gives, per foot, the frames changed and the largest
    correction of the foot in cm.
    """
    out = motion
    info = {}
    accel = FADE_ACCEL_CM_S2 / cm_per_unit(motion.skeleton)
    floor = floor_axes(motion.skeleton.up_axis)[:2]
    for n, foot in enumerate(feet):
        chain = ik.chain_between(motion.skeleton, int(motion.skeleton.parents[motion.skeleton.parents[foot]]), foot)
        world = out.world_positions()
        pos = world[:, foot]
        frames, targets = pin_targets(pos, contacts[:, n], regions,
                                      lambda d: fade_frames(d, motion.fps, ramp_s, accel), floor)
        name = motion.skeleton.names[foot]
        if len(frames) == 0:
            info[name] = {"frames": 0, "max_correction_cm": 0.0}
            continue
        targets = within_reach(world[frames][:, chain], targets)
        out, result = ik.solve(out, chain, targets, frames, method=method)
        moved = np.linalg.norm(targets - pos[frames], axis=-1).max() * cm_per_unit(motion.skeleton)
        info[name] = {"frames": int(len(frames)), "max_correction_cm": round(float(moved), 3),
                      "max_ik_error_cm": round(float(result.error.max() * cm_per_unit(motion.skeleton)), 4)}
    return out, info
