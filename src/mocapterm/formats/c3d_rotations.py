"""C3D segment rotations (the ROTATION group): markerless output such as Theia3D's, read
as a skeleton motion.

Layout (as ezc3d reads and writes it): ROTATION:USED segments, ROTATION:LABELS their
names, ROTATION:DATA_START the 512-byte block where the rotation data starts (after the
point data, if any), ROTATION:RATIO rotation frames a point frame (or ROTATION:RATE, the
rotation rate). Each rotation frame holds, for each segment, a 4x4 homogeneous transform
in column-major order (16 floats: the first column, then the second...) and a reliability
float; a negative reliability, or a matrix that is not finite, is a missing sample. The
floats are IEEE (Intel, MIPS big-endian) or DEC as the processor type says.

The transforms are the segments' world poses, and the file names no hierarchy: every
segment is a root joint whose rotation and translation are its world pose (its rest
offset the first frame's position). A missing sample holds the segment's last valid pose
(its first valid one before that; identity where a segment has none). Length unit from
POINT:UNITS, up axis from POINT:Y_SCREEN (Z without it, as the labs that write rotations use).
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from ..core import quat
from ..core import units as _units
from ..core.motion import Motion, default_channels
from ..core.skeleton import Skeleton
from ..errors import FormatError, MocaptermWarning
from .c3d_params import BLOCK, C3DParameters, dec_to_ieee
from .limits import check_rate, check_samples
from .naming import unique_names

WORDS = 17                  # 16 matrix elements and the reliability, a segment a frame


def has_rotations(params: C3DParameters) -> bool:
    """Whether the file holds segment rotations (a ROTATION group with segments)."""
    return bool(params.count("ROTATION:USED"))


class RotationLayout:
    """Where the rotation frames are and how many: from the ROTATION group, checked
    against the file's size before anything is allocated."""

    def __init__(self, params: C3DParameters, path, size: int, first_frame: int, point_frames: int):
        self.path = path
        self.segments = params.count("ROTATION:USED")
        point_rate = float(params.number("POINT:RATE", params.header.rate))
        ratio = params.count("ROTATION:RATIO")
        rate = params.number("ROTATION:RATE")
        if not ratio:
            ratio = int(round(rate / point_rate)) if rate and point_rate > 0 and np.isfinite(rate) else 1
        self.ratio = max(1, ratio)
        self.fps = check_rate(path, rate if rate else point_rate * self.ratio,
                              "ROTATION:RATE (or POINT:RATE times ROTATION:RATIO)", offset=2)
        block = params.count("ROTATION:DATA_START")
        if block is None or block <= params.header.parameter_block:
            raise FormatError(path, f"expected ROTATION:DATA_START to name a block after the "
                                    f"parameters, found {block}", offset=2)
        self.data_offset = (block - 1) * BLOCK
        self.frame_bytes = self.segments * WORDS * 4
        declared = point_frames * self.ratio
        available = max(0, size - self.data_offset) // self.frame_bytes
        if available == 0 < declared:
            raise FormatError(path, f"truncated: ROTATION:DATA_START puts {declared} rotation "
                                    f"frames at byte {self.data_offset}, the file ends at byte {size}",
                              offset=size)
        if available < declared:
            warnings.warn(f"{path}: the header says {declared} rotation frames, the file holds "
                          f"{available}; reading {available}", MocaptermWarning, stacklevel=4)
        self.frames = min(declared, available)
        check_samples(path, self.frames, self.segments, size, offset=self.data_offset)
        self.first_frame = first_frame * self.ratio
        self.dtype = np.dtype((">" if params.processor == "MIPS" else "<") + "f4")
        self.is_dec = params.processor == "DEC"

    def decode(self, raw: bytes, frames: int):
        """(rotations [F, S, 4], translations [F, S, 3], valid [F, S]) of the data bytes."""
        n = frames * self.segments * WORDS
        words = dec_to_ieee(raw[:4 * n]) if self.is_dec else np.frombuffer(raw, self.dtype, count=n)
        words = words.astype(np.float64).reshape(frames, self.segments, WORDS)
        # column-major: element (row r, column c) is word 4c + r
        m = words[..., :16].reshape(frames, self.segments, 4, 4).swapaxes(-1, -2)
        with np.errstate(invalid="ignore"):
            valid = (words[..., 16] >= 0) & np.isfinite(m).all(axis=(-1, -2))
        return _held(*_poses(m, valid), valid)


def _poses(m: np.ndarray, valid: np.ndarray):
    """Unit quaternions (the nearest rotation to each 3x3 block) and translations."""
    r = np.where(valid[..., None, None], m[..., :3, :3], np.eye(3))
    u, _, vt = np.linalg.svd(r)
    r = u @ vt
    r[np.linalg.det(r) < 0] = np.eye(3)         # a mirror is no rotation: read as missing
    return quat.from_matrix(r), np.where(valid[..., None], m[..., :3, 3], 0.0)


def _held(rot: np.ndarray, trans: np.ndarray, valid: np.ndarray):
    """Missing samples hold the last valid pose (the first one before it), vectorized:
    the index of the latest valid frame, by a running maximum."""
    frames = np.arange(valid.shape[0])[:, None]
    latest = np.maximum.accumulate(np.where(valid, frames, -1), axis=0)
    first = np.where(valid.any(axis=0), valid.argmax(axis=0), 0)
    source = np.where(latest >= 0, latest, first[None, :])
    seg = np.arange(valid.shape[1])[None, :]
    return quat.make_continuous(rot[source, seg]), trans[source, seg], valid


def motion(params: C3DParameters, layout: RotationLayout, raw: bytes, frames: int, path,
           units: str, up_axis: str | None) -> Motion:
    rot, trans, valid = layout.decode(raw, frames)
    names = _labels(params, layout.segments, path)
    unit = units
    offsets = trans[0] if frames else np.zeros((layout.segments, 3))
    sk = Skeleton(names, np.full(layout.segments, -1), offsets, units="unknown",
                  up_axis=up_axis or "z", meta={"c3d_rotations": True})
    if unit == "unknown":
        sk.units = _units.infer_from_height(float(np.ptp(offsets, axis=0).max()) if frames else 0.0)
        sk.meta["units_inferred"] = True
    else:
        sk.units = unit
    meta = {"first_frame": layout.first_frame, "c3d_processor": params.processor,
            "c3d_missing_samples": int((~valid).sum())}
    return Motion(sk, layout.fps, rot, trans, default_channels(layout.segments, np.ones(layout.segments, bool)),
                  name=os.path.splitext(os.path.basename(path))[0], meta=meta)


def _labels(params: C3DParameters, n: int, path) -> list[str]:
    param = params.get("ROTATION:LABELS")
    labels = param.strings() if param is not None else []
    return unique_names([labels[i] if i < len(labels) else "" for i in range(n)], path,
                        "segment", warn_missing=bool(labels))
