"""SJSON ("simplified JSON", as ACL writes it): a small parser that knows where things are.

Syntax: ``key = value`` pairs (a file is one implicit object), keys bare or quoted, commas
optional, ``//`` and ``/* */`` comments, values: numbers, "strings", bare words (true,
false, enum names), ``{ objects }`` and ``[ arrays ]``.

Arrays of number arrays (the sample tracks, the bulk of a clip) are not tokenized in Python:
the regex engine finds the whole block and ``textnum.parse_floats`` reads its numbers in one
call, giving a :class:`NumberRows` matrix. Every object remembers the line of each key so
callers can point at the line of a bad value. With ``lazy_rows`` (a metadata path) such
blocks are only located (:class:`RowsText`: where, how many rows) by byte searches, and
lines are counted only when asked for.
"""

from __future__ import annotations

import re

import numpy as np

from ..errors import FormatError
from ..textnum import parse_floats

MAX_DEPTH = 64

_COMMENT_OR_STRING = re.compile(rb'"(?:[^"\\\n]|\\.)*"|//[^\n]*|/\*.*?\*/', re.S)
_SPACE = re.compile(rb"[\s,]*")
_KEY = re.compile(rb'[A-Za-z_][A-Za-z0-9_.\-]*|"(?:[^"\\\n]|\\.)*"')
_NUMBER = re.compile(rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_WORD = re.compile(rb"[A-Za-z_][A-Za-z0-9_.\-]*")
_STRING = re.compile(rb'"((?:[^"\\\n]|\\.)*)"')
# One match for the common cases (fewer Python steps); anything else takes the steps above.
_MEMBER = re.compile(rb'[\s,]*+([A-Za-z_][A-Za-z0-9_.\-]*|"(?:[^"\\\n]|\\.)*")[\s,]*+[=:]')
_SCALAR = re.compile(rb'[\s,]*+(?:"((?:[^"\\\n]|\\.)*)"|([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)'
                     rb'|([A-Za-z_][A-Za-z0-9_.\-]*))')
# A block of plain number arrays: [ [1, 2] [3, 4] ... ] with nothing else inside.
_NUMBER_ROWS = re.compile(rb"\[[\s,]*+(?:\[[-+0-9.eE,\s]*+\][\s,]*+)++\]")
_ROW = re.compile(rb"\[([^\[\]]*)\]")
_FLAT_NUMBERS = re.compile(rb"\[([-+0-9.eE,\s]*)\]")   # [ 1, 2, 3 ]: the bind pose vectors
_FIRST_ROW = re.compile(rb"\[[\s,]*+\[[-+0-9.eE,\s]*+\]")
_AFTER_ROWS = (b"}", b":", b'"', b"{")      # besides "=": what a block of numbers ends before


class _Lines:
    """Offset -> line, counted when asked (a lazy parse records offsets, not lines)."""

    def __init__(self, text: bytes):
        self.text = text
        self._counted = (0, 1)      # (offset, line there): asked in order, counted once

    def __call__(self, offset: int) -> int:
        at, line = self._counted
        if offset < at:
            at, line = 0, 1
        line += self.text.count(b"\n", at, offset)
        self._counted = (offset, line)
        return line


class SObject(dict):
    """A parsed ``{ ... }``: a dict that also knows the line of each key (``line_of``)."""

    def __init__(self, line: int, lines: _Lines | None = None):
        super().__init__()
        self._at, self._to_line = line, lines
        self.lines: dict[str, int] = {}     # key -> line (offset in a lazy parse)

    @property
    def line(self) -> int:
        return self._to_line(self._at) if self._to_line else self._at

    def line_of(self, key: str) -> int:
        at = self.lines.get(key)
        if at is None:
            return self.line
        return self._to_line(at) if self._to_line else at


class SArray(list):
    """A parsed ``[ ... ]`` with its line."""

    def __init__(self, line: int, lines: _Lines | None = None):
        super().__init__()
        self._at, self._to_line = line, lines

    @property
    def line(self) -> int:
        return self._to_line(self._at) if self._to_line else self._at


class NumberRows:
    """A block of number arrays, parsed as a [rows, width] float64 matrix."""

    def __init__(self, values: np.ndarray, line: int):
        self.values = values
        self.line = line

    def __len__(self) -> int:
        return self.values.shape[0]


class RowsText:
    """A block of number arrays located, not parsed (``parse(..., lazy_rows=True)``): its
    first row is checked to be numbers and its brackets to balance; ``len`` is its rows."""

    def __init__(self, text: bytes, start: int, end: int, rows: int, at: int, lines: _Lines, path):
        self.text, self.start, self.end, self.rows = text, start, end, rows
        self._at, self._to_line, self.path = at, lines, path

    @property
    def line(self) -> int:
        return self._to_line(self._at)

    def __len__(self) -> int:
        return self.rows

    def head(self, n: int) -> list[list[float]]:
        """The first n rows' numbers."""
        out = []
        for m in _ROW.finditer(self.text, self.start + 1, self.end):
            try:
                out.append([float(t) for t in m.group(1).replace(b",", b" ").split()])
            except ValueError:
                raise FormatError(self.path, "expected numbers in this array",
                                  line=self._to_line(m.start())) from None
            if len(out) == n:
                break
        return out

    def all_same(self) -> bool:
        """Every row is the same text (so the same numbers); False does not say they differ."""
        t = self.text
        first = t.index(b"[", self.start + 1)
        first_end = t.index(b"]", first) + 1
        second = t.find(b"[", first_end, self.end)
        if second < 0:
            return True
        last_end = t.rindex(b"]", first, self.end - 1) + 1
        return t[first:second] * (self.rows - 1) + t[first:first_end] == t[first:last_end]

    def values(self) -> np.ndarray:
        """The rows as a [rows, width] matrix (FormatError at a bad row)."""
        p = _Parser(self.text, self.path, lazy_rows=True)     # lines counted only for an error
        m = _NUMBER_ROWS.match(self.text, self.start)
        if not m or m.end() != self.end:
            raise p.error("expected an array of number arrays", self.start)
        return p.number_rows(m).values


def _count(text: bytes, start: int, end: int, byte: int) -> int:
    """Occurrences of a byte: numpy's compare-and-count is 3x bytes.count on a large block,
    its set-up dearer on a small one."""
    if end - start < 1 << 16:
        return text.count(bytes((byte,)), start, end)
    return int(np.count_nonzero(np.frombuffer(text, np.uint8, end - start, start) == byte))


def strip_comments(text: bytes) -> bytes:
    """Blank out comments (strings kept), keeping every byte offset and line number."""
    def blank(m):
        s = m.group()
        if s.startswith(b'"'):
            return s
        return bytes(c if c == 0x0A else 0x20 for c in s)
    return _COMMENT_OR_STRING.sub(blank, text)


class _Parser:
    def __init__(self, text: bytes, path, lazy_rows: bool = False):
        self.text = text
        self.path = path
        self.pos = 0
        self._counted = (0, 1)      # (offset, line there): lines are counted forward only once
        self.lazy_rows = lazy_rows
        self.lines = _Lines(text) if lazy_rows else None

    def mark(self, pos: int | None = None) -> int:
        """What a parsed value records of where it is: its line, or in a lazy parse its offset."""
        pos = self.pos if pos is None else pos
        return pos if self.lazy_rows else self.line(pos)

    def line(self, pos: int | None = None) -> int:
        pos = self.pos if pos is None else pos
        at, line = self._counted
        if pos < at:
            return self.text.count(b"\n", 0, pos) + 1
        line += self.text.count(b"\n", at, pos)
        self._counted = (pos, line)
        return line

    def error(self, message: str, pos: int | None = None) -> FormatError:
        return FormatError(self.path, message, line=self.line(pos))

    def skip(self) -> None:
        self.pos = _SPACE.match(self.text, self.pos).end()

    def found(self) -> str:
        tok = self.text[self.pos:self.pos + 24].split(b"\n")[0]
        return repr(tok.decode("utf-8", "replace")) if tok else "the end of the file"

    def members(self, close: bytes | None, depth: int) -> SObject:
        obj = SObject(self.mark(), self.lines)
        while True:
            m = _MEMBER.match(self.text, self.pos)
            if m:
                key = m.group(1).strip(b'"').decode("utf-8", "replace")
                obj.lines[key] = self.mark(m.start(1))
                self.pos = m.end()
                obj[key] = self.value(depth + 1)
                continue
            self.skip()
            if self.pos >= len(self.text) or self.text[self.pos:self.pos + 1] == close:
                if close is not None and self.pos >= len(self.text):
                    raise self.error(f"expected '{close.decode()}' to close the object of line {obj.line}")
                self.pos += 1 if close is not None else 0
                return obj
            m = _KEY.match(self.text, self.pos)
            if not m:
                raise self.error(f"expected a key, found {self.found()}")
            key = m.group().strip(b'"').decode("utf-8", "replace")
            obj.lines[key] = self.mark()
            self.pos = m.end()
            self.skip()
            if self.text[self.pos:self.pos + 1] not in (b"=", b":"):
                raise self.error(f"expected '=' after {key!r}, found {self.found()}")
            self.pos += 1
            obj[key] = self.value(depth + 1)

    def value(self, depth: int):
        if depth > MAX_DEPTH:
            raise self.error(f"values nested deeper than {MAX_DEPTH} levels")
        m = _SCALAR.match(self.text, self.pos)
        if m:
            self.pos = m.end()
            return self.scalar(m)
        self.skip()
        c = self.text[self.pos:self.pos + 1]
        if c == b"{":
            self.pos += 1
            return self.members(b"}", depth)
        if c == b"[":
            return self.array(depth)
        if c == b'"':
            m = _STRING.match(self.text, self.pos)
            if not m:
                raise self.error("unterminated string")
            self.pos = m.end()
            return m.group(1).decode("utf-8", "replace").replace('\\"', '"').replace("\\\\", "\\")
        m = _NUMBER.match(self.text, self.pos)
        if m:
            self.pos = m.end()
            return float(m.group())
        m = _WORD.match(self.text, self.pos)
        if m:
            self.pos = m.end()
            word = m.group().decode()
            return {"true": True, "false": False}.get(word, word)
        raise self.error(f"expected a value, found {self.found()}")

    @staticmethod
    def scalar(m: re.Match):
        text, number, word = m.groups()
        if text is not None:
            return text.decode("utf-8", "replace").replace('\\"', '"').replace("\\\\", "\\")
        if number is not None:
            return float(number)
        word = word.decode()
        return {"true": True, "false": False}.get(word, word)

    def array(self, depth: int):
        rows = self.rows_text() if self.lazy_rows else None
        if rows is not None:
            return rows
        m = _NUMBER_ROWS.match(self.text, self.pos)
        if m:
            return self.number_rows(m)
        arr = SArray(self.mark(), self.lines)
        if self.flat_numbers(arr):
            return arr
        self.pos += 1
        while True:
            self.skip()
            if self.pos >= len(self.text):
                raise self.error(f"expected ']' to close the array of line {arr.line}")
            if self.text[self.pos:self.pos + 1] == b"]":
                self.pos += 1
                return arr
            arr.append(self.value(depth + 1))

    def flat_numbers(self, arr: SArray) -> bool:
        """Fill arr from a flat array of numbers at pos in one step (False: not one)."""
        m = _FLAT_NUMBERS.match(self.text, self.pos)
        if not m:
            return False
        try:
            arr.extend(float(t) for t in m.group(1).replace(b",", b" ").split())
        except ValueError:      # e.g. "1e": the token parser says where and what
            arr.clear()
            return False
        self.pos = m.end()
        return True

    def rows_text(self) -> RowsText | None:
        """The block of number arrays at pos, located by byte searches: it ends at the last
        "]" before the next key ("=") or anything else numbers cannot hold (None: no block)."""
        t, start = self.text, self.pos
        head = _FIRST_ROW.match(t, start)
        if not head:
            return None
        stop = t.find(b"=", head.end())
        stop = len(t) if stop < 0 else stop
        for c in _AFTER_ROWS:           # each search bounded by the nearest end found so far
            at = t.find(c, head.end(), stop)
            stop = at if at >= 0 else stop
        end = t.rfind(b"]", head.end() - 1, stop) + 1
        opens = _count(t, start, end, 0x5B)
        if opens < 2 or opens != _count(t, start, end, 0x5D):
            return None         # not one balanced block: the general parser says what it is
        self.pos = end
        return RowsText(t, start, end, opens - 1, start, self.lines, self.path)

    def number_rows(self, m: re.Match) -> NumberRows:
        line = self.mark(m.start())         # an offset in a lazy parse (RowsText.values only)
        rows = _ROW.findall(m.group(), 1)
        flat = b"\n".join(rows).replace(b",", b" ")
        values, n_rows, cols, err = parse_floats(flat)
        if err >= 0 or n_rows != len(rows) or cols <= 0:
            raise self.bad_row(m, rows)
        self.pos = m.end()
        return NumberRows(np.asarray(values, dtype=np.float64).reshape(n_rows, cols), line)

    def bad_row(self, m: re.Match, rows: list[bytes]) -> FormatError:
        """The first row of a number block that is empty, not numbers, or of another width."""
        width = None
        for row in _ROW.finditer(m.group(), 1):
            toks = row.group(1).replace(b",", b" ").split()
            where = m.start() + row.start()
            try:
                [float(t) for t in toks]
            except ValueError:
                return self.error("expected numbers in this array", where)
            if not toks:
                return self.error("expected numbers, found an empty array", where)
            if width is not None and len(toks) != width:
                return self.error(f"expected {width} numbers in this array, found {len(toks)}", where)
            width = len(toks)
        return self.error("expected an array of number arrays", m.start())


def parse(text: bytes, path=None, *, lazy_rows: bool = False) -> SObject:
    """Parse an SJSON document (comments allowed) into SObject / SArray / NumberRows / scalars
    (RowsText instead of NumberRows with ``lazy_rows``)."""
    if text.startswith(b"\xef\xbb\xbf"):
        text = b"   " + text[3:]
    if b"/" in text:        # no slash, no comment: spares a pass over a large clip
        text = strip_comments(text)
    p = _Parser(text, path, lazy_rows)
    return p.members(None, 0)
