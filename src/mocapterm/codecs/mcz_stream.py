"""Decompressing a .mcz file chunk by chunk, so memory stays flat whatever the clip's length.

BVH is written as it is decoded: the hierarchy and ``MOTION`` lines, then the frame lines
of each run of chunks, into a temporary file renamed into place at the end (a failure
leaves no partial file). Euler angles are unwrapped across runs exactly as a whole-clip
write unwraps them: each run is converted with the previous run's last frame in front, and
shifted onto that frame's written angles. Other formats are written from the whole decoded
clip (their writers take a Motion).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.motion import Motion
from .container import McZFile

STREAMED_FORMATS = ("bvh",)
RUN_FRAMES = 2048            # frames decoded and written at a time (about 2 MB for 44 joints)


def decompress(f: McZFile, output, format_name: str | None = None, start: int = 0,
               stop: int | None = None, inputs=()) -> tuple[str, int]:
    """Write frames [start, stop) of ``f`` to ``output`` (the format from its name unless
    given; never over one of ``inputs``); returns the format's name and the frames written."""
    from .. import io
    stop = f.n_frames if stop is None else min(stop, f.n_frames)
    fmt = _writer(output, format_name)
    if fmt.name in STREAMED_FORMATS and stop > start:
        with io.atomic_output(output, inputs) as tmp:
            write_bvh_stream(f, tmp, max(start, 0), stop)
        return fmt.name, stop - max(start, 0)
    motion = f.read_all() if (start, stop) == (0, f.n_frames) else f.read_frames(start, stop)
    return io.save(motion, output, fmt, inputs=inputs).name, motion.n_frames


def _writer(output, format_name):
    from .. import io
    from ..errors import UsageError
    if format_name:
        return io.format_named(format_name)
    writers = [w for w in io.formats_for_extension(output) if w.can_write]
    if not writers:
        raise UsageError(f"{output}: no format writes files named like this; pass a format with --to")
    return writers[0]


def runs(f: McZFile, start: int, stop: int, run_frames: int | None = None) -> list[tuple[int, int]]:
    """[a, b) ranges covering [start, stop) on chunk boundaries, about run_frames (default
    RUN_FRAMES) each."""
    run_frames = run_frames or RUN_FRAMES
    ids = f.chunks_of(start, stop)
    out, a = [], start
    for i in ids:
        e = f.entries[i]
        end = min(e.first_frame + e.n_frames, stop)
        if end - a >= run_frames or end == stop:
            out.append((a, end))
            a = end
    return out


def write_bvh_stream(f: McZFile, path, start: int, stop: int, precision: int = 6) -> None:
    """Frames [start, stop) of ``f`` as a BVH file at ``path`` (written in place: the
    caller gives a temporary path)."""
    from ..formats.bvh import channel_values, dfs_order, write_bvh
    sk = f.skeleton
    j = sk.n_joints
    empty = f.clip.motion(np.zeros((0, j, 4)), np.zeros((0, j, 3)),
                          np.zeros((0, j, 3)) if f.clip.has_scales else None)
    write_bvh(empty, path, precision)
    text = Path(path).read_text(encoding="utf-8")
    head, sep, tail = text.rpartition("Frames: 0\n")
    order = dfs_order(sk.parents)
    fnum = f"%.{int(precision)}f"
    previous = None                          # (the last frame's Motion, its written values)
    with open(path, "w", encoding="utf-8", newline="\n") as out:
        out.write(head + f"Frames: {stop - start}\n" + tail)
        for a, b in runs(f, start, stop):
            part = f.read_frames(a, b)
            values, previous = _continued_values(part, previous, order, channel_values)
            if values.shape[1]:
                values = np.where(np.abs(values) < 0.5 * 10.0 ** -precision, 0.0, values)  # no "-0.000000"
                row = " ".join([fnum] * values.shape[1])
                out.write(("\n".join([row] * values.shape[0]) + "\n") % tuple(values.ravel()))


def _continued_values(part: Motion, previous, order, channel_values):
    """The channel values of ``part``, its angles unwrapped onward from the previous run's
    last frame; returns them and the state for the next run."""
    if previous is None:
        values = channel_values(part, order)
    else:
        last, last_values = previous
        joined = Motion.concatenate([last, part])
        joined_values = channel_values(joined, order)
        values = joined_values[1:] + (last_values - joined_values[0])
    last = part.slice(part.n_frames - 1, part.n_frames)
    return values, (last, values[-1])
