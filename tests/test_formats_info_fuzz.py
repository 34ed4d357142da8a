"""Fuzzing the metadata-only paths on their own: `read_info` finds its way through a file by
byte searches and line counts rather than a full parse, so it gets its own mutated real
files (the full-read fuzzers reach it only when the full read succeeds). Only the project's
errors may come out, one line naming the file, and no read may take long."""

import shutil

import numpy as np
import pytest

from mocapterm import MocaptermError
from mocapterm.io import format_named
from mocapterm.testing import time_limit

from .conftest import corpus_files
from .test_formats_fuzz import binary_mutations, text_mutations

SECONDS_PER_READ = 10
MUTATIONS = 56

TEXT = {"bvh": corpus_files("bvh", "bandai_kick_normal_001.bvh"),
        "acl-sjson": corpus_files("acl", "13_07.acl.sjson") + corpus_files("acl", "09_02_with_scale.acl.sjson"),
        "trc": corpus_files("trc", "Anto.trc") + corpus_files("trc", "MOTEK__ballet_reduced.trc"),
        "ase": corpus_files("ase", "MotionCaptureROM.ase") + corpus_files("ase", "anim.ASE"),
        "amc": corpus_files("asfamc", "backflip.amc"),
        "asf": corpus_files("asfamc", "zombie.asf")}
BINARY = {"c3d": corpus_files("c3d", "sample01__Eb015pr.c3d") + corpus_files("c3d", "others__mocap36.c3d")}
CASES = [(f, p) for f, ps in TEXT.items() for p in ps] + [(f, p) for f, ps in BINARY.items() for p in ps]


@pytest.mark.corpus
@pytest.mark.parametrize("fmt_name,path", CASES, ids=[f"{f}-{p.name}" for f, p in CASES])
def test_read_info_of_mutated_files_fails_cleanly(fmt_name, path, tmp_path):
    raw = path.read_bytes()
    if fmt_name == "amc":        # the AMC's skeleton beside it, as read_info looks for it
        for asf in path.parent.glob(path.stem + ".asf"):
            shutil.copy(asf, tmp_path / ("fuzz" + asf.suffix))
    mutate = binary_mutations if fmt_name in BINARY else text_mutations
    fmt = format_named(fmt_name)
    target = tmp_path / f"fuzz{path.suffix if fmt_name != 'acl-sjson' else '.acl.sjson'}"
    rng = np.random.default_rng(sum(raw[:64]) + len(raw))
    for blob in mutate(raw, rng, MUTATIONS):
        target.write_bytes(blob)
        with time_limit(SECONDS_PER_READ, "a fuzzed read_info"):
            try:
                info = fmt.read_info(target)
            except MocaptermError as exc:
                assert "\n" not in str(exc) and str(target) in str(exc), str(exc)
            else:
                assert info.frames >= 0 and (info.fps is None or info.fps > 0 or info.fps != info.fps)
