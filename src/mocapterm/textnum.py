"""Numbers from text, fast: the motion blocks of the text formats.

``parse_floats`` reads whitespace-separated numbers (BVH, ASE and AMC blocks);
``parse_delimited`` reads tables split by a tab or comma where a cell may be empty (TRC).

Uses the optional C accelerator ``mocapterm._speedups`` when it was built (pip builds it
where a C compiler is present) and numpy otherwise; both give the same numbers.
"""

from __future__ import annotations

import io
import re

import numpy as np

try:
    from ._speedups import parse_delimited as _c_delimited
    from ._speedups import parse_floats_into as _c_parse
except ImportError:  # no compiler at install time: the numpy path below
    _c_parse = _c_delimited = None

ACCELERATED = _c_parse is not None


def parse_floats(buf: bytes, start: int = 0, *, use_c: bool | None = None):
    """Parse the numbers of buf[start:].

    Returns (values, rows, columns, error_offset): values a flat float64 array; rows the
    lines that hold numbers; columns the numbers a line, or -1 where lines differ;
    error_offset the byte offset of the first token that is not a number (values stop
    there), or -1.
    """
    if (use_c is None and _c_parse is not None) or use_c:
        # A numpy array as the output: big ones sit on huge pages, and on the project's VM
        # page faults on fresh memory cost as much as the parse itself.
        start = min(max(start, 0), len(buf))
        out = np.empty((len(buf) - start) // 2 + 1)
        n, rows, cols, err = _c_parse(buf, start, out)
        return out[:n], rows, cols, err
    return _numpy_parse(buf, start)


def _numpy_parse(buf: bytes, start: int):
    body = buf[start:]
    if not body.strip():
        return np.zeros(0), 0, 0, -1
    try:
        # loadtxt reads the whole block in C (blank lines skipped): no Python loop a line
        values = np.loadtxt(io.BytesIO(body), comments=None, ndmin=2, dtype=np.float64)
        if not np.isfinite(values).all():
            raise ValueError("nan")   # 'nan' and 'inf' are no numbers to the C parser: locate them below
        return values.ravel(), values.shape[0], values.shape[1], -1
    except (ValueError, UnicodeDecodeError):
        pass
    # Slow path, only for ragged or bad input: token by token, with offsets.
    out, rows, cols = [], 0, -2
    pos = start
    for raw_line in buf[start:].splitlines(keepends=True):
        toks = raw_line.split()
        col = 0
        search = 0
        for t in toks:
            off = raw_line.index(t, search)
            search = off + len(t)
            try:
                if t.lstrip(b"+-")[:1].isalpha() or b"_" in t:   # 'nan', 'inf', '1_0': not here
                    raise ValueError
                v = float(t)
            except ValueError:
                return np.array(out), rows, (-1 if cols == -1 else max(cols, 0)), pos + off
            out.append(v)
            col += 1
        if toks:
            rows += 1
            cols = col if cols == -2 else (cols if cols == col else -1)
        pos += len(raw_line)
    return np.array(out, dtype=np.float64), rows, max(cols, 0) if cols != -1 else -1, -1


def parse_delimited(buf: bytes, start: int, delimiter: str, columns: int, *,
                    use_c: bool | None = None) -> tuple[np.ndarray, int]:
    """Parse the table in buf[start:] whose cells are split by `delimiter` (one byte).

    Every line that holds more than whitespace and delimiters is a row of `columns`
    cells: an empty cell, or one missing at the end of a short row, is NaN; surplus empty
    cells at the end of a row are ignored. Returns (values [rows, columns], error_offset):
    the byte offset of the first cell that is not a number, or of a non-empty cell past
    `columns` (rows stop before its line), else -1.
    """
    if len(delimiter) != 1 or delimiter == "\n" or ord(delimiter) > 255 or columns < 1:
        raise ValueError("the delimiter must be one byte other than newline, columns positive")
    if (use_c is None and _c_delimited is not None) or use_c:
        data, rows, err = _c_delimited(buf, start, delimiter, columns)
        return np.frombuffer(data, dtype=np.float64).reshape(rows, columns), err
    return _cell_by_cell(buf, start, delimiter.encode("latin-1"), columns)


_NUMBER_CELL = re.compile(rb"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def _cell_by_cell(buf: bytes, start: int, delim: bytes, columns: int):
    """The fallback without the C accelerator: cell by cell (about 50x slower)."""
    out, pos = [], start
    blank = b" \t\r\v\f" + delim
    for ln in buf[start:].split(b"\n"):
        line_start, pos = pos, pos + len(ln) + 1
        if not ln.strip(blank):
            continue
        row, at = [], line_start
        for i, cell in enumerate(ln.rstrip(b"\r").split(delim)):
            text = cell.strip()
            if text and (i >= columns or not _NUMBER_CELL.fullmatch(text)):
                return np.array(out, dtype=np.float64).reshape(-1, columns), at + cell.index(text)
            if i < columns:
                row.append(float(text) if text else np.nan)
            at += len(cell) + 1
        out.append(row + [np.nan] * (columns - len(row)))
    return np.array(out, dtype=np.float64).reshape(-1, columns), -1


class LineIndex:
    """Byte offset -> line number (from 1) in any order, each in O(log lines): the newlines
    are found once, with numpy, on the first question (a reader that counts from the start
    for every block it reports on is quadratic in its blocks)."""

    def __init__(self, buf: bytes):
        self.buf = buf
        self._newlines: np.ndarray | None = None

    def __call__(self, offset: int) -> int:
        if self._newlines is None:
            self._newlines = np.flatnonzero(np.frombuffer(self.buf, np.uint8) == 10)
        return int(np.searchsorted(self._newlines, offset, side="left")) + 1
