"""Scanning an archive into its catalogue: incremental, resumable, on the job runner.

A file is read again only when it is new, or its size or mtime changed and then its hash
too (a touched file only gets its new mtime). Files are probed in batches of ``BATCH`` on
the application context's engine (local worker processes or a Dask cluster), and this
process, the catalogue's one writer, commits each batch's rows as they come back, so an
interrupted scan keeps what it did and the next scan resumes with the rest. A batch that
fails as a whole (past the time or memory limit, or its worker lost) is probed again file
by file, so only the file at fault is recorded with that error. Files gone from the disk
are marked deleted (their tags and notes stay).

A scan is a batch like the other commands' (``services.batch``): ``scan_batch`` gives one
FileResult per file found, as its batch's rows are committed: done (new or changed, read
and recorded), failed (recorded with its error, the result's message) or skipped
(unchanged, only touched, not a motion file, or gone since the walk). ``scan`` runs that
batch and returns its ScanReport, the counts the TUI and ``scan --json`` show.
"""

from __future__ import annotations

import contextlib
import os
import sqlite3
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import UsageError, os_reason, unlisted_folder
from ..services.batch import DONE, FAILED, SKIPPED, Batch, FileResult
from .catalog import Catalog, default_catalog_path
from .probe import probe_batch

BATCH = 48              # files a task probes: amortises the round trip to a worker


@dataclass
class ScanReport:
    """What a scan did: files found, and of them new, changed (both read and recorded),
    touched (same content, new mtime), unchanged, and deleted since the last scan; errors
    (recorded with their error in this scan, listed in ``error_paths``, catalogue keys).
    ``interrupted``: the scan stopped before every file was looked at (cancelled, ctrl+c
    or ``fail_fast``); what it recorded is kept and the next scan goes on from there.
    ``unreadable_folders``: folders the walk could not list (as shown); the files
    catalogued under them are kept as they were, not marked deleted."""

    root: str
    catalog: str
    found: int = 0
    new: int = 0
    changed: int = 0
    touched: int = 0
    unchanged: int = 0
    deleted: int = 0
    errors: int = 0
    elapsed_s: float = 0.0
    interrupted: bool = False
    error_paths: list[str] = field(default_factory=list)
    unreadable_folders: list[str] = field(default_factory=list)

    @property
    def read(self) -> int:
        return self.new + self.changed

    def to_json(self) -> dict:
        d = dict(self.__dict__)
        d["elapsed_s"] = round(self.elapsed_s, 3)
        return d


@dataclass
class _Job:
    path: str
    rel: str
    known_hash: str | None
    is_new: bool
    size: int = 0


def motion_extensions() -> set[str]:
    from ..io import formats
    return {e.lower() for f in formats() if f.can_read for e in f.extensions}


def _has_extension(name: str, exts: set[str]) -> bool:
    lower = name.lower()
    return any(lower.endswith(e) for e in exts)


def walk(root: str | os.PathLike, all_files: bool = False,
         unreadable: dict[str, str] | None = None) -> dict[str, tuple[str, int, int]]:
    """rel path -> (absolute path, size, mtime_ns) of the motion files under root.

    Hidden files and folders (the catalogue's own among them) are skipped; symlinked folders
    are not followed (no loops). Without ``all_files`` only names a format claims are kept.
    A folder that cannot be listed goes into ``unreadable`` (its rel prefix, "" for root,
    -> the reason), when given.
    """
    exts = motion_extensions()
    root = os.path.abspath(root)
    found: dict[str, tuple[str, int, int]] = {}
    stack = [(root, "")]
    while stack:
        folder, rel_folder = stack.pop()
        try:
            entries = list(os.scandir(folder))
        except OSError as exc:
            if unreadable is not None:
                unreadable[rel_folder] = os_reason(exc)
            continue
        for entry in entries:
            if entry.name.startswith("."):
                continue
            rel = rel_folder + entry.name
            try:
                if entry.is_dir(follow_symlinks=False):
                    stack.append((entry.path, rel + "/"))
                elif entry.is_file() and (all_files or _has_extension(entry.name, exts)):
                    st = entry.stat()
                    found[rel] = (entry.path, st.st_size, st.st_mtime_ns)
            except OSError:
                continue
    return found


def plan(found: dict, index: dict, full: bool = False,
         unlisted: tuple[str, ...] = ()) -> tuple[list[_Job], list[str], list[str]]:
    """Which files to read: (jobs, the files unchanged, paths to mark deleted). A file
    under a folder of ``unlisted`` (rel prefixes the walk could not list) is not deleted:
    its folder may be back on the next scan."""
    jobs, unchanged = [], []
    for rel, (path, size, mtime) in found.items():
        old = index.get(rel)
        if old is None or full:
            jobs.append(_Job(path, rel, None, old is None, size))
            continue
        old_size, old_mtime, old_hash, deleted = old
        if (size, mtime) == (old_size, old_mtime) and not deleted:
            unchanged.append(rel)
        elif size == old_size and old_hash:
            jobs.append(_Job(path, rel, old_hash, False, size))   # maybe only touched: hash decides
        else:
            jobs.append(_Job(path, rel, None, False, size))
    gone = [rel for rel, (_, _, _, deleted) in index.items()
            if not deleted and rel not in found and not rel.startswith(unlisted)]
    return jobs, unchanged, gone


def scan(root: str | os.PathLike, catalog: str | os.PathLike | None = None, *,
         ctx=None, workers: int | None = None, validate: bool = False, full: bool = False,
         all_files: bool = False, progress=None, cancel: threading.Event | None = None) -> ScanReport:
    """Bring the catalogue of ``root`` up to date and return what the scan did; see
    ``scan_batch`` for the arguments. Ctrl+c ends it like ``cancel`` (the report says
    ``interrupted``). Raises UsageError for a catalogue that cannot be opened or written."""
    batch = scan_batch(root, catalog, ctx=ctx, workers=workers, validate=validate, full=full,
                       all_files=all_files, progress=progress, cancel=cancel)
    try:
        batch.run()
    except KeyboardInterrupt:
        pass        # what was recorded is kept; the report says interrupted
    return batch.report


def scan_batch(root: str | os.PathLike, catalog: str | os.PathLike | None = None, *,
               ctx=None, workers: int | None = None, validate: bool = False, full: bool = False,
               all_files: bool = False, fail_fast: bool = False, progress=None,
               cancel: threading.Event | None = None) -> ScanBatch:
    """The scan of ``root`` as a batch, one result a file found (see the module docstring).

    Made, it has walked the archive and planned the work; iterated, it marks the files
    gone as deleted, probes, and commits the rows. The probes run on ``ctx``'s engine
    (default: the active application context); ``workers=1`` probes in this process
    instead, without workers or limits. ``progress(done, total)`` is called as files are
    read; setting ``cancel`` (the batch's ``cancel``) stops the scan after the batches in
    flight; ``fail_fast`` stops it at the first file that fails (recorded with its error;
    the files probed with it but after it are left for the next scan). Raises UsageError
    for a catalogue that cannot be opened or written (what was recorded is kept)."""
    from ..services.context import active
    start = time.perf_counter()
    shown = _shown_prefix(root)
    root = Path(root).resolve()
    cat_path = Path(catalog) if catalog else default_catalog_path(root)
    ctx = ctx or active()
    if workers is not None and workers > 1:
        ctx = ctx.with_runner(jobs=workers)
    with _catalog_errors(cat_path), Catalog(cat_path, root, create=True) as cat:
        unreadable: dict[str, str] = {}
        found = walk(root, all_files, unreadable)
        jobs, unchanged, gone = plan(found, cat.stat_index(), full, tuple(unreadable))
    work = _Plan(root, cat_path, shown, found, jobs, unchanged, gone, start, unreadable)
    options = _Options(ctx, workers == 1, validate, all_files, fail_fast, progress)
    return ScanBatch(work, options, cancel)


def _folder_shown(work: "_Plan", rel_folder: str) -> str:
    """A folder of the walk as shown: its rel prefix under the folder named."""
    return (work.shown + rel_folder).rstrip("/") or os.fspath(work.root)


def _shown_prefix(root) -> str:
    """What goes before a catalogue key to show a file as under the folder named."""
    given = os.fspath(root)
    return "" if os.path.normpath(given) == "." else os.path.join(given, "")


@dataclass
class _Plan:
    root: Path
    cat_path: Path
    shown: str                      # the prefix of the paths shown
    found: dict                     # walk()'s
    jobs: list[_Job]
    unchanged: list[str]
    gone: list[str]
    start: float
    unreadable: dict[str, str]      # folders the walk could not list -> why


@dataclass
class _Options:
    ctx: object
    inline: bool
    validate: bool
    all_files: bool
    fail_fast: bool
    progress: object


class ScanBatch(Batch):
    """A scan's results as they are committed; ``report`` (its ScanReport) is complete
    once the batch has been iterated. A result's ``path`` is the file as under the folder
    named (the catalogue key after that folder's prefix)."""

    def __init__(self, work: _Plan, options: _Options, cancel: threading.Event | None):
        self._work, self._options = work, options
        self.report = ScanReport(str(work.root), str(work.cat_path), found=len(work.found),
                                 unchanged=len(work.unchanged))
        self._given = 0
        found = work.found
        self._folders = [FileResult(_folder_shown(work, rel), FAILED,
                                    f"{unlisted_folder(why)} (and kept in the catalogue)")
                         for rel, why in work.unreadable.items()]
        paths = [r.path for r in self._folders] + [work.shown + rel for rel in found]
        super().__init__(self._scan(), paths, sum(j.size for j in work.jobs), cancel)

    def __iter__(self) -> Iterator[FileResult]:
        try:
            yield from super().__iter__()
        finally:        # the summary's time is the scan's, its walk and plan included
            self.summary.elapsed_s = time.perf_counter() - self._work.start

    def _scan(self) -> Iterator[FileResult]:
        w, report = self._work, self.report
        try:
            with _catalog_errors(w.cat_path), Catalog(w.cat_path, w.root, create=True) as cat:
                try:
                    report.deleted = cat.mark_deleted(w.gone) if w.gone else 0
                    report.unreadable_folders = [r.path for r in self._folders]
                    yield from self._folders
                    if self._folders and self._options.fail_fast:
                        return                  # the files are left for the next scan
                    for rel in w.unchanged:
                        self._given += 1
                        yield FileResult(w.shown + rel, SKIPPED, "unchanged", data={"change": "unchanged"})
                    yield from self._probed(cat)
                finally:
                    cat.set_meta("last_scan", str(time.time()))
        finally:
            report.interrupted = self._given < report.found
            report.elapsed_s = time.perf_counter() - w.start

    def _probed(self, cat: Catalog) -> Iterator[FileResult]:
        w, o = self._work, self._options
        new = {j.rel for j in w.jobs if j.is_new}
        done = 0
        if o.progress:
            o.progress(0, len(w.jobs))
        # closing: a fail-fast stop or a closed batch ends the engine's workers at once
        with contextlib.closing(_probe_all(w.jobs, o, self.cancel)) as probed:
            for rows in probed:
                first = next((i for i, row in enumerate(rows) if _fails(row, o.all_files)), None)
                stop = o.fail_fast and first is not None
                if stop:
                    rows = rows[:first + 1]     # the files after it are left for the next scan
                results = _record(cat, rows, self.report, new, o.all_files, w)
                done += len(rows)
                if o.progress:
                    o.progress(done, len(w.jobs))
                for result in results:
                    self._given += 1
                    yield result
                if stop:
                    self.cancel.set()           # the engine stops the batches in flight
                    return


@contextlib.contextmanager
def _catalog_errors(path: Path):
    """sqlite3.OperationalError (locked by another writer past the timeout, disk full) as a
    UsageError naming the catalogue."""
    try:
        yield
    except sqlite3.OperationalError as exc:
        raise UsageError(f"{path}: {exc}; what was read so far is kept") from None


def _fails(row: dict, all_files: bool) -> bool:
    """Whether a probe row is recorded with an error (a failed file)."""
    return bool(row.get("error")) and not (all_files and row.get("unrecognised"))


def _record(cat: Catalog, batch: list[dict], report: ScanReport, new: set[str],
            all_files: bool, w: _Plan) -> list[FileResult]:
    """Commit one batch's rows, count them in ``report``, and give each file's result."""
    touched, rows, results = [], [], []
    for row in batch:
        rel = row["path"]
        path, size = w.shown + rel, w.found[rel][1]     # the size the progress counted
        if row.get("missing"):
            results.append(FileResult(path, SKIPPED, "gone since the walk (the next scan "
                                      "marks it deleted)", size=size))
        elif row.get("unchanged"):
            touched.append((rel, row["size"], row["mtime_ns"]))
            results.append(FileResult(path, SKIPPED, "touched: same content, new mtime recorded",
                                      data={"change": "touched"}, size=size))
        elif all_files and row.get("unrecognised"):
            # --all-files: a file no format claims is simply not a motion file
            results.append(FileResult(path, SKIPPED, "not a motion file", size=size))
        else:
            rows.append(row)
            results.append(_recorded(row, rel in new, path, size))
    if touched:
        cat.touch(touched)
        report.touched += len(touched)
    if rows:
        cat.record(rows)
        fresh = sum(1 for r in rows if r["path"] in new)
        report.new += fresh
        report.changed += len(rows) - fresh
        bad = [r["path"] for r in rows if r.get("error")]
        report.errors += len(bad)
        report.error_paths += bad
    return results


def _recorded(row: dict, is_new: bool, path: str, size: int) -> FileResult:
    """The result of a file read and recorded: failed with its error, or done."""
    change = "new" if is_new else "changed"
    if row.get("error"):
        return FileResult(path, FAILED, row["error"], data={"change": change}, size=size)
    what = f"{row['format']}, {_count(row['frames'], 'frame')}"
    if row.get("n_warnings"):
        what += f", {_count(row['n_warnings'], 'warning')}"
    return FileResult(path, DONE, f"{change}: {what}", size=size,
                      data={"change": change, "format": row["format"], "frames": row["frames"]})


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _probe_all(jobs: list[_Job], o: _Options, cancel: threading.Event):
    """Yield probe results batch by batch, as batches complete."""
    chunks = [jobs[i:i + BATCH] for i in range(0, len(jobs), BATCH)]
    batches = [[(j.path, j.rel, j.known_hash) for j in chunk] for chunk in chunks]
    if o.inline or (len(batches) == 1 and not o.ctx.runner.scheduler_address()):
        for b in batches:
            if cancel.is_set():
                return
            yield probe_batch(b, o.validate)
        return
    yield from _probe_on_engine(batches, [sum(j.size for j in c) for c in chunks], o, cancel)


def _probe_on_engine(batches: list[list], sizes: list[int], o: _Options,
                     cancel: threading.Event):
    """The batches on the engine (``sizes``: their bytes, by which a Dask engine groups
    them); a batch that fails as a whole is probed again a file a task."""
    from ..services.jobs import Task
    by_key = {str(i): b for i, b in enumerate(batches)}
    retry = []
    with o.ctx.engine(len(batches)) as engine:
        tasks = [Task(k, probe_batch, (b, o.validate), size)
                 for (k, b), size in zip(by_key.items(), sizes)]
        for outcome in engine.run(tasks, cancel):
            if outcome.ok:
                yield outcome.value
            elif len(by_key[outcome.key]) == 1:
                yield [_failed_row(by_key[outcome.key][0], outcome.error)]
            else:
                retry += [[job] for job in by_key[outcome.key]]
        if retry and not cancel.is_set():
            singles = {f"r{i}": b for i, b in enumerate(retry)}
            tasks = [Task(k, probe_batch, (b, o.validate)) for k, b in singles.items()]
            for outcome in engine.run(tasks, cancel):
                yield outcome.value if outcome.ok else [_failed_row(singles[outcome.key][0], outcome.error)]


def _failed_row(job: tuple, error: str) -> dict:
    """The catalogue row of a file whose probe could not finish."""
    path, rel, _ = job
    try:
        st = os.stat(path)
        size, mtime = st.st_size, st.st_mtime_ns
    except OSError:
        return {"path": rel, "missing": True}
    return {"path": rel, "name": os.path.basename(rel).split(".")[0] or os.path.basename(rel),
            "size": size, "mtime_ns": mtime, "error": error, "warnings": "[]",
            "n_warnings": 0, "joint_names": "[]", "validated": 0}
