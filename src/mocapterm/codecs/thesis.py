"""thesis: the thesis' method. Every 4th frame is kept (two levels of halving) and the frames
between are rebuilt with Squad over the kept quaternions (the thesis' intermediate
quaternions, ``quat.squad_intermediates``) and, for positions, the matching cubic spline
(Catmull-Rom: the tangent at a key is the slope between its neighbours). The kept floats are
then quantized to 16 bits by the thesis' Algorithm 3.1, n = int(x * 32768) + 32768 masked to
16 bits, for x in [-1, 1):
- rotations: each key's rotation vector (axis times angle, angle <= pi) divided by pi, so
  three values in [-1, 1] a joint with an even error everywhere (rebuilding w from the x,
  y, z of a quaternion loses degrees where w is near 0);
- positions (joints whose translation is animated) and scales: mapped to [-1, 1) through
  each track's own range (min and max, stored as float32): the extension for positions.
Other joints keep their skeleton offset. Against the file's float32 channel data (3 Euler
angles a joint, 3 positions a translated joint) that is 4:1 in time and 2:1 in bits: 8:1.

Chunks of ``chunk_keys`` keys decode alone: each holds its first frame's key up to the next
chunk's first key (one key repeated a chunk), and Squad runs inside the chunk.
"""

from __future__ import annotations

import numpy as np

from ..core import quat
from ..errors import CodecError
from ..plugins import hookimpl
from .base import Codec, Encoded, Parameter, check_frames, split_frames
from .bitstream import BitReader, BitWriter

STRIDE = 4
_SCALE = 32768


def quantize16(x: np.ndarray) -> np.ndarray:
    """The thesis' Algorithm 3.1 (int() truncates toward zero), for x in [-1, 1)."""
    x = np.clip(np.asarray(x, dtype=np.float64), -1.0, 1.0 - 1.0 / _SCALE)
    n = np.trunc(x * _SCALE).astype(np.int64) + _SCALE
    return (n & 0xFFFF).astype(np.uint16)


def dequantize16(n: np.ndarray) -> np.ndarray:
    return (np.asarray(n, dtype=np.float64) - _SCALE) / _SCALE


def key_frames(start: int, stop: int, n_frames: int) -> np.ndarray:
    """Kept frames of the chunk [start, stop): every 4th, then the frame that closes the
    chunk (the next chunk's first, or the clip's last) so every frame lies between keys."""
    keys = np.arange(start, stop, STRIDE)
    end = min(stop, n_frames - 1)
    return keys if keys[-1] == end else np.append(keys, end)


def catmull_rom(keys: np.ndarray, key_times: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Cubic Hermite spline through keys [K, ...] with Catmull-Rom tangents, at times [N]."""
    if keys.shape[0] == 1:
        return np.broadcast_to(keys[0], (times.shape[0],) + keys.shape[1:]).copy()
    t = key_times.astype(np.float64)
    tangents = np.empty_like(keys)
    tangents[1:-1] = (keys[2:] - keys[:-2]) / (t[2:] - t[:-2]).reshape((-1,) + (1,) * (keys.ndim - 1))
    tangents[0] = (keys[1] - keys[0]) / (t[1] - t[0])
    tangents[-1] = (keys[-1] - keys[-2]) / (t[-1] - t[-2])
    seg = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 2)
    h = (t[seg + 1] - t[seg]).reshape((-1,) + (1,) * (keys.ndim - 1))
    u = ((times - t[seg]) / (t[seg + 1] - t[seg])).reshape(h.shape)
    u2, u3 = u * u, u * u * u
    return ((2 * u3 - 3 * u2 + 1) * keys[seg] + (u3 - 2 * u2 + u) * h * tangents[seg]
            + (-2 * u3 + 3 * u2) * keys[seg + 1] + (u3 - u2) * h * tangents[seg + 1])


class ThesisCodec(Codec):
    name = "thesis"
    description = "the thesis: every 4th frame, Squad and Catmull-Rom in between, 16-bit quantization"
    parameters = {
        "chunk_keys": Parameter(256, int, "kept frames a chunk (the unit of random access)",
                                minimum=1, maximum=1 << 16),
    }

    def error_bound(self, params: dict) -> str:
        return "none declared (reported by the metric)"

    @staticmethod
    def _vector_joints(header_or_motion) -> np.ndarray:
        channels = header_or_motion.channels
        return np.array([any(c.endswith("position") for c in ch) for ch in channels], bool)

    def encode(self, motion, params: dict) -> Encoded:
        params = self.resolve(params)
        moving = np.flatnonzero(self._vector_joints(motion))
        tracks = [motion.translations[:, moving]]
        if motion.scales is not None:
            tracks.append(motion.scales)
        vectors = np.concatenate(tracks, axis=1) if motion.n_frames else np.zeros((0, 0, 3))
        lo = vectors.min(axis=0).astype(np.float32) if motion.n_frames else np.zeros((0, 3), np.float32)
        hi = vectors.max(axis=0).astype(np.float32) if motion.n_frames else np.zeros((0, 3), np.float32)
        rot = motion.rotations * np.where(motion.rotations[..., :1] < 0, -1.0, 1.0)
        span = np.where(hi > lo, hi.astype(np.float64) - lo, 1.0)
        unit = 2.0 * (vectors - lo) / span - 1.0
        chunks, frames = [], []
        for a, b in split_frames(motion.n_frames, STRIDE * params["chunk_keys"]):
            k = key_frames(a, b, motion.n_frames)
            w = BitWriter()
            w.fixed(quantize16(2.0 * quat.log(rot[k]) / np.pi), 16)
            w.fixed(quantize16(unit[k]), 16)
            chunks.append(w.getvalue())
            frames.append(b - a)
        codec_data = np.concatenate([lo.ravel(), hi.ravel()]).astype("<f4").tobytes()
        return Encoded(codec_data, chunks, frames)

    def decode_chunks(self, header, params, codec_data: bytes, chunks):
        j = header.skeleton.n_joints
        moving = np.flatnonzero(self._vector_joints(header))
        n_vec = moving.size + (j if header.has_scales else 0)
        if len(codec_data) != n_vec * 6 * 4:
            raise CodecError(f"thesis data holds {len(codec_data)} bytes, expected {n_vec * 24}")
        ranges = np.frombuffer(codec_data, "<f4").astype(np.float64).reshape(2, n_vec, 3)
        lo, hi = ranges
        span = np.where(hi > lo, hi - lo, 0.0)
        out_rot, out_vec = [], []
        for first, count, data in chunks:
            _check_declared(first, count, data, header.n_frames, (j + n_vec) * 3, self.resolve(params))
            k = key_frames(first, first + count, header.n_frames)
            r = BitReader(data)
            keys_q = quat.exp(dequantize16(r.fixed(len(k) * j * 3, 16)).reshape(len(k), j, 3) * (np.pi / 2.0))
            keys_v = lo + (dequantize16(r.fixed(len(k) * n_vec * 3, 16)).reshape(len(k), n_vec, 3) + 1.0) / 2.0 * span
            times = np.arange(first, first + count, dtype=np.float64)
            out_rot.append(quat.squad_interpolate(keys_q, k.astype(np.float64), times))
            out_vec.append(catmull_rom(keys_v, k, times))
        n = sum(c[1] for c in chunks)
        rot = np.concatenate(out_rot) if out_rot else np.zeros((0, j, 4))
        vec = np.concatenate(out_vec) if out_vec else np.zeros((0, n_vec, 3))
        trans = np.broadcast_to(header.skeleton.offsets, (n, j, 3)).copy()
        trans[:, moving] = vec[:, :moving.size]
        scales = vec[:, moving.size:] if header.has_scales else None
        return check_frames((rot, trans, scales), n, j, "thesis chunk")


def _check_declared(first: int, count: int, data: bytes, n_frames: int, values_a_key: int, params: dict) -> None:
    """A chunk's declared frames against what it may hold, before anything is allocated: at
    most the chunk_keys it was written with (times the stride), inside the clip, and 16 bits a
    kept value within its bytes."""
    most = STRIDE * params["chunk_keys"]
    if not 0 < count <= most or first + count > n_frames:
        raise CodecError(f"thesis chunk declares {count} frames from frame {first}; a chunk holds 1 to "
                         f"{most} frames of the clip's {n_frames}")
    keys = -(-count // STRIDE) + 1
    if (keys - 1) * values_a_key * 16 > 8 * len(data):
        raise CodecError(f"thesis chunk declares {count} frames, more than its {len(data)} bytes can hold")


def channel_bytes(motion) -> int:
    """The file's own float32 channel data: frames x channels x 4 bytes."""
    return motion.n_frames * motion.n_channels * 4


@hookimpl
def register_codecs(register):
    register(ThesisCodec())
