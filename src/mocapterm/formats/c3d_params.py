"""C3D header and parameter section, parsed here rather than by a library because real
writers deviate from the spec in ways the libraries refuse (the c3d package and ezc3d
both stop on OptiTrack's mocap36.c3d, whose POINT:LABELS record lacks its description
length byte).

Layout (C3D.org "The C3D File Format User Guide"): a 512-byte header; at block
``header[0]`` a 4-byte parameter header (blocks in the section, processor type 84 Intel,
85 DEC, 86 MIPS/SGI); then records, each ``name length`` (int8, negative = locked),
``group id`` (int8, negative = a group, positive = a parameter of that group), the name,
a 16-bit offset from that field to the next record, and for a parameter its type (-1
char, 1 byte, 2 int16, 4 float), dimensions and data, then a description. Integers are
little-endian except on MIPS; floats are IEEE except on DEC.

Tolerated, with a warning: a next-offset that points inside the record or beyond the
section (the record's own length is used instead), a record whose next-offset leaves no
room for its description (no description), a section that overruns the file or ends
without a terminating zero-length name. A record that cannot be read at all ends the
section with a warning naming its byte offset: the parameters before it are kept, and the
header still says where the points are.
"""

from __future__ import annotations

import struct
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import FormatError, MocaptermWarning

BLOCK = 512
C3D_KEY = 0x50
PROCESSORS = {84: "INTEL", 85: "DEC", 86: "MIPS"}
_TYPES = (-1, 1, 2, 4)


def dec_to_ieee(raw: bytes) -> np.ndarray:
    """DEC (VAX F-floating) 32-bit floats to IEEE float32, vectorised: swap the 16-bit
    halves, then lower the exponent by 2 (DEC's bias is 128 and its hidden bit sits one
    place lower, a factor of 4). Exponent 0 is DEC's zero."""
    words = np.frombuffer(raw, dtype="<u2", count=len(raw) // 2).reshape(-1, 2)
    bits = (words[:, 0].astype(np.uint32) << 16) | words[:, 1]
    exponent = (bits >> 23) & 0xFF
    out = np.where(exponent > 2, bits - np.uint32(2 << 23), np.uint32(0)) | (bits & 0x80000000)
    return out.astype(np.uint32).view(np.float32)


@dataclass
class Param:
    """One parameter record: its type, dimensions (C3D order: the first varies fastest)
    and raw data bytes, decoded on demand."""

    name: str
    type: int
    dims: tuple[int, ...]
    data: bytes
    offset: int                # the record's start in the file
    processor: str = "INTEL"
    data_offset: int = 0       # where its data starts in the file

    def numbers(self) -> np.ndarray:
        """The values as a flat float64 array (characters as their codes)."""
        if self.type == 4:
            if self.processor == "DEC":
                return dec_to_ieee(self.data).astype(np.float64)
            return np.frombuffer(self.data, (">" if self.processor == "MIPS" else "<") + "f4").astype(np.float64)
        if self.type == 2:
            return np.frombuffer(self.data, (">" if self.processor == "MIPS" else "<") + "i2").astype(np.float64)
        return np.frombuffer(self.data, "i1" if self.type == 1 else "u1").astype(np.float64)

    def number(self, unsigned: bool = False) -> float | None:
        """The first value; 16-bit integers read unsigned when asked (counts such as USED)."""
        values = self.numbers()
        if not values.size:
            return None
        value = float(values[0])
        if unsigned and self.type in (1, 2) and value < 0:
            value += 256 if self.type == 1 else 65536
        return value

    def strings(self) -> list[str]:
        """A character array as its strings (the first dimension is the string length)."""
        if self.type != -1:
            return []
        if len(self.dims) < 2:
            return [self.text()]
        width = self.dims[0]
        if width == 0:          # strings of no characters: as many empty ones as dims say
            return [""] * int(np.prod(self.dims[1:], dtype=np.int64))
        return [_decode(self.data[i:i + width]).strip() for i in range(0, len(self.data), width)]

    def text(self) -> str:
        return _decode(self.data).replace("\x00", " ").strip()


def _decode(raw: bytes) -> str:
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


@dataclass
class Header:
    """The fields of the 512-byte header that locate and scale the points."""

    parameter_block: int
    points: int
    analog_words: int          # analog samples a frame, all channels
    first_frame: int
    last_frame: int
    scale: float
    data_block: int
    analog_per_frame: int
    rate: float


@dataclass
class C3DParameters:
    """The header, the processor and the parameters by "GROUP:NAME"."""

    header: Header
    processor: str
    params: dict[str, Param] = field(default_factory=dict)
    groups: list[str] = field(default_factory=list)

    def get(self, key: str) -> Param | None:
        return self.params.get(key.upper())

    def number(self, key: str, default: float | None = None, unsigned: bool = False) -> float | None:
        """The parameter's first value; `default` when it is missing or not finite."""
        param = self.get(key)
        value = param.number(unsigned) if param is not None else None
        return default if value is None or not np.isfinite(value) else value

    def count(self, key: str, default: int | None = None) -> int | None:
        """A count or block number (16-bit integers read unsigned); `default` when it is
        missing, not finite or negative."""
        value = self.number(key, unsigned=True)
        return default if value is None or value < 0 else int(value)

    def text(self, key: str) -> str | None:
        param = self.get(key)
        return param.text() if param is not None and param.type == -1 else None


def read_parameters(f, path, size: int) -> C3DParameters:
    """Header and parameter section of an open C3D file of `size` bytes."""
    head = f.read(BLOCK)
    if 2 <= len(head) < BLOCK and head[1] == C3D_KEY:
        raise FormatError(path, f"truncated: the file ends inside the {BLOCK}-byte C3D header",
                          offset=len(head))
    if len(head) < BLOCK or head[1] != C3D_KEY:
        raise FormatError(path, f"not a C3D file: expected a {BLOCK}-byte header whose byte 1 "
                                f"is 0x{C3D_KEY:02x}", offset=1 if len(head) > 1 else 0)
    start = (head[0] - 1) * BLOCK
    if head[0] < 2 or start + 4 > size:
        raise FormatError(path, f"the header puts the parameter section at block {head[0]}, "
                                f"expected a block from 2 inside the file ({size} bytes)", offset=0)
    f.seek(start)
    section_head = f.read(4)
    processor = PROCESSORS.get(section_head[3])
    if processor is None:
        raise FormatError(path, f"unknown processor type {section_head[3]} in the parameter "
                                f"header at block {head[0]}, expected 84 (Intel), 85 (DEC) or "
                                "86 (MIPS)", offset=start + 3)
    header = _header(head, processor)
    declared = start + BLOCK * section_head[2]
    # PhoeniX files declare fewer blocks than their records fill: a record may run on up
    # to the data section (never into it), but none starts past the declared end.
    data_start = (header.data_block - 1) * BLOCK
    limit = min(size, data_start if data_start > declared else declared)
    f.seek(start)
    section = f.read(limit - start)
    result = C3DParameters(header, processor)
    _parse_records(section, start, declared - start, result, path)
    return result


def _header(head: bytes, processor: str) -> Header:
    order = ">" if processor == "MIPS" else "<"
    words = struct.unpack(order + "HHHHH", head[2:12])
    block, per_frame = struct.unpack(order + "HH", head[16:20])
    if processor == "DEC":
        scale, rate = dec_to_ieee(head[12:16] + head[20:24]).tolist()
    else:
        scale, rate = struct.unpack(order + "f", head[12:16])[0], struct.unpack(order + "f", head[20:24])[0]
    return Header(head[0], words[0], words[1], words[2], words[3], float(scale), block,
                  per_frame, float(rate))


def _parse_records(section: bytes, base: int, declared: int, out: C3DParameters, path) -> None:
    """Records from byte 4 of the section until a zero-length name, a zero group id, a
    zero next-offset (the last record) or the declared end of the section."""
    order = ">" if out.processor == "MIPS" else "<"
    group_names: dict[int, str] = {}
    pending: list[tuple[int, Param]] = []
    overran = False
    pos, end = 4, len(section)
    while pos + 2 <= min(end, declared):
        length, gid = struct.unpack_from("bb", section, pos)
        if length == 0 or gid == 0:
            break
        try:
            record, content_end, next_field = _record(section, pos, abs(length), gid, order, out.processor)
        except _Truncated as exc:
            warnings.warn(f"{path}: byte {base + pos}: parameter record {exc} runs past the "
                          f"parameter section; keeping the {len(pending) + len(group_names)} "
                          "records before it", MocaptermWarning, stacklevel=4)
            break
        if content_end > declared and not overran:
            overran = True
            warnings.warn(f"{path}: byte {base + pos}: the parameter section runs past its "
                          f"declared {declared // BLOCK} blocks; reading on to the data section",
                          MocaptermWarning, stacklevel=4)
        if gid < 0:
            group_names[-gid] = record
        else:
            record.offset, record.data_offset = base + pos, base + record.data_offset
            pending.append((gid, record))
        offset = struct.unpack_from(order + "h", section, next_field)[0]
        if offset == 0:
            break
        nxt = next_field + offset
        if not content_end <= nxt <= end:
            computed = _computed_end(section, content_end)
            warnings.warn(f"{path}: byte {base + next_field}: next-record offset {offset} points "
                          f"{'outside' if nxt > end or nxt < 0 else 'inside'} the record; "
                          f"using its own length (next record at byte {base + computed})",
                          MocaptermWarning, stacklevel=4)
            nxt = computed
        pos = nxt
    for gid, param in pending:
        group = group_names.get(gid, f"GROUP{gid}")
        out.params.setdefault(f"{group}:{param.name}", param)
    out.groups = list(dict.fromkeys(group_names.values()))


class _Truncated(Exception):
    pass


def _record(section: bytes, pos: int, length: int, gid: int, order: str, processor: str):
    """(a group's name or a Param, where its content ends before the description,
    where its next-offset field is)."""
    name_end = pos + 2 + length
    if name_end + 2 > len(section):
        raise _Truncated("name")
    name = _decode(section[pos + 2:name_end]).upper().strip()
    next_field = name_end
    content = next_field + 2
    if gid < 0:
        return name, content, next_field
    if content + 2 > len(section):
        raise _Truncated(name)
    kind, ndims = struct.unpack_from("bB", section, content)
    if kind not in _TYPES:
        raise _Truncated(f"{name} (type {kind}, expected -1, 1, 2 or 4)")
    dims = tuple(section[content + 2:content + 2 + ndims])
    if len(dims) < ndims:
        raise _Truncated(name)
    data_start = content + 2 + ndims
    count = int(np.prod(dims, dtype=np.int64)) if dims else 1
    data_end = data_start + abs(kind) * count
    if data_end > len(section):
        raise _Truncated(name)
    param = Param(name, kind, dims, bytes(section[data_start:data_end]), 0, processor, data_start)
    return param, data_end, next_field


def _computed_end(section: bytes, content_end: int) -> int:
    """The end of a record from its description length byte (when there is one)."""
    if content_end >= len(section):
        return len(section)
    return min(len(section), content_end + 1 + section[content_end])
