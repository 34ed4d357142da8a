"""The local engine: worker processes on this machine, one task at a time each.

Workers are plain child processes (``mocapterm.services.worker``) that take pickled tasks
over a pair of pipes: nothing is forked from a process that runs threads (the TUI starts
batches from a worker thread), nothing re-runs the parent's main script, and a worker
imports only what its tasks need. Each worker caps its own address space (the memory
limit); the parent enforces the time limit by stopping a worker whose task runs too long
and starting another in its place. A worker that dies (killed, out of memory, a crash in
a C extension) costs only its task, which is reported with the cause.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Iterable, Iterator
from multiprocessing.connection import Connection, wait

from .jobs import Limits, Outcome, Task
from .worker import READY

_POLL_S = 0.2


def cores() -> int:
    """The cores this process may use."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


class _Worker:
    def __init__(self, limits: Limits):
        to_child, inbox = os.pipe()
        outbox, from_child = os.pipe()
        cmd = [sys.executable, "-m", "mocapterm.services.worker", str(to_child), str(from_child),
               str(limits.memory_bytes or 0)]
        self.process = subprocess.Popen(cmd, pass_fds=(to_child, from_child),
                                        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
        os.close(to_child)
        os.close(from_child)
        self.inbox = Connection(inbox, readable=False)      # what the worker reads
        self.conn = Connection(outbox, writable=False)      # what it answers
        self.inbox.send(sys.path)
        self.task: Task | None = None
        self.ready = False
        self.timeout_s = limits.timeout_s
        self.deadline = float("inf")

    def give(self, task: Task) -> None:
        """Hand over a task; its time starts once the worker is ready (a worker's start-up,
        slow on a loaded machine, is not the task's)."""
        self.task = task
        self.deadline = float("inf")
        if self.ready:
            self._start_clock()
        self.inbox.send(task)

    def became_ready(self) -> None:
        self.ready = True
        if self.task is not None:
            self._start_clock()

    def _start_clock(self) -> None:
        self.deadline = time.monotonic() + self.timeout_s if self.timeout_s else float("inf")

    @property
    def alive(self) -> bool:
        return self.process.poll() is None

    def stop(self, kill: bool = False) -> None:
        self.ask_to_stop(kill)
        self.wait_stopped()

    def ask_to_stop(self, kill: bool = False) -> None:
        """Tell the worker to exit after its task (or kill it); ``wait_stopped`` waits."""
        if not self.alive:
            return
        if kill:
            self.process.kill()
            return
        try:
            self.inbox.send(None)
        except OSError:
            pass

    def wait_stopped(self) -> None:
        try:
            self.process.wait(timeout=2)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self.inbox.close()
        self.conn.close()

    def exit_status(self) -> int | None:
        try:
            return self.process.wait(timeout=1)
        except subprocess.TimeoutExpired:
            return None


class LocalEngine:
    """``workers`` processes on this machine (default: one a core)."""

    name = "local"

    def __init__(self, workers: int | None = None, limits: Limits | None = None):
        self.workers = max(1, workers or cores())
        self.limits = limits or Limits.default(self.workers)
        self._idle: list[_Worker] = []

    def run(self, tasks: Iterable[Task], cancel: threading.Event | None = None) -> Iterator[Outcome]:
        queue = deque(tasks)
        running: list[_Worker] = []
        try:
            self._hand_out(queue, running, cancel)
            while running and not _set(cancel):     # (cancelled: the finally stops them)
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
                worker.ask_to_stop(kill=True)
            for worker in running:
                worker.wait_stopped()

    def _hand_out(self, queue: deque, running: list[_Worker], cancel) -> None:
        while queue and len(running) < self.workers and not _set(cancel):
            worker = self._idle.pop() if self._idle else _Worker(self.limits)
            worker.give(queue.popleft())
            running.append(worker)

    def _collect(self, running: list[_Worker]) -> list[tuple[Outcome, _Worker, bool]]:
        """Wait a little for results, deaths and deadlines: (outcome, worker, reusable)."""
        by_conn = {worker.conn: worker for worker in running}   # a worker that dies closes its own
        finished: dict[int, tuple[Outcome, _Worker, bool]] = {}
        for conn in wait(list(by_conn), timeout=_POLL_S):
            worker = by_conn[conn]
            outcome = self._receive(worker)
            if outcome == READY:
                worker.became_ready()
            elif outcome is None:
                finished[id(worker)] = (self._lost(worker), worker, False)
            else:       # a worker that ran out of memory exits: a fresh one takes the next task
                reusable = outcome.error != self.limits.describe_memory() and worker.alive
                finished[id(worker)] = (outcome, worker, reusable)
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
        code = worker.exit_status()
        if code is not None and code < 0:
            name = signal.Signals(-code).name if -code in signal.valid_signals() else str(-code)
            cause = f"the worker was stopped by {name}"
            if -code == signal.SIGKILL:
                cause += " (often the system running out of memory)"
        else:
            cause = f"the worker exited with status {code}"
        return Outcome(worker.task.key, error=cause)

    def close(self) -> None:
        """Stop the idle workers, all at once: each takes tens of milliseconds to exit."""
        for worker in self._idle:
            worker.ask_to_stop()
        while self._idle:
            self._idle.pop().wait_stopped()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _set(event: threading.Event | None) -> bool:
    return event is not None and event.is_set()
