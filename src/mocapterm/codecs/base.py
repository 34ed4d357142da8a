"""Codec: what a compression plugin contributes through the ``register_codecs`` hook.

A codec turns a Motion into an :class:`Encoded` clip: clip-wide ``codec_data`` bytes plus
``chunks``, each the bytes of a run of consecutive frames that decodes on its own (the .mcz
container stores them with a checksum each, so a time range is read without the rest).
The decoder gets a :class:`ClipHeader` (skeleton, fps, frame count, channel layout: what the
container stores outside the codec payload) and the chunks it needs.

Subclasses set ``name``, ``description``, ``parameters`` and ``lossless``, and implement
``encode`` and ``decode_chunks``; ``error_bound`` says in words what a decode promises.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.motion import Motion
from ..core.skeleton import Skeleton
from ..errors import CodecError, UsageError


@dataclass(frozen=True)
class Parameter:
    """One codec parameter: its default, type (float, int or str), help, allowed range."""

    default: object
    type: type
    help: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] | None = None

    def check(self, name: str, value):
        try:
            value = self.type(value)
        except (TypeError, ValueError):
            raise UsageError(f"parameter {name}: expected {self.type.__name__}, got {value!r}") from None
        if self.choices is not None and value not in self.choices:
            raise UsageError(f"parameter {name}: expected one of {', '.join(self.choices)}, got {value!r}")
        if isinstance(value, float) and not np.isfinite(value):
            raise UsageError(f"parameter {name}: expected a finite number, got {value!r}")
        if self.minimum is not None and value < self.minimum:
            raise UsageError(f"parameter {name}: expected at least {self.minimum:g}, got {value!r}")
        if self.maximum is not None and value > self.maximum:
            raise UsageError(f"parameter {name}: expected at most {self.maximum:g}, got {value!r}")
        return value


@dataclass
class ClipHeader:
    """What a decoder knows besides the payload: stored by the container in its header."""

    skeleton: Skeleton
    fps: float
    n_frames: int
    channels: list[tuple[str, ...]]
    name: str = ""
    has_scales: bool = False
    meta: dict = field(default_factory=dict)

    @classmethod
    def of(cls, motion: Motion) -> "ClipHeader":
        return cls(motion.skeleton.copy(), motion.fps, motion.n_frames, list(motion.channels),
                   motion.name, motion.scales is not None, {})

    def motion(self, rotations, translations, scales, first_frame: int = 0) -> Motion:
        """A Motion of decoded frames (the channel layout and skeleton from this header)."""
        return Motion(self.skeleton, self.fps, rotations, translations, channels=list(self.channels),
                      scales=scales if self.has_scales else None, name=self.name,
                      meta={"first_frame": first_frame} if first_frame else {})


@dataclass
class Encoded:
    """A codec's output: clip-wide data, then chunks of ``chunk_frames[i]`` frames each."""

    codec_data: bytes
    chunks: list[bytes]
    chunk_frames: list[int]

    @property
    def payload_bytes(self) -> int:
        """The compressed size as ACL counts it: everything the decoder needs beyond names
        and hierarchy (clip data, chunks, and 4 bytes a chunk for its size)."""
        return len(self.codec_data) + sum(len(c) for c in self.chunks) + 4 * len(self.chunks)

    def chunk_starts(self) -> np.ndarray:
        return np.concatenate([[0], np.cumsum(self.chunk_frames)[:-1]]).astype(np.int64) \
            if self.chunk_frames else np.zeros(0, np.int64)


def split_frames(n_frames: int, chunk_frames: int) -> list[tuple[int, int]]:
    """[start, stop) of each chunk of at most chunk_frames frames (one empty chunk for none)."""
    if n_frames == 0:
        return []
    return [(a, min(a + chunk_frames, n_frames)) for a in range(0, n_frames, chunk_frames)]


class Codec:
    name: str = ""
    description: str = ""
    parameters: dict[str, Parameter] = {}
    lossless: bool = False

    def resolve(self, params: dict | None = None) -> dict:
        """Parameters with defaults filled in and values checked (UsageError if bad)."""
        params = dict(params or {})
        unknown = sorted(set(params) - set(self.parameters))
        if unknown:
            raise UsageError(f"codec {self.name} has no parameter {', '.join(unknown)} "
                             f"(parameters: {', '.join(self.parameters) or 'none'})")
        return {k: p.check(k, params.get(k, p.default)) for k, p in self.parameters.items()}

    def error_bound(self, params: dict) -> str:
        """What a decode promises, in words (shown by reports)."""
        return "bit-exact" if self.lossless else "none declared"

    def encode(self, motion: Motion, params: dict) -> Encoded:
        raise NotImplementedError

    def decode_chunks(self, header: ClipHeader, params: dict, codec_data: bytes,
                      chunks: list[tuple[int, int, bytes]]):
        """Decode consecutive chunks, given as (first frame, frame count, bytes); returns
        rotations [N, J, 4], translations [N, J, 3] and scales [N, J, 3] (or None)."""
        raise NotImplementedError

    def decode_frames(self, header: ClipHeader, params: dict, codec_data: bytes,
                      chunks: list[tuple[int, int, bytes]], start: int, stop: int):
        """Rows [start, stop) of what ``decode_chunks`` gives for these chunks (counted from
        the first chunk's first frame): a codec that can rebuild some rows alone (vbr)
        overrides this, so one pose costs less than its chunk."""
        arrays = self.decode_chunks(header, params, codec_data, chunks)
        return tuple(None if a is None else a[start:stop] for a in arrays)

    def decode(self, header: ClipHeader, params: dict, encoded: Encoded) -> Motion:
        """The whole clip."""
        starts = encoded.chunk_starts()
        parts = [(int(a), n, c) for a, n, c in zip(starts, encoded.chunk_frames, encoded.chunks)]
        return header.motion(*self.decode_chunks(header, params, encoded.codec_data, parts))

    def __repr__(self) -> str:
        return f"<codec {self.name}>"


def check_frames(arrays, n: int, n_joints: int, what: str):
    """Decoded arrays must have the frames the chunk table promised (else the data lies)."""
    rot, trans, scales = arrays
    if rot.shape != (n, n_joints, 4) or trans.shape != (n, n_joints, 3):
        raise CodecError(f"{what}: decoded {rot.shape[0]} frames, expected {n}")
    return rot, trans, scales
