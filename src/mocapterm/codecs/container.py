"""The .mcz container: a compressed clip with its skeleton, in chunks of frames that can be
read alone. The byte layout is documented in docs/container.md.

Reading validates every declared size against the file before allocating, checks the CRC-32
of the header, the chunk table and each chunk it decodes, and names the damaged part in a
FormatError (file and byte offset). Writing goes through ``atomic_output``: a failed write
leaves no partial file. ``McZFile.read_frames(start, stop)`` decodes only the chunks that hold
those frames. The module also registers the "mcz" format, so ``load``/``save``/``convert``
read and write .mcz files like any other (writing compresses with the default codec).
"""

from __future__ import annotations

import hashlib
import json
import os
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.motion import Motion
from ..core.skeleton import Skeleton
from ..errors import CodecError, FormatError, MocaptermError
from ..info import ClipInfo
from ..plugins import hookimpl
from ..formats.base import FormatPlugin
from .base import ClipHeader, Encoded

MAGIC = b"MCZ\x00"
VERSION = 1
DEFAULT_CODEC = "vbr"
_PREAMBLE = struct.Struct("<4sHHII")          # magic, version, flags, header bytes, header crc
_ENTRY = struct.Struct("<QIIII")               # offset, size, first frame, frames, crc32
MAX_HEADER_BYTES = 64 << 20
MAX_JOINT_FRAMES = 100_000_000                 # a decode allocates at most this many joint-frames


@dataclass
class ChunkEntry:
    offset: int
    size: int
    first_frame: int
    n_frames: int
    crc32: int


def _crc(data: bytes) -> int:
    return zlib.crc32(data) & 0xFFFFFFFF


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


def source_info(motion: Motion) -> dict:
    """Name, size and SHA-256 of the file a motion was read from, where it still exists."""
    path = motion.meta.get("source_path")
    if not path or not os.path.isfile(path):
        return {"name": motion.name, "size": None, "sha256": None}
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return {"name": os.path.basename(path), "size": os.path.getsize(path), "sha256": h.hexdigest()}


def _header_json(header: ClipHeader, codec: str, params: dict, encoded: Encoded, source: dict) -> dict:
    sk = header.skeleton
    return {
        "codec": codec, "params": params, "name": header.name, "fps": header.fps,
        "n_frames": header.n_frames, "has_scales": header.has_scales,
        "channels": [list(c) for c in header.channels],
        "skeleton": {"names": sk.names, "parents": [int(p) for p in sk.parents],
                     "offsets": sk.offsets.tolist(), "units": sk.units, "up_axis": sk.up_axis,
                     "end_sites": {str(j): o.tolist() for j, o in sk.end_sites.items()},
                     "meta": _json_safe(sk.meta)},
        "source": source,
        "codec_data": {"size": len(encoded.codec_data), "crc32": _crc(encoded.codec_data)},
        "n_chunks": len(encoded.chunks),
    }


def pack(header: ClipHeader, codec: str, params: dict, encoded: Encoded, source: dict | None = None) -> bytes:
    """The bytes of a .mcz file."""
    head = zlib.compress(json.dumps(_header_json(header, codec, params, encoded, source or {}),
                                    allow_nan=False, separators=(",", ":")).encode("utf-8"), 9)
    start = _PREAMBLE.size + len(head) + _ENTRY.size * len(encoded.chunks) + 4 + len(encoded.codec_data)
    table, offset = [], start
    for first, n, chunk in zip(encoded.chunk_starts(), encoded.chunk_frames, encoded.chunks):
        table.append(_ENTRY.pack(offset, len(chunk), int(first), int(n), _crc(chunk)))
        offset += len(chunk)
    table_bytes = b"".join(table)
    return b"".join([_PREAMBLE.pack(MAGIC, VERSION, 0, len(head), _crc(head)), head, table_bytes,
                     struct.pack("<I", _crc(table_bytes)), encoded.codec_data, *encoded.chunks])


def compress(motion: Motion, codec_name: str = DEFAULT_CODEC, params: dict | None = None) -> tuple[bytes, Encoded]:
    """A motion compressed with a codec: the .mcz bytes and the encoded clip."""
    from . import get_codec
    codec = get_codec(codec_name)
    params = codec.resolve(params)
    encoded = codec.encode(motion, params)
    return pack(ClipHeader.of(motion), codec.name, params, encoded, source_info(motion)), encoded


def write(path, motion: Motion, codec_name: str = DEFAULT_CODEC, params: dict | None = None) -> Encoded:
    """Compress a motion into a .mcz file (atomically); returns the encoded clip."""
    from ..io import atomic_output
    data, encoded = compress(motion, codec_name, params)
    with atomic_output(path) as tmp:
        Path(tmp).write_bytes(data)
    return encoded


class McZFile:
    """An opened .mcz file: header and chunk table validated; chunks decoded on demand."""

    def __init__(self, path):
        self.path = os.fspath(path)
        try:
            with open(self.path, "rb") as f:
                self.data = f.read()
        except OSError as exc:
            raise FormatError(self.path, f"cannot read: {exc.strerror or exc}") from None
        self._parse()

    def _err(self, message: str, offset: int) -> FormatError:
        return FormatError(self.path, message, offset=offset)

    def _parse(self) -> None:
        d = self.data
        if len(d) < _PREAMBLE.size:
            raise self._err(f"truncated: {len(d)} bytes, shorter than the {_PREAMBLE.size}-byte preamble", 0)
        magic, version, _flags, head_len, head_crc = _PREAMBLE.unpack_from(d)
        if magic != MAGIC:
            raise self._err(f"not a .mcz file: magic {magic!r}, expected {MAGIC!r}", 0)
        if version != VERSION:
            raise self._err(f".mcz version {version}, this build reads version {VERSION}", 4)
        at = _PREAMBLE.size
        if head_len > min(MAX_HEADER_BYTES, len(d) - at):
            raise self._err(f"header declares {head_len} bytes, the file has {len(d) - at} after the preamble", 8)
        head = d[at:at + head_len]
        if _crc(head) != head_crc:
            raise self._err("the header is damaged (checksum mismatch)", at)
        try:
            inflate = zlib.decompressobj()
            text = inflate.decompress(head, MAX_HEADER_BYTES)
            if inflate.unconsumed_tail or not inflate.eof:
                raise ValueError("the compressed header is incomplete or too large")
            self.header = json.loads(text.decode("utf-8"))
            if not (isinstance(self.header.get("params"), dict) and isinstance(self.header.get("codec"), str)):
                raise ValueError("expected 'codec' text and 'params' an object")
            self.clip = self._clip_header(self.header)
            self.entries = self._table(at + head_len)      # its sizes come from the header
        except (ValueError, KeyError, TypeError, AttributeError, zlib.error, RecursionError) as exc:
            raise self._err(f"the header is not valid: {exc}" if not isinstance(exc, RecursionError)
                            else "the header is not valid: nested too deeply", at) from None

    def _clip_header(self, h: dict) -> ClipHeader:
        s = h["skeleton"]
        sk = Skeleton(s["names"], s["parents"], np.array(s["offsets"], dtype=np.float64).reshape(-1, 3),
                      {int(j): o for j, o in s["end_sites"].items()}, s["units"], s["up_axis"], s["meta"])
        n = int(h["n_frames"])
        if n < 0 or n * max(sk.n_joints, 1) > MAX_JOINT_FRAMES:
            raise ValueError(f"{n} frames of {sk.n_joints} joints is more than a clip may hold")
        fps = float(h["fps"])
        if not (np.isfinite(fps) and fps > 0):
            raise ValueError(f"fps {fps}")
        channels = [tuple(str(c) for c in ch) for ch in h["channels"]]
        if len(channels) != sk.n_joints:
            raise ValueError("channel layouts do not match the joints")
        return ClipHeader(sk, fps, n, channels, str(h.get("name", "")), bool(h["has_scales"]))

    def _table(self, at: int) -> list[ChunkEntry]:
        d, h = self.data, self.header
        n_chunks, cd = int(h["n_chunks"]), h["codec_data"]
        table_len = _ENTRY.size * n_chunks
        if n_chunks < 0 or at + table_len + 4 > len(d):
            raise self._err(f"truncated: the chunk table of {n_chunks} chunks does not fit in the file", at)
        table = d[at:at + table_len]
        (table_crc,) = struct.unpack_from("<I", d, at + table_len)
        if _crc(table) != table_crc:
            raise self._err("the chunk table is damaged (checksum mismatch)", at)
        self.codec_data_at = at + table_len + 4
        size = int(cd["size"])
        if size < 0 or self.codec_data_at + size > len(d):
            raise self._err("truncated: the codec data does not fit in the file", self.codec_data_at)
        self.codec_data = d[self.codec_data_at:self.codec_data_at + size]
        if _crc(self.codec_data) != int(cd["crc32"]):
            raise self._err("the codec data is damaged (checksum mismatch)", self.codec_data_at)
        entries, frame = [], 0
        for i in range(n_chunks):
            e = ChunkEntry(*_ENTRY.unpack_from(table, i * _ENTRY.size))
            if e.first_frame != frame or e.n_frames == 0:
                raise self._err(f"chunk {i}: starts at frame {e.first_frame}, expected {frame}", at + i * _ENTRY.size)
            if e.offset + e.size > len(d):
                raise self._err(f"chunk {i} (frames {e.first_frame}-{e.first_frame + e.n_frames - 1}) is "
                                f"truncated: it ends at byte {e.offset + e.size}, the file at {len(d)}", e.offset)
            frame += e.n_frames
            entries.append(e)
        if frame != self.clip.n_frames:
            raise self._err(f"the chunks hold {frame} frames, the header says {self.clip.n_frames}", at)
        return entries

    # --- decoding ---------------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return self.clip.n_frames

    def codec(self):
        from . import get_codec
        return get_codec(self.header["codec"])

    def chunk_bytes(self, i: int) -> bytes:
        e = self.entries[i]
        data = self.data[e.offset:e.offset + e.size]
        if _crc(data) != e.crc32:
            raise self._err(f"chunk {i} (frames {e.first_frame}-{e.first_frame + e.n_frames - 1}) is "
                            "damaged (checksum mismatch)", e.offset)
        return data

    def read_frames(self, start: int = 0, stop: int | None = None) -> Motion:
        """Frames [start, stop) decoded from the chunks that hold them alone."""
        stop = self.n_frames if stop is None else min(stop, self.n_frames)
        start = max(0, start)
        if stop <= start:
            raise MocaptermError(f"{self.path}: no frames in [{start}, {stop}) (the clip has {self.n_frames})")
        ids = [i for i, e in enumerate(self.entries) if e.first_frame < stop and e.first_frame + e.n_frames > start]
        parts = [(self.entries[i].first_frame, self.entries[i].n_frames, self.chunk_bytes(i)) for i in ids]
        codec = self.codec()
        try:
            arrays = codec.decode_chunks(self.clip, self.header["params"], self.codec_data, parts)
        except CodecError as exc:
            raise self._err(f"chunks {ids[0]}-{ids[-1]} cannot be decoded: {exc}", self.entries[ids[0]].offset) from None
        first = self.entries[ids[0]].first_frame
        rows = slice(start - first, stop - first)
        rot, trans, scales = (None if a is None else a[rows] for a in arrays)
        return self.clip.motion(rot, trans, scales, first_frame=start)

    def read_all(self) -> Motion:
        if self.n_frames == 0:
            j = self.clip.skeleton.n_joints
            return self.clip.motion(np.zeros((0, j, 4)), np.zeros((0, j, 3)),
                                    np.zeros((0, j, 3)) if self.clip.has_scales else None)
        m = self.read_frames(0, self.n_frames)
        m.meta.pop("first_frame", None)
        m.meta["mcz_codec"] = self.header["codec"]
        return m


class McZFormat(FormatPlugin):
    name = "mcz"
    description = "mocapterm compressed clips (.mcz); written with the vbr codec at its defaults"
    extensions = (".mcz",)
    # Written through vbr (0.01 cm of object-space error at its defaults): end sites, far
    # from the measured virtual vertices, move by up to ~1e-4 of the clip's size.
    round_trip_rel_tol = 1e-3
    round_trip_rot_deg = 0.5
    kind = "skeleton"
    writes = ("skeleton",)

    def sniff(self, head: bytes) -> float:
        return 1.0 if head.startswith(MAGIC) else 0.0

    def read(self, path, **options) -> Motion:
        return McZFile(path).read_all()

    def read_info(self, path) -> ClipInfo:
        f = McZFile(path)
        sk = f.clip.skeleton
        return ClipInfo("mcz", "skeleton", f.n_frames, f.clip.fps, sk.units, sk.rest_height(),
                        sk.up_axis, os.fspath(path), len(f.data), sk.n_joints, list(sk.names),
                        sum(len(c) for c in f.clip.channels), sk.signature())

    def write(self, data, path, codec: str = DEFAULT_CODEC, **params) -> None:
        Path(path).write_bytes(compress(data, codec, params)[0])


@hookimpl
def register_formats(register):
    register(McZFormat())
