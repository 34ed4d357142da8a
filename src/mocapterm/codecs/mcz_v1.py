"""Reading .mcz files of container version 1 (zlib JSON header, a separate chunk table).

Files written before version 2 keep reading: ``read_v1`` parses the JSON header and the
chunk table into the same ``Header`` and chunk entries version 2 gives. Every size is
checked against the file before anything is allocated; errors are ``HeaderError`` with the
byte offset in the file.
"""

from __future__ import annotations

import json
import struct
import zlib

import numpy as np

from ..core.skeleton import Skeleton
from .base import ClipHeader
from .mcz_binary import HeaderError
from .mcz_header import ChunkTable, Header

PREAMBLE = struct.Struct("<4sHHII")          # magic, version, flags, header bytes, header crc
ENTRY = struct.Struct("<QIIII")               # offset, size, first frame, frames, crc32
MAX_HEADER_BYTES = 64 << 20
MAX_INFLATE_RATIO = 1032                     # deflate's largest expansion


def _crc(data: bytes) -> int:
    return zlib.crc32(data) & 0xFFFFFFFF


def read_v1(read, file_size: int):
    """(Header, entries, codec data offset) of a version-1 file; ``read(offset, size)``
    gives the file's bytes."""
    _magic, _version, _flags, head_len, head_crc = PREAMBLE.unpack(read(0, PREAMBLE.size))
    at = PREAMBLE.size
    if head_len > min(MAX_HEADER_BYTES, file_size - at):
        raise HeaderError(f"header declares {head_len} bytes, the file has {file_size - at} after the preamble", 8)
    head = read(at, head_len)
    if _crc(head) != head_crc:
        raise HeaderError("the header is damaged (checksum mismatch)", at)
    try:
        inflate = zlib.decompressobj()
        text = inflate.decompress(head, min(MAX_HEADER_BYTES, MAX_INFLATE_RATIO * head_len + 64))
        if inflate.unconsumed_tail or not inflate.eof:
            raise ValueError("the compressed header is incomplete or too large")
        h = json.loads(text.decode("utf-8"))
        clip = _clip_header(h)
        n_chunks, cd = int(h["n_chunks"]), h["codec_data"]
        cd_size, cd_crc = int(cd["size"]), int(cd["crc32"])
        params, codec = dict(h["params"]), str(h["codec"])
        source = dict(h.get("source") or {})
    except RecursionError:          # a JSON header nested thousands deep, checksum and all
        raise HeaderError("the header is not valid: nested too deeply", at) from None
    except (ValueError, KeyError, TypeError, AttributeError, zlib.error) as exc:
        raise HeaderError(f"the header is not valid: {exc}", at) from None
    at += head_len
    entries, codec_data_at = _table(read, file_size, at, n_chunks, cd_size, clip.n_frames)
    header = Header(codec, params, clip, source, cd_size, cd_crc, entries,
                    np.zeros(clip.skeleton.n_joints, bool))
    return header, entries, codec_data_at


def _clip_header(h: dict) -> ClipHeader:
    s = h["skeleton"]
    sk = Skeleton(s["names"], s["parents"], np.array(s["offsets"], dtype=np.float64).reshape(-1, 3),
                  {int(j): o for j, o in s["end_sites"].items()}, s["units"], s["up_axis"], s["meta"])
    n = int(h["n_frames"])
    if n < 0:
        raise ValueError(f"{n} frames")
    fps = float(h["fps"])
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps {fps}")
    channels = [tuple(str(c) for c in ch) for ch in h["channels"]]
    if len(channels) != sk.n_joints:
        raise ValueError("channel layouts do not match the joints")
    return ClipHeader(sk, fps, n, channels, str(h.get("name", "")), bool(h["has_scales"]))


def _table(read, file_size: int, at: int, n_chunks: int, cd_size: int, n_frames: int):
    table_len = ENTRY.size * n_chunks
    if n_chunks < 0 or at + table_len + 4 > file_size:
        raise HeaderError(f"truncated: the chunk table of {n_chunks} chunks does not fit in the file", at)
    table = read(at, table_len + 4)
    (table_crc,) = struct.unpack_from("<I", table, table_len)
    if _crc(table[:table_len]) != table_crc:
        raise HeaderError("the chunk table is damaged (checksum mismatch)", at)
    codec_data_at = at + table_len + 4
    if cd_size < 0 or codec_data_at + cd_size > file_size:
        raise HeaderError("truncated: the codec data does not fit in the file", codec_data_at)
    rows = np.frombuffer(table, np.dtype([("offset", "<u8"), ("size", "<u4"), ("first", "<u4"),
                                          ("frames", "<u4"), ("crc", "<u4")]), n_chunks)
    entries = ChunkTable(rows["frames"], rows["size"], rows["crc"], rows["offset"].astype(np.int64))
    bad = np.flatnonzero((rows["first"] != entries.firsts) | (rows["frames"] == 0))
    if bad.size:
        i = int(bad[0])
        raise HeaderError(f"chunk {i}: starts at frame {int(rows['first'][i])}, expected {int(entries.firsts[i])}",
                          at + i * ENTRY.size)
    beyond = np.flatnonzero(entries.offsets + entries.sizes > file_size)
    if beyond.size:
        e = entries[int(beyond[0])]
        raise HeaderError(f"chunk {int(beyond[0])} (frames {e.first_frame}-{e.first_frame + e.n_frames - 1}) is "
                          f"truncated: it ends at byte {e.offset + e.size}, the file at {file_size}", e.offset)
    held = int(entries.frames.sum())
    if held != n_frames:
        raise HeaderError(f"the chunks hold {held} frames, the header says {n_frames}", at)
    return entries, codec_data_at
