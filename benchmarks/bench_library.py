"""Catalogue benchmark: scan, rescan and search an archive of N files made by hard-linking
the corpus files, against baselines in the same run.

    python benchmarks/bench_library.py [--files 10000] [--corpus ../shared/corpus] [--formats bvh]

The archive cycles through every corpus file a format claims, in every format (acl-sjson,
amc/asf, ase, bvh, c3d, trc; the broken files too, as a real archive has them): that is the
default mix. ``--formats bvh`` (comma-separated names) builds it from those formats only.

Targets (issue 7): first scan >= 500 files/s, rescan with nothing changed < 1 s, search
< 50 ms. Baselines: the same scan in one process (no pool), a scan that loads every file in
full (measured on a sample, extrapolated), and search by filtering every row in Python.
Besides wall time the first scan reports its CPU time a file (this process and the workers):
on a shared machine that is the steadier figure, and cores / CPU time is the rate the pool
reaches when it has the cores to itself.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from mocapterm import io  # noqa: E402
from mocapterm.errors import MocaptermError  # noqa: E402
from mocapterm.library import Catalog, scan  # noqa: E402
from mocapterm.library.scanner import motion_extensions, walk  # noqa: E402

QUERIES = ["walk", "format:bvh fps:>=60 duration:>10", "joints:31 sort:-duration",
           "tag:folk", "skeleton:0 -tag:draft", "joint:LeftHand size:>1M"]


def corpus_sources(corpus: Path, formats: set[str] | None = None) -> list[Path]:
    """Corpus files a format claims (only those of ``formats`` if given)."""
    exts = motion_extensions()
    files = sorted(p for p in corpus.rglob("*") if p.is_file() and p.stat().st_size and
                   any(p.name.lower().endswith(e) for e in exts))
    if formats:
        files = [p for p in files if _format_of(p) in formats]
    return files


def _format_of(path: Path) -> str | None:
    try:
        return io.detect(path).name
    except MocaptermError:
        return None


def probe_costs(sources: list[Path], repeat: int = 3) -> dict[str, tuple[int, float]]:
    """format -> (files, mean ms) of one probe (hash + metadata) per corpus file: the best
    of ``repeat`` in CPU time of this process (other processes' load does not count)."""
    from mocapterm.library.probe import probe
    costs: dict[str, list[float]] = {}
    for p in sources:
        best, fmt = float("inf"), "?"
        for _ in range(repeat):
            t = time.process_time()
            row = probe(str(p), p.name)
            best = min(best, time.process_time() - t)
            fmt = row.get("format") or "?"
        costs.setdefault(fmt, []).append(best)
    return {k: (len(v), 1000 * sum(v) / len(v)) for k, v in sorted(costs.items())}


def build_archive(dest: Path, sources: list[Path], n: int, per_folder: int = 100) -> None:
    """n hard links (copies where linking fails) spread over folders of per_folder files."""
    for i in range(n):
        src = sources[i % len(sources)]
        folder = dest / f"take_{i // per_folder:04d}"
        folder.mkdir(exist_ok=True)
        target = folder / f"{i:05d}_{src.name}"
        try:
            os.link(src, target)
        except OSError:
            shutil.copyfile(src, target)


def cpu_seconds() -> float:
    """CPU time of this process and its finished children (the scan workers)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def timed(fn, repeat: int = 1) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def load_or_error(path):
    """A full read, as a scan that loads files would do (a bad file costs its try)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return io.load(path)
        except MocaptermError as exc:
            return exc


def python_filter_search(clips, query: str):
    """The baseline search: every row in Python (what a catalogue without SQL would do)."""
    words = [w for w in query.split() if ":" not in w]
    return [c for c in clips if all(w.lower() in (c.path + " ".join(c.tags)).lower() for w in words)
            and (c.fps or 0) >= 60]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--files", type=int, default=10_000)
    ap.add_argument("--corpus", type=Path, default=Path(os.environ.get(
        "MOCAPTERM_CORPUS", ROOT.parent / "shared" / "corpus")))
    ap.add_argument("--keep", type=Path, help="Build the archive here and keep it.")
    ap.add_argument("--formats", help="Comma-separated formats to build the archive from "
                                      "(default: every corpus file a format claims).")
    args = ap.parse_args()
    sources = corpus_sources(args.corpus, set(args.formats.split(",")) if args.formats else None)
    tmp = Path(tempfile.mkdtemp(prefix="mocapterm-bench-")) if args.keep is None else args.keep
    try:
        run(tmp, sources, args.files)
    finally:
        if args.keep is None:
            shutil.rmtree(tmp, ignore_errors=True)


def run(tmp: Path, sources: list[Path], n: int):
    archive = tmp / "archive"
    archive.mkdir(parents=True, exist_ok=True)
    build_archive(archive, sources, n)
    mean_size = sum(p.stat().st_size for p in sources) / len(sources)
    print(f"archive: {n} files from {len(sources)} corpus files (mean {mean_size / 1e6:.2f} MB), "
          f"{os.cpu_count()} cores")
    print("one probe (hash + metadata-only read) per format, in-process:")
    for fmt, (count, ms) in probe_costs(sources).items():
        print(f"  {fmt:10s} {count:3d} files  {ms:7.2f} ms a file")

    cpu = cpu_seconds()
    t_first = timed(lambda: scan(archive))
    cpu = cpu_seconds() - cpu
    t_rescan = timed(lambda: scan(archive), repeat=3)
    serial_cat = tmp / "serial.sqlite"
    t_serial = timed(lambda: scan(archive, serial_cat, workers=1))
    sample = list(walk(archive).values())[:100]
    t_full = timed(lambda: [load_or_error(p) for p, _, _ in sample]) * n / len(sample)
    cli = [sys.executable, "-m", "mocapterm.cli", "scan", str(archive)]
    t_cli = timed(lambda: subprocess.run(cli, check=True, capture_output=True), repeat=3)

    cores = os.cpu_count() or 1
    print(f"\nfirst scan   {t_first:7.2f} s  {n / t_first:8.0f} files/s  (target >= 500)")
    print(f"  CPU        {1000 * cpu / n:6.2f} ms a file (parent and workers): "
          f"{cores * n / cpu:.0f} files/s on {cores} free cores")
    print(f"  one process {t_serial:6.2f} s  {n / t_serial:8.0f} files/s  -> pool is {t_serial / t_first:.2f}x faster")
    print(f"  full loads  {t_full:6.2f} s  {n / t_full:8.0f} files/s (extrapolated from {len(sample)})"
          f"  -> metadata-only is {t_full / t_first:.1f}x faster")
    print(f"rescan       {t_rescan * 1000:7.0f} ms (function; target < 1 s), "
          f"{t_cli * 1000:.0f} ms as `mocapterm scan` (process start included)")

    with Catalog(archive / ".mocapterm" / "catalog.sqlite") as cat:
        cat.change_tags(cat.clips_under("take_0001"), add=["folk"])
        all_clips = cat.search("")
        print(f"\nsearch over {cat.count()} clips (median of 20):")
        for q in QUERIES:
            t = timed(lambda: cat.search(q), repeat=20)
            hits = len(cat.search(q))
            print(f"  {q:40s} {t * 1000:6.2f} ms  {hits:6d} hits")
        t_sql = timed(lambda: cat.search("walk fps:>=60"), repeat=20)
        t_py = timed(lambda: python_filter_search(all_clips, "walk fps:>=60"), repeat=20)
        t_load = timed(lambda: cat.search(""), repeat=5)
        print(f"  FTS 'walk fps:>=60' {t_sql * 1000:.2f} ms vs Python filter over loaded rows "
              f"{t_py * 1000:.2f} ms (+ {t_load * 1000:.0f} ms to load them): "
              f"{(t_py + t_load) / t_sql:.0f}x")


if __name__ == "__main__":
    main()
