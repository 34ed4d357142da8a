"""Formats: C3D read against ezc3d and the c3d package used directly, TRC read against a
plain numpy read (and pandas, only where it is installed) of the same file.

    python benchmarks/bench_formats.py        # prints Markdown tables with ratios

Peers read the same bytes into numpy arrays: ezc3d.c3d(path) (C++, all frames at once);
c3d.Reader(f).read_frames() collected into an array (the package mocapterm writes with;
it parses the header and parameters itself, compared with c3d.Reader(f) alone in a
second table); np.genfromtxt / pandas.read_csv on the TRC table (empty cells
-> NaN). Besides corpus files, each format gets one long synthetic take (written by
mocapterm) so the per-frame cost shows.
"""

from __future__ import annotations

import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
from common import CORPUS, best_of, machine, ms, table

from mocapterm import textnum
from mocapterm.core.markers import Markers
from mocapterm.formats.c3d import read_c3d, write_c3d
from mocapterm.formats.c3d_params import read_parameters
from mocapterm.formats.trc import read_trc, write_trc


def _long_take(frames: int, markers: int) -> Markers:
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(frames, markers, 3)).cumsum(axis=0) + 1000.0
    pos[rng.random((frames, markers)) < 0.05] = np.nan
    return Markers([f"M{i}" for i in range(markers)], 120.0, pos, "mm", "z")


def _c3d_package(path):
    import c3d
    with open(path, "rb") as f:
        return np.array([p for _, p, _ in c3d.Reader(f).read_frames()])


def _ezc3d(path):
    import ezc3d
    return ezc3d.c3d(str(path))["data"]["points"]


def _versus(fn, ours: float, repeat: int) -> tuple[str, str]:
    """(time, ratio to ours) of a peer, or why it cannot read the file."""
    try:
        t = best_of(fn, repeat=repeat)
    except Exception as exc:   # the peers refuse some files: say so in the table
        return f"fails ({type(exc).__name__})", ""
    return ms(t), f"{t / ours:.2f}x"


def c3d_rows(files: list[Path]) -> list[dict]:
    rows = []
    for path in files:
        ours = best_of(lambda: read_c3d(path), repeat=5)
        m = read_c3d(path)
        label = f"{path.name} ({m.n_frames} frames x {m.n_markers}, {m.meta['c3d_processor']})"
        ez_text, ez_ratio = _versus(lambda: _ezc3d(path), ours, 5)
        pk_text, pk_ratio = _versus(lambda: _c3d_package(path), ours, 3)
        rows.append({"file": label, "mocapterm": ms(ours), "ezc3d": ez_text, "ezc3d / ours": ez_ratio,
                     "c3d package": pk_text, "c3d / ours": pk_ratio})
    return rows


def _package_parameters(path):
    import c3d
    with open(path, "rb") as f:
        return c3d.Reader(f)


def _our_parameters(path):
    with open(path, "rb") as f:
        return read_parameters(f, path, path.stat().st_size)


def c3d_parameter_rows(files: list[Path]) -> list[dict]:
    rows = []
    for path in files:
        ours = best_of(lambda: _our_parameters(path), repeat=20)
        pk_text, pk_ratio = _versus(lambda: _package_parameters(path), ours, 20)
        rows.append({"file": path.name, "mocapterm": ms(ours), "c3d.Reader": pk_text,
                     "c3d / ours": pk_ratio})
    return rows


def _numpy_trc(path):
    return np.genfromtxt(path, delimiter="\t", skip_header=5, dtype=np.float64)


def _pandas_trc(path):
    import pandas
    return pandas.read_csv(path, sep="\t", skiprows=5, header=None).to_numpy(np.float64)


def _peer(name: str, ratio: str, fn, ours: float) -> dict:
    try:
        t = best_of(fn, repeat=3)
    except ValueError as exc:    # e.g. rows of different lengths: the peer cannot read it
        return {name: f"fails ({str(exc).strip().splitlines()[0][:40]})", ratio: ""}
    return {name: ms(t), ratio: f"{t / ours:.1f}x"}


def trc_rows(files: list[Path]) -> list[dict]:
    try:
        import pandas  # noqa: F401  (used only where it is already installed)
        have_pandas = True
    except ImportError:
        have_pandas = False
    rows = []
    for path in files:
        ours = best_of(lambda: read_trc(path), repeat=5)
        m = read_trc(path)
        row = {"file": f"{path.name} ({m.n_frames} frames x {m.n_markers})", "mocapterm": ms(ours)}
        row.update(_peer("numpy genfromtxt", "numpy / ours", lambda: _numpy_trc(path), ours))
        if have_pandas:
            row.update(_peer("pandas read_csv", "pandas / ours", lambda: _pandas_trc(path), ours))
        else:
            row.update({"pandas read_csv": "not installed", "pandas / ours": ""})
        saved = textnum._c_delimited
        textnum._c_delimited = None
        try:
            row["mocapterm, no C accelerator"] = ms(best_of(lambda: read_trc(path), repeat=2))
        finally:
            textnum._c_delimited = saved
        rows.append(row)
    return rows


def main():
    warnings.simplefilter("ignore")
    with tempfile.TemporaryDirectory() as tmp:
        long_c3d = Path(tmp) / "long_take.c3d"
        write_c3d(_long_take(20_000, 50), long_c3d)
        long_trc = Path(tmp) / "long_take.trc"
        write_trc(_long_take(20_000, 50), long_trc)
        c3d_files = [CORPUS / "c3d" / n for n in ("sample01__Eb015pr.c3d", "sample01__Eb015sr.c3d",
                                                  "others__Gait.c3d", "sample02__pc_int.c3d",
                                                  "others__mocap36.c3d")]
        trc_files = [CORPUS / "trc" / n for n in ("Knee.trc", "Anto.trc", "Gait.trc")]
        print(f"Machine: {machine()}; C accelerator built: {textnum.ACCELERATED}\n")
        print("C3D read, points into numpy (best of 5):\n")
        print(table(c3d_rows(c3d_files + [long_c3d]),
                    ["file", "mocapterm", "ezc3d", "ezc3d / ours", "c3d package", "c3d / ours"]))
        print("\nC3D header and parameter section only (best of 20):\n")
        print(table(c3d_parameter_rows(c3d_files), ["file", "mocapterm", "c3d.Reader", "c3d / ours"]))
        print("\nTRC read, the table into numpy with NaN gaps (best of 5):\n")
        print(table(trc_rows(trc_files + [long_trc]),
                    ["file", "mocapterm", "numpy genfromtxt", "numpy / ours", "pandas read_csv",
                     "pandas / ours", "mocapterm, no C accelerator"]))


if __name__ == "__main__":
    sys.exit(main())
