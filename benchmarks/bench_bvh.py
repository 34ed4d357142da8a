"""BVH: load, forward kinematics and the metadata path, against pybvh and bvhio.

    python benchmarks/bench_bvh.py            # prints a Markdown table with ratios

Targets (issue 2): load into a Motion with quaternions >= 1.3x faster than pybvh's
read_bvh_file and >= 30x bvhio; world positions of all joints for all frames >= 20x faster
than pybvh's joint_positions(); metadata-only read of a 3 MB BVH under 2 ms.
"""

from __future__ import annotations

import os
import sys
import time
import warnings

from common import CORPUS, best_of, machine, ms, table

from mocapterm import textnum
from mocapterm.core import kinematics
from mocapterm.formats import bvh


def main():
    import bvhio
    import pybvh
    warnings.simplefilter("ignore")
    rows = []
    for name in ("94_01.bvh", "01_03.bvh"):
        path = CORPUS / "bvh" / name
        size_mb = path.stat().st_size / 1e6
        wall, cpu = _interleaved({
            "ours": lambda: bvh.read_bvh(path),
            "numpy": lambda: bvh.read_bvh(path, use_c=False),
            "previous": lambda: _read_with_numpy_euler(path),
            "pybvh": lambda: pybvh.read_bvh_file(path),
            "bvhio": lambda: bvhio.readAsBvh(str(path)),
        })
        ours, with_numpy, previous, theirs, bvhio_euler = (
            wall[k] for k in ("ours", "numpy", "previous", "pybvh", "bvhio"))
        cpu_ratio = lambda mine, peer: f"{cpu[peer] / cpu[mine]:.2f}x"  # noqa: E731
        bvhio_quat = best_of(lambda: bvhio.readAsHierarchy(str(path)), repeat=1)
        m = bvh.read_bvh(path)
        b = pybvh.read_bvh_file(path)
        fk_ours = best_of(lambda: m.world_positions())
        fk_theirs = best_of(lambda: _uncached_joint_positions(b), repeat=5)
        fk_numpy = best_of(lambda: kinematics.forward_arrays(m.skeleton.parents, m.rotations,
                                                              m.translations, use_c=False))
        info = best_of(lambda: bvh.read_bvh_info(path), repeat=20)
        rows += [
            {"file": f"{name} ({size_mb:.1f} MB, {m.n_frames} frames)", "task": "load, quaternions",
             "mocapterm": ms(ours), "peer": f"pybvh {ms(theirs)}", "ratio": f"{theirs / ours:.2f}x",
             "CPU-time ratio": cpu_ratio("ours", "pybvh")},
            {"file": "", "task": "load, C parser + numpy Euler (the previous pipeline)", "mocapterm": ms(previous),
             "peer": f"pybvh {ms(theirs)}", "ratio": f"{theirs / previous:.2f}x",
             "CPU-time ratio": cpu_ratio("previous", "pybvh")},
            {"file": "", "task": "load, numpy only (no C accelerator)", "mocapterm": ms(with_numpy),
             "peer": f"pybvh {ms(theirs)}", "ratio": f"{theirs / with_numpy:.2f}x",
             "CPU-time ratio": cpu_ratio("numpy", "pybvh")},
            {"file": "", "task": "load", "mocapterm": ms(ours), "peer": f"bvhio readAsBvh (Euler) {ms(bvhio_euler)}",
             "ratio": f"{bvhio_euler / ours:.0f}x", "CPU-time ratio": cpu_ratio("ours", "bvhio")},
            {"file": "", "task": "load", "mocapterm": ms(ours),
             "peer": f"bvhio readAsHierarchy (quaternions) {ms(bvhio_quat)}", "ratio": f"{bvhio_quat / ours:.0f}x"},
            {"file": "", "task": "world positions, all joints and frames", "mocapterm": ms(fk_ours),
             "peer": f"pybvh joint_positions {ms(fk_theirs)}", "ratio": f"{fk_theirs / fk_ours:.1f}x"},
            {"file": "", "task": "world positions, numpy FK (no C accelerator)", "mocapterm": ms(fk_numpy),
             "peer": f"pybvh joint_positions {ms(fk_theirs)}", "ratio": f"{fk_theirs / fk_numpy:.1f}x"},
            {"file": "", "task": "metadata only", "mocapterm": ms(info), "peer": "(target < 2 ms)", "ratio": ""},
        ]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"Machine: {machine()}; C accelerator built: {textnum.ACCELERATED}; load average {load:.1f}\n")
    print(table(rows, ["file", "task", "mocapterm", "peer", "ratio", "CPU-time ratio"]))


def _interleaved(fns: dict, repeat: int = 5) -> tuple[dict, dict]:
    """Best wall and best CPU time of each function, run in turns (one of each a round): on
    a shared machine load comes and goes, and runs in turns see the same conditions; CPU
    time leaves out the time other jobs held the core."""
    wall = {k: float("inf") for k in fns}
    cpu = dict(wall)
    for fn in fns.values():
        fn()   # warm caches and imports
    for _ in range(repeat):
        for k, fn in fns.items():
            t, c = time.perf_counter(), time.process_time()
            fn()
            wall[k] = min(wall[k], time.perf_counter() - t)
            cpu[k] = min(cpu[k], time.process_time() - c)
    return wall, cpu


def _uncached_joint_positions(b):
    b._node_positions_cached = None   # pybvh caches FK; time the computation, not the cache
    return b.joint_positions()


def _read_with_numpy_euler(path):
    """The load as it was before the fused C pass: C number parser, numpy Euler angles."""
    saved = bvh._c_euler, bvh._c_frames
    bvh._c_euler = bvh._c_frames = None
    try:
        return bvh.read_bvh(path)
    finally:
        bvh._c_euler, bvh._c_frames = saved


if __name__ == "__main__":
    sys.exit(main())
