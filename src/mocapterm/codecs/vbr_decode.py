"""The vbr decoder: clip data and chunks to rotations, translations and scales.

Two implementations give the same numbers bit for bit (tests compare them on every corpus
clip): the C accelerator ``mocapterm._vbr_speedups`` (one call parses the clip data and the
chunks and rebuilds the rows asked for) and numpy (the fallback when it is not built).
Before either allocates, every chunk's declared frames are checked against the codec's
chunk size and against the bits the chunk holds (``check_chunks``), so a file that claims
more frames than its bytes can code is refused in one line.
"""

from __future__ import annotations

import numpy as np

from ..errors import CodecError
from .vbr_clip import read_clip
from .vbr_stream import MAX_OFFSET, read_chunk
from .vbr_tracks import MAX_CODE, ROTATION, SCALE, TRANSLATION, rebuild_animated, rebuild_constant, step_of

try:
    from .._vbr_speedups import decode as _c_decode
except ImportError:  # not built: the numpy path
    _c_decode = None

# Every grid step a chunk may name (a track's code plus the chunk's offset), as both
# decoders use them.
STEPS = step_of(np.arange(MAX_CODE + MAX_OFFSET + 1))


def has_accelerator() -> bool:
    return _c_decode is not None


def check_chunks(chunks, chunk_frames: int) -> None:
    """Each chunk (first frame, frames, bytes) may hold at most ``chunk_frames`` frames (the
    clip's parameter, itself at most 2^16). The bound by the chunk's bits needs the clip's
    tracks: each decoder checks it (``_check_bits``) before it allocates."""
    for first, count, data in chunks:
        if count > chunk_frames:
            raise CodecError(f"the chunk at frame {first} declares {count} frames; this clip's "
                             f"chunks hold at most {chunk_frames}")


def decode(codec_data: bytes, n_joints: int, chunks, start: int = 0, stop: int | None = None,
           accelerated: bool = True):
    """Rows [start, stop) of the frames of consecutive chunks (first frame, frames, bytes),
    counted from the first chunk's first frame: rotations [N, J, 4], translations [N, J, 3],
    scales [N, J, 3] or None. ``accelerated=False`` forces the numpy decoder."""
    counts = [c[1] for c in chunks]
    total = sum(counts)
    stop = total if stop is None else min(stop, total)
    start = min(max(start, 0), stop)
    if accelerated and _c_decode is not None:
        return _decode_c(codec_data, n_joints, chunks, counts, start, stop)
    arrays = _decode_numpy(codec_data, n_joints, chunks)
    if (start, stop) == (0, total):
        return arrays
    return tuple(None if a is None else a[start:stop].copy() for a in arrays)


def _decode_c(codec_data, n_joints, chunks, counts, start, stop):
    try:
        rot, trans, scales = _c_decode(codec_data, n_joints, [c[2] for c in chunks], counts, STEPS, start, stop)
    except ValueError as exc:
        raise CodecError(str(exc)) from None
    shape = (stop - start, n_joints)
    return (np.frombuffer(rot, np.float64).reshape(shape + (4,)), np.frombuffer(trans, np.float64).reshape(shape + (3,)),
            None if scales is None else np.frombuffer(scales, np.float64).reshape(shape + (3,)))


def _decode_numpy(codec_data, n_joints, chunks):
    clip = read_clip(codec_data, n_joints)
    anim = clip["animated"]
    for first, count, data in chunks:                # before anything is allocated
        _check_bits(first, count, data, len(anim))
    n = sum(c[1] for c in chunks)
    rot = np.zeros((n, n_joints, 4))
    rot[..., 0] = 1.0
    trans = np.zeros((n, n_joints, 3))
    scales = np.ones((n, n_joints, 3)) if clip["has_scales"] else None
    arrays = {ROTATION: rot, TRANSLATION: trans, SCALE: scales}
    for kind, joint, code, value in clip["constants"]:
        arrays[kind][:, joint] = rebuild_constant(kind, value, float(step_of(code)))
    at = 0
    for first, count, data in chunks:
        offsets, idx = read_chunk(data, len(anim), count, clip["version"])
        _fill_animated(arrays, anim, offsets, idx, slice(at, at + count))
        at += count
    return rot, trans, scales


def _check_bits(first: int, count: int, data: bytes, n_animated: int) -> None:
    """A chunk's Rice codes past each track's (at most two) heads hold a 1 bit each."""
    if n_animated and count > 2 and 3 * n_animated * (count - 2) > 8 * len(data):
        raise CodecError(f"a chunk of {len(data)} bytes cannot hold {count} frames of "
                         f"{n_animated} animated tracks")


def _fill_animated(arrays, anim, offsets, idx, rows):
    """Decoded samples of every animated track of one chunk, a track kind at a time."""
    for kind in (ROTATION, TRANSLATION, SCALE):
        sel = [i for i, a in enumerate(anim) if a[0] == kind]
        if not sel:
            continue
        joints = np.array([anim[i][1] for i in sel])
        steps = STEPS[np.array([anim[i][2] for i in sel]) + offsets[sel]]
        refs = np.array([anim[i][3] for i in sel]) if kind == ROTATION else None
        values = rebuild_animated(kind, idx[sel], steps, refs)          # [T, L, C]
        arrays[kind][rows, joints] = np.moveaxis(values, 0, 1)
