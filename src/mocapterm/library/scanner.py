"""Scanning an archive into its catalogue: incremental, resumable, on the job runner.

A file is read again only when it is new, or its size or mtime changed and then its hash
too (a touched file only gets its new mtime). Files are probed in batches of ``BATCH`` on
the application context's engine (local worker processes or a Dask cluster), and this
process, the catalogue's one writer, commits each batch's rows as they come back, so an
interrupted scan keeps what it did and the next scan resumes with the rest. A batch that
fails as a whole (past the time or memory limit, or its worker lost) is probed again file
by file, so only the file at fault is recorded with that error. Files gone from the disk
are marked deleted (their tags and notes stay).
"""

from __future__ import annotations

import os
import sqlite3
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import UsageError
from .catalog import Catalog, default_catalog_path
from .probe import probe_batch

BATCH = 48              # files a task probes: amortises the round trip to a worker


@dataclass
class ScanReport:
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


def motion_extensions() -> set[str]:
    from ..io import formats
    return {e.lower() for f in formats() if f.can_read for e in f.extensions}


def _has_extension(name: str, exts: set[str]) -> bool:
    lower = name.lower()
    return any(lower.endswith(e) for e in exts)


def walk(root: str | os.PathLike, all_files: bool = False) -> dict[str, tuple[str, int, int]]:
    """rel path -> (absolute path, size, mtime_ns) of the motion files under root.

    Hidden files and folders (the catalogue's own among them) are skipped; symlinked folders
    are not followed (no loops). Without ``all_files`` only names a format claims are kept.
    """
    exts = motion_extensions()
    root = os.path.abspath(root)
    found: dict[str, tuple[str, int, int]] = {}
    stack = [(root, "")]
    while stack:
        folder, rel_folder = stack.pop()
        try:
            entries = list(os.scandir(folder))
        except OSError:
            continue        # unreadable folder: nothing to catalogue there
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


def plan(found: dict, index: dict, full: bool = False) -> tuple[list[_Job], int, list[str]]:
    """Which files to read: (jobs, unchanged count, paths to mark deleted)."""
    jobs, unchanged = [], 0
    for rel, (path, size, mtime) in found.items():
        old = index.get(rel)
        if old is None or full:
            jobs.append(_Job(path, rel, None, old is None))
            continue
        old_size, old_mtime, old_hash, deleted = old
        if (size, mtime) == (old_size, old_mtime) and not deleted:
            unchanged += 1
        elif size == old_size and old_hash:
            jobs.append(_Job(path, rel, old_hash, False))   # maybe only touched: hash decides
        else:
            jobs.append(_Job(path, rel, None, False))
    gone = [rel for rel, (_, _, _, deleted) in index.items() if not deleted and rel not in found]
    return jobs, unchanged, gone


def scan(root: str | os.PathLike, catalog: str | os.PathLike | None = None, *,
         ctx=None, workers: int | None = None, validate: bool = False, full: bool = False,
         all_files: bool = False, progress=None, cancel: threading.Event | None = None) -> ScanReport:
    """Bring the catalogue of ``root`` up to date; see the module docstring.

    The probes run on ``ctx``'s engine (default: the active application context);
    ``workers=1`` probes in this process instead, without workers or limits.
    ``progress(done, total)`` is called as files are read; setting ``cancel`` stops the scan
    after the batches in flight (everything recorded so far is kept).
    """
    from ..services.context import active
    start = time.perf_counter()
    root = Path(root).resolve()
    cat_path = Path(catalog) if catalog else default_catalog_path(root)
    report = ScanReport(str(root), str(cat_path))
    ctx = ctx or active()
    if workers is not None and workers > 1:
        ctx = ctx.with_runner(jobs=workers)
    options = _Options(ctx, workers == 1, validate, full, all_files, progress, cancel)
    try:
        _scan_into(cat_path, root, report, options)
    except sqlite3.OperationalError as exc:     # locked by another writer past the timeout, disk full
        raise UsageError(f"{cat_path}: {exc}; what was read so far is kept") from None
    report.elapsed_s = time.perf_counter() - start
    return report


@dataclass
class _Options:
    ctx: object
    inline: bool
    validate: bool
    full: bool
    all_files: bool
    progress: object
    cancel: threading.Event | None


def _scan_into(cat_path: Path, root: Path, report: ScanReport, o: _Options) -> None:
    with Catalog(cat_path, root, create=True) as cat:
        found = walk(root, o.all_files)
        report.found = len(found)
        jobs, report.unchanged, gone = plan(found, cat.stat_index(), o.full)
        report.deleted = cat.mark_deleted(gone) if gone else 0
        new = {j.rel for j in jobs if j.is_new}
        done = 0
        if o.progress:
            o.progress(0, len(jobs))
        try:
            for batch in _probe_all(jobs, o):
                _record(cat, batch, report, new, o.all_files)
                done += len(batch)
                if o.progress:
                    o.progress(done, len(jobs))
        except KeyboardInterrupt:
            report.interrupted = True
        report.interrupted = report.interrupted or bool(o.cancel and o.cancel.is_set())
        cat.set_meta("last_scan", str(time.time()))


def _record(cat: Catalog, batch: list[dict], report: ScanReport, new: set[str],
            all_files: bool) -> None:
    touched, rows = [], []
    for row in batch:
        if row.get("missing"):
            continue
        if row.get("unchanged"):
            touched.append((row["path"], row["size"], row["mtime_ns"]))
            continue
        if all_files and row.get("unrecognised"):
            continue        # --all-files: a file no format claims is simply not a motion file
        rows.append(row)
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


def _probe_all(jobs: list[_Job], o: _Options):
    """Yield probe results batch by batch, as batches complete."""
    batches = [[(j.path, j.rel, j.known_hash) for j in jobs[i:i + BATCH]]
               for i in range(0, len(jobs), BATCH)]
    if o.inline or (len(batches) == 1 and not o.ctx.runner.scheduler_address()):
        for b in batches:
            if o.cancel and o.cancel.is_set():
                return
            yield probe_batch(b, o.validate)
        return
    yield from _probe_on_engine(batches, o)


def _probe_on_engine(batches: list[list], o: _Options):
    from ..services.jobs import Task
    by_key = {str(i): b for i, b in enumerate(batches)}
    retry = []
    with o.ctx.engine(len(batches)) as engine:
        tasks = [Task(k, probe_batch, (b, o.validate)) for k, b in by_key.items()]
        for outcome in engine.run(tasks, o.cancel):
            if outcome.ok:
                yield outcome.value
            elif len(by_key[outcome.key]) == 1:
                yield [_failed_row(by_key[outcome.key][0], outcome.error)]
            else:
                retry += [[job] for job in by_key[outcome.key]]
        if retry and not (o.cancel and o.cancel.is_set()):
            singles = {f"r{i}": b for i, b in enumerate(retry)}
            tasks = [Task(k, probe_batch, (b, o.validate)) for k, b in singles.items()]
            for outcome in engine.run(tasks, o.cancel):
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
