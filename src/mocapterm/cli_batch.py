"""What every batch command shares on the command line: the runner options, the progress
display and the ending.

Options (``batch_options``): ``--jobs N`` (worker processes, default one per core),
``--scheduler tcp://HOST:PORT`` (a Dask cluster; or $MOCAPTERM_SCHEDULER), ``--timeout
SECONDS`` and ``--memory-limit SIZE`` per file, ``--fail-fast``.

Display (``show_batch``): on a terminal a rich progress bar on stderr (files, bytes, rate,
time left) with one line per failed file printed above it; on a pipe, one plain line per
file on stderr (a command may leave its skipped files out: scan's unchanged ones); with
``--json``, one JSON object per file on stdout as each completes. At the end one summary
line (N done, M failed, K skipped), each failed file on its own line, and the exit status
1 if any failed (130 after ctrl+c, 143 after SIGTERM).
"""

from __future__ import annotations

import functools
import json
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import click

from .text import printable

if TYPE_CHECKING:       # the services are imported when a batch runs, not at every start
    from .services.batch import Batch, FileResult


# The inputs of a batch command: they must exist, but an unreadable one is a failed file of
# the batch ("PATH: cannot read: permission denied", exit 1), not a usage error.
INPUTS = click.Path(exists=True, readable=False, path_type=Path)


def batch_options(command):
    """Add the runner options to a click command; it receives ``ctx`` (an AppContext with
    those settings) and ``fail_fast``."""

    @functools.wraps(command)
    def wrapper(*args, jobs=None, scheduler=None, timeout=None, memory_limit=None, **kwargs):
        from .services.context import RunnerSettings, active
        from .services.jobs import parse_bytes
        settings = RunnerSettings(jobs=jobs or None, scheduler=scheduler, timeout_s=timeout,
                                  memory_bytes=parse_bytes(memory_limit) if memory_limit else None)
        ctx = active().with_runner(**settings.__dict__)
        ctx.debug = bool(click.get_current_context().meta.get("mocapterm.debug"))
        return command(*args, ctx=ctx, **kwargs)

    for option in reversed(_OPTIONS):
        wrapper = option(wrapper)
    return wrapper


_OPTIONS = (
    click.option("--jobs", "-j", type=click.IntRange(0, 256), default=None,
                 help="Worker processes (default 0: one per core)."),
    click.option("--scheduler", metavar="tcp://HOST:PORT",
                 help="Run on this Dask scheduler's workers (default: $MOCAPTERM_SCHEDULER, "
                      "else local workers; docs/scale.md)."),
    click.option("--timeout", type=click.FloatRange(0, min_open=True), default=None,
                 help="Seconds one file may take before it is stopped and counted failed "
                      "(default 300, or $MOCAPTERM_TIMEOUT)."),
    click.option("--memory-limit", metavar="SIZE",
                 help="Memory one file may take, e.g. 2GB (default: the machine's memory "
                      "shared between the workers, at most 8GB)."),
    click.option("--fail-fast", is_flag=True, help="Stop at the first file that fails."),
)


def show_batch(batch: Batch, *, as_json: bool = False, label: str = "working",
               line: Callable[[FileResult], str | None] | None = None,
               end: Callable[[], None] | None = None) -> None:
    """Run ``batch`` showing its progress (see the module docstring), print its summary and
    exit 1 if a file failed (130 if interrupted, 143 if terminated). A single file named
    as such (not a batch: ``batch.single``) gets its one line, or its error alone, and no
    summary.

    ``line(result)`` is a file's plain line on a pipe; None leaves the file out there (it
    is still counted, and still gets its JSON object). ``end()`` prints what the command
    adds after the summary line (interrupted or not), before the exit status."""
    line = line or _default_line
    if batch.single:
        return _show_one(batch, as_json, line)
    tty = sys.stderr.isatty() and not as_json
    with _Progress(label, batch, enabled=tty) as progress:
        results = iter(batch)
        try:
            for result in results:
                progress.advance(result)
                if as_json:
                    click.echo(json.dumps(result.to_json(), ensure_ascii=True))
                elif result.failed:
                    progress.echo(f"error: {printable(failure_line(result))}")
                elif not tty and (text := line(result)) is not None:
                    progress.echo(printable(text))
        except KeyboardInterrupt as exc:    # ctrl+c, or SIGTERM (signals.Terminated)
            from . import signals
            batch.cancel.set()
            results.close()         # the workers stopped, the operation's records finished
            progress.echo(f"error: {signals.describe(exc)}; run the same command again to go on")
            _summarize(batch, as_json, end)
            sys.exit(signals.exit_status(exc))
        finally:
            results.close()         # on any error too (a locked catalogue, a closed pipe)
    _summarize(batch, as_json, end)
    if batch.summary.failed:
        sys.exit(1)


def _show_one(batch: Batch, as_json: bool, line) -> None:
    for result in batch:
        if as_json and not result.failed:
            click.echo(json.dumps(result.data, indent=2))
        if result.failed:
            click.echo(f"error: {printable(result.message)}", err=True)
            sys.exit(1)
        if not as_json:
            click.echo(printable(line(result)), err=True)


def failure_line(result: FileResult) -> str:
    """``path: why``, once (reader errors already start with the file's name)."""
    if result.message.startswith(result.path):
        return result.message
    return f"{result.path}: {result.message}"


def _default_line(result: FileResult) -> str:
    target = f" -> {result.output}" if result.output else ""
    return f"{result.path}{target}: {result.status}" + (f" ({result.message})" if result.message else "")


def _summarize(batch: Batch, as_json: bool, end: Callable[[], None] | None) -> None:
    summary = batch.summary
    click.echo(f"{summary.line()} ({summary.elapsed_s:.1f} s)", err=True)
    if not as_json and sys.stderr.isatty() and summary.failures:
        click.echo("failed:", err=True)
        for failure in summary.failures:
            click.echo(f"  {printable(failure_line(failure))}", err=True)
    if end is not None:
        end()


class _Progress:
    """A rich progress bar on stderr (terminal only), with lines printed above it."""

    UPDATE_S = 0.05     # the bar redraws 10 times a second: more updates are only cost

    def __init__(self, label: str, batch: Batch, enabled: bool):
        self.label, self.batch, self.enabled = label, batch, enabled
        self.bar = self.files = None
        self.unshown, self.shown_at = 0, 0.0       # bytes not yet on the bar, and when it was

    def __enter__(self):
        if self.enabled:
            from rich.console import Console
            from rich.progress import (BarColumn, DownloadColumn, Progress, TextColumn,
                                       TimeRemainingColumn, TransferSpeedColumn)
            self.bar = Progress(TextColumn("{task.description}"), BarColumn(), DownloadColumn(),
                                TransferSpeedColumn(), TimeRemainingColumn(),
                                console=Console(stderr=True), transient=True)
            self.bar.start()
            total = self.batch.total_bytes or None
            self.files = self.bar.add_task(self.label, total=total)
        return self

    def advance(self, result: FileResult) -> None:
        """Count a file on the bar, updated at most every UPDATE_S (a rescan skips 10^5
        files in a fraction of a second; updating the bar for each would take longer)."""
        if self.bar is None:
            return
        self.unshown += result.size
        now = time.monotonic()
        if now - self.shown_at < self.UPDATE_S:
            return
        summary = self.batch.summary
        self.bar.update(self.files, advance=self.unshown,
                        description=f"{self.label} {summary.counted}/{summary.total}")
        self.unshown, self.shown_at = 0, now

    def echo(self, text: str) -> None:
        if self.bar is not None:
            self.bar.console.print(text, markup=False, highlight=False, soft_wrap=True)
        else:
            click.echo(text, err=True)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.stop()


@contextmanager
def progress_bar(label: str, enabled: bool = True) -> Iterator[Callable[[int, int], None]]:
    """A rich progress bar on stderr for work that is not a batch of files (comparing
    clips, searching transitions): yields ``update(done, total)``, which does nothing when
    the bar is disabled or stderr is not a terminal."""
    if not enabled or not sys.stderr.isatty():
        yield lambda done, total: None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn
    with Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                  TimeRemainingColumn(), console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(label, total=None)
        yield lambda done, total: bar.update(task, completed=done, total=total)
