"""Batches: many files through one per-file task, with the same semantics for every command.

A batch keeps going past bad files: each file ends done, failed (with one line saying
why) or skipped (up to date). ``fail_fast`` stops at the first failure instead. The
:class:`Summary` counts them and keeps the failures, so a command can print one summary
line and each failed file once.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field, replace
from typing import Any

from .jobs import Outcome, Task, run_inline

DONE, FAILED, SKIPPED = "done", "failed", "skipped"


@dataclass
class FileResult:
    """What became of one file."""

    path: str
    status: str                     # DONE, FAILED or SKIPPED
    message: str = ""               # why it failed or was skipped, or what was made
    output: str | None = None       # the file written, if any
    data: dict = field(default_factory=dict)    # the operation's figures for this file
    size: int = 0                   # bytes of input, for progress and rates

    @property
    def failed(self) -> bool:
        return self.status == FAILED

    def to_json(self) -> dict:
        out = {"path": self.path, "status": self.status}
        if self.output is not None:
            out["output"] = self.output
        if self.status == FAILED:
            out["error"] = self.message
        elif self.message:
            out["message"] = self.message
        out.update(self.data)
        return out


@dataclass
class Summary:
    """The counts of a batch, and its failed files in the order they failed."""

    total: int = 0
    done: int = 0
    failed: int = 0
    skipped: int = 0
    elapsed_s: float = 0.0
    failures: list[FileResult] = field(default_factory=list)

    def add(self, result: FileResult) -> None:
        setattr(self, result.status, getattr(self, result.status) + 1)
        if result.failed:
            self.failures.append(result)

    @property
    def counted(self) -> int:
        return self.done + self.failed + self.skipped

    @property
    def interrupted(self) -> bool:
        """True when the batch ended before every file had a result."""
        return self.counted < self.total

    def line(self) -> str:
        text = f"{self.done} done, {self.failed} failed, {self.skipped} skipped"
        if self.interrupted:
            text += f" (stopped early: {self.total - self.counted} not run)"
        return text


class Batch:
    """The results of a batch as they complete; ``summary`` is complete once iterated."""

    def __init__(self, results: Iterable[FileResult], paths: list[str], total_bytes: int = 0,
                 cancel: threading.Event | None = None, single: bool = False):
        self._results = results
        self.paths = paths                  # the files, in the order they were given
        self.summary = Summary(total=len(paths))
        self.total_bytes = total_bytes
        self.cancel = cancel or threading.Event()
        self.single = single                # one file named as such, not a batch

    def __iter__(self) -> Iterator[FileResult]:
        """The results as they complete. Stopping early (a ``break``, an exception, closing
        this iterator) closes the results too, so an engine stops its workers and the
        operation finishes its records then rather than when the batch is collected."""
        start = time.perf_counter()
        try:
            for result in self._results:
                self.summary.add(result)
                yield result
        finally:
            self.summary.elapsed_s = time.perf_counter() - start
            close = getattr(self._results, "close", None)
            if close is not None:
                close()

    def in_order(self) -> list[FileResult]:
        """Every result, in the order of the files (they complete in any order)."""
        place = {path: i for i, path in enumerate(self.paths)}
        return sorted(self, key=lambda r: place.get(r.path, len(place)))

    def run(self) -> Summary:
        """Go through the whole batch, ignoring the results one by one. Interrupted (ctrl+c),
        the results are closed before the exception goes on, not when it is collected."""
        results = iter(self)
        try:
            for _ in results:
                pass
        finally:
            results.close()
        return self.summary


@dataclass(frozen=True)
class FileJob:
    """One file of a batch: the task that does it, or a result known without running one."""

    path: str
    task: Task | None = None
    known: FileResult | None = None     # skipped (up to date) or failed before any work
    size: int = 0


def run_jobs(ctx, jobs: list[FileJob], finish: Callable[[FileJob, Outcome], FileResult], *,
             fail_fast: bool = False, cancel: threading.Event | None = None,
             inline_up_to: int = 1, single: bool = False) -> Batch:
    """A batch over ``jobs``: known results first, then the tasks on the context's engine,
    each outcome turned into a FileResult by ``finish`` (in the client process: it may
    record, rename or write a ledger).

    Up to ``inline_up_to`` tasks run in this process, one after another, without workers
    or limits: for one file, or a few cheap ones (metadata reads), starting worker
    processes costs more than the work. ``single``: one file named as such, not a batch
    (the CLI shows its line or its error alone)."""
    cancel = cancel or threading.Event()
    total_bytes = sum(j.size for j in jobs)
    results = _results(ctx, jobs, finish, fail_fast, cancel, inline_up_to)
    return Batch(results, [j.path for j in jobs], total_bytes, cancel, single)


def _results(ctx, jobs, finish, fail_fast, cancel, inline_up_to) -> Iterator[FileResult]:
    pending = {}
    for job in jobs:
        if job.known is not None:
            yield job.known
            if fail_fast and job.known.failed:
                return
        else:
            pending[job.task.key] = job
    if not pending or cancel.is_set():
        return
    for job, outcome in _outcomes(ctx, pending, cancel, inline_up_to):
        result = finish(job, outcome)
        yield result
        if fail_fast and result.failed:
            cancel.set()
            return


def _outcomes(ctx, pending: dict[str, FileJob], cancel, inline_up_to) -> Iterator[tuple[FileJob, Outcome]]:
    if len(pending) <= inline_up_to and not ctx.runner.scheduler_address():
        for job in pending.values():
            if cancel.is_set():
                return
            yield job, run_inline(job.task, ctx.debug)
        return
    with ctx.engine(len(pending)) as engine:
        for outcome in engine.run(_largest_first(pending.values()), cancel):
            yield pending[outcome.key], outcome


def _largest_first(jobs: Iterable[FileJob]) -> list[Task]:
    """The jobs' tasks, the largest files first, each with its file's size: the batch does
    not end waiting on one worker's big file while the others are idle, and an engine
    that groups small tasks (Dask's) knows their sizes."""
    ordered = sorted(jobs, key=lambda j: j.size, reverse=True)
    return [j.task if j.task.size else replace(j.task, size=j.size) for j in ordered]


def result_of(job: FileJob, outcome: Outcome, describe: Callable[[Any], str] | None = None,
              output: str | None = None) -> FileResult:
    """The common ``finish``: done with the task's dict as data, or failed with its error."""
    if not outcome.ok:
        return FileResult(job.path, FAILED, outcome.error, size=job.size)
    value = outcome.value if isinstance(outcome.value, dict) else {}
    return FileResult(job.path, DONE, describe(value) if describe else "", output=output,
                      data=value, size=job.size)
