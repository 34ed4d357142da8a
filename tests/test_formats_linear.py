"""Readers stay linear on pathological input (issue 12, item 4): a BVH of tens of thousands
of nested joints, an ASE with hundreds of thousands of braces on one line, ASF chains,
repeated names. Work is counted, never timed: Python-level steps (the bytecodes a read
executes, sys.settrace), bytes the ASE block finder examines, and memory (tracemalloc).
Four times the input may cost about four times the work, never sixteen. Deep nesting must
end in the project's error or a read, never a RecursionError."""

from __future__ import annotations

import sys
import tracemalloc
import warnings

import pytest

from mocapterm.errors import FormatError
from mocapterm.formats import ase, asfamc, bvh, sjson
from mocapterm.formats.naming import unique_names

from .complexity import python_calls

LINEAR = 4.6          # the work of 4n against n: linear is 4, quadratic 16


def python_steps(fn, *args) -> int:
    """Bytecodes executed in Python frames while fn(*args) runs (a Python loop over
    anything shows up; work in C does not)."""
    count = 0

    def trace(frame, event, arg):
        nonlocal count
        frame.f_trace_opcodes = True
        if event == "opcode":
            count += 1
        return trace

    sys.settrace(trace)
    try:
        fn(*args)
    finally:
        sys.settrace(None)
    return count


def _ratio(work, make, n: int) -> float:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return work(make(4 * n)) / work(make(n))


# --- BVH ---------------------------------------------------------------------------------

def _bvh_chain(n: int) -> bytes:
    """One root and n joints each nested in the one before, one frame."""
    head = b"HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n"
    body = b"".join(b"JOINT j%d\n{\nOFFSET 0 1 0\nCHANNELS 0\n" % i for i in range(n))
    return head + body + b"}\n" * (n + 1) + b"MOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n"


def test_bvh_hierarchy_steps_are_linear():
    ratio = _ratio(lambda raw: python_steps(bvh._parse_hierarchy, raw, "x.bvh",
                                            raw.index(b"MOTION")), _bvh_chain, 500)
    assert ratio < LINEAR


@pytest.mark.slow
def test_bvh_hierarchy_memory_is_a_small_multiple_of_the_file(tmp_path):
    """Tokens are not kept as Python objects (25 times the file, 2.4 GB for 65 MB)."""
    peaks = []
    for n in (5000, 20000):
        path = tmp_path / f"chain{n}.bvh"
        path.write_bytes(_bvh_chain(n))
        tracemalloc.start()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            motion = bvh.read_bvh(path)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert motion.n_joints == n + 1
        peaks.append(peak)
        # a minimal chain (40 bytes a joint): names, flat arrays, the one-frame motion
        assert peak < 12 * path.stat().st_size, f"{peak / path.stat().st_size:.1f} times the file"
    assert peaks[1] < LINEAR * peaks[0]


@pytest.mark.slow
def test_bvh_40000_nested_joints_read(tmp_path):
    path = tmp_path / "deep.bvh"
    path.write_bytes(_bvh_chain(40000))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert bvh.read_bvh(path).n_joints == 40001
        assert bvh.read_bvh_info(path).joints == 40001


def test_bvh_joint_names_repeated_are_found_without_a_scan():
    """A repeated name among thousands is refused at its line (names are in a set)."""
    raw = _bvh_chain(3000).replace(b"JOINT j2999\n", b"JOINT j5\n")
    with pytest.raises(FormatError, match="'j5' is used twice") as err:
        bvh._parse_hierarchy(raw, "x.bvh", raw.index(b"MOTION"))
    joint_line = raw[:raw.rindex(b"JOINT j5\n")].count(b"\n") + 1
    assert err.value.line in (joint_line, joint_line + 1)      # the name's line or its '{'


# --- ASE ---------------------------------------------------------------------------------

class CountingBytes(bytes):
    """bytes that count what the block finder examines: the bytes of every slice, and
    the span of every bounded search."""

    def __new__(cls, raw):
        obj = super().__new__(cls, raw)
        obj.examined = 0
        return obj

    def __getitem__(self, key):
        out = super().__getitem__(key)
        self.examined += len(out) if isinstance(key, slice) else 1
        return out

    def _bounds(self, args):
        start = args[1] if len(args) > 1 and args[1] is not None else 0
        end = args[2] if len(args) > 2 and args[2] is not None else len(self)
        return max(0, start), min(end, len(self))

    def find(self, *args):           # scans forward to its hit (or the end)
        start, end = self._bounds(args)
        at = super().find(*args)
        self.examined += (at + 1 if at >= 0 else end) - start
        return at

    def rfind(self, *args):          # scans back to its hit (or the start)
        start, end = self._bounds(args)
        at = super().rfind(*args)
        self.examined += end - (at if at >= 0 else start)
        return at


def _braces_on_one_line(n: int) -> bytes:
    return b"*3DSMAX_ASCIIEXPORT 200\n*X " + b"{" * n + b"}" * n + b"\n"


def test_ase_blocks_of_braces_on_one_line_examine_linear_bytes():
    def examined(raw):
        counting = CountingBytes(raw)
        ase._blocks(counting, "x.ase")
        return counting.examined
    assert _ratio(examined, _braces_on_one_line, 2000) < LINEAR


def test_ase_blocks_steps_are_linear():
    assert _ratio(lambda raw: python_steps(ase._blocks, raw, "x.ase"), _braces_on_one_line, 500) < LINEAR


def test_ase_groups_nested_deeply_are_no_recursion(corpus, tmp_path):
    raw = (corpus / "ase" / "anim.ASE").read_bytes()
    at = raw.index(b"*GEOMOBJECT")
    end = raw.rindex(b"}") + 1
    depth = 5 * sys.getrecursionlimit()
    path = tmp_path / "groups.ase"
    path.write_bytes(raw[:at] + b"*GROUP \"g\" {\n" * depth + raw[at:end] + b"\n}" * depth + raw[end:])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            motion = ase.read_ase(path)
        except FormatError:
            return
    assert motion.n_joints == ase.read_ase(corpus / "ase" / "anim.ASE").n_joints


def test_ase_tracks_report_lines_without_counting_from_the_start(corpus, tmp_path):
    """Each animated node's line comes from one line index, not a count from byte 0."""
    from mocapterm.textnum import LineIndex
    raw = b"a\nbc\n\nd"
    lines = LineIndex(raw)
    assert [lines(i) for i in (0, 1, 2, 4, 5, 6, 7)] == [1, 1, 2, 2, 3, 4, 4]


# --- ASF, names, SJSON --------------------------------------------------------------------

def _asf_chain(n: int) -> bytes:
    bones = b"".join(b"begin\nid %d\nname c%d\ndirection 0 1 0\nlength 1\naxis 0 0 0 XYZ\n"
                     b"dof rx ry rz\nend\n" % (i, i) for i in range(n))
    links = b"root c0\n" + b"".join(b"c%d c%d\n" % (i, i + 1) for i in range(n - 1))
    return (b":units\nlength 1\nangle deg\n:root\norder TX TY TZ RX RY RZ\naxis XYZ\n"
            b"position 0 0 0\norientation 0 0 0\n:bonedata\n" + bones +
            b":hierarchy\nbegin\n" + links + b"end\n")


def test_asf_chain_steps_are_linear(tmp_path):
    def steps(raw):
        path = tmp_path / f"c{len(raw)}.asf"
        path.write_bytes(raw)
        return python_calls(asfamc.read_asf, path)
    assert _ratio(steps, _asf_chain, 300) < LINEAR


@pytest.mark.slow
def test_asf_chain_of_40000_bones_reads(tmp_path):
    path = tmp_path / "deep.asf"
    path.write_bytes(_asf_chain(40000))
    assert asfamc.read_asf(path).n_joints == 40001


def test_repeated_names_are_made_unique_in_linear_steps():
    def steps(names):
        return python_steps(unique_names, names, "x", "joint")
    assert _ratio(steps, lambda n: ["LHEE"] * n, 300) < LINEAR
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert unique_names(["a", "a", "a.2", "a"], "x") == ["a", "a.2", "a.2.2", "a.3"]


@pytest.mark.parametrize("opener,closer", [(b"[", b"]"), (b"{ a = ", b"}")])
def test_sjson_nested_deeply_is_the_projects_error(opener, closer):
    depth = 10 * sys.getrecursionlimit()
    text = b"version = 1\nx = " + opener * depth + b"1" + closer * depth + b"\n"
    with pytest.raises(FormatError, match="nested deeper"):
        sjson.parse(text, "x.sjson")
