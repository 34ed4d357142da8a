"""The byte-level pieces of the .mcz header: varints, strings and number arrays.

``ByteWriter`` appends; ``ByteReader`` reads with every length checked against the bytes
left, so a header that declares more than it holds fails (``HeaderError``, with the byte
offset inside the header) before anything is allocated.

Number arrays (``ByteWriter.floats``) keep every value bit for bit, in the smallest of:
all one value (stored once); short decimals (each value an integer m over 10^k, as text
formats write them, stored as varints of the magnitude and sign; m / 10^k in float64 is
the correctly rounded quotient, the same double the text parsed to); float32 (where every
value is one); float64; or a mix (a bit a value saying which, then the float32 values,
then the float64 ones).
"""

from __future__ import annotations

import numpy as np

EMPTY, CONSTANT, DECIMAL, FLOAT32, FLOAT64, MIXED = range(6)
MAX_DECIMAL_DIGITS = 9
_MAX_EXACT_INT = 2 ** 52


class HeaderError(ValueError):
    """A header that does not parse: ``offset`` is the byte inside the inflated header."""

    def __init__(self, message: str, offset: int):
        super().__init__(message)
        self.offset = offset


def _varint_bytes(values: np.ndarray) -> bytes:
    """LEB128 of non-negative integers, vectorised over the array."""
    v = np.asarray(values, np.uint64).ravel()
    if v.size == 0:
        return b""
    n_bytes = 1 + sum((v >= np.uint64(1 << (7 * k))).astype(np.int64) for k in range(1, 10))
    total = int(n_bytes.sum())
    owner = np.repeat(np.arange(v.size), n_bytes)
    first = np.concatenate([[0], np.cumsum(n_bytes)[:-1]])
    k = np.arange(total) - first[owner]
    out = ((v[owner] >> (7 * k).astype(np.uint64)) & np.uint64(0x7F)).astype(np.uint8)
    out[k < n_bytes[owner] - 1] |= 0x80
    return out.tobytes()


def _same_bits(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.asarray(a, np.float64).view(np.uint64) == np.asarray(b, np.float64).view(np.uint64)


def _decimal_digits(v: np.ndarray) -> tuple[int, np.ndarray] | None:
    """(k, codes) with v == ±m / 10^k bit for bit for the fewest digits k, or None; the
    codes are m * 2 + sign (sign and magnitude, so -0.0 stays -0.0)."""
    sign = np.signbit(v)
    for k in range(MAX_DECIMAL_DIGITS + 1):
        scale = 10.0 ** k
        with np.errstate(over="ignore", invalid="ignore"):
            m = np.abs(np.round(v * scale))
        if not np.all(m < _MAX_EXACT_INT):
            continue
        m = m.astype(np.int64)
        back = m.astype(np.float64) / scale
        if np.all(_same_bits(np.where(sign, -back, back), v)):
            return k, (m.astype(np.uint64) << np.uint64(1)) | sign.astype(np.uint64)
    return None


def _from_decimal(codes: np.ndarray, k: int) -> np.ndarray:
    back = (codes >> np.uint64(1)).astype(np.float64) / 10.0 ** k
    return np.where((codes & np.uint64(1)).astype(bool), -back, back)


class ByteWriter:
    def __init__(self):
        self.parts: list[bytes] = []

    def getvalue(self) -> bytes:
        return b"".join(self.parts)

    def raw(self, data: bytes) -> None:
        self.parts.append(bytes(data))

    def byte(self, value: int) -> None:
        self.parts.append(bytes([value]))

    def varint(self, value: int) -> None:
        self.parts.append(_varint_bytes(np.array([value], np.uint64)))

    def varints(self, values) -> None:
        self.parts.append(_varint_bytes(values))

    def string(self, text: str) -> None:
        data = text.encode("utf-8", "surrogateescape")
        self.varint(len(data))
        self.raw(data)

    def floats(self, values) -> None:
        """A float64 array in the smallest exact form (see the module docstring)."""
        v = np.ascontiguousarray(values, np.float64).ravel()
        self.varint(v.size)
        if v.size == 0:
            self.byte(EMPTY)
            return
        if v.size > 1 and np.all(_same_bits(v, v[0])):
            self.byte(CONSTANT)
            self.floats(v[:1])
            return
        self.parts.append(_smallest_encoding(v))


def _smallest_encoding(v: np.ndarray) -> bytes:
    with np.errstate(over="ignore", invalid="ignore"):
        f32 = _same_bits(v.astype(np.float32).astype(np.float64), v)
    options = []
    if f32.all():
        options.append(bytes([FLOAT32]) + v.astype("<f4").tobytes())
    else:
        options.append(bytes([FLOAT64]) + v.astype("<f8").tobytes())
        if f32.any():
            options.append(bytes([MIXED]) + np.packbits(f32, bitorder="little").tobytes()
                           + v[f32].astype("<f4").tobytes() + v[~f32].astype("<f8").tobytes())
    dec = _decimal_digits(v)
    if dec is not None:
        options.append(bytes([DECIMAL, dec[0]]) + _varint_bytes(dec[1]))
    return min(options, key=len)


class ByteReader:
    """Reads what ByteWriter wrote; every length is checked against the bytes left."""

    def __init__(self, data: bytes, max_items: int):
        self.data, self.at, self.max_items = data, 0, max_items

    def left(self) -> int:
        return len(self.data) - self.at

    def fail(self, message: str):
        raise HeaderError(message, self.at)

    def raw(self, n: int, what: str) -> bytes:
        if n < 0 or n > self.left():
            self.fail(f"{what} declares {n} bytes, the header has {self.left()} left")
        out = self.data[self.at:self.at + n]
        self.at += n
        return out

    def byte(self, what: str) -> int:
        return self.raw(1, what)[0]

    def varint(self, what: str) -> int:
        value, shift = 0, 0
        while True:
            b = self.byte(what)
            value |= (b & 0x7F) << shift
            shift += 7
            if b < 0x80:
                return value
            if shift > 63:
                self.fail(f"{what}: a number longer than 64 bits")

    def count(self, what: str, limit: int | None = None) -> int:
        """A count of items that each take at least a byte (so at most the bytes left)."""
        n = self.varint(what)
        cap = min(self.left() if limit is None else limit, self.max_items)
        if n > cap:
            self.fail(f"{what}: {n} declared, at most {cap} fit")
        return n

    def varints(self, n: int, what: str) -> np.ndarray:
        if n > self.left():
            self.fail(f"{what}: {n} numbers declared, the header has {self.left()} bytes left")
        return np.array([self.varint(what) for _ in range(n)], np.uint64) if n < 64 else self._varints_fast(n, what)

    def _varints_fast(self, n: int, what: str) -> np.ndarray:
        buf = np.frombuffer(self.data, np.uint8, offset=self.at)
        ends = np.flatnonzero(buf < 0x80)
        if ends.size < n:
            self.fail(f"{what}: {n} numbers declared, fewer are stored")
        ends = ends[:n]
        starts = np.concatenate([[0], ends[:-1] + 1])
        lengths = ends - starts + 1
        if lengths.max() > 9:
            self.fail(f"{what}: a number longer than 63 bits")
        owner = np.repeat(np.arange(n), lengths)
        k = np.arange(int(ends[-1]) + 1) - starts[owner]
        parts = (buf[:ends[-1] + 1] & 0x7F).astype(np.uint64) << (7 * k).astype(np.uint64)
        out = np.zeros(n, np.uint64)
        np.add.at(out, owner, parts)
        self.at += int(ends[-1]) + 1
        return out

    def string(self, what: str) -> str:
        n = self.varint(what)
        return self.raw(n, what).decode("utf-8", "surrogateescape")

    def floats(self, what: str, expected: int | None = None) -> np.ndarray:
        n = self.varint(what)
        if expected is not None and n != expected:
            self.fail(f"{what}: {n} numbers, expected {expected}")
        tag = self.byte(what)
        if tag == EMPTY:
            if n:
                self.fail(f"{what}: {n} numbers declared, none stored")
            return np.zeros(0)
        if tag == CONSTANT:
            if n > self.max_items:
                self.fail(f"{what}: {n} numbers declared, at most {self.max_items} allowed")
            return np.full(n, self.floats(what, 1)[0])
        if n > self.left():
            self.fail(f"{what}: {n} numbers declared, the header has {self.left()} bytes left")
        if tag == FLOAT32:
            return np.frombuffer(self.raw(4 * n, what), "<f4").astype(np.float64)
        if tag == FLOAT64:
            return np.frombuffer(self.raw(8 * n, what), "<f8").astype(np.float64)
        if tag == MIXED:
            mask = np.unpackbits(np.frombuffer(self.raw((n + 7) // 8, what), np.uint8),
                                 bitorder="little")[:n].astype(bool)
            n32 = int(mask.sum())
            out = np.empty(n)
            out[mask] = np.frombuffer(self.raw(4 * n32, what), "<f4")
            out[~mask] = np.frombuffer(self.raw(8 * (n - n32), what), "<f8")
            return out
        if tag == DECIMAL:
            k = self.byte(what)
            if k > MAX_DECIMAL_DIGITS:
                self.fail(f"{what}: {k} decimal digits, at most {MAX_DECIMAL_DIGITS}")
            return _from_decimal(self.varints(n, what), k)
        self.fail(f"{what}: unknown number encoding {tag}")
