"""Compression over many files: compress into .mcz containers, decompress them, and the
codec report (what each codec costs and loses on each file)."""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import UsageError
from .batch import Batch, FileJob, run_jobs
from .files import OutputPlan, _size, clip_files, is_batch, task_options, task_path
from .jobs import Outcome, Task
from .ledger import source_stamp


@dataclass(frozen=True)
class CompressRequest:
    inputs: tuple[Path, ...]
    output: Path
    codec: str = "vbr"
    params: dict = field(default_factory=dict)      # the codec's parameters (parsed)
    read_options: dict = field(default_factory=dict)
    force: bool = False

    def settings(self) -> dict:
        return {"op": "compress", "codec": self.codec, "params": self.params,
                "read": {k: os.fspath(v) for k, v in self.read_options.items()}}


def compress_task(source: str, target: str, codec: str, params: dict, read_options: dict,
                  make_folder: bool = False) -> dict:
    """One file into one .mcz container (written atomically; ``make_folder``: its folder
    is made when missing, as a batch's subfolders are)."""
    from ..codecs import container
    from ..codecs.report import load_skeleton
    from ..io import atomic_output
    from ..outputs import check_output, inputs_of
    inputs = inputs_of(source, read_options=read_options)
    if make_folder:
        Path(target).parent.mkdir(parents=True, exist_ok=True)
    check_output(target, inputs)                 # before the read: a refusal costs nothing
    stamp = source_stamp(source) if make_folder else None    # a batch records it
    motion = load_skeleton(source, **read_options)
    with atomic_output(target, inputs) as tmp:
        enc = container.write(tmp, motion, codec, params)
    raw = motion.n_joints * motion.n_frames * 40
    out = {"input": source, "output": target, "codec": codec, "frames": motion.n_frames,
           "payload_bytes": enc.payload_bytes, "file_bytes": os.path.getsize(target),
           "ratio_acl": raw / enc.payload_bytes if enc.payload_bytes else 0.0}
    return out | ({"source_stamp": stamp} if stamp else {})


def compress(ctx, request: CompressRequest, *, fail_fast: bool = False) -> Batch:
    """Each skeleton file of the inputs into an .mcz container: ``output`` is the file for
    one input, else a folder (made if missing) that gets the inputs' folder structure.
    Containers up to date with their sources are skipped unless ``force``."""
    from ..codecs import get_codec
    codec = get_codec(request.codec)
    codec.resolve(request.params)                   # bad values fail before any work
    files = clip_files(request.inputs, kinds=("skeleton",))
    files = [f for f in files if not f.name.lower().endswith(".mcz")]
    plan = OutputPlan(request.inputs, files, request.output, ".mcz", request.settings(), request.force)
    describe = lambda d: f"{d['file_bytes']} bytes ({d['ratio_acl']:.1f}:1 on ACL's basis)"  # noqa: E731
    return plan.run(ctx, compress_task, (codec.name, request.params, task_options(ctx, request.read_options)),
                    describe, fail_fast)


# --- decompress ---------------------------------------------------------------------------

@dataclass(frozen=True)
class DecompressRequest:
    inputs: tuple[Path, ...]
    output: Path
    to_format: str | None = None
    frames: tuple[int, int | None] | None = None    # (start, stop or None): a frame range
    force: bool = False

    def settings(self) -> dict:
        return {"op": "decompress", "to": self.to_format, "frames": self.frames}


def parse_frames(text: str | None) -> tuple[int, int | None] | None:
    """'START:STOP' (either may be left out; 'START' alone runs to the end) -> (start, stop
    or None); None for no text."""
    if not text:
        return None
    a, _, b = text.partition(":")
    try:
        start, stop = int(a or 0), (int(b) if b else None)
    except ValueError:
        raise UsageError(f"--frames expects START:STOP, got {text!r}") from None
    if start < 0 or (stop is not None and stop < 0):   # not Python's from-the-end
        raise UsageError(f"--frames expects START:STOP of frames from 0, got {text!r}")
    return start, stop


def decompress_task(source: str, target: str, to_format: str | None,
                    frames: tuple[int, int | None] | None, make_folder: bool = False) -> dict:
    """One .mcz decoded into a motion file (BVH written chunk by chunk as it is decoded)."""
    from ..codecs.container import McZFile
    from ..codecs.mcz_stream import decompress as write_frames
    from ..outputs import check_output
    if make_folder:
        Path(target).parent.mkdir(parents=True, exist_ok=True)
    check_output(target, [source])
    stamp = source_stamp(source) if make_folder else None    # a batch records it
    f = McZFile(source)
    start, stop = frames or (0, None)
    stop = f.n_frames if stop is None else stop
    if min(stop, f.n_frames) <= start:
        raise UsageError(f"{source}: no frames in [{start}, {stop}) (the clip has {f.n_frames})")
    fmt, n = write_frames(f, target, to_format, start, stop, inputs=[source])
    out = {"input": source, "output": target, "format": fmt, "frames": n}
    return out | ({"source_stamp": stamp} if stamp else {})


def decompress(ctx, request: DecompressRequest, *, fail_fast: bool = False) -> Batch:
    """Each .mcz of the inputs decoded: ``output`` is the file for one input, else a folder
    (made if missing) of files in ``to_format``; outputs up to date are skipped unless
    ``force``."""
    from ..io import format_named
    files = [f for f in clip_files(request.inputs, kinds=("skeleton",))
             if f.name.lower().endswith(".mcz") or f.is_dir()]    # a folder it could not list
    ext = ""
    if files and is_batch(request.inputs, files, request.output):
        if not request.to_format:
            raise UsageError("decompressing several files needs --to FORMAT (the format of the outputs)")
        ext = format_named(request.to_format).extensions[0]
    plan = OutputPlan(request.inputs, files, request.output, ext, request.settings(), request.force)
    return plan.run(ctx, decompress_task, (request.to_format, request.frames),
                    lambda d: f"{d['format']}, {d['frames']} frames", fail_fast)


# --- the codec report ---------------------------------------------------------------------

def report(ctx, paths, codecs: list[str], params: dict | None = None, *,
           read_options: dict | None = None, progress=None,
           cancel: threading.Event | None = None) -> list:
    """Report rows for every (file, codec), in file then codec order (see
    ``mocapterm.codecs.report``). Each (file, codec) is one task on the context's engine;
    ``progress(done, total, row)`` is called as rows come in; setting ``cancel`` stops
    handing out tasks (the rows done so far come back). A file that fails gives a row with
    ``error`` set, also when its task ran out of time or memory."""
    from ..codecs.report import ReportRow, measure, report_files
    params, read_options = params or {}, read_options or {}
    files = report_files(paths)
    read_options = task_options(ctx, read_options)
    tasks = [Task(f"{i}", measure, (task_path(ctx, f), c, params.get(c, {}), read_options))
             for i, (f, c) in enumerate((f, c) for f in files for c in codecs)]
    jobs = [FileJob(t.args[0], t, size=_size(Path(t.args[0]))) for t in tasks]
    rows: list = [None] * len(tasks)
    done = 0

    def finish(job: FileJob, outcome: Outcome):
        from .batch import DONE, FAILED, FileResult
        nonlocal done
        row = outcome.value if outcome.ok else ReportRow(job.task.args[0], job.task.args[1],
                                                         error=outcome.error)
        rows[int(job.task.key)] = row
        done += 1
        if progress:
            progress(done, len(rows), row)
        return FileResult(job.path, FAILED if row.error else DONE, row.error or "", size=job.size)

    run_jobs(ctx, jobs, finish, cancel=cancel).run()
    return [r for r in rows if r is not None]
