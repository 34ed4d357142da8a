"""Choreography: one continuous motion from a TOML plan of clips.

A plan (see docs/synthesis.md for the full format)::

    [options]
    method = "crossfade"     # any registered synthesizer
    window = "auto"          # or a duration: "0.3s", "300ms", 0.3
    tempo = 120              # optional, BPM: every seam falls on a beat
    min_segment = "1s"       # each clip plays at least this long between its seams
    cleanup = true           # pin planted feet through the seams
    decay = "quintic"        # options of the synthesizer, passed on (inertialize: decay)

    [[clip]]
    path = "../shared/corpus/bvh/60_01_scaled.bvh"    # relative to the plan's folder
    in = "auto"              # where this clip is entered: "auto" (searched) or a time
    out = "12.5s"            # where it is left: "auto" or a time
    read = { fps = 120 }     # reader options of this clip (paths relative to the plan's folder)

Transitions are chosen clip after clip (greedy): the best window pair (search.py) that
leaves every segment at least ``min_segment`` long, with fixed in/out times pinning the
seam there and a tempo restricting seams to beat frames. The first clip starts at its
``in`` (default its start), the last ends at its ``out`` (default its end).
"""

from __future__ import annotations

import math
import os
import re
import stat
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.motion import Motion
from ..errors import FormatError, PluginError, cannot_read
from .base import get_synthesizer
from .contacts import foot_joints
from .features import window_frames
from .options import parse_seconds, parse_window
from .pairing import SynthesisError, clip_label, prepare_pair
from .search import DEFAULT_WINDOW_S, Candidate, candidate_from, pair_features, search_features
from .stitching import stitch
from .judge import Judge, SeamReport
from .transition import AUTO_WINDOWS_S, auto_windows, choose_window, resized

MAX_CLIPS = 1000
MAX_PLAN_BYTES = 1 << 20
DEFAULT_MIN_SEGMENT_S = 1.0
CANDIDATES = 5          # transitions offered per seam to the auto window (cheapest smooth one wins)
_OPTION_KEYS = {"method", "window", "tempo", "min_segment", "cleanup", "feet"}
_CLIP_KEYS = {"path", "in", "out", "read"}


@dataclass
class PlanClip:
    path: Path
    entry: float | None = None      # seconds, None for "auto"
    exit: float | None = None
    read: dict = field(default_factory=dict)   # reader options, file paths relative to the plan


@dataclass
class Plan:
    clips: list[PlanClip]
    method: str = "crossfade"
    window: float | str = "auto"
    tempo: float | None = None
    min_segment: float = DEFAULT_MIN_SEGMENT_S
    cleanup: bool = True
    feet: list[str] | None = None
    synth_options: dict = field(default_factory=dict)
    source: str = "<plan>"

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Plan":
        path = Path(path)
        try:
            st = path.stat()
            if not stat.S_ISREG(st.st_mode):   # a pipe would block for ever, a device never end
                raise FormatError(path, "not a regular file (a pipe or a device), expected a plan")
            size = st.st_size
            if size > MAX_PLAN_BYTES:
                raise FormatError(path, f"plan is {size} bytes, more than {MAX_PLAN_BYTES}")
            text = path.read_bytes().decode("utf-8")
        except FileNotFoundError:
            raise FormatError(path, "no such file") from None
        except UnicodeDecodeError as exc:
            raise FormatError(path, "not UTF-8 text", offset=exc.start) from None
        except OSError as exc:
            raise cannot_read(path, exc) from None
        return cls.parse(text, path)

    @classmethod
    def parse(cls, text: str, path: str | os.PathLike = "<plan>") -> "Plan":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            m = re.search(r"line (\d+)", str(exc))
            raise FormatError(path, f"not valid TOML: {exc}", line=int(m.group(1)) if m else None) from None
        try:
            return cls._from_dict(data, Path(path))
        except SynthesisError as exc:
            raise FormatError(path, str(exc)) from None

    @classmethod
    def _from_dict(cls, data: dict, path: Path) -> "Plan":
        unknown = set(data) - {"options", "clip"}
        if unknown:
            raise SynthesisError(f"unknown table(s) {', '.join(sorted(unknown))} (expected [options] "
                                 "and [[clip]])")
        opts = data.get("options", {})
        clips = data.get("clip", [])
        if not isinstance(opts, dict):
            raise SynthesisError("[options] must be a table")
        if not isinstance(clips, list) or not clips or not all(isinstance(c, dict) for c in clips):
            raise SynthesisError("the plan lists no clips (add [[clip]] tables with a path)")
        if len(clips) > MAX_CLIPS:
            raise SynthesisError(f"{len(clips)} clips, more than {MAX_CLIPS}")
        base = path.parent if str(path) != "<plan>" else Path(".")
        plan = cls([_clip(c, k, base) for k, c in enumerate(clips)], source=str(path))
        plan._options(opts)
        return plan

    def _options(self, opts: dict) -> None:
        synth_opts = {k: v for k, v in opts.items() if k not in _OPTION_KEYS}
        if "method" in opts:
            if not isinstance(opts["method"], str):
                raise SynthesisError(f"options.method: expected a name, got {opts['method']!r}")
            self.method = opts["method"]
        try:
            synth = get_synthesizer(self.method)
        except PluginError as exc:
            raise SynthesisError(f"options.method: {exc}") from None
        bad = [k for k in synth_opts if k not in synth.parameters]
        if bad:
            known = sorted(_OPTION_KEYS | set(synth.parameters))
            raise SynthesisError(f"options: unknown key(s) {', '.join(bad)} for method {self.method} "
                                 f"(known: {', '.join(known)})")
        self.synth_options = synth_opts
        if "window" in opts:
            self.window = parse_window(opts["window"])
        if "tempo" in opts:
            t = opts["tempo"]
            if isinstance(t, bool) or not isinstance(t, (int, float)) or not (0 < t <= 600) or not math.isfinite(t):
                raise SynthesisError(f"options.tempo: expected beats per minute in (0, 600], got {t!r}")
            self.tempo = float(t)
        if "min_segment" in opts:
            self.min_segment = parse_seconds(opts["min_segment"], "options.min_segment")
        if "cleanup" in opts:
            if not isinstance(opts["cleanup"], bool):
                raise SynthesisError(f"options.cleanup: expected true or false, got {opts['cleanup']!r}")
            self.cleanup = opts["cleanup"]
        if "feet" in opts:
            feet = opts["feet"]
            if not isinstance(feet, list) or not all(isinstance(f, str) for f in feet):
                raise SynthesisError(f"options.feet: expected a list of joint names, got {feet!r}")
            self.feet = feet


def _clip(entry: dict, k: int, base: Path) -> PlanClip:
    where = f"clip {k + 1}"
    unknown = set(entry) - _CLIP_KEYS
    if unknown:
        raise SynthesisError(f"{where}: unknown key(s) {', '.join(sorted(unknown))} (expected path, in, out, "
                             "read)")
    if not isinstance(entry.get("path"), str) or not entry["path"]:
        raise SynthesisError(f"{where}: needs a path")
    p = Path(entry["path"])
    clip = PlanClip(p if p.is_absolute() else base / p, read=_read_options(entry.get("read", {}), where))
    for key, attr in (("in", "entry"), ("out", "exit")):
        value = entry.get(key, "auto")
        if not (isinstance(value, str) and value.strip().lower() == "auto"):
            setattr(clip, attr, parse_seconds(value, f"{where}.{key}"))
    if clip.entry is not None and clip.exit is not None and clip.exit <= clip.entry:
        raise SynthesisError(f"{where}: out ({clip.exit:g} s) must come after in ({clip.entry:g} s)")
    return clip


def _read_options(read, where: str) -> dict:
    """A clip's ``read = { asf = "12.asf", fps = 60 }``: texts and numbers, checked by the
    clip's format when it is read."""
    ok = isinstance(read, dict) and all(isinstance(v, (str, int, float)) and not isinstance(v, bool)
                                        for v in read.values())
    if not ok:
        raise SynthesisError(f"{where}.read: expected a table of reader options such as "
                             f'{{ asf = "skeleton.asf" }}, got {read!r}')
    return dict(read)


def _check_clip_file(plan: "Plan", k: int, path: Path) -> None:
    """A clip must be a regular file: a plan is data, and a pipe or a device named in it
    would block the reader for ever or never end."""
    if not path.exists():
        raise SynthesisError(f"{plan.source}: clip {k + 1}: no such file {path}")
    if not path.is_file():
        raise SynthesisError(f"{plan.source}: clip {k + 1}: {path} is not a regular file "
                             "(a pipe, a device or a directory)")


def _clip_options(pc: PlanClip, base: Path, options: dict, where: str) -> dict:
    """The command line's reader options, then the clip's (a relative file path in them is
    relative to the plan's folder, and must name a regular file, checked here whatever
    the loader)."""
    from .. import io
    if not pc.read:
        return options
    declared = io.detect(pc.path).read_options or {}
    own = {k: _option_path(base, v, f"{where}: read option {k}") if declared.get(k) is Path else v
           for k, v in pc.read.items()}
    return {**options, **own}


def _option_path(base: Path, value, label: str) -> Path:
    from ..io import check_option_file
    path = Path(str(value))
    return check_option_file(path if path.is_absolute() else base / path, label)


@dataclass
class ChoreoReport:
    plan: Plan
    fps: float
    frames: int
    segments: list[dict]
    seams: list[SeamReport]

    def to_json(self) -> dict:
        return {"plan": self.plan.source, "method": self.plan.method,
                "window": self.plan.window, "tempo_bpm": self.plan.tempo, "fps": self.fps,
                "frames": self.frames, "duration_s": round(self.frames / self.fps, 6),
                "segments": self.segments, "transitions": [s.to_json(self.fps) for s in self.seams]}


def load_clips(plan: Plan, loader=None, read_options: dict | None = None) -> list[Motion]:
    """The plan's clips, each file read once, all on the first clip's skeleton, rate, unit;
    ``read_options`` go to every clip's reader (a clip's own ``read`` adds to them)."""
    from .. import io
    from ..core.markers import Markers
    load = loader or io.load
    base = Path(plan.source).parent if plan.source != "<plan>" else Path(".")
    cache: dict[str, Motion] = {}
    clips = []
    for k, pc in enumerate(plan.clips):
        _check_clip_file(plan, k, pc.path)
        options = _clip_options(pc, base, read_options or {}, f"{plan.source}: clip {k + 1}")
        key = repr((os.fspath(pc.path), sorted(options.items())))
        if key not in cache:
            data = load(pc.path, **options)
            if isinstance(data, Markers):
                raise SynthesisError(f"{plan.source}: clip {k + 1}: {pc.path} holds markers, not a skeleton")
            data.name = data.name or pc.path.name
            if clips:
                data = prepare_pair(clips[0], data)[1]
            cache[key] = data
        clips.append(cache[key])
    return clips


class _Cursor:
    """Where the stitch stands: output frames so far and the current clip's entry frame."""

    def __init__(self, entry: int):
        self.out_frames = 0
        self.entry = entry


def _frame(seconds: float | None, fps: float, n: int, what: str) -> int | None:
    if seconds is None:
        return None
    f = int(round(seconds * fps))
    if f > n:
        raise SynthesisError(f"{what} at {seconds:g} s is past the clip's end ({n / fps:g} s)")
    return f


def _beat_starts(cursor: _Cursor, lo: int, hi: int, k: int, fps: float, bpm: float) -> np.ndarray:
    """A's window starts in [lo, hi) whose seam (window middle) lands on a beat of the output."""
    beat = 60.0 * fps / bpm
    first_out = cursor.out_frames + (lo - cursor.entry) + k // 2
    last_out = cursor.out_frames + (hi - 1 - cursor.entry) + k // 2
    beats = np.arange(math.ceil(first_out / beat), math.floor(last_out / beat) + 1)
    out_frames = np.unique(np.round(beats * beat).astype(np.int64))
    return out_frames - cursor.out_frames + cursor.entry - k // 2


def choreograph(plan: Plan, clips: list[Motion] | None = None, progress=None) -> tuple[Motion, ChoreoReport]:
    """The plan as one motion and its report. `progress(done, total)` is called per seam."""
    clips = load_clips(plan) if clips is None else clips
    fps = clips[0].fps
    first, last = plan.clips[0], plan.clips[-1]
    start = _frame(first.entry, fps, clips[0].n_frames, "clip 1: in") or 0
    stop = _frame(last.exit, fps, clips[-1].n_frames, f"clip {len(clips)}: out")
    stop = clips[-1].n_frames if stop is None else stop
    if len(clips) == 1 and stop <= start:
        raise SynthesisError("clip 1: out must come after in")
    search_window = DEFAULT_WINDOW_S if plan.window == "auto" else plan.window
    k = window_frames(search_window, fps)
    min_seg = int(round(plan.min_segment * fps))
    feet = foot_joints(clips[0].skeleton, plan.feet)
    judge = Judge(clips, feet)
    cursor = _Cursor(start)
    transitions = []
    for n in range(len(clips) - 1):
        cands, leave = _next_transitions(plan, clips, n, cursor, k, min_seg, stop,
                                         CANDIDATES if plan.window == "auto" else 1)
        t = cands[0]
        if len(cands) > 1:
            t = _first_smooth(plan, clips, n, cands, cursor.entry + min_seg, leave, judge)
        transitions.append(t)
        cursor.out_frames += (t.frame_a - cursor.entry) + t.window
        cursor.entry = t.frame_b + t.window
        if progress:
            progress(n + 1, len(clips) - 1)
    if stop - cursor.entry < 0:
        raise SynthesisError(f"clip {len(clips)}: the transition into it enters past its out time")
    if plan.window == "auto":
        transitions = auto_windows(clips, transitions, start, stop, plan.method, judge,
                                   min_segment=min_seg, options=plan.synth_options, cleanup=plan.cleanup)
    stitched = stitch(clips, transitions, start, stop, plan.method, plan.synth_options)
    motion, seams = judge.finish(stitched, transitions, plan.method, cleanup=plan.cleanup)
    segments = _segments(plan, clips, stitched, start, stop, transitions)
    return motion, ChoreoReport(plan, fps, motion.n_frames, segments, seams)


def _first_smooth(plan, clips, n, cands, earliest: int, leave: int, judge) -> Candidate:
    """The cheapest candidate that some auto window keeping the segments long enough makes
    smooth (transition.choose_transition on the windows that fit), else the cheapest."""
    a, b = clips[n], clips[n + 1]

    def fitting(c):
        return [w for w in AUTO_WINDOWS_S if _fits(resized(c, w, a.fps, a.n_frames, b.n_frames), earliest, leave)]
    usable = [c for c in cands if fitting(c)]
    if not usable:
        return cands[0]
    for c in usable:
        _, tried = choose_window(a, b, c, plan.method, judge, n, choices=fitting(c),
                                 cleanup=plan.cleanup, options=plan.synth_options)
        if min(r for _, r in tried) <= 1.0:
            return c
    return cands[0]


def _fits(t: Candidate, earliest: int, leave: int) -> bool:
    return t.frame_a >= earliest and t.frame_b + t.window <= leave


def _next_transitions(plan, clips, n, cursor, k, min_seg, stop, count: int = 1):
    """Up to `count` transitions from clip n into clip n + 1 under the plan's constraints,
    cheapest first, and the last frame B's window may reach (leaving min_segment after it)."""
    a, b = clips[n], clips[n + 1]
    fps = a.fps
    label = f"clips {n + 1} -> {n + 2} ({clip_label(a)} -> {clip_label(b)})"
    exit_at = _frame(plan.clips[n].exit, fps, a.n_frames, f"clip {n + 1}: out")
    entry_at = _frame(plan.clips[n + 1].entry, fps, b.n_frames, f"clip {n + 2}: in")
    # A's window starts after the current segment's minimum; B's must leave room after it.
    a_lo = cursor.entry + min_seg
    a_hi = a.n_frames - k + 1
    b_end = stop if n + 1 == len(clips) - 1 else b.n_frames - k
    b_lo, b_hi = 0, b_end - min_seg - k + 1
    if exit_at is not None:
        a_lo, a_hi = max(a_lo, exit_at - k // 2), exit_at - k // 2 + 1
    if entry_at is not None:
        b_lo, b_hi = entry_at - k // 2, min(b_hi, entry_at - k // 2 + 1)
    if a_hi <= a_lo or b_hi <= max(0, b_lo):
        raise SynthesisError(f"{label}: no room for a transition (clips too short for "
                             f"min_segment {plan.min_segment:g} s and the window, or in/out times too close)")
    a_starts = None
    if plan.tempo:
        a_starts = _beat_starts(cursor, a_lo, a_hi, k, fps, plan.tempo)
        if len(a_starts) == 0:
            raise SynthesisError(f"{label}: no beat of {plan.tempo:g} BPM falls where clip {n + 1} may end")
    fa, fb = pair_features(a, b)
    found = search_features(fa, fb, k, n=count, a_range=(a_lo, a_hi + k - 1),
                            b_range=(max(0, b_lo), b_hi + k - 1), a_starts=a_starts, same_clip=a is b)
    if not found:
        raise SynthesisError(f"{label}: no transition found under the plan's constraints")
    return [candidate_from(fa, fb, a, *f, k) for f in found], b_end - min_seg


def _segments(plan, clips, stitched, start, stop, transitions) -> list[dict]:
    """Where each clip shows in the output (from the start of the window into it) and the
    source frames it contributes (windows included)."""
    fps, out = clips[0].fps, []
    for n, pc in enumerate(plan.clips):
        begin = stitched.windows[n - 1][0] if n else 0
        first = transitions[n - 1].frame_b if n else start
        last = transitions[n].frame_a + transitions[n].window if n < len(transitions) else stop
        out.append({"clip": os.fspath(pc.path), "output_start_frame": int(begin),
                    "output_start_s": round(begin / fps, 6), "source_frames": [int(first), int(last)],
                    "source_start_s": round(first / fps, 6), "source_stop_s": round(last / fps, 6)})
    return out
