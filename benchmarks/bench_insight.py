"""Archive insight benchmark: `similar` over a 10,000-clip catalogue, what descriptors and
QA add to a validating scan, and what they add to the catalogue an hour of motion.

    python benchmarks/bench_insight.py [--clips 10000] [--corpus ../shared/corpus] [--repeat 5]

Targets (issue 15): a query < 100 ms in process over 10,000 clips; descriptors and QA add
<= 25% to the time a scan reads a file in full (`scan --validate`); the catalogue grows by
<= 100 KB an hour of motion. Peers: none of pybvh, fairmotion, bvhio or ezc3d searches by
motion, so the baselines are mocapterm's own: the same probe without the analysis, and a
query that compares the query with every clip in a Python loop (what a plugin without the
one-array index would do).
"""

from __future__ import annotations

import argparse
import shutil
import sqlite3
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import CORPUS, machine, table  # noqa: E402

from mocapterm import io  # noqa: E402
from mocapterm.library import descriptors as D  # noqa: E402
from mocapterm.library import probe as probe_module  # noqa: E402
from mocapterm.library.jointmap import BUILTIN_MAPS  # noqa: E402
from mocapterm.library.scanner import motion_extensions  # noqa: E402
from mocapterm.library.similar import Index, query_phases  # noqa: E402

QUERY = "bvh/Boxing_Toes.bvh"


def synthetic_rows(n: int, real: list[tuple], seed: int = 15) -> list[tuple]:
    """n clips of 10 s to 1 min: smooth random sequences in the range real windows take,
    with the real clips among them."""
    rng = np.random.default_rng(seed)
    rows = list(real)
    for k in range(n - len(real)):
        w = int(rng.integers(20, 120))
        steps = rng.normal(0, 6, (w, D.FEATURES)).cumsum(axis=0) * 0.3 + rng.normal(0, 30, D.FEATURES)
        windows = np.clip(np.rint(steps), -127, 127).astype(np.int8)
        rows.append((f"synthetic/{k:05d}.bvh", 120.0, w * 60, w * 15, windows.tobytes()))
    return rows


def bench_similar(n: int, repeat: int) -> list[dict]:
    real = []
    for rel in ("bvh/Boxing_Toes.bvh", "bvh/05_20-daz.bvh", "bvh/94_01.bvh", "acl/27_06.acl.sjson"):
        body = D.body_points(load(CORPUS / rel), BUILTIN_MAPS)
        d = D.describe(body)
        real.append((rel, body.source_fps, 0, d.frames30, d.windows.tobytes()))
    rows = synthetic_rows(n, real)
    t = time.perf_counter()
    index = Index(rows)
    build = time.perf_counter() - t
    query = load(CORPUS / QUERY).slice(600, 1800)            # 12 s of the boxing take
    phases, shift, length30 = query_phases(D.body_points(query, BUILTIN_MAPS))
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        best = index.search(phases, shift, length30, 10)
        times.append(time.perf_counter() - t)
    assert best[0].path == QUERY, best[0]
    loop = python_loop_query(index, phases[0])
    hours = sum(r[3] for r in rows) / 30 / 3600
    return [{"what": f"similar, {n} clips ({hours:.0f} h, {len(index.windows):,} windows)",
             "mocapterm": f"{min(times) * 1000:.1f} ms a query", "baseline": f"{loop * 1000:.0f} ms (a loop over clips)",
             "ratio": f"{loop / min(times):.0f}x", "note": f"index built in {build * 1000:.0f} ms"}]


def python_loop_query(index: Index, q: np.ndarray) -> float:
    """The same coarse comparison, one clip at a time (numpy inside, a Python loop over clips)."""
    t = time.perf_counter()
    n = len(q)
    best = []
    for c in range(len(index)):
        w = index.clip_windows(c)
        if len(w) < n:
            continue
        views = np.lib.stride_tricks.sliding_window_view(w, (n, D.FEATURES))[:, 0]
        d = ((views - q[None]) ** 2).mean(axis=(1, 2))
        best.append((float(d.min()), c))
    best.sort()
    return time.perf_counter() - t


def load(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return io.load(path)


def corpus_files() -> list[Path]:
    exts = motion_extensions()
    return sorted(p for p in CORPUS.rglob("*") if p.is_file() and p.stat().st_size
                  and any(p.name.lower().endswith(e) for e in exts))


def bench_scan(repeat: int) -> list[dict]:
    """CPU time of probe(validate=True) over every corpus file, with and without the
    analysis (best of ``repeat``; CPU time is the steadier figure on a shared machine)."""
    files = corpus_files()
    real_insight = probe_module._insight

    def run(with_insight: bool) -> float:
        probe_module._insight = real_insight if with_insight else (lambda data, maps=None: {})
        try:
            t = time.process_time()
            probe_module.probe_batch([(str(f), f.name, None) for f in files], validate=True)
            return time.process_time() - t
        finally:
            probe_module._insight = real_insight

    run(True)    # warm imports and caches
    base = min(run(False) for _ in range(repeat))
    full = min(run(True) for _ in range(repeat))
    metadata = min(_timed(lambda: [probe_module.probe(str(f), f.name) for f in files]) for _ in range(repeat))
    return [{"what": f"scan --validate, {len(files)} corpus files (CPU time)",
             "mocapterm": f"{full:.2f} s with descriptors and QA", "baseline": f"{base:.2f} s without",
             "ratio": f"+{(full / base - 1) * 100:.0f}%", "note": f"metadata-only scan {metadata:.2f} s"}]


def bench_scan_archive(copies: int, repeat: int) -> list[dict]:
    """`scan --validate` of the corpus copied ``copies`` times (hard links), end to end with
    one worker (walk, hash, read, analyse, record), with and without the analysis: CPU time
    of this process and the workers it started."""
    from mocapterm.library import scan
    files = corpus_files()
    real_insight = probe_module._insight
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "archive"
        for k in range(copies):
            for f in files:
                dest = root / f"copy{k}" / f.relative_to(CORPUS)
                dest.parent.mkdir(parents=True, exist_ok=True)
                try:
                    dest.hardlink_to(f)
                except OSError:
                    shutil.copyfile(f, dest)

        def run(with_insight: bool) -> float:
            shutil.rmtree(root / ".mocapterm", ignore_errors=True)
            probe_module._insight = real_insight if with_insight else (lambda data, maps=None: {})
            try:
                t = _cpu_with_children()
                scan(root, validate=True, workers=1)
                return _cpu_with_children() - t
            finally:
                probe_module._insight = real_insight

        times = {True: [], False: []}
        for _ in range(repeat):                     # interleaved: the machine's load hits both
            for flag in (False, True):
                times[flag].append(run(flag))
    base, full = min(times[False]), min(times[True])
    return [{"what": f"scan --validate end to end, {copies * len(files)} files (CPU time, workers=1: in process)",
             "mocapterm": f"{full:.2f} s with descriptors and QA", "baseline": f"{base:.2f} s without",
             "ratio": f"+{(full / base - 1) * 100:.0f}%", "note": "walk, hash, read, record"}]


def _cpu_with_children() -> float:
    """CPU seconds of this process and of its finished children (the scan's workers)."""
    import resource
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _timed(fn) -> float:
    t = time.process_time()
    fn()
    return time.process_time() - t


def bench_bytes() -> list[dict]:
    """What a validating scan of the corpus adds to the catalogue, an hour of motion:
    skeleton takes and marker takes apart (a marker's gaps are one flag each)."""
    from mocapterm.library import scan
    from mocapterm.library.catalog import default_catalog_path
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "corpus"
        shutil.copytree(CORPUS, root)
        scan(root, validate=True, workers=1)
        db = sqlite3.connect(default_catalog_path(root))
        for kind in ("skeleton", "markers"):
            used, seconds, clips = db.execute(
                "SELECT sum(length(d.data) + length(d.hash) + coalesce(length(d.joint_map), 0) + 8 + "
                "coalesce(length(q.flags), 0) + coalesce(length(q.kinds) + 8, 0)), sum(c.duration), count(*) "
                "FROM clips c JOIN descriptors d ON d.id = c.id LEFT JOIN qa_flags q ON q.id = c.id "
                "WHERE c.kind = ? AND c.duration > 0", (kind,)).fetchone()
            out.append({"what": f"catalogue growth, {kind} takes ({clips} files, {seconds / 60:.1f} min)",
                        "mocapterm": f"{used / seconds * 3.6:.0f} KB an hour", "baseline": "100 KB an hour (goal)",
                        "ratio": f"{used / seconds * 3.6 / 100:.2f}x", "note": "descriptors, QA, row keys"})
        db.close()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clips", type=int, default=10000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--copies", type=int, default=4, help="corpus copies the end-to-end scan reads")
    args = ap.parse_args(argv)
    rows = (bench_similar(args.clips, args.repeat) + bench_scan(args.repeat)
            + bench_scan_archive(args.copies, max(1, args.repeat // 2)) + bench_bytes())
    print(f"# insight benchmark ({machine()})\n")
    print(table(rows, ["what", "mocapterm", "baseline", "ratio", "note"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
