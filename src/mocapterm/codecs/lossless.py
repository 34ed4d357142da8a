"""lossless: float32 tracks and a general-purpose compressor, bit-exact after decode.

The baseline every report shows. Each chunk holds rotations (w, x, y, z), translations and,
where the motion has them, scales as float32; the bit patterns are differenced along time
(as unsigned 32-bit integers, wrapping), their bytes split into four planes, and the planes
compressed with lzma (or zlib). Decoding undoes the steps exactly, so a decode gives back
the float32 values bit for bit (the motion's float64 values rounded once to float32).
"""

from __future__ import annotations

import lzma
import zlib

import numpy as np

from ..errors import CodecError
from ..plugins import hookimpl
from .base import Codec, Encoded, Parameter, check_frames, split_frames

_LZMA_FILTERS = [{"id": lzma.FILTER_LZMA2, "preset": 9}]
MAX_CHUNK_BYTES = 1 << 28
ZLIB_MAX_RATIO = 1032          # deflate's largest expansion: 258 bytes from 2 bits


def _compress(raw: bytes, method: str) -> bytes:
    if method == "zlib":
        return zlib.compress(raw, 9)
    return lzma.compress(raw, format=lzma.FORMAT_RAW, filters=_LZMA_FILTERS)


def _decompress(data: bytes, method: str, expected: int) -> bytes:
    try:
        if method == "zlib":
            d = zlib.decompressobj()
            raw = d.decompress(data, expected + 1)
        else:
            d = lzma.LZMADecompressor(format=lzma.FORMAT_RAW, filters=_LZMA_FILTERS)
            raw = d.decompress(data, max_length=expected + 1)
    except (zlib.error, lzma.LZMAError) as exc:
        raise CodecError(f"lossless chunk does not decompress: {exc}") from None
    if len(raw) != expected:
        raise CodecError(f"lossless chunk holds {len(raw)} bytes, expected {expected}")
    if not d.eof:   # all the bytes, but the stream's end (and, for zlib, its checksum) is cut off
        raise CodecError("lossless chunk is truncated: the compressed stream does not end")
    return raw


def _check_declared(n: int, cols: int, data: bytes, params: dict) -> None:
    """A chunk's declared frames against what it may hold, before anything is inflated: at
    most the chunk_frames it was written with, at most MAX_CHUNK_BYTES of float32, and (zlib)
    at most what deflate can expand its bytes to."""
    expected = n * cols * 4
    if n > params["chunk_frames"]:
        raise CodecError(f"lossless chunk declares {n} frames, more than the {params['chunk_frames']} "
                         "frames a chunk was written with")
    if expected > MAX_CHUNK_BYTES:
        raise CodecError(f"lossless chunk of {n} frames ({expected} bytes) is larger than a chunk may be")
    if params["compressor"] == "zlib" and expected > ZLIB_MAX_RATIO * len(data) + 64:
        raise CodecError(f"lossless chunk declares {expected} bytes, more than its {len(data)} "
                         "compressed bytes can hold")


def _columns(n_joints: int, has_scales: bool) -> int:
    return n_joints * (10 if has_scales else 7)


def _pack_frames(rot, trans, scales) -> np.ndarray:
    """[L, J*C] float32 bit patterns as uint32, one column per joint channel."""
    parts = [rot, trans] + ([scales] if scales is not None else [])
    flat = np.concatenate([p.reshape(p.shape[0], -1) for p in parts], axis=1)
    return flat.astype(np.float32).view(np.uint32)


class LosslessCodec(Codec):
    name = "lossless"
    description = "float32 tracks, time-differenced and byte-split, then lzma or zlib (bit-exact)"
    lossless = True
    parameters = {
        "compressor": Parameter("lzma", str, "general-purpose compressor", choices=("lzma", "zlib")),
        "chunk_frames": Parameter(512, int, "frames a chunk (the unit of random access)",
                                  minimum=1, maximum=1 << 20),
    }

    def error_bound(self, params: dict) -> str:
        return "bit-exact float32"

    def encode(self, motion, params: dict) -> Encoded:
        params = self.resolve(params)
        bits = _pack_frames(motion.rotations, motion.translations, motion.scales)
        chunks, frames = [], []
        for a, b in split_frames(motion.n_frames, params["chunk_frames"]):
            block = bits[a:b]
            delta = np.diff(block, axis=0, prepend=np.zeros((1, block.shape[1]), np.uint32))
            planes = delta.view(np.uint8).reshape(delta.shape + (4,)).transpose(2, 1, 0)
            chunks.append(_compress(np.ascontiguousarray(planes).tobytes(), params["compressor"]))
            frames.append(b - a)
        return Encoded(b"", chunks, frames)

    def decode_chunks(self, header, params, codec_data: bytes, chunks):
        params = self.resolve(params)
        j = header.skeleton.n_joints
        cols = _columns(j, header.has_scales)
        for first, n, data in chunks:
            _check_declared(n, cols, data, params)
        values = np.empty((sum(c[1] for c in chunks), cols))
        at = 0
        for first, n, data in chunks:       # each chunk straight into the output: no copies
            raw = _decompress(data, params["compressor"], n * cols * 4)
            planes = np.frombuffer(raw, np.uint8).reshape(4, cols, n)
            delta = np.ascontiguousarray(planes.transpose(2, 1, 0)).view(np.uint32)[..., 0]
            values[at:at + n] = np.cumsum(delta, axis=0, dtype=np.uint32).view(np.float32)
            at += n
        n = values.shape[0]
        rot = values[:, :4 * j].reshape(n, j, 4)
        trans = values[:, 4 * j:7 * j].reshape(n, j, 3)
        scales = values[:, 7 * j:].reshape(n, j, 3) if header.has_scales else None
        return check_frames((rot, trans, scales), n, j, "lossless chunk")


@hookimpl
def register_codecs(register):
    register(LosslessCodec())
