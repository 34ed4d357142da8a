"""The local engine: worker processes on this machine, one task at a time each.

Workers are started with multiprocessing's "spawn" method: nothing is forked from a
process that runs threads (the TUI starts batches from a worker thread), and a worker
imports only what its tasks need. Each worker caps its own address space (the memory
limit); the parent enforces the time limit by stopping a worker whose task runs too long
and starting another in its place. A worker that dies (killed, out of memory, a crash in
a C extension) costs only its task, which is reported with the cause.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Iterable, Iterator
from multiprocessing.connection import Connection, wait

from .jobs import Limits, Outcome, Task, run_inline

_POLL_S = 0.2


def cores() -> int:
    """The cores this process may use."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def _serve(conn: Connection, memory_bytes: int | None) -> None:
    """A worker's loop: receive a Task, send back its Outcome, until told to stop (None)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)    # the parent decides when to stop
    if memory_bytes:
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        try:
            outcome = run_inline(task)
        except MemoryError:
            outcome = Outcome(task.key, error=Limits(None, memory_bytes).describe_memory()
                              if memory_bytes else "ran out of memory")
            conn.send(outcome)
            return                                  # a fresh worker for what comes next
        conn.send(outcome)


class _Worker:
    def __init__(self, context, limits: Limits):
        self.conn, child = multiprocessing.Pipe()
        self.process = context.Process(target=_serve, args=(child, limits.memory_bytes), daemon=True)
        self.process.start()
        child.close()
        self.task: Task | None = None
        self.deadline = float("inf")

    def give(self, task: Task, timeout_s: float | None) -> None:
        self.task = task
        self.deadline = time.monotonic() + timeout_s if timeout_s else float("inf")
        self.conn.send(task)

    def stop(self, kill: bool = False) -> None:
        if self.process.is_alive():
            if kill:
                self.process.kill()
            else:
                try:
                    self.conn.send(None)
                except OSError:
                    pass
            self.process.join(timeout=2)
            if self.process.is_alive():
                self.process.kill()
                self.process.join()
        self.conn.close()


class LocalEngine:
    """``workers`` processes on this machine (default: one a core)."""

    name = "local"

    def __init__(self, workers: int | None = None, limits: Limits | None = None):
        self.workers = max(1, workers or cores())
        self.limits = limits or Limits.default(self.workers)
        self._context = multiprocessing.get_context("spawn")
        self._idle: list[_Worker] = []

    def run(self, tasks: Iterable[Task], cancel: threading.Event | None = None) -> Iterator[Outcome]:
        queue = deque(tasks)
        running: list[_Worker] = []
        try:
            self._hand_out(queue, running, cancel)
            while running:
                finished = self._collect(running)
                for _, worker, reusable in finished:
                    running.remove(worker)
                    if reusable:
                        self._idle.append(worker)
                    else:
                        worker.stop(kill=True)
                # The next tasks go out before the outcomes are used: a worker does not sit
                # idle while the caller records a result (a catalogue commit, a ledger line).
                self._hand_out(queue, running, cancel)
                for outcome, _, _ in finished:
                    yield outcome
        finally:
            for worker in running:
                worker.stop(kill=True)

    def _hand_out(self, queue: deque, running: list[_Worker], cancel) -> None:
        while queue and len(running) < self.workers and not _set(cancel):
            worker = self._idle.pop() if self._idle else _Worker(self._context, self.limits)
            worker.give(queue.popleft(), self.limits.timeout_s)
            running.append(worker)

    def _collect(self, running: list[_Worker]) -> list[tuple[Outcome, _Worker, bool]]:
        """Wait a little for results, deaths and deadlines: (outcome, worker, reusable)."""
        by_handle = {}
        for worker in running:
            by_handle[worker.conn] = by_handle[worker.process.sentinel] = worker
        finished: dict[int, tuple[Outcome, _Worker, bool]] = {}
        for ready in wait(list(by_handle), timeout=_POLL_S):
            worker = by_handle[ready]
            if id(worker) in finished:
                continue
            outcome = self._receive(worker) if ready is worker.conn else None
            if outcome is None:
                finished[id(worker)] = (self._lost(worker), worker, False)
            else:
                fresh = outcome.error is None or not outcome.error.startswith("stopped at the memory")
                finished[id(worker)] = (outcome, worker, fresh and worker.process.is_alive())
        now = time.monotonic()
        for worker in running:
            if worker.deadline < now and id(worker) not in finished:
                finished[id(worker)] = (Outcome(worker.task.key, error=self.limits.describe_timeout()),
                                        worker, False)
        return list(finished.values())

    @staticmethod
    def _receive(worker: _Worker) -> Outcome | None:
        try:
            return worker.conn.recv()
        except (EOFError, OSError):
            return None

    def _lost(self, worker: _Worker) -> Outcome:
        worker.process.join(timeout=1)
        code = worker.process.exitcode
        if code is not None and code < 0:
            name = signal.Signals(-code).name if -code in signal.valid_signals() else str(-code)
            cause = f"the worker was stopped by {name}"
            if -code == signal.SIGKILL:
                cause += " (often the system running out of memory)"
        else:
            cause = f"the worker exited with status {code}"
        return Outcome(worker.task.key, error=cause)

    def close(self) -> None:
        while self._idle:
            self._idle.pop().stop()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _set(event: threading.Event | None) -> bool:
    return event is not None and event.is_set()
