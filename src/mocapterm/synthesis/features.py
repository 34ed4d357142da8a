"""Per-frame features for comparing poses: joint positions and velocities in metres.

A pose is a weighted point cloud of its joints (Kovar, Gleicher and Pighin's Motion Graphs,
2002). Each joint weighs the rest length of the bone that ends at it, so the cloud samples
the body along its bones and a hand's twenty finger joints count about as much as the
forearm, not twenty times the elbow; a root weighs the mean of the others. Velocities join
the cloud scaled by ``velocity_weight_s`` seconds (metres per second times seconds is a
length), so one distance compares where joints are and where they are going.

Coordinates are split into the floor plane, stored as complex numbers ``h1 + i h2`` (a
rotation about the up axis is then a multiplication by e^(i phi)), and the up axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import units as _units
from ..core.motion import Motion

DEFAULT_VELOCITY_WEIGHT_S = 0.1
SEARCH_MIN_SHARE = 0.25


def floor_axes(up_axis: str) -> tuple[int, int, int]:
    """(h1, h2, up) axis indices with h1 x h2 = up, so a turn by phi about up is e^(i phi)."""
    up = "xyz".index(up_axis)
    return (up + 1) % 3, (up + 2) % 3, up


def metres_per_unit(skeleton) -> float:
    """Metres in one of the skeleton's length units ('unknown' counts as metres)."""
    return _units.scale(skeleton.units, "m")


def joint_weights(skeleton) -> np.ndarray:
    """Weights [J] that sum to 1: each joint's incoming rest bone length; roots the mean."""
    lengths = np.linalg.norm(skeleton.offsets, axis=1)
    roots = skeleton.parents < 0
    lengths[roots] = lengths[~roots].mean() if np.any(~roots) else 1.0
    total = lengths.sum()
    return lengths / total if total > 0 else np.full(skeleton.n_joints, 1.0 / skeleton.n_joints)


@dataclass
class PoseFeatures:
    """One clip's point clouds, frame by frame (metres)."""

    floor: np.ndarray        # [F, J] complex: weighted sqrt(w) * floor-plane position
    floor_vel: np.ndarray    # [F, J] complex: sqrt(w) * velocity_weight_s * floor-plane velocity
    up: np.ndarray           # [F, J] sqrt(w) * height above the shared reference
    up_vel: np.ndarray       # [F, J] sqrt(w) * velocity_weight_s * vertical velocity
    sqrt_w: np.ndarray       # [J]
    floor_mean: complex      # the floor-plane centre taken out of `floor` (unweighted by sqrt w)
    fps: float

    @property
    def n_frames(self) -> int:
        return self.floor.shape[0]

    def centroids(self) -> np.ndarray:
        """Weighted floor-plane centroid [F] (complex) of each frame's joints."""
        return self.floor @ self.sqrt_w

    def main_joints(self, min_share: float = SEARCH_MIN_SHARE) -> "PoseFeatures":
        """The features of the joints that weigh at least `min_share` of the mean weight,
        weights renormalised to sum to 1 (zero-length bones and fingertips drop out: a
        cheaper cloud for the all-pairs search; exact scores use every joint)."""
        w = self.sqrt_w ** 2
        keep = w >= min_share / len(w)
        if keep.all() or not keep.any():
            return self
        scale = 1.0 / np.sqrt(w[keep].sum())
        return PoseFeatures(self.floor[:, keep] * scale, self.floor_vel[:, keep] * scale,
                            self.up[:, keep] * scale, self.up_vel[:, keep] * scale,
                            self.sqrt_w[keep] * scale, self.floor_mean, self.fps)

    def every(self, step: int, start: int = 0) -> "PoseFeatures":
        """Frames start, start + step, ... (views, no copies)."""
        if step == 1 and start == 0:
            return self
        rows = slice(start, None, step)
        return PoseFeatures(self.floor[rows], self.floor_vel[rows], self.up[rows], self.up_vel[rows],
                            self.sqrt_w, self.floor_mean, self.fps / step)

    def energy(self) -> np.ndarray:
        """Weighted sum [F] of squared coordinates (positions and scaled velocities)."""
        return (np.abs(self.floor) ** 2 + np.abs(self.floor_vel) ** 2 + self.up ** 2
                + self.up_vel ** 2).sum(axis=1)


def world_metres(motion: Motion) -> np.ndarray:
    """World joint positions [F, J, 3] in metres."""
    return motion.world_positions() * metres_per_unit(motion.skeleton)


def velocities(positions: np.ndarray, fps: float) -> np.ndarray:
    """Central-difference velocities [F, ...] (one-sided at the ends); zero for one frame."""
    if positions.shape[0] < 2:
        return np.zeros_like(positions)
    return np.gradient(positions, axis=0) * fps


def pose_features(motion: Motion, *, velocity_weight_s: float = DEFAULT_VELOCITY_WEIGHT_S,
                  up_reference: float = 0.0, positions: np.ndarray | None = None) -> PoseFeatures:
    """Features of every frame; `up_reference` (metres) is subtracted from heights (pass the
    same value for both clips of a comparison: it only keeps the numbers small)."""
    pos = world_metres(motion) if positions is None else positions
    h1, h2, up = floor_axes(motion.skeleton.up_axis)
    sqrt_w = np.sqrt(joint_weights(motion.skeleton))
    floor = pos[..., h1] + 1j * pos[..., h2]
    mean = complex(floor.mean()) if floor.size else 0j
    vel = velocities(pos, motion.fps) * velocity_weight_s
    return PoseFeatures(
        floor=(floor - mean) * sqrt_w, floor_vel=(vel[..., h1] + 1j * vel[..., h2]) * sqrt_w,
        up=(pos[..., up] - up_reference) * sqrt_w, up_vel=vel[..., up] * sqrt_w,
        sqrt_w=sqrt_w, floor_mean=mean, fps=motion.fps)


def window_frames(window_s: float, fps: float) -> int:
    """Frames in a window of `window_s` seconds (at least 2)."""
    return max(2, int(round(window_s * fps)))


def window_offsets(k: int, samples: int) -> np.ndarray:
    """Up to `samples` frame offsets spread evenly over a k-frame window (first and last kept)."""
    return np.unique(np.round(np.linspace(0, k - 1, max(2, min(k, samples)))).astype(np.intp))
