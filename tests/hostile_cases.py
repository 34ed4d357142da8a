"""Real corpus files damaged in the ways issue 14 found readers failing ("hostile or broken
input"): each builder writes its case under tmp_path and returns (format, path). The
specific outcomes are checked in tests/test_formats_hostile.py; tests/test_formats_info.py
checks that read_info and a full read agree on every one."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from mocapterm.formats.c3d_params import read_parameters


def _sub_once(pattern: bytes, repl: bytes, raw: bytes) -> bytes:
    out, n = re.subn(pattern, repl, raw, count=1)
    assert n == 1, pattern
    return out


def amc_cr_at_line_starts(corpus: Path, tmp: Path):
    """Carriage returns opening some lines of an AMC (str.splitlines saw extra lines)."""
    raw = (corpus / "asfamc" / "backflip.amc").read_bytes()
    lines = raw.split(b"\n")
    for i in range(20, 60, 3):
        lines[i] = b"\r" + lines[i]
    return _amc(corpus, tmp, b"\n".join(lines), "cr")


def amc_numbered_from_minus_five(corpus: Path, tmp: Path):
    raw = (corpus / "asfamc" / "backflip.amc").read_bytes()
    renumbered = re.sub(rb"(?m)^(\d+)[ \t]*\r?$", lambda m: b"%d" % (int(m.group(1)) - 6), raw)
    return _amc(corpus, tmp, renumbered, "minus5")


def _amc(corpus: Path, tmp: Path, raw: bytes, name: str):
    shutil.copyfile(corpus / "asfamc" / "backflip.asf", tmp / f"{name}.asf")
    (tmp / f"{name}.amc").write_bytes(raw)
    return "amc", tmp / f"{name}.amc"


def c3d_labels_of_zero_width(corpus: Path, tmp: Path):
    """POINT:LABELS whose first dimension (the string length) is 0."""
    src = corpus / "c3d" / "sample01__Eb015pi.c3d"
    raw = bytearray(src.read_bytes())
    with open(src, "rb") as f:
        labels = read_parameters(f, src, len(raw)).get("POINT:LABELS")
    raw[labels.data_offset - len(labels.dims)] = 0
    path = tmp / "labels0.c3d"
    path.write_bytes(bytes(raw))
    return "c3d", path


def bvh_frame_time_subnormal(corpus: Path, tmp: Path):
    raw = (corpus / "bvh" / "walk-cycle.bvh").read_bytes()
    path = tmp / "tiny.bvh"
    path.write_bytes(_sub_once(rb"Frame Time: \S+", b"Frame Time: 1e-320", raw))
    return "bvh", path


def acl_version_infinite(corpus: Path, tmp: Path):
    raw = (corpus / "acl" / "90_10.acl.sjson").read_bytes()
    path = tmp / "v.acl.sjson"
    path.write_bytes(_sub_once(rb"version = 1", b"version = 1e400", raw))
    return "acl-sjson", path


def acl_quaternion_huge(corpus: Path, tmp: Path):
    raw = (corpus / "acl" / "90_10.acl.sjson").read_bytes()
    path = tmp / "q.acl.sjson"
    at = raw.index(b"tracks =")
    path.write_bytes(raw[:at] + _sub_once(rb"\[ -0\.7071067811865475,", b"[ 1e300,", raw[at:]))
    return "acl-sjson", path


def ase_singular_tm(corpus: Path, tmp: Path):
    raw = (corpus / "ase" / "anim.ASE").read_bytes()
    path = tmp / "singular.ase"
    path.write_bytes(_sub_once(rb"\*TM_ROW0 1\.0000\t0\.0000\t0\.0000", b"*TM_ROW0 0.0000\t0.0000\t0.0000", raw))
    return "ase", path


def ase_billion_frames(corpus: Path, tmp: Path):
    raw = (corpus / "ase" / "anim.ASE").read_bytes()
    path = tmp / "billion.ase"
    path.write_bytes(_sub_once(rb"\*SCENE_LASTFRAME 100", b"*SCENE_LASTFRAME 1000000000", raw))
    return "ase", path


def asf_huge_length(corpus: Path, tmp: Path):
    raw = (corpus / "asfamc" / "backflip.asf").read_bytes()
    path = tmp / "huge.asf"
    path.write_bytes(_sub_once(rb"length 2\.21591", b"length 1e300", raw))
    return "asf", path


def trc_rate_subnormal(corpus: Path, tmp: Path):
    raw = (corpus / "trc" / "Anto.trc").read_bytes()
    lines = raw.split(b"\n")
    lines[2] = lines[2].replace(b"100.00", b"1e-320", 1)
    path = tmp / "rate.trc"
    path.write_bytes(b"\n".join(lines))
    return "trc", path


CASES = {f.__name__: f for f in (
    amc_cr_at_line_starts, amc_numbered_from_minus_five, c3d_labels_of_zero_width,
    bvh_frame_time_subnormal, acl_version_infinite, acl_quaternion_huge, ase_singular_tm,
    ase_billion_frames, asf_huge_length, trc_rate_subnormal)}
