"""The job runner's vocabulary: a task, its outcome, the limits, and what an engine is.

A task is a plain module-level function and its arguments, so the same task runs in this
process, in a local worker process or on a Dask worker. An engine runs tasks and yields
one outcome per task as each completes, in completion order. A task that raises, runs past
the time limit, goes over the memory limit or loses its worker has an outcome with
``error`` set (one line); it never stops the other tasks.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any, Protocol

from ..errors import MocaptermError

DEFAULT_TIMEOUT_S = 300.0
MEMORY_ENV = "MOCAPTERM_MEMORY_LIMIT"
TIMEOUT_ENV = "MOCAPTERM_TIMEOUT"


@dataclass(frozen=True)
class Task:
    """One unit of work: ``fn(*args)``, known by ``key`` (unique within a run)."""

    key: str
    fn: Callable[..., Any]
    args: tuple = ()
    size: int = 0           # the bytes it reads, for progress and rates


@dataclass(frozen=True)
class Outcome:
    """What became of one task: its return value, or a one-line error."""

    key: str
    value: Any = None
    error: str | None = None
    detail: str = ""        # the traceback of an internal error (shown with --debug)

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class Limits:
    """What one task may take: wall-clock seconds and bytes of address space (None: no limit)."""

    timeout_s: float | None = DEFAULT_TIMEOUT_S
    memory_bytes: int | None = None

    @classmethod
    def default(cls, workers: int) -> "Limits":
        """The time limit from MOCAPTERM_TIMEOUT (default 300 s); the memory limit from
        MOCAPTERM_MEMORY_LIMIT, else the machine's memory shared between the workers
        (at least 1 GiB, at most 8 GiB each)."""
        timeout = float(os.environ.get(TIMEOUT_ENV, DEFAULT_TIMEOUT_S))
        memory = os.environ.get(MEMORY_ENV)
        return cls(timeout if timeout > 0 else None,
                   parse_bytes(memory) if memory else default_memory_limit(workers))

    def describe_timeout(self) -> str:
        return f"stopped after the time limit of {self.timeout_s:g} s (--timeout)"

    def describe_memory(self) -> str:
        if not self.memory_bytes:
            return "ran out of memory"
        return f"stopped at the memory limit of {self.memory_bytes / 2**20:.0f} MiB (--memory-limit)"


def default_memory_limit(workers: int) -> int:
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        total = 8 * 2**30
    return int(min(8 * 2**30, max(2**30, total // max(1, workers))))


_UNITS = {"": 1, "b": 1, "k": 2**10, "kb": 2**10, "kib": 2**10, "m": 2**20, "mb": 2**20,
          "mib": 2**20, "g": 2**30, "gb": 2**30, "gib": 2**30}


def parse_bytes(text: str) -> int:
    """'512MB', '2G', '1073741824' -> bytes (binary units)."""
    from ..errors import UsageError
    s = text.strip().lower()
    digits = s.rstrip("abcdefghijklmnopqrstuvwxyz ")
    unit = s[len(digits):].strip()
    try:
        value = float(digits)
    except ValueError:
        value = -1.0
    if unit not in _UNITS or not value > 0:
        raise UsageError(f"expected a memory size such as 512MB or 2GB, got {text!r}")
    return int(value * _UNITS[unit])


class Engine(Protocol):
    """Runs tasks; the local engine and the Dask engine both have this shape."""

    name: str
    workers: int

    def run(self, tasks: Iterable[Task], cancel: threading.Event | None = None) -> Iterator[Outcome]:
        """Yield one Outcome per task as each completes. Setting ``cancel`` stops handing
        out tasks and stops the ones running (they give no outcome); the iterator ends."""

    def close(self) -> None:
        """Stop the workers this engine started."""


def run_inline(task: Task, debug: bool = False) -> Outcome:
    """Run a task in this process (no limits): the one-file path, and each worker's body.
    With ``debug`` an error is raised, not reported (the CLI's --debug traceback)."""
    if debug:
        return Outcome(task.key, value=task.fn(*task.args))
    try:
        return Outcome(task.key, value=task.fn(*task.args))
    except MemoryError:
        raise
    except MocaptermError as exc:
        return Outcome(task.key, error=str(exc))
    except Exception as exc:    # a reader's or codec's bug: one line, never the batch
        import traceback
        return Outcome(task.key, error=internal_error(exc), detail=traceback.format_exc())


def internal_error(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"internal error: {type(exc).__name__}" + (f": {text}" if text else "")
