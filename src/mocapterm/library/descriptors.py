"""Motion descriptors: what a clip's motion looks like, comparable across skeletons.

A clip becomes a short sequence of 0.5 s windows at a common rate, each window ten
numbers, skeleton-agnostic and facing-invariant:

1. the body's canonical points (root, head, hands, feet, elbows, knees, shoulders, hips; see
   :mod:`.jointmap`) are found by name and their world positions resampled to 30 Hz;
2. each frame is turned into the root's heading (the hip and shoulder lines give the
   sideways axis, the up axis stays); limbs are measured from where they join the body
   and in their own lengths, so units, body size and proportions drop out;
3. a frame's ten features: each hand's height and forward offset from its shoulder and
   how far apart sideways the hands are (in arm lengths), each foot's height and forward
   offset from its hip (in leg lengths), and the root's horizontal speed (the distance it
   covers in 0.5 s, in leg lengths); the limbs' velocities are in the sequence of windows;
4. a window is the mean of 15 frames (0.5 s), windows follow each other every 0.5 s, and
   each number is stored as an int8 in hundredths (of a limb length): 10 bytes a window,
   20 bytes a second of motion (72 KB an hour).

The query side of a search computes the windows at all 15 phases (starting at frame 0, 1,
..., 14 of the 30 Hz copy) so a match is placed to the frame, not to the window.
"""

from __future__ import annotations

import base64
from dataclasses import dataclass

import numpy as np

from .jointmap import CANONICAL, best_map

RATE = 30.0              # Hz: every clip is resampled to this rate first
WINDOW = 15              # frames at RATE: 0.5 s a window
FEATURES = 10
SCALE = 100.0            # int8 steps a stature
VERSION = 1              # bumped when descriptors change meaning: old ones are recomputed
FEATURE_NAMES = ("lhand_up", "rhand_up", "lhand_fwd", "rhand_fwd", "hands_apart",   # a window's
                 "lfoot_up", "rfoot_up", "lfoot_fwd", "rfoot_fwd", "root_speed")    # columns
_P = {name: i for i, name in enumerate(CANONICAL)}


@dataclass
class BodyPoints:
    """The canonical points of one clip at 30 Hz: ``positions`` [F30, len(CANONICAL), 3]
    in file units (NaN where the clip has no such point or a marker gap), ``up`` the up
    axis index, ``stature`` in file units, ``source_fps`` the clip's own rate and
    ``joint_map`` the map that named the points."""

    positions: np.ndarray
    up: int
    stature: float
    source_fps: float
    joint_map: str

    @property
    def n_frames(self) -> int:
        return self.positions.shape[0]

    def to_source_frame(self, frame30):
        """A 30 Hz frame number (or array) as a frame number of the clip."""
        return np.rint(np.asarray(frame30, float) * self.source_fps / RATE).astype(int)


@dataclass
class Descriptor:
    """The stored form: ``windows`` [W, FEATURES] int8, one a 0.5 s window from frame 0 of
    the 30 Hz copy, plus the clip's stature and 30 Hz length."""

    windows: np.ndarray
    frames30: int
    stature: float
    joint_map: str

    def to_row(self) -> dict:
        """JSON-ready fields of a probe row (the array as base64 of its int8 bytes)."""
        return {"descriptor": base64.b64encode(self.windows.astype(np.int8).tobytes()).decode("ascii"),
                "descriptor_frames30": int(self.frames30), "descriptor_map": self.joint_map}


def length(v: np.ndarray) -> np.ndarray:
    """Euclidean length along the last axis (2 or 3 components): the components' squares
    summed one by one, a fifth of np.linalg.norm's time on the short arrays here."""
    total = v[..., 0] * v[..., 0]
    for k in range(1, v.shape[-1]):                       # two or three components
        total = total + v[..., k] * v[..., k]
    return np.sqrt(total)


def decode_windows(blob: bytes) -> np.ndarray:
    """Stored bytes back to windows [W, FEATURES] int8 (a partial last row is dropped)."""
    a = np.frombuffer(blob, dtype=np.int8)
    return a[: len(a) // FEATURES * FEATURES].reshape(-1, FEATURES)


# --- canonical points at 30 Hz ------------------------------------------------------------

def _grid(n_frames: int, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Source frame i0 and weight t of each 30 Hz sample (lerp between i0 and i0 + 1)."""
    if n_frames < 2:
        return np.zeros(n_frames, np.intp), np.zeros(n_frames)
    n30 = int(np.floor((n_frames - 1) / fps * RATE + 1e-9)) + 1
    x = np.arange(n30) * (fps / RATE)
    i0 = np.minimum(np.floor(x).astype(np.intp), n_frames - 2)
    return i0, x - i0


def _ancestors(parents: np.ndarray, joints: list[int]) -> np.ndarray:
    """The joints and all their ancestors, sorted (parents before children)."""
    keep = set()
    for j in joints:
        while j >= 0 and j not in keep:
            keep.add(j)
            j = int(parents[j])
    return np.array(sorted(keep), np.intp)


def _skeleton_points(motion, found: dict[str, list[int]]) -> np.ndarray:
    sk = motion.skeleton
    wanted = [found[p][0] for p in CANONICAL if p in found]
    sub = _ancestors(sk.parents, wanted)
    remap = np.full(sk.n_joints, -1, np.intp)
    remap[sub] = np.arange(len(sub))
    parents = np.where(sk.parents[sub] >= 0, remap[np.maximum(sk.parents[sub], 0)], -1)
    i0, t = _grid(motion.n_frames, motion.fps)
    if motion.fps >= 2 * RATE or not t.any():
        # Fast clips: the nearest frame (at most 1/(2 fps) away; exact for 30, 60, 120, 240 Hz).
        frames = np.minimum(i0 + np.rint(t).astype(np.intp), motion.n_frames - 1)
        lerp = _fk(motion, sub, parents, frames)
    else:
        pos = _fk(motion, sub, parents, slice(None))
        nxt = np.minimum(i0 + 1, motion.n_frames - 1)
        lerp = pos[i0] * (1 - t[:, None, None]) + pos[nxt] * t[:, None, None]
    out = np.full((len(i0), len(CANONICAL), 3), np.nan)
    for point, idx in found.items():
        out[:, _P[point]] = lerp[:, remap[idx[0]]]
    return out


def _fk(motion, sub, parents, frames) -> np.ndarray:
    """World positions [F, len(sub), 3] of the joints ``sub`` (a closed sub-tree) at ``frames``."""
    from ..core.kinematics import forward_arrays
    pick = (lambda a: a[frames][:, sub]) if isinstance(frames, slice) else \
        (lambda a: np.take(np.take(a, frames, axis=0), sub, axis=1))   # frames first: the cheaper gather
    scales = None if motion.scales is None else pick(motion.scales)
    rot, trans = pick(motion.rotations), pick(motion.translations)
    bad = None
    if not (np.isfinite(rot.sum()) and np.isfinite(trans.sum())):
        # A frame with a non-finite transform has no positions (a gap the features bridge;
        # the QA's nan flag says where): computed as identity, then blanked.
        bad = ~(np.isfinite(rot).all(axis=-1).all(axis=-1) & np.isfinite(trans).all(axis=-1).all(axis=-1))
        rot, trans = np.nan_to_num(rot), np.nan_to_num(trans)
        rot[~np.any(rot, axis=-1)] = (1.0, 0.0, 0.0, 0.0)
    pos, _ = forward_arrays(parents, rot, trans, scales)
    if bad is not None:
        pos[bad] = np.nan
    return pos


def _marker_points(markers, found: dict[str, list[int]]) -> np.ndarray:
    i0, t = _grid(markers.n_frames, markers.fps)
    p = markers.positions
    out = np.full((len(i0), len(CANONICAL), 3), np.nan)
    for point, idx in found.items():
        centre = _mean_present(p[:, idx])                   # [F, 3]; NaN where all missing
        nxt = centre[np.minimum(i0 + 1, len(centre) - 1)]
        # where a sample falls on a frame, that frame alone (a gap next to it stays out)
        out[:, _P[point]] = np.where(t[:, None] > 0, centre[i0] * (1 - t[:, None]) + nxt * t[:, None], centre[i0])
    return out


def _mean_present(p: np.ndarray) -> np.ndarray:
    """[F, K, 3] -> [F, 3]: the mean of the markers present in each frame (NaN if none)."""
    present = np.isfinite(p[..., 0])
    count = present.sum(axis=1)[:, None]
    total = np.where(present[..., None], p, 0.0).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / count, np.nan)


def body_points(data, maps) -> BodyPoints | None:
    """The canonical points of a Motion or Markers at 30 Hz, or None when no joint map
    names enough of them (a camera, a cube, an unnamed marker set) or the clip is empty."""
    from ..core.markers import Markers
    is_markers = isinstance(data, Markers)
    names = data.names if is_markers else data.skeleton.names
    chosen = best_map(maps, names, "markers" if is_markers else "skeleton")
    if chosen is None or data.n_frames < 2:
        return None
    map_name, found = chosen
    pos = _marker_points(data, found) if is_markers else _skeleton_points(data, found)
    up = _up_axis(pos, "xyz".index(data.up_axis if is_markers else data.skeleton.up_axis))
    stature = _stature(pos, up)
    if not (np.isfinite(stature) and stature > 0):
        return None
    return BodyPoints(pos, up, stature, float(data.fps), map_name)


MEDIAN_STEP = 4                # lengths are medians over every 4th frame at 30 Hz (7.5 a second)


def _up_axis(pos: np.ndarray, declared: int) -> int:
    """The axis the body stands along: the declared one, unless the feet-to-head line
    clearly points up another axis (a Z-up take written to a format that says Y-up, as a
    3ds Max scene exported to BVH is)."""
    with np.errstate(invalid="ignore"):
        rise = pos[:, _P["head"]] - 0.5 * (pos[:, _P["lfoot"]] + pos[:, _P["rfoot"]])
    rise = rise[np.isfinite(rise).all(axis=-1)]
    if len(rise) == 0:
        return declared
    mean = rise.mean(axis=0)
    best = int(np.argmax(np.abs(mean)))
    others = np.delete(np.abs(mean), best)
    if best != declared and mean[best] > 0 and mean[best] > 2.0 * others.max():
        return best
    return declared


def _sampled(pos: np.ndarray) -> np.ndarray:
    """Every MEDIAN_STEP-th frame, or all of them when those miss most points (gaps)."""
    sub = pos[::MEDIAN_STEP]
    return sub if np.isfinite(sub).mean() > 0.5 else pos


def _median(values: np.ndarray) -> float:
    """Median of the finite values (NaN when there are none)."""
    v = values[np.isfinite(values)]
    return float(np.median(v)) if len(v) else float("nan")


def _stature(pos: np.ndarray, up: int) -> float:
    """Median over frames of root-to-head plus the mean leg (hip-knee-foot) length; the
    head's height above the lower foot where the legs are not all there."""
    pos = _sampled(pos)
    g = lambda name: pos[:, _P[name]]   # noqa: E731
    dist = lambda a, b: length(g(a) - g(b))   # noqa: E731
    legs = 0.5 * (dist("lhip", "lknee") + dist("lknee", "lfoot") + dist("rhip", "rknee") + dist("rknee", "rfoot"))
    total = _median(dist("root", "head") + legs)
    if not np.isfinite(total):
        total = _median(g("head")[:, up] - np.fmin(g("lfoot")[:, up], g("rfoot")[:, up]))
    return total


# --- features -------------------------------------------------------------------------------

def frame_features(body: BodyPoints) -> np.ndarray:
    """[F30, FEATURES] float32: the ten numbers of every 30 Hz frame.

    Each hand is measured from its shoulder in arm lengths and each foot from its hip in
    leg lengths, so skeletons that place joints differently (a long or short pelvis, a
    high or low neck, a spine of three joints or five) still agree; the root's speed is in
    leg lengths. (The head's lean was tried: it is where skeletons disagree most, the
    same take on two of them as far apart there as two different takes.)"""
    pos = body.positions
    up = body.up
    h1, h2 = (up + 1) % 3, (up + 2) % 3
    g = lambda name: pos[:, _P[name]]   # noqa: E731
    side = np.nan_to_num(g("lhip") - g("rhip")) + np.nan_to_num(g("lshoulder") - g("rshoulder"))
    lat = np.stack([side[:, h1], side[:, h2]], axis=-1)
    norm = length(lat)[:, None]
    lat = np.where(norm > 1e-9, lat / np.maximum(norm, 1e-12), (1.0, 0.0))
    fwd = np.stack([lat[:, 1], -lat[:, 0]], axis=-1)          # lateral x up
    arm, leg = limb_lengths(body)

    def local(name, origin, length):
        r = (g(name) - g(origin)) / length
        hz = np.stack([r[:, h1], r[:, h2]], axis=-1)
        return (hz * fwd).sum(-1), (hz * lat).sum(-1), r[:, up]

    lh, rh = local("lhand", "lshoulder", arm), local("rhand", "rshoulder", arm)
    lf, rf = local("lfoot", "lhip", leg), local("rfoot", "rhip", leg)
    speed = _root_speed(g("root"), h1, h2) / leg
    f = np.stack([lh[2], rh[2], lh[0], rh[0], 0.5 * (lh[1] - rh[1]), lf[2], rf[2], lf[0], rf[0], speed], axis=-1)
    return _fill_gaps(f).astype(np.float32)


def limb_lengths(body: BodyPoints) -> tuple[float, float]:
    """Arm (shoulder-elbow-hand) and leg (hip-knee-foot) lengths, the median over frames
    of both sides; a limb a clip lacks is estimated from the stature."""
    pos = _sampled(body.positions)
    g = lambda name: pos[:, _P[name]]   # noqa: E731
    dist = lambda a, b: length(g(a) - g(b))   # noqa: E731
    arm = _median(0.5 * (dist("lshoulder", "lelbow") + dist("lelbow", "lhand")
                         + dist("rshoulder", "relbow") + dist("relbow", "rhand")))
    leg = _median(0.5 * (dist("lhip", "lknee") + dist("lknee", "lfoot")
                         + dist("rhip", "rknee") + dist("rknee", "rfoot")))
    fix = lambda v, share: float(v) if np.isfinite(v) and v > 1e-6 * body.stature else share * body.stature  # noqa: E731
    return fix(arm, 0.33), fix(leg, 0.5)


def _root_speed(root: np.ndarray, h1: int, h2: int) -> np.ndarray:
    """Horizontal distance the root covers in one window (central difference)."""
    hz = root[:, [h1, h2]]
    n = len(hz)
    half = WINDOW // 2
    a = np.clip(np.arange(n) - half, 0, n - 1)
    b = np.clip(np.arange(n) + half, 0, n - 1)
    span = np.maximum(b - a, 1)
    return length(hz[b] - hz[a]) * (WINDOW / span)


def _fill_gaps(f: np.ndarray) -> np.ndarray:
    """Non-finite entries replaced by linear interpolation along time (0 if a column has
    none): a marker gap must not make a window unusable."""
    bad = ~np.isfinite(f)
    if not bad.any():
        return f
    f = f.copy()
    x = np.arange(len(f))
    for k in np.flatnonzero(bad.any(axis=0)):      # a loop over the feature columns
        good = ~bad[:, k]
        f[:, k] = np.interp(x, x[good], f[good, k]) if good.any() else 0.0
    return f


def windows(features: np.ndarray, phase: int = 0) -> np.ndarray:
    """Window means [W, FEATURES] of the frames ``phase + WINDOW*i ...`` (complete windows)."""
    n = (len(features) - phase) // WINDOW
    if n <= 0:
        return np.zeros((0, features.shape[1]), np.float32)
    block = features[phase: phase + n * WINDOW].reshape(n, WINDOW, -1)
    return block.mean(axis=1)


def all_phases(features: np.ndarray) -> np.ndarray:
    """[WINDOW, W, FEATURES] float32 in int8 steps: the windows at each phase 0..14,
    trimmed to the shortest so they stack (what a query is matched with)."""
    per = [windows(features, p) for p in range(WINDOW)]
    n = min(len(w) for w in per)
    return np.stack([w[:n] for w in per]) * np.float32(SCALE)


def quantise(w: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(w * SCALE), -127, 127).astype(np.int8)


def describe(body: BodyPoints) -> Descriptor | None:
    """The stored descriptor of a clip's points (None for a clip shorter than a window)."""
    w = windows(frame_features(body))
    if len(w) == 0:
        return None
    return Descriptor(quantise(w), body.n_frames, body.stature, body.joint_map)
