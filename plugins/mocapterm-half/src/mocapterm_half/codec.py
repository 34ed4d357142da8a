"""The half codec: float16 tracks, with a guaranteed object-space error.

float16 keeps 11 significant bits: a quaternion component to about 2.4e-4, a position of
100 cm to about 0.03 cm. Whether that is good enough depends on the clip (long bone chains
amplify rotation error, a root far from the origin loses position bits), so the encoder
does not guess: for each chunk of frames it tries the narrow widths first, decodes them,
measures mocapterm's object-space (virtual vertex) error, and keeps the first choice within
``max_error``. Float64 is exact, so every chunk finds one. The declared bound is therefore
a promise, which is what mocapterm's conformance kit checks.

A chunk is two width bytes (rotations, then translations and scales: 2, 4 or 8 bytes a
value) followed by the rotations [n, J, 4], translations [n, J, 3] and, for a clip with
scales, scales [n, J, 3], little-endian. Each chunk decodes on its own (random access).
"""

from __future__ import annotations

import numpy as np

from mocapterm.codecs import ClipHeader, Codec, Encoded, Parameter
from mocapterm.codecs.base import check_frames, split_frames
from mocapterm.codecs.metrics import object_space_error
from mocapterm.errors import CodecError

_DTYPES = {2: np.dtype("<f2"), 4: np.dtype("<f4"), 8: np.dtype("<f8")}
# (rotation width, translation and scale width), smallest chunk first; the last is exact.
_CHOICES = ((2, 2), (2, 4), (4, 2), (4, 4), (8, 8))


class HalfCodec(Codec):
    name = "half"
    description = "float16 tracks where they meet max_error, float32 or float64 chunks where not"
    lossless = False
    parameters = {
        "max_error": Parameter(0.1, float, "largest object-space (virtual vertex) error, cm", minimum=0.0),
        "shell_distance": Parameter(0.0, float, "virtual vertex distance in cm (0: the file's, "
                                    "else 3 cm)", minimum=0.0),
        "chunk_frames": Parameter(64, int, "frames a chunk (the unit of random access)",
                                  minimum=1, maximum=1 << 16),
    }

    def max_error_cm(self, params: dict) -> float:
        """The bound the conformance kit checks decodes against."""
        return float(params["max_error"])

    def error_bound(self, params: dict) -> str:
        return f"object-space error <= {params['max_error']:g} cm"

    def encode(self, motion, params: dict) -> Encoded:
        params = self.resolve(params)
        header = ClipHeader.of(motion)
        shell = params["shell_distance"] or None
        chunks, frames = [], []
        for a, b in split_frames(motion.n_frames, params["chunk_frames"]):
            part = motion.slice(a, b)
            chunks.append(_narrowest(part, header, params["max_error"], shell))
            frames.append(b - a)
        return Encoded(b"", chunks, frames)

    def decode_chunks(self, header, params: dict, codec_data: bytes, chunks):
        j = header.skeleton.n_joints
        parts = [_unpack(data, n, j, header.has_scales, first) for first, n, data in chunks]
        if not parts:
            return np.zeros((0, j, 4)), np.zeros((0, j, 3)), (np.ones((0, j, 3)) if header.has_scales else None)
        rot = np.concatenate([p[0] for p in parts])
        trans = np.concatenate([p[1] for p in parts])
        scales = np.concatenate([p[2] for p in parts]) if header.has_scales else None
        return check_frames((rot, trans, scales), sum(n for _, n, _ in chunks), j, "half chunk")


def _narrowest(part, header: ClipHeader, max_error: float, shell) -> bytes:
    """The smallest encoding of a chunk whose decode is within max_error everywhere."""
    for widths in _CHOICES:
        data = _pack(part, widths)
        if widths == _CHOICES[-1]:
            return data
        try:
            decoded = header.motion(*_unpack(data, part.n_frames, part.n_joints, header.has_scales, 0))
        except CodecError:                  # float16 overflowed (inf): too narrow
            continue
        if object_space_error(part, decoded, shell).max(initial=0.0) <= max_error:
            return data
    raise AssertionError("unreachable: float64 is always within the bound")


def _pack(part, widths: tuple[int, int]) -> bytes:
    rw, tw = widths
    tracks = [(part.rotations, rw), (part.translations, tw)]
    if part.scales is not None:
        tracks.append((part.scales, tw))
    with np.errstate(all="ignore"):
        return bytes(widths) + b"".join(a.astype(_DTYPES[w]).tobytes() for a, w in tracks)


def _unpack(data: bytes, n: int, j: int, has_scales: bool, first: int):
    """(rotations, translations, scales or None) of one chunk; CodecError if it is damaged."""
    where = f"half: the chunk at frame {first}"
    if len(data) < 2 or data[0] not in _DTYPES or data[1] not in _DTYPES:
        raise CodecError(f"{where} does not start with two widths of 2, 4 or 8 bytes")
    rw, tw = data[0], data[1]
    sizes = [n * j * 4 * rw, n * j * 3 * tw] + ([n * j * 3 * tw] if has_scales else [])
    if len(data) != 2 + sum(sizes):
        raise CodecError(f"{where} holds {len(data)} bytes, expected {2 + sum(sizes)} "
                         f"for {n} frames of {j} joints")
    arrays, at = [], 2
    for size, width, comps in zip(sizes, (rw, tw, tw), (4, 3, 3)):
        arrays.append(np.frombuffer(data, _DTYPES[width], size // width, at).astype(np.float64).reshape(n, j, comps))
        at += size
    rot = arrays[0]
    norms = np.linalg.norm(rot, axis=-1, keepdims=True)
    if not all(np.isfinite(a).all() for a in arrays) or (norms < 0.5).any():
        raise CodecError(f"{where} holds values that are no motion (non-finite, or not rotations)")
    rot /= norms        # float16 components are not quite of unit length
    return rot, arrays[1], arrays[2] if has_scales else None
