"""Stitching clips into one motion through a chain of transitions.

Given clips C0..Cn (one skeleton, rate and unit: see pairing.prepare_pair) and transitions
T0..Tn-1 (T_k from C_k's window at frame_a into C_k+1's at frame_b), the output is

    C0[start:T0.a] + blend(T0) + C1[T0.b + w:T1.a] + blend(T1) + ... + Cn[Tn-1.b + w:stop]

with every clip placed by the chain of alignments (C_k+1 in C_k's frame, C_k in the output's),
so the result is one continuous take. Each output frame remembers the clip and frame it
shows (a window's first half counts as A's, its second half as B's) and, inside a window,
the other clip's frame it mixes in: the metrics and the foot clean-up carry the sources'
contact flags through that map.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..core import quat
from ..core.motion import Motion
from .alignment import align, up_rotation
from .base import get_synthesizer
from .blending import PRECEDING
from .pairing import SynthesisError, clip_label
from .search import Candidate


@dataclass(frozen=True)
class Placement:
    """A turn about the up axis then a floor move: p -> R(rotation) p + offset."""

    rotation: float = 0.0
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def then(self, inner: "Placement", up_axis: str) -> "Placement":
        """This placement applied after `inner` (inner first)."""
        off = quat.rotate(up_rotation(up_axis, self.rotation), np.asarray(inner.offset, float))
        return Placement(self.rotation + inner.rotation,
                         tuple(float(v) for v in off + np.asarray(self.offset, float)))


@dataclass
class Stitched:
    motion: Motion
    source_clip: np.ndarray      # [F] index of the clip each output frame shows
    source_frame: np.ndarray     # [F] that clip's frame
    other_clip: np.ndarray       # [F] inside a window the other clip mixed in, else -1
    other_frame: np.ndarray      # [F] its frame (-1 outside windows)
    windows: list[tuple[int, int]]   # each transition's window [start, stop) in the output
    placements: list[Placement]
    window_pairs: list[tuple[Motion, Motion]]   # each window's A and B frames, placed


def _check_order(clips, transitions, start, stop):
    if len(transitions) != len(clips) - 1:
        raise SynthesisError(f"{len(clips)} clips need {len(clips) - 1} transitions, got {len(transitions)}")
    entries = [start] + [t.frame_b + t.window for t in transitions]
    exits = [t.frame_a for t in transitions] + [stop]
    for k, (clip, lo, hi) in enumerate(zip(clips, entries, exits)):
        if not (0 <= lo <= hi <= clip.n_frames):
            raise SynthesisError(f"segment {k} of the stitch ({clip_label(clip)}) would play frames "
                                 f"[{lo}, {hi}) of {clip.n_frames}: transitions overlap or leave the clip")
    return entries, exits


class _Tape:
    """The output as it is recorded: pieces of motion and, for each frame, where it came from."""

    def __init__(self):
        self.pieces, self.clip, self.frame, self.other_clip, self.other_frame = [], [], [], [], []
        self.frames = 0

    def record(self, motion: Motion, clip_ids, frames, others=None, other_frames=None):
        self.pieces.append(motion)
        self.clip.append(clip_ids)
        self.frame.append(frames)
        self.other_clip.append(np.full(len(frames), -1) if others is None else others)
        self.other_frame.append(np.full(len(frames), -1) if other_frames is None else other_frames)
        self.frames += motion.n_frames

    def record_window(self, frames: Motion, t: Candidate, k: int):
        """A transition's frames: the first half counts as clip k's, the rest as clip k + 1's."""
        first_half = np.arange(t.window) < t.window // 2
        in_a, in_b = t.frame_a + np.arange(t.window), t.frame_b + np.arange(t.window)
        self.record(frames, np.where(first_half, k, k + 1), np.where(first_half, in_a, in_b),
                    np.where(first_half, k + 1, k), np.where(first_half, in_b, in_a))


def stitch(clips: list[Motion], transitions: list[Candidate], start: int = 0, stop: int | None = None,
           method: str = "crossfade", options: dict | None = None) -> Stitched:
    """One motion from clips and the transitions between consecutive ones."""
    stop = clips[-1].n_frames if stop is None else stop
    entries, exits = _check_order(clips, transitions, start, stop)
    synth = get_synthesizer(method)
    up = clips[0].skeleton.up_axis
    placements = [Placement()]
    for t in transitions:
        placements.append(placements[-1].then(Placement(t.rotation, t.offset), up))
    tape, windows, pairs = _Tape(), [], []
    for k, clip in enumerate(clips):
        lo, hi = entries[k], exits[k]
        if hi > lo:
            tape.record(_placed(clip, placements[k], lo, hi), np.full(hi - lo, k), np.arange(lo, hi))
        if k == len(transitions):
            break
        t = transitions[k]
        # A few frames before each window too: inertialization reads velocities there.
        a = _placed(clip, placements[k], t.frame_a - PRECEDING, t.frame_a + t.window)
        b = _placed(clips[k + 1], placements[k + 1], t.frame_b - PRECEDING, t.frame_b + t.window)
        local = replace(t, frame_a=min(PRECEDING, t.frame_a), frame_b=min(PRECEDING, t.frame_b))
        frames = synth.blend(a, b, local, **(options or {}))
        if frames.n_frames != t.window:
            raise SynthesisError(f"synthesizer {method!r} made {frames.n_frames} frames for a "
                                 f"{t.window}-frame window")
        windows.append((tape.frames, tape.frames + t.window))
        pairs.append((a.slice(local.frame_a, local.frame_a + t.window),
                      b.slice(local.frame_b, local.frame_b + t.window)))
        tape.record_window(frames, t, k)
    out = replace(Motion.concatenate(tape.pieces), name="", euler_hint=None,
                  meta={k: v for k, v in clips[0].meta.items() if k not in ("source_path", "warnings")})
    return Stitched(out, np.concatenate(tape.clip), np.concatenate(tape.frame), np.concatenate(tape.other_clip),
                    np.concatenate(tape.other_frame), windows, placements, pairs)


def _placed(clip: Motion, placement: Placement, lo: int, hi: int) -> Motion:
    """Frames [max(0, lo), hi) of the clip, placed in the output's frame."""
    part = clip.slice(max(0, lo), hi)
    if placement.rotation == 0.0 and not any(placement.offset):
        return part
    return align(part, placement.rotation, placement.offset)
