"""C3D (biomechanics 3D points), read and write.

The header and parameter section are parsed by ``c3d_params`` (all three processor types,
tolerant of real writers' deviations); the data block is decoded here in one numpy pass.
Points become Markers: a point whose residual word is negative (or whose coordinates are
not finite) is a gap; labels from POINT:LABELS (LABELS2...), rate from POINT:RATE, unit
from POINT:UNITS, up axis from POINT:Y_SCREEN. Analog channels are not read (their count,
rate and labels go to meta["analog"]).

Tolerated, with a warning: no parameter section (labels M1.., unit inferred from the
height), POINT:DATA_START disagreeing with the header (the header wins), fewer frames in
the file than the header says (what is there is read), missing or repeated labels.
Writing uses the pure-Python ``c3d`` package's writer: Intel floating point, no analog.
A file of segment rotations (a ROTATION group) and no points reads as a Motion instead
(``c3d_rotations``: markerless output such as Theia3D's).
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from ..core import units as _units
from ..core.markers import Markers, contradicted_up_axis, infer_up_axis
from ..core.motion import Motion
from ..errors import FormatError, MocaptermWarning
from ..info import ClipInfo
from ..plugins import hookimpl
from . import c3d_rotations
from .base import FormatPlugin
from .c3d_params import BLOCK, C3D_KEY, C3DParameters, dec_to_ieee, read_parameters
from .naming import unique_names

_INFO_SAMPLE_FRAMES = 256   # frames read by read_info for the height and the up axis
_WRITE_UNITS = ("m", "cm", "mm")


def _c3d():
    import c3d   # imported on use: `mocapterm info` on BVH files need not load it
    return c3d


class _Layout:
    """Where the points are and how they are encoded, from the header and parameters
    (a parameter, when present, wins over its header field, as the spec says)."""

    def __init__(self, params: C3DParameters, path, size: int):
        header = params.header
        self.path = path
        self.points = params.count("POINT:USED", header.points)
        self.scale = float(params.number("POINT:SCALE", header.scale))
        self.is_float = self.scale < 0
        self.word = 4 if self.is_float else 2
        self.processor = params.processor                 # "INTEL", "DEC" or "MIPS"
        self.is_dec = self.processor == "DEC"
        big = self.processor == "MIPS"
        self.dtype = np.dtype((">" if big else "<") + ("f4" if self.is_float else "i2"))
        self.fps = float(params.number("POINT:RATE", header.rate))
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise FormatError(path, f"expected a positive point rate (POINT:RATE or the header), "
                                    f"found {self.fps:g}", offset=20)
        self.analog_words = _analog_words(params, self.fps)
        self.frame_words = 4 * self.points + self.analog_words
        block = _data_block(params, path, size)
        self.data_offset = (block - 1) * BLOCK
        if self.points <= 0 or self.data_offset < BLOCK:
            raise FormatError(path, f"no 3D points to read (POINT:USED {self.points}, data block "
                                    f"{block})", offset=2)
        self.first_frame, declared = _frame_range(params)
        available = max(0, size - self.data_offset) // (self.frame_words * self.word)
        if available == 0 < declared:       # cut before its data: nothing to recover
            raise FormatError(path, f"truncated: the header says {declared} frames from byte "
                                    f"{self.data_offset}, the file ends at byte {size}", offset=size)
        if available < declared:
            warnings.warn(f"{path}: the header says {declared} frames, the file holds {available}; "
                          f"reading {available}", MocaptermWarning, stacklevel=3)
        self.frames = min(declared, available)

    def decode(self, raw: bytes, frames: int) -> np.ndarray:
        """Positions [frames, points, 3] with NaN gaps from the data block bytes."""
        if frames == 0:                     # (a frame size no file holds cannot be reshaped)
            return np.zeros((0, self.points, 3))
        n = frames * self.frame_words
        if self.is_float and self.is_dec:
            words = dec_to_ieee(raw[:n * 4])
        else:
            words = np.frombuffer(raw, dtype=self.dtype, count=n)
        block = words.reshape(frames, self.frame_words)[:, :4 * self.points]
        block = block.reshape(frames, self.points, 4)
        with np.errstate(invalid="ignore"):     # signalling NaNs in the data: gaps below
            xyz = block[..., :3].astype(np.float64)
        if not self.is_float:
            xyz *= abs(self.scale)
        # The fourth word: camera mask and residual bytes; negative means "no sample".
        fourth = block[..., 3]
        with np.errstate(invalid="ignore"):     # a NaN or huge word: cast to a gap, quietly
            residual = np.where(np.isfinite(fourth), fourth, -1).astype(np.int32) if self.is_float else fourth
        # (x + y + z is not finite exactly when one of them is not: float32 sums cannot overflow)
        gap = (residual < 0) | ~np.isfinite(xyz[..., 0] + xyz[..., 1] + xyz[..., 2])
        xyz[gap] = np.nan
        return xyz


def _data_block(params: C3DParameters, path, size: int) -> int:
    """The header's data block, or POINT:DATA_START where only that one is possible (a
    block after the parameter section's start, inside the file); a disagreement warns."""
    header = params.header
    start = params.count("POINT:DATA_START")

    def possible(block):
        return block is not None and header.parameter_block < block and (block - 1) * BLOCK < size

    if start is None or start == header.data_block:
        return header.data_block
    if possible(header.data_block) or not possible(start):
        warnings.warn(f"{path}: POINT:DATA_START is {start}, the header says block "
                      f"{header.data_block}; reading from the header's", MocaptermWarning, stacklevel=4)
        return header.data_block
    warnings.warn(f"{path}: the header's data block {header.data_block} is impossible; reading "
                  f"from POINT:DATA_START's block {start}", MocaptermWarning, stacklevel=4)
    return start


def _analog_words(params: C3DParameters, fps: float) -> int:
    """Analog samples a frame: ANALOG:USED channels times the analog to point rate ratio,
    else the header's count."""
    used = params.count("ANALOG:USED")
    if used is None:
        return params.header.analog_words
    rate = params.number("ANALOG:RATE", params.header.analog_per_frame * fps)
    return used * int(max(0.0, rate) / fps) if used else 0


def _frame_range(params: C3DParameters) -> tuple[int, int]:
    """(first frame, frames declared): the header's 16-bit range, unless TRIAL:ACTUAL_*_FIELD
    (two 16-bit words) or POINT:FRAMES / LONG_FRAMES say more (long captures overflow it)."""
    header = params.header
    first = header.first_frame
    start, end = params.get("TRIAL:ACTUAL_START_FIELD"), params.get("TRIAL:ACTUAL_END_FIELD")
    last = header.last_frame
    if end is not None and end.type == 2 and len(end.data) >= 4:
        last = max(last, _two_words(end))
    if start is not None and start.type == 2 and len(start.data) >= 4:
        first = _two_words(start)
    declared = max(0, last - first + 1)
    for key in ("POINT:LONG_FRAMES", "POINT:FRAMES"):
        count = params.count(key)
        if count is not None and count > declared:
            declared = count
    return first, declared


def _two_words(param) -> int:
    low, high = (int(v) % 65536 for v in param.numbers()[:2])
    return low + 65536 * high


def _labels(params: C3DParameters, n: int, path) -> list[str]:
    labels: list[str] = []
    for key in ["POINT:LABELS"] + [f"POINT:LABELS{k}" for k in range(2, 100)]:
        param = params.get(key)
        if param is None:
            break
        labels += param.strings()
    return unique_names([labels[i] if i < len(labels) else "" for i in range(n)], path,
                        warn_missing=bool(labels))


def _units_of(params: C3DParameters, path) -> str:
    text = params.text("POINT:UNITS")
    if not text:
        return "unknown"
    try:
        return _units.canonical(text)
    except ValueError:
        warnings.warn(f"{path}: unknown POINT:UNITS {text!r}; inferring the unit from the "
                      "subject's height", MocaptermWarning, stacklevel=3)
        return "unknown"


def _up_axis(params: C3DParameters) -> str | None:
    """The axis POINT:Y_SCREEN names ("+Z": the screen's up is the lab's z)."""
    text = (params.text("POINT:Y_SCREEN") or "").upper()
    return text[-1].lower() if text[-1:] in ("X", "Y", "Z") else None


def _checked_up_axis(declared: str | None, positions, params, path, meta: dict) -> str:
    """Y_SCREEN's axis unless the markers plainly stand on another; inferred without it."""
    if declared is None:
        meta["up_axis_inferred"] = True
        return infer_up_axis(positions)
    other = contradicted_up_axis(positions, declared)
    if other is None:
        return declared
    warnings.warn(f"{path}: POINT:Y_SCREEN says {params.text('POINT:Y_SCREEN')} but the markers "
                  f"go below the floor along {declared} and stand on {other}: {other} is up",
                  MocaptermWarning, stacklevel=3)
    meta["up_axis_inferred"] = True
    return other


def _check_tolerated(params: C3DParameters, layout: _Layout, path) -> None:
    if not params.params:
        warnings.warn(f"{path}: no parameter section; labels M1.., rate {layout.fps:g} from the "
                      "header, unit inferred from the height", MocaptermWarning, stacklevel=3)


def _analog_meta(params: C3DParameters, fps: float) -> dict:
    used = params.count("ANALOG:USED", params.header.analog_words)
    if not used:
        return {}
    param = params.get("ANALOG:LABELS")
    labels = param.strings()[:used] if param is not None else []
    rate = params.number("ANALOG:RATE", params.header.analog_per_frame * fps)
    return {"analog": {"channels": used, "rate": float(rate), "labels": labels,
                       "note": "analog samples are not read"}}


def _read(path, max_frames: int | None = None) -> tuple[Markers | Motion, int]:
    size = os.path.getsize(path)
    with open(path, "rb") as f:
        params = read_parameters(f, path, size)
        if c3d_rotations.has_rotations(params) and not params.count("POINT:USED", params.header.points):
            return _read_rotations(f, params, path, size, max_frames)
        layout = _Layout(params, path, size)
        _check_tolerated(params, layout, path)
        frames = layout.frames if max_frames is None else min(layout.frames, max_frames)
        f.seek(layout.data_offset)
        raw = f.read(frames * layout.frame_words * layout.word)
    positions = layout.decode(raw, frames)
    names = _labels(params, layout.points, path)
    units = _units_of(params, path)
    up = _up_axis(params)
    meta = {"first_frame": layout.first_frame, "c3d_processor": layout.processor,
            **_analog_meta(params, layout.fps)}
    up = _checked_up_axis(up, positions, params, path, meta)
    data = Markers(names, layout.fps, positions, units, up,
                   os.path.splitext(os.path.basename(path))[0], meta)
    if data.units == "unknown":
        data.units = _units.infer_from_height(data.height())
        data.meta["units_inferred"] = True
    return data, layout.frames


def _read_rotations(f, params: C3DParameters, path, size: int, max_frames: int | None):
    """A file of segment rotations and no points, as a Motion (c3d_rotations)."""
    first, declared = _frame_range(params)
    layout = c3d_rotations.RotationLayout(params, path, size, first, declared)
    frames = layout.frames if max_frames is None else min(layout.frames, max_frames)
    f.seek(layout.data_offset)
    raw = f.read(frames * layout.frame_bytes)
    motion = c3d_rotations.motion(params, layout, raw, frames, path, _units_of(params, path),
                                  _up_axis(params))
    return motion, layout.frames


def read_c3d(path: str | os.PathLike) -> Markers | Motion:
    """The points as Markers; a file of segment rotations and no points as a Motion."""
    return _read(path)[0]


def read_c3d_info(path: str | os.PathLike) -> ClipInfo:
    """Header and parameters; only the first frames are decoded (height, up axis)."""
    sample, frames = _read(path, _INFO_SAMPLE_FRAMES)
    if isinstance(sample, Motion):       # rotations: the height is the first frame's
        info = ClipInfo.of(sample, "c3d", path)
        info.frames = frames
        return info
    return ClipInfo("c3d", "markers", frames, sample.fps, sample.units, sample.height(),
                    sample.up_axis, os.fspath(path), os.path.getsize(path),
                    markers=sample.n_markers, marker_names=list(sample.names))


def write_c3d(markers: Markers, path: str | os.PathLike) -> None:
    """Intel floating-point C3D with POINT:LABELS, RATE, UNITS and X/Y_SCREEN; gaps have
    residual -1. Units other than m, cm, mm are written as mm (converted)."""
    if markers.n_markers == 0:
        raise FormatError(path, "a C3D file needs at least one point; these markers have none")
    c3d = _c3d()
    unit, factor = (markers.units, 1.0) if markers.units in _WRITE_UNITS else ("mm", _units.scale(markers.units, "mm"))
    writer = c3d.Writer(point_rate=float(markers.fps), analog_rate=0.0, point_scale=-1.0,
                        point_units=unit.ljust(4))
    writer.set_point_labels(list(markers.names))
    x_screen = {"x": "+Y", "y": "+X", "z": "+X"}[markers.up_axis]
    writer.set_screen_axis(X=x_screen, Y="+" + markers.up_axis.upper())
    points = np.zeros((markers.n_frames, markers.n_markers, 5), np.float32)
    gap = markers.gaps()
    points[..., :3] = np.where(gap[..., None], 0.0, markers.positions * factor)
    points[..., 3] = np.where(gap, -1.0, 0.0)
    no_analog = np.zeros((0, 0), np.float32)
    writer.add_frames([(p, no_analog) for p in points])
    with open(path, "wb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)      # "No analog data found": none written
        writer.write(f)


class C3DFormat(FormatPlugin):
    name = "c3d"
    description = "C3D 3D point data (all processor types; segment rotations as a skeleton): read, write"
    extensions = (".c3d",)
    kind = "markers"
    writes = ("markers",)

    def sniff(self, head: bytes) -> float:
        if len(head) >= 2 and head[1] == C3D_KEY and 1 <= head[0] <= 127:
            return 0.9
        return 0.0

    def read(self, path, **options) -> Markers:
        return read_c3d(path)

    def read_info(self, path) -> ClipInfo:
        return read_c3d_info(path)

    def write(self, data, path, **options) -> None:
        if data.n_frames == 0:
            raise FormatError(path, "a C3D file needs at least one frame")
        write_c3d(data, path)


@hookimpl
def register_formats(register):
    register(C3DFormat())
