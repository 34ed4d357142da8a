"""Finding the clips of a batch, and the per-file operations on them: info, validate, convert.

Directories are walked for the files a reading format claims. A file that only describes
the skeleton of its neighbours (an ASF skeleton beside its AMC takes) is not a clip of its
own, so batches leave it out (its takes read it).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import MocaptermWarning, UsageError, cannot_read
from ..outputs import prepare_batch_folder
from .batch import FAILED, SKIPPED, Batch, FileJob, FileResult, result_of, run_jobs
from .jobs import Task
from .ledger import Ledger, source_stamp


def clip_files(paths: Iterable, kinds: tuple[str, ...] = ("skeleton", "markers")) -> list[Path]:
    """The files named, and under directories the clips of ``kinds`` (companions left out),
    each once: a file named twice, or named and under a folder named, is one file. A folder
    that cannot be listed is kept, so that its task fails naming it."""
    from ..io import _suffixes, formats, iter_motion_files
    readers = [f for f in formats() if f.can_read]
    wanted = {e for f in readers if f.kind in kinds for e in f.extensions}
    companions = companion_extensions()
    out = []
    for p in map(Path, paths):
        if not p.is_dir():
            out.append(p)
            continue
        walked = [f for f in iter_motion_files([p])     # with the folders it could not list
                  if any(s in wanted for s in _suffixes(f)) or f.is_dir()]
        out += [f for f in walked if not _is_companion(f, companions)]
    return _once(out)


def _once(files: list[Path]) -> list[Path]:
    """``files`` without the later namings of one path ("a.bvh", "./a.bvh", its absolute
    path); hard links stay apart, since they are files of their own to the archive."""
    seen, out = set(), []
    for f in files:
        key = os.path.abspath(f)
        if key not in seen:
            seen.add(key)
            out.append(f)
    return out


def companion_extensions() -> dict[str, tuple[str, ...]]:
    """Each extension a reading format claims, and the extensions of the files a file of
    that format describes (``companion_of``: ".asf" -> (".amc",)); most have none."""
    from ..io import formats
    return {e: getattr(f, "companion_of", ()) for f in formats() if f.can_read for e in f.extensions}


def _is_companion(path: Path, companions: dict) -> bool:
    ext = path.suffix.lower()
    takes = companions.get(ext, ())
    return bool(takes) and any(sib.suffix.lower() in takes for sib in path.parent.iterdir())


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0


def task_options(ctx, options: dict) -> dict:
    """Reader options as a task takes them: paths absolute on a Dask cluster too."""
    return {k: task_path(ctx, v) if isinstance(v, os.PathLike) else v for k, v in options.items()}


def task_path(ctx, path) -> str:
    """A path as a task names it: absolute when the tasks run on a Dask cluster, whose
    workers run in folders of their own (a relative path would name another file there)."""
    return os.path.abspath(path) if ctx.runner.scheduler_address() else os.fspath(path)


# --- info ---------------------------------------------------------------------------------

INFO_INLINE = 16    # metadata reads take milliseconds: a few run here, not in workers

def info_task(path: str, format_name: str | None, read_options: dict, units: str | None) -> dict:
    from .. import io
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MocaptermWarning)
        meta = io.info(path, format_name, **read_options)
    if units:
        meta.units = units
    return meta.to_json()


def info(ctx, paths, *, format_name: str | None = None, read_options: dict | None = None,
         units: str | None = None, fail_fast: bool = False) -> Batch:
    """Metadata of each file (``FileResult.data`` is its ``info --json`` object)."""
    files = clip_files(paths)
    jobs = [FileJob(os.fspath(f), Task(os.fspath(f), info_task,
                                   (task_path(ctx, f), format_name, read_options or {}, units)),
                    size=_size(f)) for f in files]
    return run_jobs(ctx, jobs, result_of, fail_fast=fail_fast, inline_up_to=INFO_INLINE)


# --- validate -----------------------------------------------------------------------------

def validate_task(path: str, format_name: str | None, read_options: dict) -> dict:
    from .. import io
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MocaptermWarning)
        data = io.load(path, format_name, **read_options)
    return {"warnings": list(data.meta.get("warnings", []))}


def validate(ctx, paths, *, format_name: str | None = None, read_options: dict | None = None,
             fail_fast: bool = False) -> Batch:
    """Each file read in full; its reader's warnings in ``data["warnings"]``."""
    files = clip_files(paths)
    jobs = [FileJob(os.fspath(f), Task(os.fspath(f), validate_task,
                                   (task_path(ctx, f), format_name, read_options or {})),
                    size=_size(f)) for f in files]
    return run_jobs(ctx, jobs, result_of, fail_fast=fail_fast)


# --- convert ------------------------------------------------------------------------------

@dataclass(frozen=True)
class ConvertRequest:
    inputs: tuple[Path, ...]
    output: Path
    to_format: str | None = None
    from_format: str | None = None
    units: str | None = None
    precision: int | None = None
    read_options: dict = field(default_factory=dict)
    force: bool = False

    def settings(self) -> dict:
        """What makes two runs' outputs differ (a change redoes the files)."""
        return {"op": "convert", "to": self.to_format, "from": self.from_format,
                "units": self.units, "precision": self.precision,
                "read": {k: os.fspath(v) for k, v in self.read_options.items()}}


def convert_task(source: str, target: str, to_format: str | None, from_format: str | None,
                 units: str | None, precision: int | None, read_options: dict,
                 make_folder: bool = False) -> dict:
    """One file converted (``make_folder``: a batch's subfolder made when missing)."""
    from .. import io
    from ..core.motion import Motion
    from ..outputs import check_output, inputs_of
    inputs = inputs_of(source, read_options=read_options)
    if make_folder:
        Path(target).parent.mkdir(parents=True, exist_ok=True)
    check_output(target, inputs)                 # before the read: a refusal costs nothing
    stamp = source_stamp(source) if make_folder else None    # a batch records it
    data = io.load(source, from_format, units=units, **read_options)
    opts = {} if precision is None else {"precision": precision}
    fmt = io.save_as(data, target, to_format, inputs=inputs, **opts)
    kind = "skeleton" if isinstance(data, Motion) and "skeleton" in fmt.writes else "markers"
    out = {"input": source, "output": target, "format": fmt.name, "kind": kind,
           "frames": data.n_frames}
    return out | ({"source_stamp": stamp} if stamp else {})


def convert(ctx, request: ConvertRequest, *, fail_fast: bool = False) -> Batch:
    """Each input converted into ``request.output`` (a file for one input, else a folder
    that gets the inputs' folder structure); outputs up to date with their sources are
    skipped unless ``force``."""
    from ..io import format_named
    files = clip_files(request.inputs)
    ext = None
    if is_batch(request.inputs, files, request.output):
        if not request.to_format:
            raise UsageError("converting several files needs --to FORMAT (the format of the outputs)")
        ext = format_named(request.to_format).extensions[0]
    plan = OutputPlan(request.inputs, files, request.output, ext or "", request.settings(), request.force)
    extra = (request.to_format, request.from_format, request.units, request.precision,
             task_options(ctx, request.read_options))
    return plan.run(ctx, convert_task, extra, lambda d: f"{d['format']}, {d['frames']} frames",
                    fail_fast)


# --- shared by the batches that write one output a file ---------------------------------------

@dataclass
class OutputPlan:
    """Where each file of a writing batch goes (``output`` itself for one file, else a file
    named like the input with extension ``ext`` in the output folder), which outputs are
    already up to date (its ledger), and which files fail before any work because another
    file would be written to their output (``clashes``)."""

    inputs: tuple
    files: list[Path]
    output: Path
    ext: str
    settings: dict
    force: bool = False

    def __post_init__(self):
        if not self.files:
            raise UsageError("no motion files found in the inputs")
        self.clashes: dict[Path, str] = {}      # file -> why it fails: its output is shared
        if is_batch(self.inputs, self.files, self.output):
            targets = batch_targets(self.inputs, self.files, self.output, self.ext)
            self.targets, self.clashes = split_clashes(targets)
            self.ledger = Ledger.open(prepare_batch_folder(self.output))
        else:
            self.targets, self.ledger = {self.files[0]: self.output}, None

    def run(self, ctx, task_fn, extra: tuple, describe, fail_fast: bool) -> Batch:
        """The batch of ``task_fn(source, target, *extra, make_folder)`` over the files;
        ``describe(data)`` is the line of a file done."""
        jobs = [self._job(ctx, f, target, task_fn, extra) for f, target in self.targets.items()]
        by_name = {os.fspath(f): t for f, t in self.targets.items()}

        def finish(job: FileJob, outcome) -> FileResult:
            """The file's result, and its ledger entry once done."""
            target = by_name[job.path]
            result = result_of(job, outcome, describe, output=os.fspath(target))
            stamp = result.data.pop("source_stamp", None)
            if self.ledger is not None and not result.failed:
                self.ledger.record(Path(job.path), target, self.settings, stamp)
            return result

        return run_jobs(ctx, jobs, finish, fail_fast=fail_fast, single=self.ledger is None)

    def _job(self, ctx, source: Path, target: Path, task_fn, extra: tuple) -> FileJob:
        name, size = os.fspath(source), _size(source)
        if source in self.clashes:      # no task: neither file of a clash writes the output
            return FileJob(name, known=FileResult(name, FAILED, self.clashes[source], size=size),
                           size=size)
        known = _skip_if_current(self.ledger, source, target, self.settings, self.force)
        args = (task_path(ctx, source), task_path(ctx, target), *extra, self.ledger is not None)
        return FileJob(name, Task(name, task_fn, args), known, size)


def is_batch(inputs, files, output: Path) -> bool:
    return output.is_dir() or len(files) > 1 or any(Path(p).is_dir() for p in inputs)


def batch_targets(inputs, files, output: Path, ext: str) -> dict[Path, Path]:
    """Each file's output in ``output``, in the folders it had under a directory named
    (two files may get the same one: ``split_clashes``)."""
    dirs = [Path(p) for p in inputs if Path(p).is_dir()]
    out = {}
    for f in files:
        base = next((d for d in dirs if f.is_relative_to(d)), None)
        folder = f.parent.relative_to(base) if base is not None else Path()
        out[f] = output / folder / (f.name.split(".")[0] + ext)
    return out


def split_clashes(targets: dict[Path, Path]) -> tuple[dict[Path, Path], dict[Path, str]]:
    """``targets`` less the files that only describe a take with the same output (an ASF
    skeleton named with its AMC take: the take reads it), and the one-line error of each
    file whose output another file would also be written to: those files fail, the
    others go on."""
    by_target: dict[Path, list[Path]] = {}
    for f, target in targets.items():
        by_target.setdefault(target, []).append(f)
    companions = companion_extensions()
    left_out, clashes = set(), {}
    for target, group in by_target.items():
        takes = {f.suffix.lower() for f in group}
        described = {f for f in group if takes & set(companions.get(f.suffix.lower(), ()))}
        left_out |= described
        sharing = [f for f in group if f not in described]
        if len(sharing) > 1:
            clashes |= {f: clash_message(f, sharing, target) for f in sharing}
    return {f: t for f, t in targets.items() if f not in left_out}, clashes


def clash_message(source: Path, sharing: list[Path], target: Path) -> str:
    """Why ``source`` fails, naming it first (its failure line names it once): "a.trc and
    a.bvh would both be written to out/a.mcz; ..."."""
    others = [os.fspath(f) for f in sharing if f != source]
    if len(others) == 1:
        return (f"{source} and {others[0]} would both be written to {target}; "
                "rename one or move it to another folder")
    return (f"{source}, {', '.join(others[:-1])} and {others[-1]} would all be written to "
            f"{target}; rename all but one or move them to other folders")


def _skip_if_current(ledger: Ledger | None, source: Path, target: Path, settings: dict,
                     force: bool) -> FileResult | None:
    if ledger is None or force:
        return None
    try:
        if ledger.is_current(source, target, settings):
            return FileResult(os.fspath(source), SKIPPED, "up to date", output=os.fspath(target),
                              size=_size(source))
    except OSError as exc:
        return FileResult(os.fspath(source), FAILED, cannot_read(source, exc).message,
                          size=_size(source))
    return None
