"""A quick run of the fuzz harness (benchmarks/fuzz_readers.py): a few hundred mutated
corpus files over every reader, each read in a child limited to 1 GB and 5 s of CPU.
None may end in an internal error, over a limit, or with read_info disagreeing with a
full read. (The full run, 10,000 cases, is in docs/benchmarks.md.)"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

HARNESS = Path(__file__).resolve().parents[1] / "benchmarks" / "fuzz_readers.py"


def _harness():
    spec = importlib.util.spec_from_file_location("fuzz_readers", HARNESS)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module          # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def fuzz():
    return _harness()


def test_every_reader_is_fuzzed(fuzz, corpus, tmp_path):
    seeds = fuzz.seed_files(corpus, tmp_path)
    assert {"acl-sjson", "amc", "asf", "ase", "bvh", "c3d", "mcz", "trc"} <= set(seeds)


@pytest.mark.slow
def test_a_few_hundred_mutations_end_cleanly(fuzz, corpus):
    report = fuzz.run(cases=200, seed=7, corpus=corpus)
    bad = [f"{r.reader} {r.seed_file} {r.mutation}: {r.outcome}: {r.detail}" for r in report.bad]
    assert not bad, "\n".join(bad[:10])
    assert report.total("clean") > 100 and report.total("ok") > 20     # both paths exercised


def test_a_case_over_the_limits_is_counted_as_such(fuzz, tmp_path):
    """The limits work: a read that allocates 2 GB is over memory, one that spins over time."""
    path = tmp_path / "x.bvh"
    path.write_bytes(b"HIERARCHY\n")
    big = fuzz.run_call("bvh", path, "read", time_limit=5)
    assert big["outcome"] == "clean"
    from unittest import mock
    with mock.patch("mocapterm.formats.bvh.read_bvh", lambda p: bytearray(2 << 30)):
        assert fuzz.run_call("bvh", path, "read")["outcome"] == "memory"
    with mock.patch("mocapterm.formats.bvh.read_bvh", lambda p: sum(range(10 ** 12))):
        assert fuzz.run_call("bvh", path, "read", time_limit=1)["outcome"] == "time"
