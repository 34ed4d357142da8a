"""The local engine: outcomes as tasks complete, and each kind of failure costing only its task."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest

from mocapterm.errors import FormatError
from mocapterm.services import AppContext, Limits, Task
from mocapterm.services.batch import FileJob, result_of, run_jobs
from mocapterm.services.jobs import parse_bytes
from mocapterm.services.local import LocalEngine


# Tasks run in spawned workers, so they are module-level functions of an importable module.

def square(x):
    return x * x


def sleep_then(x, seconds):
    time.sleep(seconds)
    return x


def refuse(x):
    raise FormatError(f"clip{x}.bvh", "expected HIERARCHY", line=1)


def buggy(x):
    return {}["missing"]


def hog(x):
    return bytearray(2 * 2**30)         # past a 512 MiB limit


def die(x):
    os.kill(os.getpid(), signal.SIGKILL)


def by_key(outcomes):
    return {o.key: o for o in outcomes}


def test_outcomes_come_as_tasks_complete():
    """A slow task does not hold back the fast ones behind it (completion order)."""
    tasks = [Task("slow", sleep_then, ("slow", 1.5))] + [Task(str(i), square, (i,)) for i in range(6)]
    with LocalEngine(2, Limits(timeout_s=30)) as engine:
        order = [o.key for o in engine.run(tasks)]
    assert sorted(order) == sorted(t.key for t in tasks)
    assert order[-1] == "slow"


def test_each_failure_costs_only_its_task():
    tasks = [Task("ok", square, (3,)), Task("refused", refuse, (1,)), Task("bug", buggy, (1,)),
             Task("slow", sleep_then, (1, 60)), Task("hog", hog, (1,)), Task("dies", die, (1,)),
             Task("ok2", square, (4,))]
    start = time.monotonic()
    with LocalEngine(2, Limits(timeout_s=3, memory_bytes=512 * 2**20)) as engine:
        got = by_key(engine.run(tasks))
    assert time.monotonic() - start < 40                        # the slow one was stopped
    assert got["ok"].value == 9 and got["ok2"].value == 16
    assert got["refused"].error == "clip1.bvh:1: expected HIERARCHY"
    assert got["bug"].error == "internal error: KeyError: 'missing'" and "Traceback" in got["bug"].detail
    assert got["slow"].error == "stopped after the time limit of 3 s (--timeout)"
    assert got["hog"].error == "stopped at the memory limit of 512 MiB (--memory-limit)"
    assert "stopped by SIGKILL" in got["dies"].error


def test_cancel_stops_handing_out_tasks():
    cancel = threading.Event()
    tasks = [Task(str(i), sleep_then, (i, 0.3)) for i in range(20)]
    with LocalEngine(2, Limits(timeout_s=30)) as engine:
        seen = []
        for outcome in engine.run(tasks, cancel):
            seen.append(outcome.key)
            cancel.set()
    assert 1 <= len(seen) <= 3


def test_a_batch_keeps_going_and_fail_fast_stops():
    ctx = AppContext().with_runner(jobs=2)
    jobs = [FileJob(f"f{i}", Task(f"f{i}", refuse if i == 2 else square, (i,))) for i in range(6)]
    batch = run_jobs(ctx, jobs, result_of)
    results = batch.in_order()
    assert [r.status for r in results] == ["done", "done", "failed", "done", "done", "done"]
    assert batch.summary.line() == "5 done, 1 failed, 0 skipped"
    assert [f.path for f in batch.summary.failures] == ["f2"]
    quick = run_jobs(ctx.with_runner(jobs=1), jobs, result_of, fail_fast=True)
    quick.run()
    assert quick.summary.failed == 1 and quick.summary.interrupted
    assert quick.summary.done < 5


def test_memory_sizes():
    assert parse_bytes("512MB") == 512 * 2**20 and parse_bytes("2g") == 2 * 2**30
    assert parse_bytes("1024") == 1024
    for bad in ("lots", "-1GB", "0", "3 parsecs"):
        with pytest.raises(Exception, match="expected a memory size"):
            parse_bytes(bad)
