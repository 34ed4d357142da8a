"""The .mcz container: a compressed clip with its skeleton, in chunks of frames that can be
read alone. The byte layout is documented in docs/container.md.

Version 2 (written now): a 20-byte preamble, a binary header (``mcz_header``) compressed
with zlib and a preset dictionary of common skeletons (``mcz_dictionary``), then the codec's
clip data and its chunks back to back. Version 1 files (JSON header, ``mcz_v1``) still read.

Reading validates every declared size against the file's length before allocating (the
header is inflated with a bound equal to the size it declares), checks the CRC-32 of the
header and of each chunk it decodes, and names the damaged part in a FormatError (file and
byte offset). Only the preamble and header are read at open; chunks are read from the file
when decoded, so memory follows the chunks asked for, not the file. Writing goes through
``atomic_output``: a failed write leaves no partial file. ``McZFile.read_frames(start,
stop)`` decodes only the chunks that hold those frames. The module also registers the
"mcz" format, so ``load``/``save``/``convert`` read and write .mcz files like any other
(writing compresses with the default codec).
"""

from __future__ import annotations

import hashlib
import os
import struct
import zlib
from pathlib import Path

import numpy as np

from ..core.motion import Motion
from ..errors import CodecError, FormatError, MocaptermError, UsageError, cannot_read
from ..formats.base import FormatPlugin
from ..info import ClipInfo
from ..plugins import hookimpl
from .base import ClipHeader, Encoded
from .mcz_binary import HeaderError
from .mcz_dictionary import DICTIONARY_ID, dictionary
from .mcz_header import ChunkTable, Header, read_header, write_header
from .mcz_v1 import read_v1

MAGIC = b"MCZ\x00"
VERSION = 2
READABLE_VERSIONS = (1, 2)
DEFAULT_CODEC = "vbr"
_PREAMBLE = struct.Struct("<4sHBBIII")   # magic, version, dictionary, flags, stored, raw, crc
MAX_HEADER_BYTES = 16 << 20
MAX_INFLATE_RATIO = 1032                 # deflate's largest expansion (258 bytes from 2 bits)
MAX_JOINT_FRAMES = 100_000_000           # joint-frames a clip may declare
MAX_CHUNK_JOINT_FRAMES = 1 << 19         # joint-frames a chunk may hold (its decode's memory)


def _crc(data: bytes) -> int:
    return zlib.crc32(data) & 0xFFFFFFFF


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


# --- writing ------------------------------------------------------------------------------

def _first_frame(motion: Motion | None):
    if motion is None or motion.n_frames == 0:
        return None
    return (motion.rotations[0], motion.translations[0],
            None if motion.scales is None else motion.scales[0])


def derived_offsets(header: ClipHeader, codec_name: str, params: dict, encoded: Encoded,
                    motion: Motion | None) -> np.ndarray:
    """[J] joints whose offset the header takes from the decoded first frame: their channels
    animate the position, their offset is their first frame's translation, and the codec
    rebuilds that translation without being told the offset (checked by decoding chunk 0
    with those offsets unknown)."""
    sk = header.skeleton
    first = _first_frame(motion)
    if first is None or not encoded.chunks:
        return np.zeros(sk.n_joints, bool)
    positioned = np.array([any(c.endswith("position") for c in ch) for ch in header.channels], bool)
    same = np.all(sk.offsets.view(np.uint64) == np.asarray(first[1], np.float64).view(np.uint64), axis=1)
    candidate = positioned & same
    if not candidate.any():
        return candidate
    from . import get_codec
    probe = ClipHeader(sk.copy(), header.fps, header.n_frames, header.channels, header.name, header.has_scales)
    probe.skeleton.offsets[candidate] = np.nan
    try:
        _rot, trans, _scales = get_codec(codec_name).decode_chunks(
            probe, params, encoded.codec_data, [(0, encoded.chunk_frames[0], encoded.chunks[0])])
    except (CodecError, ValueError, IndexError):
        return np.zeros(sk.n_joints, bool)
    return candidate & np.isfinite(trans[0]).all(axis=1)


def header_bytes(header: ClipHeader, codec: str, params: dict, encoded: Encoded,
                 source: dict | None = None, motion: Motion | None = None) -> bytes:
    """The header of a .mcz file before compression (``motion``: the clip encoded, so values
    its first frame carries are not stored twice)."""
    chunks = ChunkTable(encoded.chunk_frames, [len(c) for c in encoded.chunks], [_crc(c) for c in encoded.chunks])
    derived = derived_offsets(header, codec, params, encoded, motion)
    return write_header(header, codec, params, source or {},
                        (len(encoded.codec_data), _crc(encoded.codec_data)), chunks, derived, _first_frame(motion))


def pack(header: ClipHeader, codec: str, params: dict, encoded: Encoded, source: dict | None = None,
         motion: Motion | None = None) -> bytes:
    """The bytes of a .mcz file. Pass the encoded ``motion`` too: without it the offsets
    and bind pose are stored even where the first frame carries them."""
    for n in encoded.chunk_frames:
        if n * header.skeleton.n_joints > MAX_CHUNK_JOINT_FRAMES:
            raise UsageError(f"a chunk of {n} frames of {header.skeleton.n_joints} joints is more than "
                             f"{MAX_CHUNK_JOINT_FRAMES} joint-frames a chunk may hold; use smaller chunks")
    raw = header_bytes(header, codec, params, encoded, source, motion)
    return b"".join([preamble_and_header(raw), encoded.codec_data, *encoded.chunks])


def preamble_and_header(raw: bytes) -> bytes:
    """The preamble and the compressed header of a file whose header is ``raw``."""
    packer = zlib.compressobj(9, zlib.DEFLATED, 15, 9, zlib.Z_DEFAULT_STRATEGY, zdict=dictionary(DICTIONARY_ID))
    stored = packer.compress(raw) + packer.flush()
    return _PREAMBLE.pack(MAGIC, VERSION, DICTIONARY_ID, 0, len(stored), len(raw), _crc(stored)) + stored


def compress(motion: Motion, codec_name: str = DEFAULT_CODEC, params: dict | None = None) -> tuple[bytes, Encoded]:
    """A motion compressed with a codec: the .mcz bytes and the encoded clip."""
    from . import get_codec
    codec = get_codec(codec_name)
    params = codec.resolve(params)
    encoded = codec.encode(motion, params)
    return pack(ClipHeader.of(motion), codec.name, params, encoded, source_info(motion), motion), encoded


def write(path, motion: Motion, codec_name: str = DEFAULT_CODEC, params: dict | None = None) -> Encoded:
    """Compress a motion into a .mcz file (atomically); returns the encoded clip."""
    from ..io import atomic_output
    data, encoded = compress(motion, codec_name, params)
    with atomic_output(path) as tmp:
        Path(tmp).write_bytes(data)
    return encoded


# --- reading ------------------------------------------------------------------------------

class McZFile:
    """An opened .mcz file: preamble, header and chunk layout validated against the file's
    length; chunks read from the file and decoded on demand."""

    def __init__(self, path):
        self.path = os.fspath(path)
        try:
            self.size = os.path.getsize(self.path)
            with open(self.path, "rb") as f:
                head = f.read(_PREAMBLE.size)
        except OSError as exc:
            raise cannot_read(self.path, exc) from None
        self._first = None                       # chunk 0's arrays, once decoded
        try:
            self._parse(head)
        except HeaderError as exc:
            raise self._err(str(exc), exc.offset) from None

    def _err(self, message: str, offset: int) -> FormatError:
        return FormatError(self.path, message, offset=offset)

    def read_bytes(self, offset: int, size: int) -> bytes:
        """``size`` bytes of the file from ``offset`` (the layout already checked they exist)."""
        try:
            with open(self.path, "rb") as f:
                f.seek(offset)
                data = f.read(size)
        except OSError as exc:
            raise cannot_read(self.path, exc, offset=offset) from None
        if len(data) != size:
            raise self._err(f"truncated: {size} bytes expected here, the file has {len(data)}", offset)
        return data

    def _parse(self, head: bytes) -> None:
        if len(head) < 8:
            raise HeaderError(f"truncated: {len(head)} bytes, shorter than the preamble", 0)
        magic, version = struct.unpack_from("<4sH", head)
        if magic != MAGIC:
            raise HeaderError(f"not a .mcz file: magic {magic!r}, expected {MAGIC!r}", 0)
        if version not in READABLE_VERSIONS:
            raise HeaderError(f".mcz version {version}, this build reads versions "
                              f"{', '.join(map(str, READABLE_VERSIONS))}", 4)
        self.version = version
        if version == 1:
            if self.size < 16:
                raise HeaderError(f"truncated: {self.size} bytes, shorter than the 16-byte preamble", 0)
            self.header, self.entries, self.codec_data_at = read_v1(self.read_bytes, self.size)
        else:
            self.header, self.codec_data_at = self._header_v2(head)
            self.entries = self._layout_v2()
        self._check_sizes()
        self.codec_data = self.read_bytes(self.codec_data_at, self.header.codec_data_size)
        if _crc(self.codec_data) != self.header.codec_data_crc:
            raise HeaderError("the codec data is damaged (checksum mismatch)", self.codec_data_at)
        if not self.header.needs_first_frame:
            self.header.complete(None, None, None)

    def _header_v2(self, head: bytes) -> tuple[Header, int]:
        if len(head) < _PREAMBLE.size:
            raise HeaderError(f"truncated: {len(head)} bytes, shorter than the {_PREAMBLE.size}-byte preamble", 0)
        _magic, _version, dict_id, _flags, stored, raw, crc = _PREAMBLE.unpack(head)
        at = _PREAMBLE.size
        if stored > self.size - at:
            raise HeaderError(f"truncated: the header declares {stored} bytes, the file has {self.size - at} "
                              "after the preamble", 8)
        if raw > min(MAX_HEADER_BYTES, MAX_INFLATE_RATIO * stored + 64):
            raise HeaderError(f"the header declares {raw} bytes inflated from {stored}: more than "
                              "zlib can give or a header may hold", 12)
        data = self.read_bytes(at, stored)
        if _crc(data) != crc:
            raise HeaderError("the header is damaged (checksum mismatch)", at)
        try:
            inflate = zlib.decompressobj(zdict=dictionary(dict_id))
            text = inflate.decompress(data, raw)
            if len(text) != raw or not inflate.eof or inflate.unconsumed_tail:
                raise HeaderError(f"the header inflates to more or fewer than the {raw} bytes it declares", at)
        except (zlib.error, KeyError) as exc:
            raise HeaderError(f"the header does not inflate: {exc}", at) from None
        try:
            return read_header(text), at + stored
        except HeaderError as exc:
            raise HeaderError(f"the header is not valid (byte {exc.offset} inflated): {exc}", at) from None

    def _layout_v2(self) -> ChunkTable:
        h = self.header
        end = self.codec_data_at + h.codec_data_size + int(h.chunks.sizes.sum())
        if end != self.size:
            what = "truncated" if end > self.size else "trailing bytes"
            raise HeaderError(f"{what}: the header declares {end} bytes of file, the file has {self.size}",
                              min(end, self.size))
        if np.any(h.chunks.frames == 0):
            raise HeaderError(f"chunk {int(np.argmax(h.chunks.frames == 0))} declares no frames", _PREAMBLE.size)
        return h.chunks.placed(self.codec_data_at + h.codec_data_size)

    def _check_sizes(self) -> None:
        """Declared frames against the limits: the clip's and each chunk's joint-frames."""
        clip = self.clip
        j = max(clip.skeleton.n_joints, 1)
        if clip.n_frames * j > MAX_JOINT_FRAMES:
            raise HeaderError(f"{clip.n_frames} frames of {j} joints is more than a clip may hold", _PREAMBLE.size)
        held = int(self.entries.frames.sum())
        if held != clip.n_frames:
            raise HeaderError(f"the chunks hold {held} frames, the header says {clip.n_frames}", _PREAMBLE.size)
        big = np.flatnonzero(self.entries.frames * j > MAX_CHUNK_JOINT_FRAMES)
        if big.size:
            e = self.entries[int(big[0])]
            raise HeaderError(f"chunk {int(big[0])} declares {e.n_frames} frames of {j} joints, more than the "
                              f"{MAX_CHUNK_JOINT_FRAMES} joint-frames a chunk may hold", e.offset)

    # --- decoding ---------------------------------------------------------------------------
    @property
    def clip(self) -> ClipHeader:
        return self.header.clip

    @property
    def n_frames(self) -> int:
        return self.clip.n_frames

    def codec(self):
        from . import get_codec
        return get_codec(self.header.codec)

    def chunk_bytes(self, i: int) -> bytes:
        e = self.entries[i]
        data = self.read_bytes(e.offset, e.size)
        if _crc(data) != e.crc32:
            raise self._err(f"chunk {i} (frames {e.first_frame}-{e.first_frame + e.n_frames - 1}) is "
                            "damaged (checksum mismatch)", e.offset)
        return data

    def chunks_of(self, start: int, stop: int) -> list[int]:
        """The chunks that hold frames [start, stop)."""
        firsts = self.entries.firsts
        a = int(np.searchsorted(firsts, start, side="right")) - 1
        b = int(np.searchsorted(firsts, stop, side="left"))
        return list(range(max(a, 0), b))

    def decode_chunks(self, ids: list[int]):
        """(rotations, translations, scales) of consecutive chunks ``ids``."""
        if list(ids) == [0] and self._first is not None:       # decoded once for the header
            return tuple(None if a is None else a.copy() for a in self._first)
        parts = [(self.entries[i].first_frame, self.entries[i].n_frames, self.chunk_bytes(i)) for i in ids]
        try:
            return self.codec().decode_chunks(self.clip, self.header.params, self.codec_data, parts)
        except CodecError as exc:
            raise self._err(f"chunks {ids[0]}-{ids[-1]} cannot be decoded: {exc}", self.entries[ids[0]].offset) from None

    def _complete(self) -> None:
        """Offsets and bind pose the header takes from the first frame, once."""
        if not self.header.needs_first_frame:
            return
        self._first = rot, trans, scales = self.decode_chunks([0])
        self.header.complete(rot[0], trans[0], None if scales is None else scales[0])

    def read_frames(self, start: int = 0, stop: int | None = None) -> Motion:
        """Frames [start, stop) decoded from the chunks that hold them alone."""
        stop = self.n_frames if stop is None else min(stop, self.n_frames)
        start = max(0, start)
        if stop <= start:
            raise MocaptermError(f"{self.path}: no frames in [{start}, {stop}) (the clip has {self.n_frames})")
        self._complete()
        ids = self.chunks_of(start, stop)
        arrays = self.decode_chunks(ids)
        first = self.entries[ids[0]].first_frame
        rows = slice(start - first, stop - first)
        rot, trans, scales = (None if a is None else a[rows] for a in arrays)
        return self.clip.motion(rot, trans, scales, first_frame=start)

    # --- a source of frames on demand (what render.Scene.from_frames takes) -----------------
    @property
    def skeleton(self):
        """The clip's skeleton, its offsets complete (chunk 0 decoded where they need it)."""
        self._complete()
        return self.clip.skeleton

    @property
    def fps(self) -> float:
        return self.clip.fps

    @property
    def name(self) -> str:
        return self.clip.name

    @property
    def channels(self) -> list[tuple[str, ...]]:
        return self.clip.channels

    @property
    def chunk_starts(self) -> np.ndarray:
        """The first frame of each chunk: the unit a decode costs."""
        return self.entries.firsts

    def read_all(self) -> Motion:
        if self.n_frames == 0:
            j = self.clip.skeleton.n_joints
            return self.clip.motion(np.zeros((0, j, 4)), np.zeros((0, j, 3)),
                                    np.zeros((0, j, 3)) if self.clip.has_scales else None)
        m = self.read_frames(0, self.n_frames)
        m.meta.pop("first_frame", None)
        m.meta["mcz_codec"] = self.header.codec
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
        sk = f.skeleton
        return ClipInfo("mcz", "skeleton", f.n_frames, f.clip.fps, sk.units, sk.rest_height(),
                        sk.up_axis, os.fspath(path), f.size, sk.n_joints, list(sk.names),
                        sum(len(c) for c in f.clip.channels), sk.signature())

    def write(self, data, path, codec: str = DEFAULT_CODEC, **params) -> None:
        Path(path).write_bytes(compress(data, codec, params)[0])

    def open_frames(self, path) -> McZFile:
        """The file as a source of frames decoded on demand (for players: no whole-clip
        decode before the first frame)."""
        return McZFile(path)


@hookimpl
def register_formats(register):
    register(McZFormat())
