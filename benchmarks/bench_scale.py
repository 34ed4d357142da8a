"""Archive jobs at scale: scan, `report --codec lossless` and `compress` on one and two local
workers and on a two-worker Dask cluster on this machine, over a synthetic archive of hard
links.

    python benchmarks/bench_scale.py [--files 10000] [--work-files 200] [--rounds 2]
                                     [--ops scan,report,compress] [--no-dask]

The archive holds ``--files`` hard links of corpus BVH takes (folders of 100; the mix cycles
through the takes below, from one frame to 994 frames of 19-49 joints). ``scan`` walks the
whole archive. ``report`` and ``compress`` cost 0.05-2 s a file on this machine, so they run
on the first ``--work-files`` files (``--work-files 0``: the whole archive). A run's figures
are files/s over the batch's wall time (the workers' start-up included) and the CPU time a
file of the client (this process) and of the workers; each figure is the best of
``--rounds`` runs, the engines taking turns forwards, then backwards.

The Dask cluster is what ``LocalCluster(n_workers=2, threads_per_worker=1, processes=True)``
makes, but started as ``dask scheduler`` and ``dask worker --nworkers 2 --nthreads 1`` in
processes of their own (with docs/dask-mocapterm.yaml, the settings docs/scale.md
advises), so that the scheduler's and nannies' CPU is not counted as
the client's. It is started and warmed once, as a real cluster outlives a batch; the local
engine starts its workers for each batch.

"cores used" is the run's CPU time (client and workers) over its wall time: on a machine
shared with other sessions' work the kernel shares the cores between sessions (autogroup),
so all of this benchmark's processes together get one session's share, whatever the number
of workers; the speed-up from workers then shows only when that share exceeds one core.

Goals (issue 12): 2 local workers >= 1.8x one worker for compress on this 2-core machine, and
the Dask engine within 15% of the local one on the same two workers. Also measured: the
catalogue writer alone (rows/s committed by Catalog.record, in batches as a scan commits
them) and the client's own work for a compressed file (its ledger entry: a stat and one
line appended), the two rates a single client caps a cluster at (docs/scale.md's
projection).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import CORPUS, machine, table  # noqa: E402

TAKES = ["walk-cycle.bvh", "angry_13_000.bvh", "Swagger2.bvh", "neutral_01_000.bvh",
         "bandai_walk-turn-left_masculine_001.bvh", "rest.bvh", "bandai_walk_happy_001.bvh",
         "Brekel_03_11_2016_15_47_42_body1.bvh", "t-pose.bvh", "bandai_bow_musical_001.bvh",
         "Swagger.bvh", "131_01.bvh"]
FOLDER = 100
DASK_SETTINGS = ROOT / "docs" / "dask-mocapterm.yaml"     # what docs/scale.md advises


def make_archive(folder: Path, n: int, corpus: Path) -> Path:
    """``n`` hard links of the corpus takes, ``FOLDER`` a folder, unique names."""
    sources = [corpus / "bvh" / name for name in TAKES if (corpus / "bvh" / name).is_file()]
    if not sources:
        sys.exit(f"no corpus BVH takes under {corpus}")
    for i in range(n):
        sub = folder / f"d{i // FOLDER:04d}"
        if i % FOLDER == 0:
            sub.mkdir(parents=True)
        src = sources[i % len(sources)]
        target = sub / f"{i:06d}_{src.name}"
        try:
            os.link(src, target)
        except OSError:                 # another file system: a symlink reads the same
            target.symlink_to(src)
    return folder


class Cluster:
    """A scheduler and two worker processes of one thread each, started as `dask scheduler`
    and `dask worker` in processes of their own (as docs/scale.md starts them), so this
    process's CPU time is the client's alone."""

    def __init__(self, folder: Path):
        self.file = folder / "scheduler.json"
        env = dict(os.environ, DASK_CONFIG=str(DASK_SETTINGS))
        log = open(folder / "dask.log", "ab")
        self.processes = [subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
             "--port", "0", "--no-dashboard", "--scheduler-file", str(self.file)],
            env=env, stdout=log, stderr=log)]
        deadline = time.monotonic() + 60
        while not self.file.exists():
            if self.processes[0].poll() is not None or time.monotonic() > deadline:
                self.close()
                sys.exit(f"the Dask scheduler did not start; see {folder / 'dask.log'}")
            time.sleep(0.1)
        self.processes.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file",
             str(self.file), "--nworkers", "2", "--nthreads", "1", "--no-dashboard"],
            env=env, stdout=log, stderr=log))
        import json
        import distributed
        self.scheduler_address = json.loads(self.file.read_text())["address"]
        with distributed.Client(self.scheduler_address, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=120)

    def cpu(self) -> float:
        """CPU seconds the scheduler and the workers have used."""
        import distributed
        with distributed.Client(self.scheduler_address, set_as_default=False) as client:
            times = [*client.run(os.times).values(), client.run_on_scheduler(os.times)]
        return sum(t.user + t.system for t in times)

    def close(self) -> None:
        for process in reversed(self.processes):
            process.terminate()
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()


def contexts(cluster) -> dict:
    from mocapterm.services import AppContext
    base = AppContext()
    out = {"local, 1 worker": base.with_runner(jobs=1), "local, 2 workers": base.with_runner(jobs=2)}
    if cluster is not None:
        out["Dask, 2 workers"] = base.with_runner(scheduler=cluster.scheduler_address)
    return out


def run_scan(ctx, archive: Path, scratch: Path) -> int:
    from mocapterm.library import scan
    catalog = scratch / f"catalog-{time.monotonic_ns()}.sqlite"
    report = scan(archive, catalog, ctx=ctx)
    assert not report.interrupted
    return report.found


def run_report(ctx, archive: Path, scratch: Path) -> int:
    from mocapterm.services.compression import report
    rows = report(ctx, [archive], ["lossless"])
    return len(rows)


def run_compress(ctx, archive: Path, scratch: Path) -> int:
    from mocapterm.services.compression import CompressRequest, compress
    out = scratch / f"out-{time.monotonic_ns()}"
    summary = compress(ctx, CompressRequest(inputs=(archive,), output=out, force=True)).run()
    return summary.done + summary.failed


OPS = {"scan": run_scan, "report": run_report, "compress": run_compress}


def measure(op: str, ctx, archive: Path, scratch: Path, cluster=None) -> dict:
    """One run: files/s, and CPU ms a file of this process (the client) and of the workers
    (local ones are reaped children; the Dask workers and scheduler report their own)."""
    load = os.getloadavg()[0]
    before, workers_before = os.times(), cluster.cpu() if cluster else 0.0
    start = time.perf_counter()
    files = OPS[op](ctx, archive, scratch)
    wall = time.perf_counter() - start
    after, workers_after = os.times(), cluster.cpu() if cluster else 0.0
    client = after.user + after.system - before.user - before.system
    workers = (after.children_user + after.children_system - before.children_user
               - before.children_system) + workers_after - workers_before
    n = max(1, files)
    return {"files": files, "wall": wall, "rate": files / wall, "load": load,
            "client_ms": 1000 * client / n, "worker_ms": 1000 * workers / n,
            "cores": (client + workers) / wall}



def catalogue_writer(scratch: Path, rows: int, unique: bool, batch: int = 48) -> tuple[float, float]:
    """Rows a second (wall, CPU) that Catalog.record commits in batches of ``batch`` into a
    fresh catalogue: real probe rows under new names, each with a hash of its own
    (``unique``, as in a real archive) or sharing the dozen hashes of the takes (as in
    this benchmark's archive of hard links)."""
    from mocapterm.library import Catalog
    from mocapterm.library.probe import probe_batch
    sources = [CORPUS / "bvh" / name for name in TAKES if (CORPUS / "bvh" / name).is_file()]
    probed = probe_batch([(str(p), p.name, None) for p in sources], False)
    template = [r for r in probed if not r.get("error")]
    root = scratch / f"writer-{unique}"
    root.mkdir()

    def row(i: int) -> dict:
        r = dict(template[i % len(template)], path=f"d{i // FOLDER:04d}/{i:07d}.bvh")
        if unique:
            r["hash"] = f"{i:064x}"
        return r

    with Catalog(root / "catalog.sqlite", root, create=True) as cat:
        start, cpu = time.perf_counter(), time.process_time()
        for first in range(0, rows, batch):
            cat.record([row(i) for i in range(first, min(rows, first + batch))])
        return rows / (time.perf_counter() - start), rows / (time.process_time() - cpu)


def ledger_cost(archive: Path, scratch: Path, n: int = 500) -> float:
    """Milliseconds the client spends on one compressed file's ledger entry (the source's
    stamp, with its hash, comes from the worker, as in a batch)."""
    from mocapterm.services.ledger import Ledger, source_stamp
    files = sorted(archive.rglob("*.bvh"))[:n]
    stamps = [source_stamp(f) for f in files]
    out = scratch / "ledger"
    out.mkdir()
    target = out / "x.mcz"
    target.write_bytes(b"x")
    ledger = Ledger.open(out)
    start = time.perf_counter()
    for f, stamp in zip(files, stamps):
        ledger.record(f, target, {"op": "compress"}, stamp)
    return 1000 * (time.perf_counter() - start) / len(files)


def main(argv=None) -> None:
    # The readers' warnings (t-pose.bvh has two) would fill the output from every worker.
    os.environ.setdefault("PYTHONWARNINGS", "ignore::UserWarning")
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--files", type=int, default=10000)
    parser.add_argument("--work-files", type=int, default=200,
                        help="files for report and compress (0: the whole archive)")
    parser.add_argument("--ops", default="scan,report,compress")
    parser.add_argument("--rounds", type=int, default=1,
                        help="runs of each engine, in turns (the best is kept)")
    parser.add_argument("--no-dask", action="store_true")
    parser.add_argument("--corpus", type=Path, default=CORPUS)
    args = parser.parse_args(argv)
    ops = [o for o in args.ops.split(",") if o]
    with_bytecode()
    with tempfile.TemporaryDirectory(prefix="bench_scale_") as tmp:
        scratch = Path(tmp)
        archive = make_archive(scratch / "archive", args.files, args.corpus)
        work_n = args.work_files or args.files
        work = archive if work_n >= args.files else make_archive(scratch / "work", work_n, args.corpus)
        cluster = None if args.no_dask else Cluster(scratch)
        try:
            if cluster is not None:         # warm the workers (imports), as a running cluster is
                warm = make_archive(scratch / "warm", 4, args.corpus)
                run_report(contexts(cluster)["Dask, 2 workers"], warm, scratch)
            print(f"# bench_scale: {machine()}; archive {args.files} files, report and compress on {work_n}")
            print(f"# load average before: {os.getloadavg()[0]:.2f}")
            results = run_all(ops, contexts(cluster), archive, work, scratch, cluster, args.rounds)
        finally:
            if cluster is not None:
                cluster.close()
        print(summary_table(results))
        print()
        for unique in (True, False):
            wall, cpu = catalogue_writer(scratch, max(20000, args.files), unique)
            kind = "a hash each" if unique else "12 hashes shared"
            print(f"catalogue writer alone (Catalog.record, batches of 48, {kind}): "
                  f"{wall:,.0f} rows/s, {cpu:,.0f} rows a CPU second")
        print(f"client's ledger entry per compressed file (the output's stat, one line appended): "
              f"{ledger_cost(archive, scratch):.2f} ms")
        print(f"# load average after: {os.getloadavg()[0]:.2f}")


def with_bytecode() -> None:
    """Workers that start as an installed mocapterm's do: with its modules compiled once
    (pip compiles them when it installs). Under PYTHONDONTWRITEBYTECODE every worker would
    compile them again as it starts, 0.2 s of CPU, a cost a real cluster does not pay."""
    if os.environ.pop("PYTHONDONTWRITEBYTECODE", None) is not None:
        subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "src" / "mocapterm")],
                       check=True)


def run_all(ops, ctxs: dict, archive: Path, work: Path, scratch: Path, cluster,
            rounds: int = 1) -> dict:
    """Each operation on each engine, ``rounds`` times, the engines in turn forwards then
    backwards (the machine's load drifts); the run with the best rate is kept."""
    results = {}
    for op in ops:
        target = archive if op == "scan" else work
        for k in range(rounds):
            names = list(ctxs) if k % 2 == 0 else list(reversed(ctxs))
            for name in names:
                r = measure(op, ctxs[name], target, scratch, cluster if name.startswith("Dask") else None)
                print(f"{op:9s} {name:17s} {r['files']:6d} files {r['wall']:8.2f} s {r['rate']:9.1f} files/s"
                      f"  CPU a file: client {r['client_ms']:.2f} ms, workers {r['worker_ms']:.2f} ms;"
                      f" cores used {r['cores']:.2f} (load {r['load']:.1f})", flush=True)
                best = results.get((op, name))
                if best is None or r["rate"] > best["rate"]:
                    results[op, name] = r
    return results


def summary_table(results: dict) -> str:
    rows = []
    for op in dict.fromkeys(op for op, _ in results):
        one = results.get((op, "local, 1 worker"))
        two = results.get((op, "local, 2 workers"))
        dask = results.get((op, "Dask, 2 workers"))
        row = {"operation": op, "files": (one or two)["files"]}
        for label, r in (("local 1", one), ("local 2", two), ("Dask 2", dask)):
            row[label + " files/s"] = f"{r['rate']:.1f}" if r else ""
        row["2 / 1 workers"] = f"{two['rate'] / one['rate']:.2f}x" if one and two else ""
        row["Dask / local (2)"] = f"{dask['rate'] / two['rate']:.2f}" if dask and two else ""
        for label, r in (("local 1", one), ("local 2", two), ("Dask 2", dask)):
            row[label + " CPU ms a file (cores used)"] = (
                f"{r['client_ms'] + r['worker_ms']:.1f} ({r['cores']:.2f})" if r else "")
        rows.append(row)
    return table(rows, list(rows[0]))


if __name__ == "__main__":
    main()
