"""Start-up CPU time of the CLI, against another source tree in the same run.

    python benchmarks/bench_startup.py [BASELINE_SRC] [--runs N]

Each case is a fresh interpreter; its user + system CPU time (not wall time, which the
other jobs on a shared machine distort more) is read from the children's rusage. Runs of
this tree and of BASELINE_SRC (e.g. `git archive OLD src | tar -x -C /tmp/old`, then
/tmp/old/src) alternate, and the medians are printed with their ratio. The floors
(`python -c pass`, importing numpy, click and rich) show what no change here can remove.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
from pathlib import Path

from common import CORPUS, ROOT, machine

SMALL = CORPUS / "bvh" / "Swagger2.bvh"
CASES = {
    "python -c pass": ["-c", "pass"],
    "import numpy, click, rich (floor)": ["-c", "import numpy, click, pluggy, rich.console, rich.table"],
    "mocapterm --help": ["-m", "mocapterm", "--help"],
    "mocapterm info small.bvh": ["-m", "mocapterm", "info", str(SMALL)],
    "mocapterm info --json small.bvh": ["-m", "mocapterm", "info", "--json", str(SMALL)],
    "scan worker start (formats ready)": [
        "-c", "from mocapterm.services.local import _serve; "
              "from mocapterm.plugins import get_registry; get_registry('formats')"],
}


def cpu_seconds(src: Path, args: list[str]) -> float:
    env = dict(os.environ, PYTHONPATH=str(src))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, *args], env=env, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, check=False)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def median(values: list[float]) -> float:
    return sorted(values)[len(values) // 2]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("baseline", nargs="?", type=Path, help="another tree's src/ to compare")
    parser.add_argument("--runs", type=int, default=11)
    args = parser.parse_args()
    trees = {"this tree": ROOT / "src"}
    if args.baseline:
        trees["baseline"] = args.baseline
    print(machine())
    print("| case | " + " | ".join(trees) + (" | ratio |" if args.baseline else ""))
    print("|---" * (len(trees) + 1 + bool(args.baseline)) + "|")
    for name, case in CASES.items():
        runs: dict[str, list[float]] = {t: [] for t in trees}
        for _ in range(args.runs):
            for tree, src in trees.items():
                runs[tree].append(cpu_seconds(src, case))
        med = {t: median(v) for t, v in runs.items()}
        cells = [f"{1000 * med[t]:.0f} ms" for t in trees]
        if args.baseline:
            cells.append(f"{med['baseline'] / med['this tree']:.2f}x")
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
