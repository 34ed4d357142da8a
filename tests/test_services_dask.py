"""The Dask engine against the local one, on a two-worker LocalCluster this module starts
on localhost: the same catalogue rows, report rows and .mcz bytes; a failing file, a task
past the time limit and a lost worker each one failed outcome; a bad address one line."""

from __future__ import annotations

import dataclasses
import logging
import os
import shutil
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from .conftest import corpus_files
from mocapterm.errors import UsageError
from mocapterm.services import AppContext, Limits, Task
from mocapterm.services.compression import CompressRequest, compress, report

distributed = pytest.importorskip("distributed")
dask_engine = pytest.importorskip("mocapterm.services.dask_engine")

# Small real files (fast to compress; t-pose.bvh lacks ROOT and reads with a warning), one
# a format reads but not as a skeleton (C3D), and two bad ones: an empty TRC, and
# walk-cycle.bvh cut inside its hierarchy (made by the archive fixture).
GOOD = [("bvh", "walk-cycle.bvh"), ("bvh", "Swagger2.bvh"), ("bvh", "rest.bvh"),
        ("bvh", "t-pose.bvh"), ("c3d", "others__MyCube.c3d")]
BAD = [("trc", "Empty.trc")]
TRUNCATED = "bvh/truncated.bvh"


@pytest.fixture(scope="module")
def cluster():
    """Two worker processes of one thread each; a worker lost twice fails its task. A task
    goes to a worker only when a thread is free there (saturation 1.0, as docs/scale.md
    advises), so a worker that dies takes no queued task with it.

    The tests kill workers on purpose, and their nannies start them again. LocalCluster
    closes a worker's nanny for good when, 15 s (``lost-worker-timeout``) after one of its
    deaths, no worker of that name is there: on a loaded machine that moment can fall in
    a later restart, and the cluster would go on with one worker. So that timeout is an
    hour here, set for as long as the cluster lives (it is read at each death)."""
    import dask
    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.scheduler.worker-saturation": 1.0,
                          "distributed.deploy.lost-worker-timeout": "1h"}):
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                           host="127.0.0.1", dashboard_address=None,
                                           # its HTTP routes on a free port of localhost only
                                           scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                           silence_logs=logging.CRITICAL)
        yield cluster
        cluster.close()


@pytest.fixture(scope="module")
def address(cluster) -> str:
    return cluster.scheduler_address


@pytest.fixture(scope="module")
def archive(tmp_path_factory, corpus) -> Path:
    root = tmp_path_factory.mktemp("dask") / "archive"
    for folder, name in GOOD + BAD:
        found = corpus_files(folder, name)
        assert found, f"the corpus has no {folder}/{name}"
        (root / folder).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(found[0], root / folder / name)
    (root / TRUNCATED).write_bytes((root / "bvh" / "walk-cycle.bvh").read_bytes()[:300])
    return root


@pytest.fixture(scope="module")
def whole_corpus(tmp_path_factory, corpus) -> Path:
    """The whole corpus (every format, 66 files, good and bad), and the truncated BVH: more
    files than the cluster has threads, so the Dask engine sends most of them in groups."""
    root = tmp_path_factory.mktemp("dask") / "corpus"
    shutil.copytree(corpus, root, ignore=shutil.ignore_patterns("*.md", "*.txt", ".*"))
    (root / TRUNCATED).write_bytes((root / "bvh" / "walk-cycle.bvh").read_bytes()[:300])
    return root


def _engines(address):
    return {"local": AppContext().with_runner(jobs=2),
            "dask": AppContext().with_runner(scheduler=address)}


def _catalogue_rows(path: Path) -> list[tuple]:
    db = sqlite3.connect(path)
    try:
        columns = [c[1] for c in db.execute("PRAGMA table_info(clips)")
                   if c[1] not in ("id", "scanned_at", "deleted_at")]
        rows = db.execute(f"SELECT {', '.join(columns)} FROM clips ORDER BY path").fetchall()
        text = db.execute("SELECT c.path, t.joint_names, t.warnings FROM clips c "
                          "JOIN clip_text t ON t.id = c.id ORDER BY c.path").fetchall()
    finally:
        db.close()
    return rows + text


def test_scan_gives_the_same_catalogue_rows(address, whole_corpus, tmp_path):
    from mocapterm.library import scan
    rows, errors = {}, {}
    for name, ctx in _engines(address).items():
        catalog = tmp_path / f"{name}.sqlite"
        result = scan(whole_corpus, catalog, ctx=ctx)
        errors[name] = sorted(result.error_paths)
        rows[name] = _catalogue_rows(catalog)
    assert rows["dask"] == rows["local"]
    assert errors["dask"] == errors["local"]
    assert TRUNCATED in errors["local"] and len(rows["local"]) > 2 * 60


def test_lossless_report_gives_the_same_rows(address, whole_corpus):
    timeless = lambda row: dataclasses.replace(row, encode_s=0.0, decode_s=0.0)   # noqa: E731
    rows = {name: [timeless(r) for r in report(ctx, [whole_corpus], ["lossless"])]
            for name, ctx in _engines(address).items()}
    assert rows["dask"] == rows["local"]
    failed = [Path(r.path).name for r in rows["local"] if r.error]
    assert "truncated.bvh" in failed and len(rows["local"]) - len(failed) > 30
    assert all(r.payload_bytes > 0 for r in rows["local"] if not r.error)


def test_compress_writes_the_same_containers(address, whole_corpus, tmp_path):
    outputs, results = {}, {}
    for name, ctx in _engines(address).items():
        out = tmp_path / name
        batch = compress(ctx, CompressRequest(inputs=(whole_corpus,), output=out))
        results[name] = sorted((Path(r.path).name, r.status, r.message) for r in batch)
        outputs[name] = {p.relative_to(out): p.read_bytes() for p in out.rglob("*.mcz")}
    assert results["dask"] == results["local"]
    assert outputs["dask"] == outputs["local"]
    assert ("truncated.bvh", "failed") in [r[:2] for r in results["dask"]]
    assert len(outputs["dask"]) == sum(r[1] == "done" for r in results["dask"]) > 30


def test_relative_paths_name_the_same_files_on_workers_elsewhere(address, archive, tmp_path,
                                                                 monkeypatch):
    """Dask workers run in folders of their own: the archive and the output folder given
    relative to this process's folder are still the ones the workers read and write."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(archive.parent)
    ctx = AppContext().with_runner(scheduler=address)
    with distributed.Client(address, set_as_default=False) as client:
        before = client.run(os.getcwd)
        client.run(os.chdir, str(elsewhere))
        try:
            batch = compress(ctx, CompressRequest(inputs=(Path(archive.name),), output=Path("out")))
            results = sorted((Path(r.path).name, r.status) for r in batch)
        finally:
            for worker, folder in before.items():
                client.run(os.chdir, folder, workers=[worker])
    assert ("walk-cycle.bvh", "done") in results
    assert len(list((archive.parent / "out").rglob("*.mcz"))) == 4
    assert not list(elsewhere.iterdir())


def test_a_task_past_the_time_limit_fails_alone(address):
    tasks = [Task("slow", time.sleep, (60,))] + [Task(f"quick{i}", abs, (-i,)) for i in range(8)]
    start = time.monotonic()
    with dask_engine.DaskEngine(address, Limits(timeout_s=3.0)) as engine:
        outcomes = {o.key: o for o in engine.run(tasks)}
    assert time.monotonic() - start < 30        # the sleeping thread was not waited for
    assert "time limit of 3 s" in outcomes["slow"].error
    assert [(outcomes[f"quick{i}"].value, outcomes[f"quick{i}"].error) for i in range(8)] == [
        (i, None) for i in range(8)]
    _wait_for_workers(address, 2)


def test_a_lost_worker_fails_its_task_alone(address):
    tasks = [Task(f"quick{i}", abs, (-i,)) for i in range(4)] + [Task("dies", os._exit, (1,))]
    with dask_engine.DaskEngine(address, Limits(timeout_s=60)) as engine:
        outcomes = {o.key: o for o in engine.run(tasks)}
    error = outcomes["dies"].error
    assert "worker died 2 times" in error and "\n" not in error
    assert [(outcomes[f"quick{i}"].value, outcomes[f"quick{i}"].error) for i in range(4)] == [
        (i, None) for i in range(4)]
    _wait_for_workers(address, 2)


@pytest.mark.parametrize("group_s", [0.0, dask_engine.GROUP_S])
def test_tasks_in_flight_stay_bounded(address, group_s):
    pulled = 0

    def tasks():
        nonlocal pulled
        for i in range(300):
            pulled += 1
            yield Task(str(i), abs, (-i,))

    with dask_engine.DaskEngine(address, Limits(timeout_s=60), in_flight_per_thread=2,
                                group_s=group_s) as engine:
        bound = engine.workers * 2 * (dask_engine.GROUP_MAX if group_s else 1) + 1
        seen = 0
        for _ in engine.run(tasks()):
            assert pulled - seen <= bound
            seen += 1
    assert seen == pulled == 300


def _dask_key(i: int) -> tuple[int, str]:
    """``i``, and the key of the Dask task this runs in (the group's)."""
    return i, distributed.get_worker().get_current_task()


def test_quick_tasks_go_in_groups(address):
    tasks = [Task(str(i), _dask_key, (i,), size=1000 + i) for i in range(400)]
    with dask_engine.DaskEngine(address, Limits(timeout_s=60)) as engine:
        outcomes = list(engine.run(tasks))
    assert sorted(o.value[0] for o in outcomes) == list(range(400))
    assert all(o.key == str(o.value[0]) for o in outcomes)
    groups = {o.value[1] for o in outcomes}
    # The first tasks go alone (nothing is known of their cost), then in groups of up to 64.
    assert len(groups) <= 400 // 8
    assert max(sum(1 for o in outcomes if o.value[1] == g) for g in groups) <= dask_engine.GROUP_MAX
    with dask_engine.DaskEngine(address, Limits(timeout_s=60), group_s=0) as engine:
        assert len({o.value[1] for o in engine.run(tasks[:20])}) == 20


def test_a_slow_task_in_a_group_fails_alone(address):
    tasks = ([Task(f"quick{i}", abs, (-i,)) for i in range(60)] + [Task("slow", time.sleep, (60,))]
             + [Task(f"after{i}", abs, (-i,)) for i in range(10)])
    start = time.monotonic()
    with dask_engine.DaskEngine(address, Limits(timeout_s=3.0)) as engine:
        outcomes = {o.key: o for o in engine.run(tasks)}
    assert time.monotonic() - start < 40
    assert "time limit of 3 s" in outcomes["slow"].error
    assert [o.key for o in outcomes.values() if not o.ok] == ["slow"]
    assert len(outcomes) == 71
    _wait_for_workers(address, 2)


def test_a_task_that_kills_its_group_s_worker_fails_alone(address):
    tasks = [Task(f"quick{i}", abs, (-i,)) for i in range(60)] + [Task("dies", os._exit, (1,))]
    with dask_engine.DaskEngine(address, Limits(timeout_s=60)) as engine:
        outcomes = {o.key: o for o in engine.run(tasks)}
    assert "worker died 2 times" in outcomes["dies"].error
    assert [o.key for o in outcomes.values() if not o.ok] == ["dies"]
    assert len(outcomes) == 61
    _wait_for_workers(address, 2)


def test_cancel_stops_submitting(address):
    cancel = threading.Event()
    pulled = 0

    def tasks():
        nonlocal pulled
        for i in range(40):
            pulled += 1
            yield Task(str(i), time.sleep, (0.2,))

    with dask_engine.DaskEngine(address, Limits(timeout_s=60)) as engine:
        outcomes = []
        for outcome in engine.run(tasks(), cancel):
            if not cancel.is_set():
                cancel.set()
                submitted = pulled
            outcomes.append(outcome)
    assert pulled == submitted <= engine.workers * dask_engine.IN_FLIGHT_PER_THREAD
    assert 1 <= len(outcomes) <= submitted and all(o.ok for o in outcomes)


@pytest.mark.parametrize("engine", ["local", "dask"])
def test_the_next_task_runs_while_the_caller_uses_an_outcome(engine, address, tmp_path):
    """A caller that takes its time over an outcome (a catalogue commit) does not keep the
    workers idle: the next task was handed out before the outcome was."""
    from mocapterm.services.local import LocalEngine
    marker = tmp_path / "second-started"
    tasks = [Task("first", abs, (-1,)), Task("second", Path.touch, (marker,))]
    runner = (LocalEngine(1, Limits(timeout_s=60)) if engine == "local"
              else dask_engine.DaskEngine(address, Limits(timeout_s=60)))
    with runner:
        outcomes = runner.run(tasks)
        first = next(outcomes).key          # "first" (one local worker); either on a cluster
        time.sleep(3.0)                     # the caller's work on the first outcome
        caller_done = time.time()
        assert sorted([first] + [o.key for o in outcomes]) == ["first", "second"]
    assert marker.stat().st_mtime < caller_done - 1.0     # it ran during the caller's 3 s


def test_an_unreachable_scheduler_is_one_line():
    start = time.monotonic()
    with pytest.raises(UsageError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:1"):
        dask_engine.DaskEngine("tcp://127.0.0.1:1", connect_timeout_s=2)
    with pytest.raises(UsageError, match="expects tcp://HOST:PORT"):
        dask_engine.DaskEngine("tcp://127.0.0.1:port")
    assert time.monotonic() - start < 5


def test_the_command_with_a_bad_scheduler_prints_one_line(archive, tmp_path):
    env = dict(os.environ, MOCAPTERM_SCHEDULER="tcp://127.0.0.1:1")
    done = subprocess.run([sys.executable, "-m", "mocapterm", "compress", str(archive),
                           "-o", str(tmp_path / "out")],
                          capture_output=True, text=True, env=env, timeout=60)
    assert done.returncode != 0
    assert done.stderr.strip().splitlines() == [
        "error: cannot reach the Dask scheduler at tcp://127.0.0.1:1: Connection refused "
        "(is `dask scheduler` running there?)"]


def test_a_worker_with_another_version_is_refused(address, monkeypatch):
    import mocapterm
    monkeypatch.setattr(mocapterm, "__version__", "0.0.0-other")   # this process only
    with pytest.raises(UsageError, match=r"has mocapterm \S+, this process 0.0.0-other"):
        dask_engine.DaskEngine(address)


def test_without_dask_the_error_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)      # import distributed fails
    with pytest.raises(UsageError, match=r"pip install 'mocapterm\[dask\]'"):
        dask_engine.DaskEngine("tcp://127.0.0.1:8786")


def _wait_for_workers(address: str, n: int) -> None:
    """The next test starts with the whole cluster (a restarted worker takes seconds)."""
    with distributed.Client(address, set_as_default=False) as client:
        client.wait_for_workers(n, timeout=60)


def test_the_advised_dask_settings_file_holds_what_docs_scale_says():
    import dask.config
    root = Path(__file__).resolve().parents[1]
    settings = next(iter(dask.config.collect_yaml([str(root / "docs" / "dask-mocapterm.yaml")])))
    d = settings["distributed"]
    assert d["scheduler"]["worker-saturation"] == 1.0
    assert d["worker"]["profile"]["enabled"] is False
    assert d["nanny"]["pre-spawn-environ"]["MALLOC_TRIM_THRESHOLD_"] == 32 * 2**20
    assert "dask-mocapterm.yaml" in (root / "docs" / "scale.md").read_text()
