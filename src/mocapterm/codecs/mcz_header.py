"""The .mcz header (container version 2): what a decoder needs besides the codec's bytes,
in binary (the layout, byte by byte, is in docs/container.md).

``write_header`` gives the header's bytes before compression; ``read_header`` parses them
back into a ``Header``. Values the codec's first frame already carries are not stored
twice: a joint whose channels animate its position and whose offset is its first frame's
translation (ACL clips, where the reader defines the offset so) takes its offset from the
decoded first frame, and bind pose entries equal to the offsets or the first frame are
stored as a reference to them. ``Header.complete`` fills those in from the decoded first
frame; until then ``Header.needs_first_frame`` says it must be called.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from ..core.skeleton import UP_AXES, Skeleton
from .base import ClipHeader
from .mcz_binary import ByteReader, ByteWriter, HeaderError

MAX_JOINTS = 1 << 16
MAX_ITEMS = 1 << 24          # items a count may declare (chunks, numbers), each also bounded by the bytes left
BIND_KEYS = (("bind_rotation", 4), ("bind_translation", 3), ("bind_scale", 3))
ABSENT, EXPLICIT, AS_OFFSET, AS_FIRST_FRAME = range(4)


@dataclass
class ChunkEntry:
    """A chunk's place in the file, its frames and its CRC-32."""

    offset: int
    size: int
    first_frame: int
    n_frames: int
    crc32: int


class ChunkTable:
    """Each chunk's frames, size in bytes and CRC-32 as arrays (a table of a million chunks
    is three arrays, not a million objects) and, once placed in a file, its byte offset."""

    def __init__(self, frames, sizes, crcs, offsets=None):
        self.frames = np.asarray(frames, np.int64).reshape(-1)
        self.sizes = np.asarray(sizes, np.int64).reshape(-1)
        self.crcs = np.asarray(crcs, np.uint32).reshape(-1)
        self.offsets = None if offsets is None else np.asarray(offsets, np.int64).reshape(-1)
        self.firsts = np.concatenate([[0], np.cumsum(self.frames)[:-1]]).astype(np.int64) \
            if self.frames.size else np.zeros(0, np.int64)

    @classmethod
    def of(cls, rows) -> "ChunkTable":
        """From (frames, size, crc32) rows."""
        rows = np.array(list(rows), np.int64).reshape(-1, 3)
        return cls(rows[:, 0], rows[:, 1], rows[:, 2])

    def placed(self, start: int) -> "ChunkTable":
        """The table with the chunks stored back to back from byte ``start``."""
        offsets = start + np.concatenate([[0], np.cumsum(self.sizes)[:-1]]) if self.sizes.size else []
        return ChunkTable(self.frames, self.sizes, self.crcs, offsets)

    def __len__(self) -> int:
        return int(self.frames.size)

    def __getitem__(self, i: int) -> ChunkEntry:
        if not -len(self) <= i < len(self):
            raise IndexError(i)
        offset = -1 if self.offsets is None else int(self.offsets[i])
        return ChunkEntry(offset, int(self.sizes[i]), int(self.firsts[i]), int(self.frames[i]), int(self.crcs[i]))

    def __iter__(self):
        return (self[i] for i in range(len(self)))


@dataclass
class Header:
    """A parsed header. ``derived_offsets`` [J] marks offsets taken from the first frame;
    ``bind_codes`` [3, J] say where each bind pose entry comes from (ABSENT, EXPLICIT,
    AS_OFFSET, AS_FIRST_FRAME) for rotation, translation and scale."""

    codec: str
    params: dict
    clip: ClipHeader
    source: dict
    codec_data_size: int
    codec_data_crc: int
    chunks: ChunkTable
    derived_offsets: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    bind_codes: np.ndarray | None = None
    bind_values: list[np.ndarray] = field(default_factory=list)

    @property
    def needs_first_frame(self) -> bool:
        return bool(self.derived_offsets.any()) or (
            self.bind_codes is not None and bool(np.any(self.bind_codes == AS_FIRST_FRAME)))

    def complete(self, rot0: np.ndarray | None, trans0: np.ndarray | None, scales0: np.ndarray | None) -> None:
        """Offsets and bind pose from the decoded first frame (rot0 [J, 4] w, x, y, z)."""
        sk = self.clip.skeleton
        if self.derived_offsets.any():
            sk.offsets[self.derived_offsets] = trans0[self.derived_offsets]
        if self.bind_codes is not None:
            sk.meta["acl_bind"] = _bind_list(self.bind_codes, self.bind_values, sk.offsets, rot0, trans0, scales0)
        self.derived_offsets = np.zeros(sk.n_joints, bool)
        self.bind_codes, self.bind_values = None, []


# --- writing ------------------------------------------------------------------------------

def write_header(clip: ClipHeader, codec: str, params: dict, source: dict, codec_data: tuple[int, int],
                 chunks: ChunkTable, derived: np.ndarray, first_frame=None) -> bytes:
    """The header's bytes (before compression). ``codec_data`` is (size, CRC-32) of the
    codec's clip data, ``chunks`` each chunk's frames, size and CRC-32; ``derived`` [J]
    marks the offsets to take from the first frame; ``first_frame`` (rot0, trans0, scales0)
    lets bind pose entries equal to it be stored as a reference."""
    sk = clip.skeleton
    w = ByteWriter()
    _write_skeleton(w, sk, clip.channels, derived)
    meta = dict(sk.meta)
    _write_vertex_distance(w, meta, sk.n_joints)
    _write_bind(w, meta, sk, derived, first_frame)
    w.string(_json(meta))
    w.string(codec)
    w.string(_json(params))
    w.string(clip.name)
    w.floats([clip.fps])
    w.varint(clip.n_frames)
    w.byte(int(clip.has_scales))
    _write_source(w, source)
    w.varint(codec_data[0])
    w.raw(int(codec_data[1]).to_bytes(4, "little"))
    w.varint(len(chunks))
    w.varints(chunks.frames)
    w.varints(chunks.sizes)
    w.raw(chunks.crcs.astype("<u4").tobytes())
    return w.getvalue()


def _json(obj: dict) -> str:
    return json.dumps(_json_safe(obj), allow_nan=False, separators=(",", ":")) if obj else ""


def _json_safe(meta: dict) -> dict:
    """The JSON-serialisable part of a meta dict (lists, numbers, strings, nested dicts)."""
    out = {}
    for k, v in meta.items():
        try:
            json.dumps(v, allow_nan=False)
        except (TypeError, ValueError):
            continue
        out[str(k)] = v
    return out


def _write_skeleton(w: ByteWriter, sk: Skeleton, channels, derived: np.ndarray) -> None:
    w.varint(sk.n_joints)
    for name in sk.names:
        w.string(name)
    w.varints(np.arange(sk.n_joints) - np.where(sk.parents < 0, np.arange(sk.n_joints), sk.parents))
    w.string(sk.units)
    w.byte(UP_AXES.index(sk.up_axis))
    layouts = list(dict.fromkeys(tuple(c) for c in channels))
    w.varint(len(layouts))
    for layout in layouts:
        w.varint(len(layout))
        for c in layout:
            w.string(c)
    w.varints([layouts.index(tuple(c)) for c in channels])
    w.raw(np.packbits(derived, bitorder="little").tobytes())
    w.floats(sk.offsets[~derived])
    ends = sorted(sk.end_sites)
    w.varint(len(ends))
    w.varints(np.diff(ends, prepend=0))
    w.floats(np.array([sk.end_sites[j] for j in ends]).reshape(-1))


def _write_vertex_distance(w: ByteWriter, meta: dict, n_joints: int) -> None:
    vd = meta.get("vertex_distance")
    ok = isinstance(vd, list) and len(vd) == n_joints and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in vd)
    w.byte(int(ok))
    if ok:
        w.floats(np.array(vd, np.float64))
        del meta["vertex_distance"]


def _bind_entries(meta: dict, n_joints: int) -> list[dict] | None:
    """ACL's bind pose (a dict a joint with bind_rotation, _translation, _scale), or None
    where meta holds something else under that key (then it stays in the JSON)."""
    bind = meta.get("acl_bind")
    if not (isinstance(bind, list) and len(bind) == n_joints):
        return None
    widths = dict(BIND_KEYS)
    for entry in bind:
        if not isinstance(entry, dict) or set(entry) - set(widths):
            return None
        for key, value in entry.items():
            if not (isinstance(value, (list, tuple)) and len(value) == widths[key]
                    and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
                return None
    return bind


def _same(a, b) -> bool:
    return b is not None and np.array_equal(np.asarray(a, np.float64).view(np.uint64),
                                            np.asarray(b, np.float64).view(np.uint64))


def _write_bind(w: ByteWriter, meta: dict, sk: Skeleton, derived: np.ndarray, first_frame) -> None:
    bind = _bind_entries(meta, sk.n_joints)
    w.byte(int(bind is not None))
    if bind is None:
        return
    del meta["acl_bind"]
    rot0, trans0, scales0 = first_frame if first_frame is not None else (None, None, None)
    firsts = {"bind_rotation": None if rot0 is None else rot0[:, [1, 2, 3, 0]],
              "bind_translation": trans0, "bind_scale": scales0}
    for key, width in BIND_KEYS:
        codes, values = np.zeros(sk.n_joints, np.uint8), []
        for j, entry in enumerate(bind):
            if key not in entry:
                continue
            v = np.array(entry[key], np.float64)
            first = firsts[key]
            if key == "bind_translation" and not derived[j] and _same(v, sk.offsets[j]):
                codes[j] = AS_OFFSET
            elif first is not None and _same(v, first[j]):
                codes[j] = AS_FIRST_FRAME
            else:
                codes[j] = EXPLICIT
                values.append(v)
        w.raw(codes.tobytes())
        w.floats(np.concatenate(values) if values else np.zeros(0))


def _write_source(w: ByteWriter, source: dict) -> None:
    w.string(str(source.get("name") or ""))
    size = source.get("size")
    w.varint(0 if size is None else int(size) + 1)
    digest = bytes.fromhex(source["sha256"]) if source.get("sha256") else b""
    w.byte(len(digest))
    w.raw(digest)


# --- reading ------------------------------------------------------------------------------

def read_header(raw: bytes) -> Header:
    """The header parsed from its bytes; HeaderError (with the byte offset) if it does not."""
    r = ByteReader(raw, max_items=MAX_ITEMS)
    sk_parts = _read_skeleton(r)
    names, parents, offsets, derived, ends, units, up, channels = sk_parts
    j = len(names)
    meta = {}
    if r.byte("vertex distances"):
        meta["vertex_distance"] = r.floats("vertex distances", j).tolist()
    bind_codes, bind_values = _read_bind(r, j)
    extra = r.string("skeleton meta")
    meta.update(_parse_json(r, extra, "skeleton meta"))
    try:
        sk = Skeleton(names, parents, offsets, ends, units, up, meta)
    except ValueError as exc:
        r.fail(f"the skeleton is not valid: {exc}")
    codec = r.string("codec name")
    params = _parse_json(r, r.string("codec parameters"), "codec parameters")
    name = r.string("clip name")
    fps = float(r.floats("frame rate", 1)[0])
    if not (math.isfinite(fps) and fps > 0):
        r.fail(f"frame rate {fps} is not a positive number")
    n_frames = r.varint("frame count")
    has_scales = bool(r.byte("scales flag"))
    source = _read_source(r)
    cd_size = r.varint("codec data size")
    cd_crc = int.from_bytes(r.raw(4, "codec data checksum"), "little")
    n_chunks = r.count("chunk count")
    frames = r.varints(n_chunks, "chunk frames").astype(np.int64)
    sizes = r.varints(n_chunks, "chunk sizes").astype(np.int64)
    crcs = np.frombuffer(r.raw(4 * n_chunks, "chunk checksums"), "<u4")
    if r.left():
        r.fail(f"{r.left()} bytes after the end of the header")
    clip = ClipHeader(sk, fps, n_frames, channels, name, has_scales)
    chunks = ChunkTable(frames, sizes, crcs)
    return Header(codec, params, clip, source, cd_size, cd_crc, chunks, derived, bind_codes, bind_values)


def _parse_json(r: ByteReader, text: str, what: str) -> dict:
    if not text:
        return {}
    try:
        value = json.loads(text)
    except ValueError as exc:
        r.fail(f"{what}: {exc}")
    if not isinstance(value, dict):
        r.fail(f"{what}: expected an object")
    return value


def _read_skeleton(r: ByteReader):
    j = r.count("joint count", MAX_JOINTS)
    names = [r.string("joint name") for _ in range(j)]
    delta = r.varints(j, "parents").astype(np.int64)
    index = np.arange(j)
    if np.any(delta > index):
        r.fail("a joint's parent comes before the first joint")
    parents = np.where(delta == 0, -1, index - delta)
    units = r.string("units")
    up = r.byte("up axis")
    if up >= len(UP_AXES):
        r.fail(f"up axis {up}, expected 0 to {len(UP_AXES) - 1}")
    n_layouts = r.count("channel layouts", max(j, 1))
    layouts = []
    for _ in range(n_layouts):
        n = r.count("channels of a layout", 64)
        layouts.append(tuple(r.string("channel name") for _ in range(n)))
    which = r.varints(j, "channel layout of each joint").astype(np.int64)
    if j and (which.max() >= n_layouts):
        r.fail("a joint names a channel layout that is not there")
    derived = np.unpackbits(np.frombuffer(r.raw((j + 7) // 8, "derived offsets"), np.uint8),
                            bitorder="little")[:j].astype(bool)
    offsets = np.zeros((j, 3))
    offsets[~derived] = r.floats("offsets", 3 * int((~derived).sum())).reshape(-1, 3)
    n_ends = r.count("end sites", j)
    end_joints = np.cumsum(r.varints(n_ends, "end site joints").astype(np.int64))
    if n_ends and (end_joints[-1] >= j or np.any(np.diff(end_joints) <= 0)):
        r.fail("end sites name joints that are not there")
    end_offsets = r.floats("end site offsets", 3 * n_ends).reshape(-1, 3)
    ends = {int(e): o for e, o in zip(end_joints, end_offsets)}
    channels = [layouts[i] for i in which]
    return names, parents, offsets, derived, ends, units, UP_AXES[up], channels


def _read_bind(r: ByteReader, j: int):
    if not r.byte("bind pose flag"):
        return None, []
    codes, values = np.zeros((len(BIND_KEYS), j), np.uint8), []
    for k, (key, width) in enumerate(BIND_KEYS):
        codes[k] = np.frombuffer(r.raw(j, key), np.uint8)
        if np.any(codes[k] > AS_FIRST_FRAME) or (key != "bind_translation" and np.any(codes[k] == AS_OFFSET)):
            r.fail(f"{key}: a bad source code")
        n = int((codes[k] == EXPLICIT).sum())
        values.append(r.floats(key, n * width).reshape(n, width))
    return codes, values


def _read_source(r: ByteReader) -> dict:
    name = r.string("source name")
    size = r.varint("source size")
    n = r.byte("source hash length")
    digest = r.raw(n, "source hash")
    return {"name": name, "size": size - 1 if size else None, "sha256": digest.hex() if digest else None}


def _bind_list(codes, values, offsets, rot0, trans0, scales0) -> list[dict]:
    """ACL's bind pose list from the stored codes and values (and the first frame)."""
    j = codes.shape[1]
    out = [{} for _ in range(j)]
    firsts = (None if rot0 is None else rot0[:, [1, 2, 3, 0]], trans0,
              np.ones((j, 3)) if scales0 is None else scales0)
    for k, (key, _width) in enumerate(BIND_KEYS):
        explicit = iter(values[k])
        for i in range(j):
            code = codes[k, i]
            if code == EXPLICIT:
                out[i][key] = next(explicit).tolist()
            elif code == AS_OFFSET:
                out[i][key] = offsets[i].tolist()
            elif code == AS_FIRST_FRAME:
                out[i][key] = firsts[k][i].tolist()
    return out
