"""Hostile or broken input (issue 14): real files damaged where readers used to fail with
an internal error (IndexError, OverflowError, LinAlgError, "range() arg 3 must not be
zero") or to accept absurd values. Each reader is called as a plugin (not through
io.load's safety net): only the project's errors may come out, naming the line."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from mocapterm.errors import FormatError
from mocapterm.io import format_named

from . import hostile_cases as cases


def _read(fmt_name, path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return format_named(fmt_name).read(path)


def _info(fmt_name, path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return format_named(fmt_name).read_info(path)


def _refused_by_both(fmt_name, path, match: str, line: int | None = None):
    for call in (_read, _info):
        with pytest.raises(FormatError, match=match) as err:
            call(fmt_name, path)
        assert "\n" not in str(err.value) and str(path) in str(err.value)
        if line is not None:
            assert err.value.line == line, str(err.value)


def test_amc_with_carriage_returns_at_line_starts_reads_as_the_original(corpus, tmp_path):
    fmt, path = cases.amc_cr_at_line_starts(corpus, tmp_path)
    original = _read("amc", corpus / "asfamc" / "backflip.amc")
    damaged = _read(fmt, path)
    np.testing.assert_array_equal(damaged.rotations, original.rotations)
    assert _info(fmt, path).frames == original.n_frames


def test_amc_line_breaks_python_sees_and_the_counts_do_not_give_a_line(corpus, tmp_path):
    """A file separator byte alone on a line: one token to the counts, none to str.split."""
    raw = (corpus / "asfamc" / "backflip.amc").read_bytes()
    lines = raw.split(b"\n")
    lines[30] = b"\x1c"
    fmt, path = cases._amc(corpus, tmp_path, b"\n".join(lines), "fs")
    with pytest.raises(FormatError) as err:
        _read(fmt, path)
    assert err.value.line == 31


def test_amc_numbered_from_minus_five_reads_and_info_agrees(corpus, tmp_path):
    fmt, path = cases.amc_numbered_from_minus_five(corpus, tmp_path)
    motion = _read(fmt, path)
    assert motion.meta["first_frame"] == -5
    assert _info(fmt, path).frames == motion.n_frames == _read("amc", corpus / "asfamc" / "backflip.amc").n_frames


def test_c3d_labels_of_zero_width_read_as_unnamed_markers(corpus, tmp_path):
    fmt, path = cases.c3d_labels_of_zero_width(corpus, tmp_path)
    markers = _read(fmt, path)
    assert markers.names[:3] == ["M1", "M2", "M3"]
    assert _info(fmt, path).marker_names == markers.names


def test_bvh_frame_time_that_gives_an_infinite_rate(corpus, tmp_path):
    fmt, path = cases.bvh_frame_time_subnormal(corpus, tmp_path)
    line = path.read_bytes().split(b"\n").index(b"Frame Time: 1e-320") + 1
    _refused_by_both(fmt, path, "frame time '1e-320' to give a frame rate", line)


def test_acl_version_infinite(corpus, tmp_path):
    fmt, path = cases.acl_version_infinite(corpus, tmp_path)
    _refused_by_both(fmt, path, "whole version number", 1)


def test_acl_quaternion_components_huge(corpus, tmp_path):
    fmt, path = cases.acl_quaternion_huge(corpus, tmp_path)
    with pytest.raises(FormatError, match="is not a quaternion") as err:
        _read(fmt, path)
    assert err.value.line is not None


def test_ase_singular_node_tm_is_refused_by_read_and_info(corpus, tmp_path):
    fmt, path = cases.ase_singular_tm(corpus, tmp_path)
    tm_line = path.read_bytes()[:path.read_bytes().index(b"*TM_ROW0 0.0000")].count(b"\n")
    _refused_by_both(fmt, path, "singular", None)
    with pytest.raises(FormatError) as err:
        _read(fmt, path)
    assert tm_line - 5 <= err.value.line <= tm_line


def test_ase_billion_frames_is_refused_by_read_and_info(corpus, tmp_path):
    fmt, path = cases.ase_billion_frames(corpus, tmp_path)
    _refused_by_both(fmt, path, "1000000001 frames of")


def test_asf_huge_length_is_refused_at_its_line(corpus, tmp_path):
    fmt, path = cases.asf_huge_length(corpus, tmp_path)
    line = path.read_bytes().split(b"\n").index(b"     length 1e300 ") + 1
    _refused_by_both(fmt, path, "at most", line)


def test_trc_subnormal_rate(corpus, tmp_path):
    fmt, path = cases.trc_rate_subnormal(corpus, tmp_path)
    _refused_by_both(fmt, path, "DataRate to give a frame rate", 3)


def test_amc_values_beyond_any_length_are_refused_at_their_frame(corpus, tmp_path):
    raw = (corpus / "asfamc" / "backflip.amc").read_bytes()
    fmt, path = cases._amc(corpus, tmp_path, raw.replace(b"root 18.8993", b"root 1e300", 1), "big")
    with pytest.raises(FormatError, match="beyond") as err:
        _read(fmt, path)
    assert err.value.line == raw.split(b"\n").index(b"1") + 2


@pytest.mark.parametrize("header", [b'{"a":' * 100000 + b"1" + b"}" * 100000,
                                    b'{"codec": "lossless", "params": [], "n_chunks": []}'])
def test_mcz_header_nested_deeply_or_of_the_wrong_types(corpus, tmp_path, header):
    """A version-1 (JSON) header with a good checksum but no clip in it: the project's
    error, not a RecursionError or a TypeError."""
    import zlib
    from mocapterm.codecs import container, mcz_v1
    head = zlib.compress(header)
    path = tmp_path / "bad.mcz"
    path.write_bytes(mcz_v1.PREAMBLE.pack(container.MAGIC, 1, 0, len(head), container._crc(head))
                     + head + b"\0" * 64)
    _refused_by_both("mcz", path, "the header is not valid")
