"""The optional pieces the screens bring together, found at run time.

Each screen works with whatever is installed: these functions return what is there, or
say which plugin is missing, and never raise at import. The preview player comes from
``mocapterm.render.widget``, codecs and reports from ``mocapterm.codecs``, transitions from
``mocapterm.synthesis``.
"""

from __future__ import annotations

import importlib
import inspect
import os
from dataclasses import dataclass


@dataclass
class Missing:
    """Why a feature is not available (shown by the screens instead of the feature)."""

    feature: str
    plugin: str
    reason: str

    def __str__(self) -> str:
        return f"{self.feature} needs the {self.plugin} plugin ({self.reason})"


def _module(name: str, feature: str, plugin: str):
    try:
        return importlib.import_module(name)
    except Exception as exc:  # not installed, or broken: either way the screen says so
        return Missing(feature, plugin, f"{name}: {type(exc).__name__}: {exc}")


def motion_view_class():
    """The preview player widget class, or Missing."""
    mod = _module("mocapterm.render.widget", "The preview", "preview")
    if isinstance(mod, Missing):
        return mod
    cls = getattr(mod, "MotionView", None)
    return cls if cls is not None else Missing("The preview", "preview", "no MotionView widget")


def codecs():
    """The codec registry entries (objects with a ``name``), or Missing."""
    mod = _module("mocapterm.codecs", "Compression", "codecs")
    if isinstance(mod, Missing):
        return mod
    from ..plugins import get_registry
    try:
        found = list(get_registry("codecs"))
    except Exception as exc:
        return Missing("Compression", "codecs", f"{type(exc).__name__}: {exc}")
    return found or Missing("Compression", "codecs", "no codec is registered")


def report_runner():
    """``run_report(paths, codecs, params, progress=, cancel=) -> rows``, or Missing."""
    mod = _module("mocapterm.codecs", "Compression", "codecs")
    if isinstance(mod, Missing):
        return mod
    for place in (mod, _module("mocapterm.codecs.report", "Compression", "codecs")):
        fn = getattr(place, "run_report", None)
        if callable(fn):
            return fn
    return Missing("Compression", "codecs", "mocapterm.codecs has no run_report")


def report_jobs(runner, tasks: int) -> dict:
    """``jobs=`` for a report runner that takes it: a process a core this process may use,
    never more than the tasks (one a clip and codec); {} for a runner without it."""
    try:
        takes = "jobs" in inspect.signature(runner).parameters
    except (TypeError, ValueError):
        takes = False
    if not takes:
        return {}
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"jobs": max(1, min(cores or 1, tasks))}


def roundtrip(motion, codec_name: str, params: dict):
    """Encode and decode ``motion`` with a codec: (decoded Motion, per-joint max error [J] cm)."""
    from mocapterm.codecs import get_codec
    from mocapterm.codecs.base import ClipHeader
    from mocapterm.codecs.metrics import per_joint_error
    codec = get_codec(codec_name)
    p = codec.resolve(params)
    decoded = codec.decode(ClipHeader.of(motion), p, codec.encode(motion, p))
    return decoded, per_joint_error(motion, decoded)


def write_container(target, motion, codec_name: str, params: dict, inputs=()) -> None:
    """Write ``motion`` compressed by a codec as an .mcz file (atomically, never over one of
    ``inputs``)."""
    from mocapterm.codecs.container import write
    from ..io import atomic_output
    with atomic_output(target, inputs) as tmp:
        write(tmp, motion, codec_name, params)


def report_exporters():
    """{'.md': fn(rows) -> text, ...} from mocapterm.codecs.report, or Missing."""
    mod = _module("mocapterm.codecs.report", "Export", "codecs")
    if isinstance(mod, Missing):
        return mod
    return {".md": mod.to_markdown, ".markdown": mod.to_markdown, ".csv": mod.to_csv,
            ".json": mod.to_json}


def synthesizer_names() -> list[str]:
    """The transition methods installed (empty without the synthesis plugin)."""
    mod = _module("mocapterm.synthesis", "Transitions", "synthesis")
    names = getattr(mod, "synthesizer_names", None)
    try:
        return list(names()) if callable(names) else []
    except Exception:
        return []


def transition_functions():
    """``(find_transitions, make_transition)`` from mocapterm.synthesis, or Missing."""
    mod = _module("mocapterm.synthesis", "Transitions", "synthesis")
    if isinstance(mod, Missing):
        return mod
    find = getattr(mod, "find_transitions", None)
    make = getattr(mod, "make_transition", None)
    if not (callable(find) and callable(make)):
        return Missing("Transitions", "synthesis", "mocapterm.synthesis lacks find_transitions "
                                                   "or make_transition")
    return find, make


def field(obj, *names, default=None):
    """The first of ``names`` that ``obj`` has, as an attribute or a key."""
    for name in names:
        if isinstance(obj, dict) and name in obj:
            return obj[name]
        if hasattr(obj, name):
            return getattr(obj, name)
    return default
