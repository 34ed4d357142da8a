"""TRC (Motion Analysis / OpenSim marker trajectories), read and write.

Layout: a PathFileType line, a line of header keys (DataRate, CameraRate, NumFrames,
NumMarkers, Units, OrigDataRate, OrigDataStartFrame, OrigNumFrames) and one of their
values, the marker names (one every three columns after Frame# and Time), the X1 Y1 Z1 ...
row, then one row a frame. Cells are split by tabs (or commas; or runs of spaces where a
line has neither: the header's lines and the rows each by their own); an empty cell is a
gap (NaN), so is a cell past the end of a short row.
Frame# and Time may be missing (some exports write the marker columns only).

Tolerated, with a warning: header counts (NumFrames, NumMarkers) that disagree with the
rows and columns (what is there is read), an unknown Units value (the unit is inferred
from the subject's height), repeated or missing marker names (made unique).
"""

from __future__ import annotations

import os
import re
import warnings

import numpy as np

from ..core import units as _units
from ..core.markers import Markers, infer_up_axis
from ..errors import FormatError, MocaptermWarning
from ..info import ClipInfo
from ..plugins import hookimpl
from ..textnum import parse_delimited, parse_floats
from .base import FormatPlugin
from .limits import check_rate, check_samples
from .naming import unique_names

HEADER_KEYS = ("DataRate", "CameraRate", "NumFrames", "NumMarkers", "Units", "OrigDataRate",
               "OrigDataStartFrame", "OrigNumFrames")
_HEADER_LINES = 5            # PathFileType, keys, values, names, X1 Y1 Z1
_INFO_SAMPLE_ROWS = 256      # rows read by read_info for the height and up axis
_ROW = re.compile(rb"(?m)^[^\S\n]*[^\s,][^\n]*$")   # a line with something in it
_WRITE_UNITS = ("m", "cm", "mm")                      # units other tools read; others -> mm


class _Header:
    """The five header lines of a TRC file, parsed."""

    def __init__(self, raw: bytes, path):
        self.path = path
        lines, self.data_start = _header_lines(raw, path)
        self.delimiter = _delimiter(lines[0])
        keys = [k.strip() for k in self.split(lines[1])]
        values = [v.strip() for v in self.split(lines[2])]
        self.fields = {k.decode("latin-1"): v.decode("latin-1") for k, v in zip(keys, values) if k}
        self.fps = self._positive("DataRate", fallback="CameraRate")
        self.names = self._marker_names(lines[3], lines[4])
        self.columns = self.lead + 3 * len(self.names)
        # the rows' own delimiter: some writers put tab-delimited headers over spaced rows
        first_row = _ROW.search(raw, self.data_start)
        self.row_delimiter = self.delimiter if first_row is None else _delimiter(first_row.group())
        self.units = self._units()

    def split(self, line: bytes) -> list[bytes]:
        line = line.rstrip(b"\r")
        return line.split() if self.delimiter is None else line.split(self.delimiter.encode())

    def _positive(self, key: str, fallback: str) -> float:
        text = self.fields.get(key) or self.fields.get(fallback)
        try:
            value = float(text)
            if not (np.isfinite(value) and value > 0):
                raise ValueError
        except (TypeError, ValueError):
            raise FormatError(self.path, f"expected a positive {key} in the header, found "
                                         f"{text!r}", line=3) from None
        return check_rate(self.path, value, key if self.fields.get(key) else fallback, line=3)

    def count(self, key: str) -> int | None:
        try:
            return int(float(self.fields[key]))
        except (KeyError, ValueError, OverflowError):
            return None

    def _marker_names(self, names_line: bytes, axes_line: bytes) -> list[str]:
        cells = [c.strip().decode("utf-8", "replace") for c in self.split(names_line)]
        # Frame# and Time lead the columns; some exports leave one or both out.
        self.has_frame = bool(cells) and cells[0].lower() in ("frame#", "frame")
        rest = cells[1:] if self.has_frame else cells
        self.has_time = bool(rest) and rest[0].lower() == "time"
        self.lead = int(self.has_frame) + int(self.has_time)
        axes = [c.strip() for c in self.split(axes_line)]
        if not self.lead and axes[:1] != [b"X1"]:
            raise FormatError(self.path, "expected the marker names line to start with 'Frame#' "
                                         "and 'Time' (or marker names over an X1 Y1 Z1 line)", line=4)
        n_axes = sum(1 for c in axes if c[:1] in (b"X", b"x"))
        named = cells[self.lead::3] if self.delimiter is not None else cells[self.lead:]
        n = max(n_axes, len([c for c in named if c]))
        if n == 0:
            raise FormatError(self.path, "expected marker names (after 'Frame#' and 'Time')", line=4)
        declared = self.count("NumMarkers")
        if declared is not None and declared != n:
            warnings.warn(f"{self.path}: the header says {declared} markers, the names line "
                          f"names {n}", MocaptermWarning, stacklevel=3)
        return unique_names([named[i] if i < len(named) else "" for i in range(n)], self.path)

    def _units(self) -> str:
        text = self.fields.get("Units", "").strip()
        try:
            return _units.canonical(text) if text else "unknown"
        except ValueError:
            warnings.warn(f"{self.path}: unknown Units {text!r}; inferring the unit from the "
                          "subject's height", MocaptermWarning, stacklevel=3)
            return "unknown"


def _header_lines(raw: bytes, path) -> tuple[list[bytes], int]:
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = b"   " + raw[3:]                  # keep offsets; the BOM reads as blanks
    if not raw or raw.isspace():
        raise FormatError(path, "empty file, expected a TRC header ('PathFileType ...')", line=1)
    lines, pos = [], 0
    expected = ("'PathFileType'", "the header keys (DataRate ...)", "the header values",
                "the marker names (Frame# Time ...)", "the X1 Y1 Z1 ... line")
    for what in expected:
        end = raw.find(b"\n", pos)
        if end < 0 and pos >= len(raw):
            raise FormatError(path, f"the file ends in the header, expected {what}",
                              line=len(lines) + 1)
        end = len(raw) if end < 0 else end
        lines.append(raw[pos:end])
        pos = end + 1
    if not lines[0].lstrip().startswith(b"PathFileType"):
        raise FormatError(path, "expected 'PathFileType' at the start of a TRC file", line=1)
    return lines, min(pos, len(raw))


def _delimiter(first_line: bytes) -> str | None:
    if b"\t" in first_line:
        return "\t"
    if b"," in first_line:
        return ","
    return None


def _line_of(raw: bytes, offset: int) -> int:
    return raw.count(b"\n", 0, offset) + 1


def _parse_rows(raw: bytes, h: _Header, path, size: int | None = None) -> np.ndarray:
    """The data rows as [rows, columns] (NaN gaps), in one vectorized parse. Rows that
    reach past the named markers widen the table (unnamed markers), with a warning.
    `size`: the whole file's (raw may be its first rows)."""
    size = len(raw) if size is None else size
    _check_table(raw, h, path, size)
    if h.row_delimiter is None:
        return _parse_spaced(raw, h, path)
    values, err = parse_delimited(raw, h.data_start, h.row_delimiter, h.columns)
    if err >= 0 and _is_number(raw, err):        # a filled cell past the named markers
        _widen(h, _used_cells(raw, h.data_start, h.row_delimiter), path)
        _check_table(raw, h, path, size)
        values, err = parse_delimited(raw, h.data_start, h.row_delimiter, h.columns)
    if err >= 0:
        raise FormatError(path, f"expected a number or an empty cell, found {_cell(raw, err)!r} "
                                f"(a row holds {h.columns} cells)", line=_line_of(raw, err))
    _check_finite(values, raw, h, path)
    return values


def _check_table(raw: bytes, h: _Header, path, size: int) -> None:
    """Refuse a table too large for its file before it is allocated: its lines (at most
    the rows) times the markers of a row."""
    lines = raw.count(b"\n", h.data_start) + 1
    check_samples(path, lines, len(h.names), size, line=4)


def _parse_spaced(raw: bytes, h: _Header, path) -> np.ndarray:
    flat, rows, cols, err = parse_floats(raw, h.data_start)
    if err >= 0:
        raise FormatError(path, f"expected a number, found {_cell(raw, err)!r}", line=_line_of(raw, err))
    if rows and cols != h.columns:
        raise FormatError(path, f"expected {h.columns} values a row (Frame#, Time and X Y Z for "
                                f"{len(h.names)} markers)", line=_first_row_line(raw, h))
    values = flat.reshape(-1, h.columns) if rows else np.zeros((0, h.columns))
    _check_finite(values, raw, h, path)
    return values


def _check_finite(values: np.ndarray, raw: bytes, h: _Header, path) -> None:
    bad = np.isinf(values)
    if bad.any():
        row, _ = np.argwhere(bad)[0]
        raise FormatError(path, f"row {row + 1} holds an infinite value, expected a number",
                          line=_first_row_line(raw, h) + int(row))


def _cell(raw: bytes, offset: int) -> str:
    return re.split(rb"[\t,\r\n]", raw[offset:offset + 40])[0].strip()[:24].decode("latin-1")


def _is_number(raw: bytes, offset: int) -> bool:
    try:
        float(_cell(raw, offset))
        return True
    except ValueError:
        return False


def _used_cells(raw: bytes, start: int, delimiter: str) -> int:
    """Cells up to the last non-empty one, in the widest line after `start`; counted with
    numpy over the bytes (no loop over lines)."""
    b = np.frombuffer(raw, np.uint8)[start:]
    if b.size == 0:
        return 0
    newline = b == 10
    delim = b == ord(delimiter)
    content = ~(delim | newline | (b == 32) | (b == 9) | (b == 13))
    line = np.cumsum(newline, dtype=np.int32) - newline
    delims_before = np.cumsum(delim, dtype=np.int32) - delim
    filled = np.flatnonzero(content)
    if filled.size == 0:
        return 0
    filled_line = line[filled]                             # non-decreasing
    last = filled[np.append(np.flatnonzero(np.diff(filled_line)), filled.size - 1)]
    starts = np.searchsorted(line, line[last])             # each such line's first byte
    cells = delims_before[last] - delims_before[starts] + 1
    return int(cells.max())


def _widen(h: _Header, cells: int, path) -> None:
    n = -(-(cells - h.lead) // 3)
    if n > len(h.names):
        warnings.warn(f"{path}: the rows hold {n} markers, the names line names "
                      f"{len(h.names)}; the others are named M{len(h.names) + 1}..M{n}",
                      MocaptermWarning, stacklevel=4)
        h.names = unique_names(h.names + [f"M{i + 1}" for i in range(len(h.names), n)], path)
        h.columns = h.lead + 3 * n


def _first_row_line(raw: bytes, h: _Header) -> int:
    m = _ROW.search(raw, h.data_start)
    return _line_of(raw, m.start() if m else h.data_start)


def _markers(h: _Header, rows: np.ndarray, name: str, path, sample: bool = False) -> Markers:
    positions = rows[:, h.lead:].reshape(rows.shape[0], len(h.names), 3)
    declared = h.count("NumFrames")
    if declared is not None and declared != rows.shape[0] and not sample:
        warnings.warn(f"{path}: the header says {declared} frames, the file holds "
                      f"{rows.shape[0]}; reading {rows.shape[0]}", MocaptermWarning, stacklevel=3)
    up = infer_up_axis(positions)
    has_first = h.has_frame and len(rows) and np.isfinite(rows[0, 0]) and abs(rows[0, 0]) < 2**31
    meta = {"first_frame": int(rows[0, 0]) if has_first else 1,
            "up_axis_inferred": True, "trc_header": dict(h.fields)}
    data = Markers(h.names, h.fps, positions, h.units, up, name, meta)
    if data.units == "unknown":
        data.units = _units.infer_from_height(data.height())
        data.meta["units_inferred"] = True
    return data


def read_trc(path: str | os.PathLike) -> Markers:
    raw = _read(path)
    h = _Header(raw, path)
    rows = _parse_rows(raw, h, path)
    data = _markers(h, rows, os.path.splitext(os.path.basename(path))[0], path)
    data.meta["trc_decimals"] = _decimals(raw, h)
    return data


def _read(path) -> bytes:
    with open(path, "rb") as f:
        return f.read()


def _decimals(raw: bytes, h: _Header) -> int:
    """Decimals printed in the first data row (a writer gives the file back at them)."""
    m = _ROW.search(raw, h.data_start)
    if not m:
        return 5
    digits = [len(d) for d in re.findall(rb"\.(\d+)", m.group())[int(h.has_time):]]   # not the time
    return max(digits, default=5)


def read_trc_info(path: str | os.PathLike) -> ClipInfo:
    """Header and the first rows (height, up axis); the rows counted by byte scans where
    the table is regular (_counted_rows), else read in full (one vectorized parse)."""
    raw = _read(path)
    h = _Header(raw, path)
    first = _ROW.search(raw, h.data_start)
    columns = h.columns
    cut = _after_lines(raw, first.start(), _INFO_SAMPLE_ROWS) if first else len(raw)
    rows = _parse_rows(raw[:cut], h, path, len(raw))
    n = rows.shape[0]
    if cut < len(raw):
        counted = _counted_rows(raw, h, first.start(), rows) if h.columns == columns else None
        if counted is None:             # irregular (or widened): read in full
            rows = _parse_rows(raw, h, path)
            counted, rows = rows.shape[0], rows[:_INFO_SAMPLE_ROWS]
        else:                           # the full read's check, on the whole file
            _check_table(raw, h, path, len(raw))
        n = counted
    sample = _markers(h, rows, "", path, sample=True)
    declared = h.count("NumFrames")
    if declared is not None and declared != n:
        warnings.warn(f"{path}: the header says {declared} frames, the file holds "
                      f"{n}", MocaptermWarning, stacklevel=2)
    return ClipInfo("trc", "markers", n, h.fps, sample.units, sample.height(),
                    sample.up_axis, os.fspath(path), len(raw), markers=len(h.names),
                    marker_names=list(h.names))


def _after_lines(raw: bytes, start: int, n: int) -> int:
    """The offset after n lines from start (the end of the file if it has fewer)."""
    pos = start
    for _ in range(n):
        pos = raw.find(b"\n", pos) + 1
        if pos == 0:
            return len(raw)
    return pos


def _counted_rows(raw: bytes, h: _Header, start: int, sample: np.ndarray) -> int | None:
    """The data rows from start, as lines, when the table is regular: frame numbers in steps
    of one from the first row to the last (so no blank or stray lines) and every line with
    the first row's cells, none past the named markers but an empty last one. None: unsure."""
    if h.delimiter is None or not np.isfinite(sample[0, 0]):
        return None
    d = h.delimiter.encode()
    blank = b" \r\n" + (b"" if d == b"\t" else b"\t")
    end = len(raw)
    while end > start and raw[end - 1] in blank:
        end -= 1
    lines = raw.count(b"\n", start, end) + 1
    last = raw[raw.rfind(b"\n", start, end) + 1:end].split(d, 1)[0]
    try:
        if float(last) - sample[0, 0] + 1 != lines:
            return None
    except ValueError:
        return None
    per_row = raw.count(d, start, raw.find(b"\n", start, end) if lines > 1 else end)
    if raw.count(d, start, end) != per_row * lines or per_row + 1 > h.columns + 1:
        return None
    if per_row + 1 > h.columns:         # one cell past the markers on every row: empty
        closed = raw.count(d + b"\n", start, end) + raw.count(d + b"\r\n", start, end)
        if closed + (raw[end - 1:end] == d) != lines:
            return None
    return lines


# --- writing ---------------------------------------------------------------------------------

def write_trc(markers: Markers, path: str | os.PathLike, precision: int | None = None) -> None:
    """Tab-delimited TRC; gaps are empty cells. Units other than m, cm, mm are written as
    mm (converted); 'unknown' is written as m (the project's stand-in)."""
    decimals = int(precision if precision is not None else markers.meta.get("trc_decimals", 5))
    units, factor = _write_units(markers.units)
    pos = markers.positions * factor
    n_frames, n_markers = markers.n_frames, markers.n_markers
    first = int(markers.meta.get("first_frame", 1))
    header = [
        f"PathFileType\t4\t(X/Y/Z)\t{os.path.basename(path)}",
        "\t".join(HEADER_KEYS),
        "\t".join([f"{markers.fps:.{max(decimals, 2)}f}"] * 2 + [str(n_frames), str(n_markers), units,
                  f"{markers.fps:.{max(decimals, 2)}f}", str(first), str(n_frames)]),
        "\t".join(["Frame#", "Time"] + [f"{_cell_text(n)}\t\t" for n in markers.names]).rstrip("\t"),
        "\t".join(["", ""] + [f"{a}{k + 1}" for k in range(n_markers) for a in "XYZ"]),
        "",
    ]
    table = np.empty((n_frames, 2 + 3 * n_markers))
    table[:, 0] = first + np.arange(n_frames)
    table[:, 1] = np.arange(n_frames) / markers.fps
    table[:, 2:] = pos.reshape(n_frames, 3 * n_markers)
    row = "\t".join(["%d"] + [f"%.{decimals}f"] * (table.shape[1] - 1))
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(header) + "\n")
        for a in range(0, n_frames, 2048):
            block = table[a:a + 2048]
            block = np.where(np.abs(block) < 0.5 * 10.0 ** -decimals, 0.0, block)  # no "-0.000"
            f.write((("\n".join([row] * block.shape[0]) + "\n") % tuple(block.ravel())).replace("nan", ""))


def _cell_text(name: str) -> str:
    return name.replace("\t", " ").replace("\n", " ").replace("\r", " ")


def _write_units(unit: str) -> tuple[str, float]:
    if unit == "unknown":
        warnings.warn("the markers' unit is unknown; writing them as metres", MocaptermWarning,
                      stacklevel=3)
        return "m", 1.0
    if unit in _WRITE_UNITS:
        return unit, 1.0
    return "mm", _units.scale(unit, "mm")


class TRCFormat(FormatPlugin):
    name = "trc"
    description = "TRC marker trajectories (Motion Analysis, OpenSim): read, write"
    extensions = (".trc",)
    kind = "markers"
    writes = ("markers",)

    def sniff(self, head: bytes) -> float:
        h = head.lstrip(b"\xef\xbb\xbf \t\r\n")
        if h.startswith(b"PathFileType"):
            return 1.0
        return 0.5 if b"DataRate" in head and b"NumMarkers" in head else 0.0

    def read(self, path, **options) -> Markers:
        return read_trc(path)

    def read_info(self, path) -> ClipInfo:
        return read_trc_info(path)

    def write(self, data, path, precision: int | None = None, **options) -> None:
        write_trc(data, path, precision=precision)


@hookimpl
def register_formats(register):
    register(TRCFormat())
