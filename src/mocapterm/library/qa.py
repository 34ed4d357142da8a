"""Capture QA: defects of one clip, each with its frames and its joint or marker.

Kinds (thresholds are the module's constants, explained in docs/qa.md):

- ``nan``: frames whose rotations, translations or marker samples are not finite (a marker
  gap is a ``gap``, not a ``nan``: a marker file's NaN is its missing sample);
- ``frozen``: a joint whose rotation (or a marker whose position) does not change at all
  for at least ``FROZEN_MIN_S`` while the rest of the body moves, though it moves elsewhere
  in the clip (a stuck track);
- ``pop``: a frame that leaves the path of its neighbours faster than a body can
  accelerate (angular for rotations, linear for translated joints and markers);
- ``teleport``: the root jumping further in one frame than a body runs;
- ``skate``: a foot sliding along the floor while it stands on it;
- ``tpose``: a calibration T-pose at the start or the end of the take;
- ``gap``: a marker missing from some frames (detail: its share of missing frames and the
  longest gap, which the flag's frames are).

Frames are the clip's own, ``start`` inclusive and ``end`` exclusive. Every check is a few
vectorised passes over the arrays; the Python loops run over joints' flagged runs only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .descriptors import RATE, BodyPoints, _P, length

KINDS = ("nan", "frozen", "pop", "teleport", "skate", "tpose", "gap")

POP_ANGULAR_ACCEL = 1000.0     # rad/s^2: no joint of a body turns faster into and out of a frame
POP_MIN_ANGLE = np.radians(10.0)   # and the frame is off its neighbours' path by at least this
POP_LINEAR_ACCEL = 150.0       # statures/s^2 (about 25 g)
POP_MIN_DISTANCE = 0.03        # statures (5 cm for 1.7 m)
TELEPORT_SPEED = 8.0           # statures/s (about 14 m/s for 1.7 m): faster than a sprint
TELEPORT_MIN_DISTANCE = 0.1    # statures in one frame
FROZEN_MIN_S = 0.5             # seconds without any change
FROZEN_EPS = 1e-7              # "no change" for a marker, statures
MOVING_REST = 0.05             # statures/s: the mean speed of the rest of the body that counts as moving
CONTACT_HEIGHT = 0.02          # statures above the foot's own lowest height
CONTACT_VSPEED = 0.25          # statures/s vertically
CONTACT_MIN_S = 0.3            # a foot stays down this long to be standing (a swing passes by)
CONTACT_MAX_SPEED = 0.6        # statures/s: a foot faster than this along the floor is swinging or
                               # sliding on purpose (a dance step), not standing
SKATE_SPEED = 0.15             # statures/s (25 cm/s for 1.7 m) along the floor while standing
SKATE_MIN_S = 0.4              # seconds of sliding (a pivot on the toes or heel is shorter)
TPOSE_ARM_LEVEL = 0.35         # |vertical part| / length of the shoulder-to-hand vector at most
TPOSE_EXTENSION = 0.85         # of the longest shoulder-to-hand distance of the clip
MAX_FLAGS_PER_KIND = 64        # a broken file would otherwise list every frame


@dataclass
class Flag:
    """One defect: ``kind`` (see KINDS), the joint or marker (``target``, None for the whole
    body), frames [start, end) and ``detail`` (numbers, see docs/qa.md)."""

    kind: str
    target: str | None
    start: int
    end: int
    detail: dict = field(default_factory=dict)
    on: str = "joint"           # "joint" or "marker": what target names

    def to_json(self) -> dict:
        return {"kind": self.kind, self.on: self.target, "start": int(self.start),
                "end": int(self.end), "detail": self.detail}


@dataclass
class Report:
    """The flags of one clip and the summary the catalogue searches (``gaps``: the share of
    missing marker samples, None for a skeleton)."""

    flags: list[Flag]
    gaps: float | None = None

    @property
    def kinds(self) -> list[str]:
        return sorted({f.kind for f in self.flags})

    def to_json(self) -> list[dict]:
        return [f.to_json() for f in self.flags]


# --- runs of frames -------------------------------------------------------------------------

def runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Starts and ends (exclusive) of the True runs of a 1-D mask."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def dilate(mask: np.ndarray, k: int) -> np.ndarray:
    """Each True spreads ``k`` frames both ways along axis 0 (joins near events)."""
    if k <= 0:
        return mask
    c = np.concatenate([np.zeros((1,) + mask.shape[1:], np.int64), np.cumsum(mask, axis=0)])
    n = len(mask)
    hi = np.minimum(np.arange(n) + k + 1, n)
    lo = np.maximum(np.arange(n) - k, 0)
    return (c[hi] - c[lo]) > 0


def column_runs(mask: np.ndarray, gap: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The True runs of every column of a [F, J] mask at once: (column, start, end) arrays,
    by column then start; runs of a column less than ``gap`` frames apart joined."""
    f, j = mask.shape
    edges = np.diff(np.concatenate([np.zeros((j, 1), np.int8), mask.T.astype(np.int8),
                                    np.zeros((j, 1), np.int8)], axis=1), axis=1)
    col, start = np.nonzero(edges == 1)
    _, end = np.nonzero(edges == -1)
    if gap > 0 and len(start) > 1:
        new = np.concatenate([[True], (col[1:] != col[:-1]) | (start[1:] - end[:-1] >= gap)])
        last = np.concatenate([new[1:], [True]])
        col, start, end = col[new], start[new], end[last]
    return col, start, end


def _flags_of(kind: str, mask: np.ndarray, names: list[str], on: str, value: np.ndarray | None = None,
              min_len: int = 1, unit: str = "", merge: int = 0) -> list[Flag]:
    """Flags for the runs of a [F, J] mask (one a run of each column, runs closer than
    ``merge`` frames joined, runs shorter than ``min_len`` dropped), the worst value kept;
    at most MAX_FLAGS_PER_KIND."""
    if not mask.any():
        return []
    if min_len > 1:             # only columns with that many flagged frames can hold such a run
        wide = np.flatnonzero(mask.sum(axis=0) >= min_len)
        if len(wide) == 0:
            return []
        mask, names = mask[:, wide], [names[j] for j in wide] if names else names
        value = None if value is None else value[:, wide]
    col, start, end = column_runs(mask, merge)
    keep = (end - start) >= min_len
    col, start, end = col[keep][:MAX_FLAGS_PER_KIND], start[keep][:MAX_FLAGS_PER_KIND], end[keep][:MAX_FLAGS_PER_KIND]
    out = []
    for j, s, e in zip(col.tolist(), start.tolist(), end.tolist()):   # a loop over flags, not frames
        detail = {}
        if value is not None:
            detail["peak" + unit] = float(f"{float(np.nanmax(value[s:e, j])):.3g}")
        out.append(Flag(kind, names[j] if names else None, s, e, detail, on))
    return out


# --- skeleton clips -------------------------------------------------------------------------

def check_motion(motion, body: BodyPoints | None = None) -> Report:
    """The flags of a Motion (``body``: its canonical points at 30 Hz, for the checks that
    need feet and arms; without it skate and tpose are skipped). Rotation checks look at
    the joints that carry at least ``MAJOR_EXTENT`` of the body below them (a finger's
    stillness or twitch moves nothing that shows)."""
    names = list(motion.skeleton.names)
    rot, trans = motion.rotations, motion.translations
    finite = _finite_mask(rot, trans)
    flags = [] if finite is None else _nan_flags(finite, names)
    if finite is not None:
        rot = np.where(finite[..., None], rot, (1.0, 0.0, 0.0, 0.0))
        trans = np.where(finite[..., None], trans, 0.0)
    stature = body.stature if body is not None else max(motion.skeleton.rest_height(), 1e-9)
    fps = motion.fps
    tpose = tposes(body) if body is not None else []
    if motion.n_frames >= 3:
        major = _major_joints(motion.skeleton, stature)
        sub = [names[j] for j in major]
        ok = None if finite is None else finite[:, major]
        r32 = np.take(rot, major, axis=1).astype(np.float32)
        # A quaternion's four float32 as one 16-byte number: "unchanged" in one comparison.
        packed = r32.view(np.complex128)[..., 0]
        still = packed[1:] == packed[:-1]                                       # [F-1, Jm]
        dot = np.abs(r32[1:, :, 0] * r32[:-1, :, 0] + r32[1:, :, 1] * r32[:-1, :, 1]
                     + r32[1:, :, 2] * r32[:-1, :, 2] + r32[1:, :, 3] * r32[:-1, :, 3])
        theta = np.sqrt(np.maximum(8.0 * (1.0 - dot), 0.0))   # the angle for small steps (2 acos dot)
        flags += _outside(_rotation_pops(r32, theta, ok, sub, fps), tpose)
        flags += _translation_pops(trans, finite, motion.translated_joints(), names, fps, stature)
        flags += _teleports(trans, finite, motion.skeleton.parents, names, fps, stature)
        flags += _frozen_rotations(still, ok, sub, fps)
    if body is not None:
        flags += skating(body) + tpose
    return Report(flags)


def _nan_flags(finite: np.ndarray, names: list[str]) -> list[Flag]:
    """Non-finite frames: one flag for the body where every joint is, else one a joint."""
    whole = ~finite.any(axis=1)
    flags = _flags_of("nan", whole[:, None], [None], "joint")
    return flags + _flags_of("nan", ~finite & ~whole[:, None], names, "joint")


def _finite_mask(rot, trans) -> np.ndarray | None:
    """[F, J] True where a joint's transform is finite; None when all of it is (one sum
    each tells, the usual case)."""
    if np.isfinite(rot.sum()) and np.isfinite(trans.sum()):
        return None
    return np.isfinite(rot).all(-1) & np.isfinite(trans).all(-1)


MAJOR_EXTENT = 0.06            # statures of the body at or below a joint (rest pose)


def _major_joints(skeleton, stature: float) -> np.ndarray:
    """Joints whose subtree (rest pose, end sites included) reaches at least MAJOR_EXTENT of
    the stature from the joint; roots always."""
    rest = skeleton.rest_positions(include_end_sites=True)
    n = skeleton.n_joints
    parents = skeleton.parents
    above = np.eye(n, dtype=bool)                          # above[j, k]: k is j or an ancestor of j
    for j in range(n):                                     # a loop over joints (parents come first)
        if parents[j] >= 0:
            above[j] |= above[parents[j]]
    owner = np.concatenate([np.arange(n), np.fromiter(skeleton.end_sites, np.intp, len(skeleton.end_sites))])
    dist = length(rest[:, None, :] - rest[None, :n, :])      # [points, joints]
    extent = np.where(above[owner], dist, 0.0).max(axis=0)
    keep = (extent >= MAJOR_EXTENT * stature) | (skeleton.parents < 0)
    return np.flatnonzero(keep)


def _outside(flags: list[Flag], around: list[Flag], margin: int = 2) -> list[Flag]:
    """Flags that do not touch the frames of ``around`` (the jump out of a T-pose is not a pop)."""
    spans = [(a.start - margin, a.end + margin) for a in around]
    return [f for f in flags if not any(f.start < e and f.end > s for s, e in spans)]


POP_MAX_FRAMES = 3             # a pop lasts at most this many frames before it comes back


def _rotation_pops(r, theta, ok, names, fps) -> list[Flag]:
    """Frames a joint jumps away from and back to within POP_MAX_FRAMES: a big step
    (theta, the angle between frames) out, a big step back, and the frames on either
    side close to each other; only the big steps (rare) are looked at closely."""
    t, j = np.nonzero(theta > POP_MIN_ANGLE)
    if ok is not None:
        keep = ok[t, j] & ok[np.minimum(t + 1, len(ok) - 1), j]
        t, j = t[keep], j[keep]
    mask = np.zeros((len(r), len(names)), bool)
    value = np.full((len(r), len(names)), np.nan)
    n = len(theta)
    for length in range(1, POP_MAX_FRAMES + 1):             # a loop over pop lengths
        back = t + length
        c = back < n
        tt, jj, bb = t[c], j[c], back[c]
        c = theta[bb, jj] > POP_MIN_ANGLE
        tt, jj, bb = tt[c], jj[c], bb[c]
        span = 2.0 * np.arccos(np.clip(np.abs(np.sum(r[tt, jj] * r[bb + 1, jj], axis=-1)), 0.0, 1.0))
        dev = 0.5 * (theta[tt, jj] + theta[bb, jj]) - 0.5 * span
        hit = (span < np.minimum(theta[tt, jj], theta[bb, jj])) & (dev > POP_MIN_ANGLE) & \
              (2.0 * dev * fps * fps > POP_ANGULAR_ACCEL)
        for k in range(length):                              # the frames of the pop
            mask[tt[hit] + 1 + k, jj[hit]] = True
            value[tt[hit] + 1 + k, jj[hit]] = np.degrees(dev[hit])
    return _flags_of("pop", mask, names, "joint", value, unit="_deg", merge=_merge(fps))


def _translation_pops(trans, finite, translated, names, fps, stature) -> list[Flag]:
    """Linear pops of the joints with position channels whose translation changes (the
    root, and the few joints a file animates: a 6-channel BVH carries constant offsets on
    most)."""
    moving = np.flatnonzero(translated)
    flat = trans[:, moving].reshape(len(trans), -1)   # one 2-D pass: a tuple of axes is 10x slower
    moving = moving[(flat != flat[:1]).any(axis=0).reshape(-1, 3).any(axis=-1)]
    if len(moving) == 0:
        return []
    p = trans[:, moving] / stature
    dev = length(p[1:-1] - 0.5 * (p[:-2] + p[2:]))
    sep = length(p[2:] - p[:-2])
    accel = 2.0 * dev * fps * fps
    pop = (accel > POP_LINEAR_ACCEL) & (dev > POP_MIN_DISTANCE) & (dev > sep)
    if finite is not None:
        fin = finite[:, moving]
        pop &= fin[:-2] & fin[1:-1] & fin[2:]
    pop = pop | (dilate(pop, 1) & (dev > 0.5 * POP_MIN_DISTANCE))
    sub = [names[j] for j in moving]
    return _flags_of("pop", _pad(pop, 1), sub, "joint", _pad(dev, 1), unit="_statures", merge=_merge(fps))


POP_MERGE_S = 0.1              # pops of one joint closer than this are one glitchy stretch


def _merge(fps: float) -> int:
    return int(round(POP_MERGE_S * fps))


def _pad(a: np.ndarray, k: int) -> np.ndarray:
    """Rows added before and after (False or NaN) so a [F-2k, J] array lines up with frames."""
    fill = np.zeros((k,) + a.shape[1:], a.dtype) if a.dtype == bool else np.full((k,) + a.shape[1:], np.nan)
    return np.concatenate([fill, a, fill])


def _teleports(trans, finite, parents, names, fps, stature) -> list[Flag]:
    roots = np.flatnonzero(parents < 0)
    p = trans[:, roots] / stature
    step = length(np.diff(p, axis=0))                          # frame t-1 -> t
    later = length(p[np.minimum(np.arange(2, len(p) + 1), len(p) - 1)] - p[:-1])
    jump = (step * fps > TELEPORT_SPEED) & (step > TELEPORT_MIN_DISTANCE) & (later > 0.5 * step)
    if finite is not None:
        jump &= finite[:-1, roots] & finite[1:, roots]
    mask = np.concatenate([np.zeros((1, len(roots)), bool), jump])
    value = np.concatenate([np.full((1, len(roots)), np.nan), step])
    return _flags_of("teleport", mask, [names[r] for r in roots], "joint", value, unit="_statures")


FROZEN_MOVING_SHARE = 0.2      # the joint changes in at least this share of the clip's frames


def _frozen_rotations(still, ok, names, fps) -> list[Flag]:
    if ok is not None:
        still &= ok[1:] & ok[:-1]
    moves_elsewhere = (~still).mean(axis=0) >= FROZEN_MOVING_SHARE           # [Jm]
    body_moves = (~still).mean(axis=1) >= 0.5      # most joints change: not a held or padded pose
    mask = still & moves_elsewhere[None, :] & body_moves[:, None]
    min_len = max(5, int(round(FROZEN_MIN_S * fps)))
    return _flags_of("frozen", np.concatenate([mask, np.zeros((1, mask.shape[1]), bool)]), names,
                     "joint", min_len=min_len)


# --- what needs the canonical points (skeletons and markers alike) ----------------------------

def _to_source(body: BodyPoints, flags: list[Flag]) -> list[Flag]:
    """Flags found at 30 Hz with the clip's own frame numbers."""
    for f in flags:
        f.start = int(body.to_source_frame(f.start))
        f.end = max(f.start + 1, int(body.to_source_frame(f.end)))
    return flags


def skating(body: BodyPoints) -> list[Flag]:
    """Feet sliding while they stand: a foot within CONTACT_HEIGHT of its own lowest height,
    barely moving up or down and slower than CONTACT_MAX_SPEED for CONTACT_MIN_S stands;
    moving along the floor faster than SKATE_SPEED for SKATE_MIN_S while standing skates.
    Both feet at once: columns of [F, 2] arrays."""
    feet = body.positions[:, [_P["lfoot"], _P["rfoot"]]] / body.stature      # [F, 2, 3]
    if len(feet) < 3 or not np.isfinite(feet).any():
        return []
    up = body.up
    v = np.empty_like(feet)                                   # central differences, a frame a step
    v[1:-1] = 0.5 * (feet[2:] - feet[:-2])
    v[0], v[-1] = feet[1] - feet[0], feet[-1] - feet[-2]
    v *= RATE
    height = feet[..., up]
    k = len(height) // 50
    floor = np.partition(np.where(np.isfinite(height), height, np.inf), k, axis=0)[k]   # 2nd percentile
    speed = length(v[..., [(up + 1) % 3, (up + 2) % 3]])
    with np.errstate(invalid="ignore"):      # a frame without the foot (a gap) is not standing
        low = (height - floor < CONTACT_HEIGHT) & (np.abs(v[..., up]) < CONTACT_VSPEED) & (speed < CONTACT_MAX_SPEED)
    slide = _long_runs(low, int(round(CONTACT_MIN_S * RATE))) & (speed > SKATE_SPEED)
    flags = _flags_of("skate", slide, ["lfoot", "rfoot"], "joint", speed,
                      min_len=int(round(SKATE_MIN_S * RATE)), unit="_statures_per_s")
    return _to_source(body, flags)


def _long_runs(mask: np.ndarray, min_len: int) -> np.ndarray:
    """A [F, J] mask with its runs shorter than ``min_len`` cleared."""
    col, start, end = column_runs(mask)
    long = (end - start) >= min_len
    edges = np.zeros((len(mask) + 1, mask.shape[1]), np.int64)
    np.add.at(edges, (start[long], col[long]), 1)
    np.add.at(edges, (end[long], col[long]), -1)
    return np.cumsum(edges[:-1], axis=0) > 0


def tposes(body: BodyPoints) -> list[Flag]:
    """A T-pose at the start or end: both arms stretched out level and sideways (opposite
    directions), legs straight under the hips."""
    pos = body.positions
    up = body.up
    arm_l = pos[:, _P["lhand"]] - pos[:, _P["lshoulder"]]
    arm_r = pos[:, _P["rhand"]] - pos[:, _P["rshoulder"]]
    len_l, len_r = length(arm_l), length(arm_r)
    if not (np.isfinite(len_l).any() and np.isfinite(len_r).any()):
        return []
    with np.errstate(invalid="ignore", divide="ignore"):
        level = (np.abs(arm_l[:, up]) < TPOSE_ARM_LEVEL * len_l) & (np.abs(arm_r[:, up]) < TPOSE_ARM_LEVEL * len_r)
        apart = np.sum(arm_l * arm_r, axis=-1) / (len_l * len_r) < -0.8
        out = (len_l > TPOSE_EXTENSION * np.nanmax(len_l)) & (len_r > TPOSE_EXTENSION * np.nanmax(len_r))
        leg = pos[:, _P["root"], up] - np.fmin(pos[:, _P["lfoot"], up], pos[:, _P["rfoot"], up])
        straight = leg > 0.9 * np.nanmax(leg)
    t = level & apart & out & straight
    starts, ends = runs(t)
    n = len(t)
    flags = [Flag("tpose", None, int(s), int(e), {"frames": int(e - s)})
             for s, e in zip(starts, ends) if (s == 0 or e == n) and e - s < n]
    return _to_source(body, flags)


# --- marker clips ---------------------------------------------------------------------------

def check_markers(markers, body: BodyPoints | None = None) -> Report:
    """The flags of a Markers clip: gaps per marker, pops, frozen markers, and (with the
    canonical points) skating and T-poses."""
    p = markers.positions
    names = list(markers.names)
    gap = ~np.isfinite(p).all(-1)                                                 # [F, M]
    flags = _gaps(gap, names)
    stature = body.stature if body is not None else max(markers.height(), 1e-9)
    fps = markers.fps
    if markers.n_frames >= 3:
        q = np.nan_to_num(p) / stature
        ok = ~gap
        dev = length(q[1:-1] - 0.5 * (q[:-2] + q[2:]))
        accel = 2.0 * dev * fps * fps
        both = ok[:-2] & ok[1:-1] & ok[2:]
        pop = both & (accel > POP_LINEAR_ACCEL) & (dev > POP_MIN_DISTANCE)
        pop = pop | (dilate(pop, 1) & both & (dev > 0.5 * POP_MIN_DISTANCE))
        flags += _flags_of("pop", _pad(pop, 1), names, "marker", _pad(dev, 1), unit="_statures",
                           merge=_merge(fps))
        flags += _frozen_markers(q, ok, names, fps)
    if body is not None:
        flags += skating(body) + tposes(body)      # found on the canonical feet and arms
    share = float(gap.mean()) if gap.size else 0.0
    return Report(flags, share)


def _gaps(gap: np.ndarray, names: list[str]) -> list[Flag]:
    """One flag a marker with missing samples: its longest gap, the share missing, the
    number of gaps."""
    if not gap.any():
        return []
    share = gap.mean(axis=0)
    col, start, end = column_runs(gap)
    length = end - start
    order = np.lexsort((-length, col))                      # each marker's longest gap first
    first = order[np.concatenate([[True], col[order][1:] != col[order][:-1]])]
    count = np.bincount(col, minlength=gap.shape[1])
    return [Flag("gap", names[m], s, e, {"share": round(float(share[m]), 4), "longest": e - s,
                                         "gaps": int(count[m])}, "marker")
            for m, s, e in zip(col[first].tolist(), start[first].tolist(), end[first].tolist())]


def _frozen_markers(q, ok, names, fps) -> list[Flag]:
    step = length(np.diff(q, axis=0))
    both = ok[1:] & ok[:-1]
    still = (step < FROZEN_EPS) & both
    rest = np.sum(np.where(both & ~still, step, 0.0), axis=1) / np.maximum(both.sum(axis=1), 1) * fps
    moves_elsewhere = (np.where(both, step, 0.0) > FROZEN_EPS).any(axis=0)
    mask = still & moves_elsewhere[None, :] & (rest > MOVING_REST)[:, None]
    min_len = max(5, int(round(FROZEN_MIN_S * fps)))
    return _flags_of("frozen", np.concatenate([mask, np.zeros((1, mask.shape[1]), bool)]), names,
                     "marker", min_len=min_len)


def check(data, body: BodyPoints | None = None) -> Report:
    """The QA report of a Motion or Markers."""
    from ..core.markers import Markers
    return check_markers(data, body) if isinstance(data, Markers) else check_motion(data, body)
