"""What a file may make a reader believe or allocate: the rates and sizes a header declares
are checked here, in the same way by a full read and by the metadata-only ``read_info``
(so the two agree on which files they refuse).

- A frame rate is a finite number from MIN_FPS to MAX_FPS (a frame time of 1e-320 s would
  give an infinite rate; a DataRate of 1e-320 a clip longer than the universe).
- A reader turns frames x joints into arrays of about 80 bytes a sample (rotations,
  translations, Euler angles or scales). Samples the file's own bytes stand for are
  allowed (a sample takes at least two bytes of text: "0 "); beyond that, at most
  UNBACKED_SAMPLES (about 160 MB of arrays), so a small file cannot claim gigabytes.
"""

from __future__ import annotations

import math

from ..errors import FormatError

MIN_FPS = 1e-3
MAX_FPS = 1e6
UNBACKED_SAMPLES = 2_000_000


def rate_is_valid(fps) -> bool:
    return isinstance(fps, (int, float)) and math.isfinite(fps) and MIN_FPS <= fps <= MAX_FPS


def check_rate(path, fps, what: str, *, line: int | None = None, offset: int | None = None) -> float:
    """fps as a float, or FormatError naming `what` (e.g. "DataRate") where it is wrong."""
    if not rate_is_valid(fps):
        shown = f"{fps:g}" if isinstance(fps, (int, float)) else repr(fps)
        raise FormatError(path, f"expected {what} to give a frame rate from {MIN_FPS:g} to "
                                f"{MAX_FPS:g} frames a second, found {shown}", line=line, offset=offset)
    return float(fps)


def max_samples(size: int) -> int:
    """Frames x joints a file of `size` bytes may declare."""
    return max(UNBACKED_SAMPLES, size // 2)


def check_samples(path, frames: int, joints: int, size: int, *, line: int | None = None,
                  offset: int | None = None) -> None:
    """FormatError when frames x joints is more than a file of `size` bytes may declare."""
    if frames * joints > max_samples(size):
        raise FormatError(path, f"{frames} frames of {joints} joints is more than this file's "
                                f"{size} bytes can hold (at most {max_samples(size)} samples)",
                          line=line, offset=offset)
