"""The Dask engine: the same per-file tasks on an existing Dask distributed cluster.

``DaskEngine(address, limits)`` connects a ``distributed.Client`` to a running scheduler
(``dask scheduler``; see docs/scale.md) and has the shape of every engine: ``run(tasks,
cancel)`` yields one :class:`Outcome` per task as each completes. This process stays the
only one that writes the catalogue, the ledger and the report: the workers compute and
send back each outcome (a few hundred bytes), not data to merge.

- **Connecting.** An address nothing answers on is one UsageError within the connect
  timeout (5 s), and so is a scheduler without workers, or a worker that cannot import
  mocapterm or has another version of it.
- **Groups.** A Dask task costs the client and the scheduler a few milliseconds, as much
  as a small file's work, so the engine sends tasks in groups: one Dask task runs a
  group's tasks one after another and returns each one's outcome. A group is sized to
  about ``group_s`` (0.5 s) of work, estimated from the run's completed groups (the
  worker times them) and the tasks' sizes in bytes; until a group has completed, and
  with ``group_s=0``, every task goes alone. A group that fails as a whole (past the time
  limit, its worker lost) is run again one task at a time, so only the task at fault
  fails: such a task has had its time limit twice before it is reported.
- **In flight.** At most ``in_flight_per_thread`` (3) groups a worker thread are on the
  cluster at once; the next is submitted as one completes, so 10^5 files never all go
  to the scheduler, and the client's memory stays bounded. The cluster's threads are
  counted again every few seconds (workers that join are used).
- **A lost worker.** A worker that dies (killed, a crash, its nanny stopping it past its
  ``--memory-limit``) costs the scheduler's retries: its tasks run again on other workers,
  up to ``distributed.scheduler.allowed-failures`` (3) deaths a task, after which the task
  is one failed outcome naming the cause (KilledWorker). A task that raises outside its own
  body (the worker cannot unpickle it) is retried ``retries`` times (Dask's ``retries=``).
- **The time limit** is a client-side deadline per task: its clock starts when the task is
  estimated to start running (when it is submitted while fewer tasks than the cluster's
  threads run, else when a running task ends). Past it the future is cancelled and the
  outcome says the limit. Python cannot stop a running thread, and Dask keeps counting a
  cancelled task's thread as busy until its function returns, so the engine then ends the
  process of the worker running it, and its nanny starts a fresh one (the worker's other
  tasks run again elsewhere, as for a lost worker). A worker without a nanny (``dask worker
  --no-nanny``) is left alone: its thread runs on until the function returns and its result
  is dropped.
- **The memory limit** is the Dask worker's own: ``dask worker --memory-limit SIZE`` with
  its nanny, which restarts a worker past 95% of it (then the lost-worker rule above).
  ``Limits.memory_bytes`` is not applied on Dask workers: a per-task address-space cap
  would cap the whole worker process and every thread in it.
- **Cancel** stops submitting, cancels the tasks not yet started and yields the outcomes of
  the ones running; leaving the iterator early cancels everything still on the cluster.
"""

from __future__ import annotations

import itertools
import math
import os
import socket
import threading
import time
import uuid
from collections import deque
from collections.abc import Iterable, Iterator

from ..errors import UsageError
from .jobs import Limits, Outcome, Task, internal_error, run_inline

CONNECT_TIMEOUT_S = 5.0
RETRIES = 2                     # a task that raises on a worker; a lost worker is the scheduler's
IN_FLIGHT_PER_THREAD = 3
GROUP_S = 0.5                   # the work a Dask task is sized to: its overhead stays ~2%
GROUP_MAX = 64                  # tasks a group holds at most
DEFAULT_PORT = 8786             # dask scheduler's default
INSTALL_HINT = "pip install 'mocapterm[dask]'"
_POLL_S = 0.25                  # the longest wait between looks at deadlines and cancel
_RECOUNT_S = 5.0                # how often the cluster's threads are counted again
_NO_WORKERS_S = 30.0            # how long a run waits for a cluster that lost every worker


def run_task(task: Task) -> Outcome:
    """A task's body on a Dask worker: its outcome, also when it runs out of memory."""
    try:
        return run_inline(task)
    except MemoryError:
        return Outcome(task.key, error="ran out of memory on its Dask worker")


def run_group(tasks: list[Task]) -> tuple[list[Outcome], float]:
    """A group's tasks one after another on a Dask worker: their outcomes, and the seconds
    they took (the client sizes the next groups by it)."""
    start = time.perf_counter()
    outcomes = [run_task(task) for task in tasks]
    return outcomes, time.perf_counter() - start


def mocapterm_version() -> str:
    """The mocapterm version a worker runs (the engine checks them when it connects)."""
    from .. import __version__
    return __version__


def load_distributed():
    """The ``distributed`` module, or the one-line UsageError that says how to install it."""
    try:
        import distributed
    except ImportError:
        raise UsageError("running on a Dask scheduler needs Dask's distributed package: "
                         f"{INSTALL_HINT}") from None
    return distributed


def connect(address: str, timeout_s: float = CONNECT_TIMEOUT_S):
    """A ``distributed.Client`` of the scheduler at ``address``; UsageError in one line
    (within ``timeout_s``) when it cannot be reached."""
    distributed = load_distributed()
    _check_reachable(address, timeout_s)
    try:
        return distributed.Client(address, timeout=timeout_s, set_as_default=False)
    except (OSError, ValueError, TimeoutError) as exc:
        raise UsageError(f"cannot connect to the Dask scheduler at {address}: {_one_line(exc)}") from None


def _check_reachable(address: str, timeout_s: float) -> None:
    """Refuse an address before a Client is made for it: a Client that fails to connect
    leaves a thread behind that delays the exit and prints its own traceback."""
    from distributed.comm.addressing import parse_address, parse_host_port
    try:
        scheme, location = parse_address(address)
        host, port = parse_host_port(location, DEFAULT_PORT)
    except (ValueError, TypeError) as exc:
        raise UsageError(f"--scheduler expects tcp://HOST:PORT, got {address!r} ({_one_line(exc)})") from None
    if scheme not in ("tcp", "tls"):
        return                  # other transports: the Client's own timeout applies
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            pass
    except OSError as exc:
        why = "no answer within {:g} s".format(timeout_s) if isinstance(exc, TimeoutError) else (
            exc.strerror or _one_line(exc))
        raise UsageError(f"cannot reach the Dask scheduler at {address}: {why} "
                         "(is `dask scheduler` running there?)") from None


class DaskEngine:
    """The tasks of a batch on the Dask cluster whose scheduler is at ``address`` (see the
    module docstring for retries, limits and cancelling). ``workers`` is the cluster's
    threads: how many tasks run at once."""

    name = "dask"

    def __init__(self, address: str, limits: Limits | None = None, *,
                 connect_timeout_s: float = CONNECT_TIMEOUT_S, retries: int = RETRIES,
                 in_flight_per_thread: int = IN_FLIGHT_PER_THREAD, group_s: float = GROUP_S):
        self.address = address
        self.limits = limits or Limits.default(1)
        self.retries = retries
        self.in_flight_per_thread = max(1, in_flight_per_thread)
        self.group_s = group_s
        self._distributed = load_distributed()
        self._client = connect(address, connect_timeout_s)
        try:
            self.workers = self._count_threads(connect_timeout_s)
            self._check_versions()
        except BaseException:
            self._client.close()
            raise
        run = uuid.uuid4().hex[:12]             # keys unique on a cluster other clients share
        self._keys = (f"mocapterm-{run}-{n}" for n in itertools.count())
        self._restarts: list[threading.Thread] = []

    # --- the cluster -----------------------------------------------------------------------

    def _count_threads(self, wait_s: float, none_left: str | None = None) -> int:
        """The cluster's worker threads, waiting up to ``wait_s`` for a first worker; with
        none, UsageError saying so (``none_left``: what to add when a run lost them all)."""
        threads = sum(self._client.nthreads().values())
        if threads:
            return threads
        try:
            self._client.wait_for_workers(1, timeout=wait_s)
        except TimeoutError:
            why = f"; {none_left}" if none_left else f" (start some with `dask worker {self.address}`)"
            raise UsageError(f"the Dask scheduler at {self.address} has no workers{why}") from None
        return max(1, sum(self._client.nthreads().values()))

    def _check_versions(self) -> None:
        """Every worker imports mocapterm, at this process's version."""
        mine = mocapterm_version()
        for worker, theirs in self._client.run(mocapterm_version, on_error="return").items():
            if isinstance(theirs, BaseException):
                raise UsageError(f"the Dask worker {worker} cannot run mocapterm ({_one_line(theirs)}): "
                                 f"install mocapterm {mine} on every worker")
            if theirs != mine:
                raise UsageError(f"the Dask worker {worker} has mocapterm {theirs}, this process "
                                 f"{mine}: install the same version on every worker")

    # --- running ---------------------------------------------------------------------------

    def run(self, tasks: Iterable[Task], cancel: threading.Event | None = None) -> Iterator[Outcome]:
        """Yield one Outcome per task as each completes (see the module docstring)."""
        flight = _Flight(self.limits.timeout_s, self.workers)
        groups = _Groups(tasks, self.group_s)
        done = self._distributed.as_completed(loop=self._client.loop, with_results=True,
                                              raise_errors=False)
        recounted = time.monotonic()
        try:
            while True:
                if cancel is not None and cancel.is_set():
                    self._cancel(flight.drop_unstarted())
                    groups.stop()
                else:
                    self._submit(groups, flight, done)
                if not flight:
                    return
                for future, result in _ready(done, flight.wait_s()):
                    group = flight.pop(future.key)
                    if group is not None:           # else it was already timed out
                        yield from self._outcomes(group, future, result, groups)
                yield from self._expire(flight, groups)
                if time.monotonic() - recounted > _RECOUNT_S:
                    flight.threads = self.workers = self._count_threads(_NO_WORKERS_S, "they were lost during the run; what finished is kept")
                    recounted = time.monotonic()
        finally:
            self._cancel(flight.drop_all())

    def _submit(self, groups: "_Groups", flight: "_Flight", done) -> None:
        for _ in range(self.workers * self.in_flight_per_thread - len(flight)):
            group = groups.next()
            if not group:
                return
            future = self._client.submit(run_group, group, key=next(self._keys),
                                         retries=self.retries, pure=False)
            flight.add(future.key, group, future)
            done.add(future)

    def _outcomes(self, group: list[Task], future, result, groups: "_Groups") -> Iterator[Outcome]:
        """The outcomes of a completed future (``result``: what as_completed fetched). A
        group that failed as a whole goes back to be run one task at a time."""
        if future.status == "finished" and isinstance(result, tuple):
            outcomes, seconds = result
            groups.learn(group, seconds)
            yield from outcomes
        elif len(group) > 1:
            groups.retry_alone(group)
        else:
            yield self._outcome(group[0], future, result)

    def _outcome(self, task: Task, future, result) -> Outcome:
        """The Outcome of a task whose future did not finish with its outcomes."""
        if future.status == "error":
            _, exc, tb = result
            import traceback
            return Outcome(task.key, error=self._failure(exc),
                           detail="".join(traceback.format_exception(type(exc), exc, tb)))
        if future.status == "cancelled":
            return Outcome(task.key, error="cancelled on the Dask cluster")
        return Outcome(task.key, error=f"its result was lost on the Dask cluster ({future.status})")

    def _failure(self, exc: BaseException) -> str:
        """One line for a task that failed outside its own body."""
        if isinstance(exc, self._distributed.KilledWorker):
            return (f"its Dask worker died {exc.allowed_failures + 1} times while running it "
                    f"(killed, crashed or past the worker's --memory-limit; the last was "
                    f"{exc.last_worker.address}): see the worker's log")
        if isinstance(exc, ImportError):
            return (f"the Dask worker cannot run it ({_one_line(exc)}): install mocapterm "
                    f"{mocapterm_version()} on every worker")
        return "the Dask worker failed to run it: " + internal_error(exc)

    def _expire(self, flight: "_Flight", groups: "_Groups") -> Iterator[Outcome]:
        """Time out the groups past their deadline, and restart the workers running them.
        The other tasks those workers hold run again elsewhere: their clocks start again.
        A group of several tasks runs again one task at a time; a task alone has failed."""
        overdue = flight.overdue()
        if not overdue:
            return
        stuck = self._workers_holding(overdue)
        entries = [flight.pop(key, keep=True) for key in overdue]
        self._cancel([future for _, future in entries])
        self._restart(sorted(stuck))
        flight.restart_clocks(key for keys in stuck.values() for key in keys)
        for group, _ in entries:
            if len(group) > 1:
                groups.retry_alone(group)
            else:
                yield Outcome(group[0].key, error=self.limits.describe_timeout())

    def _workers_holding(self, keys: list[str]) -> dict[str, list[str]]:
        """The workers that hold one of ``keys``, and every task each holds."""
        wanted = set(keys)
        return {worker: list(held) for worker, held in self._client.processing().items()
                if wanted & set(held)}

    def _restart(self, workers: list[str]) -> None:
        """Stop the processes of the workers that have a nanny, which starts them again:
        the only way to free a thread that runs on past its time limit. A worker without
        a nanny is left as it is (stopping it would lose it)."""
        if not workers:
            return
        info = self._client.scheduler_info(n_workers=-1).get("workers", {})
        with_nanny = [w for w in workers if info.get(w, {}).get("nanny")]
        if with_nanny:      # not restart_workers: its nanny waits 4 s for the stuck thread
            thread = threading.Thread(target=self._client.run, args=(os._exit, 1),
                                      kwargs={"workers": with_nanny, "on_error": "ignore"},
                                      daemon=True)
            thread.start()
            self._restarts.append(thread)

    def _cancel(self, futures: list) -> None:
        if futures:
            try:
                self._client.cancel(futures, force=True)
            except Exception:       # the scheduler is gone: nothing left to cancel there
                pass

    def close(self) -> None:
        """Disconnect from the scheduler (the cluster keeps running)."""
        for thread in self._restarts:
            thread.join(timeout=30)
        self._client.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _Flight:
    """The groups on the cluster, by Dask key: their futures, and clocks for the time limit.

    A group's clock starts when it is estimated to start running: when fewer groups than
    the cluster's threads have a running clock, the oldest waiting group's starts (the
    scheduler hands them out in the order they were submitted)."""

    def __init__(self, timeout_s: float | None, threads: int):
        self.timeout_s = timeout_s
        self.threads = threads
        self.groups: dict[str, tuple[list[Task], object]] = {}
        self.waiting: deque[str] = deque()          # keys whose clock has not started
        self.deadlines: dict[str, float] = {}       # keys estimated running -> deadline

    def __len__(self) -> int:
        return len(self.groups)

    def add(self, key: str, group: list[Task], future) -> None:
        self.groups[key] = (group, future)
        self.waiting.append(key)
        self._start_clocks()

    def pop(self, key: str, keep: bool = False):
        """Forget a group: its tasks (or (tasks, future) with ``keep``); None if unknown."""
        entry = self.groups.pop(key, None)
        self.deadlines.pop(key, None)
        self._start_clocks()
        if entry is None:
            return None
        return entry if keep else entry[0]

    def _start_clocks(self) -> None:
        deadline = time.monotonic() + self.timeout_s if self.timeout_s else math.inf
        while self.waiting and len(self.deadlines) < self.threads:
            key = self.waiting.popleft()
            if key in self.groups:
                self.deadlines[key] = deadline

    def restart_clocks(self, keys) -> None:
        """These tasks start again (their worker was lost): their clocks start anew."""
        for key in keys:
            if self.deadlines.pop(key, None) is not None:
                self.waiting.appendleft(key)
        self._start_clocks()

    def overdue(self) -> list[str]:
        now = time.monotonic()
        return [key for key, deadline in self.deadlines.items() if deadline <= now]

    def wait_s(self) -> float:
        """How long to wait for results before looking at the deadlines again."""
        first = min(self.deadlines.values(), default=math.inf)
        return max(0.0, min(_POLL_S, first - time.monotonic()))

    def drop_unstarted(self) -> list:
        """Forget the tasks whose clock has not started; their futures (to cancel)."""
        keys = [k for k in self.waiting if k in self.groups]
        self.waiting.clear()
        return [self.groups.pop(k)[1] for k in keys]

    def drop_all(self) -> list:
        futures = [future for _, future in self.groups.values()]
        self.groups.clear()
        self.waiting.clear()
        self.deadlines.clear()
        return futures


class _Groups:
    """The run's tasks in groups of about ``group_s`` seconds of work (see the module
    docstring): tasks that failed in a group come first, each alone."""

    def __init__(self, tasks: Iterable[Task], group_s: float):
        self.source = iter(tasks)
        self.group_s = group_s
        self.alone: deque[Task] = deque()           # to run one at a time
        self.held: Task | None = None               # the task that did not fit the last group
        self.done_tasks = self.done_bytes = 0       # what the completed groups held
        self.done_s = 0.0                           # and the seconds they took

    def next(self) -> list[Task]:
        """The next group to submit; empty when every task has been handed out."""
        if self.alone:
            return [self.alone.popleft()]
        first = self._take()
        if first is None:
            return []
        group, budget = [first], self.group_s - self._cost(first)
        while len(group) < GROUP_MAX and budget > 0:
            task = self._take()
            if task is None:
                break
            budget -= self._cost(task)
            if budget < 0:
                self.held = task
                break
            group.append(task)
        return group

    def _take(self) -> Task | None:
        task, self.held = self.held, None
        return task if task is not None else next(self.source, None)

    def _cost(self, task: Task) -> float:
        """The seconds a task is estimated to take: the completed groups' time a byte (a
        task, when sizes are unknown); infinite before any group completed."""
        if not self.done_tasks:
            return math.inf
        per_task = self.done_s / self.done_tasks
        if task.size and self.done_bytes:
            return per_task * task.size / (self.done_bytes / self.done_tasks)
        return per_task

    def learn(self, group: list[Task], seconds: float) -> None:
        self.done_tasks += len(group)
        self.done_bytes += sum(t.size for t in group)
        self.done_s += seconds

    def retry_alone(self, group: list[Task]) -> None:
        self.alone.extend(group)

    def stop(self) -> None:
        """Hand out nothing more."""
        self.source, self.held = iter(()), None
        self.alone.clear()


def _ready(done, wait_s: float) -> list:
    """The (future, result) pairs completed so far, waiting up to ``wait_s`` for a first.
    The check and the wait hold as_completed's condition, so no completion is missed."""
    with done.thread_condition:
        if not done.has_ready() and wait_s > 0:
            done.thread_condition.wait(wait_s)
    return done.next_batch(block=False)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__
