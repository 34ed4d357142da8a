"""Helpers for the side-by-side benchmarks: best-of-N timing and ratio tables."""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORPUS = Path(os.environ.get("MOCAPTERM_CORPUS", ROOT.parent / "shared" / "corpus"))


def best_of(fn, repeat: int = 7, min_time: float = 0.0, clock=time.perf_counter) -> float:
    """Best time of `repeat` runs (seconds) on `clock` (wall time by default;
    time.process_time for this process's CPU time): the least disturbed by a noisy machine."""
    fn()   # warm caches and imports
    best = float("inf")
    for _ in range(repeat):
        t = clock()
        fn()
        best = min(best, clock() - t)
    return best


def machine() -> str:
    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def table(rows: list[dict], columns: list[str]) -> str:
    """A Markdown table (what docs/benchmarks.md holds)."""
    out = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        out.append("| " + " | ".join(str(r.get(c, "")) for c in columns) + " |")
    return "\n".join(out)


def ms(seconds: float) -> str:
    return f"{seconds * 1000:.2f} ms"
