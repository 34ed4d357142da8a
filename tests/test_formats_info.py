"""Every format's metadata-only ``read_info`` agrees with a full read, on every corpus file
it claims (the catalogue records what read_info says, so a difference is a wrong row)."""

from __future__ import annotations

import warnings

import pytest

from .conftest import CORPUS
from mocapterm import io
from mocapterm.errors import FormatError, MocaptermError, MocaptermWarning
from mocapterm.library.scanner import motion_extensions
from mocapterm.testing import check_info


def _claimed() -> list:
    """(format name, path) of every non-empty corpus file a format claims."""
    if not CORPUS.is_dir():
        return []
    exts = motion_extensions()
    out = []
    for p in sorted(CORPUS.rglob("*")):
        if p.is_file() and p.stat().st_size and any(p.name.lower().endswith(e) for e in exts):
            try:
                out.append((io.detect(p).name, p))
            except MocaptermError:
                continue
    return out


CLAIMED = _claimed()


def _loads(fmt, path) -> bool:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MocaptermWarning)
        try:
            io.load(path, fmt)
            return True
        except MocaptermError:
            return False


def test_every_format_is_in_the_corpus(corpus):
    assert {"acl-sjson", "amc", "asf", "ase", "bvh", "c3d", "trc"} <= {f for f, _ in CLAIMED}


@pytest.mark.corpus
@pytest.mark.parametrize("fmt,path", CLAIMED, ids=[f"{f}-{p.name}" for f, p in CLAIMED])
def test_read_info_agrees_with_a_full_read(fmt, path):
    if not _loads(fmt, path):
        pytest.skip("a full read rejects this file (the scan records its error)")
    check_info(io.format_named(fmt), path)


ACL_CLIP = b"""version = 5
clip = { name = "t" num_samples = 3 sample_rate = 30 }
bones = [
  { name = "root" parent = "" vertex_distance = 3.0 }
  { name = "arm" parent = "root" bind_translation = [ 0, 10, 0 ] }
]
tracks = [
  { name = "root"
    rotations = [ [ 0, 0, 0, 1 ] [ 0, 0, 0, 1 ] [ 0, 0, 0, 1 ] ]
    translations = [ [ 0, 0, 0 ] [ 0, 1, 0 ] [ 0, 2, 0 ] ] }
  { name = "arm"
    translations = [ [ 0, 10, 0 ] [ 0, 10.0, 0 ] [ 0, 1e1, 0 ] ] }
]
"""


def test_acl_read_info_reads_rows_only_where_needed(tmp_path):
    """The arm's rows differ as text but not as numbers: no position channel, as a full read."""
    path = tmp_path / "t.acl.sjson"
    path.write_bytes(ACL_CLIP)
    check_info(io.format_named("acl-sjson"), path)
    assert io.info(path).channels == 6 + 3


@pytest.mark.parametrize("old,new,expected", [
    (b"[ 0, 1, 0 ] [ 0, 2, 0 ] ]", b"[ 0, 2, 0 ] ]", "has 2 samples"),
    (b"[ [ 0, 10, 0 ]", b"[ [ 0, 10 ]", "expected 3 values"),
    (b"[ 0, 1e1, 0 ]", b"[ 0, 1e1 ]", "expected 3 numbers in this array, found 2"),   # row 3
])
def test_acl_read_info_rejects_what_it_can_see(tmp_path, old, new, expected):
    path = tmp_path / "t.acl.sjson"
    path.write_bytes(ACL_CLIP.replace(old, new))
    with pytest.raises(FormatError, match=expected) as info:
        io.info(path)
    assert info.value.line is not None


@pytest.mark.parametrize("body,frames", [
    (b"1\nroot 0 0\nbone 1\n2\nroot 0 0\nbone 1\n", 2),
    (b"1\r\nroot 0 0\r\nbone 1\r\n2\r\nroot 0 0\r\nbone 1", 2),       # CRLF, no last newline
    (b"1\nroot 0 0\nbone 1\n\n2\nroot 0 0\nbone 1\n\n\n", 2),         # blank lines: counted exactly
    (b"1\nroot 0 0\nbone 1\n7\nroot 0 0\nbone 1\n9\nroot 0\nbone 1\n", 3),   # numbers skip: exactly
    (b"5\nroot 0 0\n", 1),
])
def test_amc_frames_are_counted_by_lines(body, frames):
    from mocapterm.formats.asfamc import _count_amc_frames
    head = b":FULLY-SPECIFIED\n:DEGREES\n"
    assert _count_amc_frames(head + body, len(head)) == frames


def _long_trc(tmp_path, rows: int = 600):
    from mocapterm.core.markers import Markers
    import numpy as np
    rng = np.random.default_rng(0)
    standing = np.array([[0, 0, 0.1], [0.2, 0, 0.9], [0, 0.1, 1.4], [0.1, 0.1, 1.7]])
    pos = standing + 0.01 * rng.normal(size=(rows, 4, 3))
    pos[300:, 3] = np.nan                    # a marker lost late in the take
    path = tmp_path / "long.trc"
    io.save(Markers(["a", "b", "c", "d"], 100.0, pos, "m", "z"), path)
    return path


@pytest.mark.parametrize("edit", ["none", "blank line", "skipped frame", "wide row"])
def test_trc_rows_counted_beyond_the_sample(tmp_path, edit):
    """Past the sampled rows, lines are counted only when the table is regular; anything
    irregular is read in full, so read_info still says what a full read says."""
    path = _long_trc(tmp_path)
    lines = path.read_bytes().split(b"\n")
    if edit == "blank line":
        lines.insert(400, b"")
    elif edit == "skipped frame":
        del lines[400]
    elif edit == "wide row":
        lines[500] += b"\t1\t2\t3"
    path.write_bytes(b"\n".join(lines))
    check_info(io.format_named("trc"), path)


# --- complexity: no metadata path loops over frames ------------------------------------------

def _acl_clip(n: int) -> bytes:
    """Three bones; the root moves, the arm's rows are the same text, the hand's the same
    numbers in other text (so its block is read as numbers)."""
    rows = lambda fmt: " ".join(fmt.format(i) for i in range(n))  # noqa: E731
    return (b'version = 5\nclip = { name = "t" num_samples = %d sample_rate = 30 }\n' % n + b"""
bones = [ { name = "root" parent = "" } { name = "arm" parent = "root" }
          { name = "hand" parent = "arm" } ]
tracks = [
  { name = "root" rotations = [ """ + rows("[ 0, 0, 0, 1 ]").encode() + b""" ]
    translations = [ """ + rows("[ 0, {0}, 0 ]").encode() + b""" ] }
  { name = "arm" translations = [ """ + rows("[ 0, 10, 0 ]").encode() + b""" ] }
  { name = "hand" translations = [ """ + " ".join(
        "[ 0, 5, 0 ]" if i % 2 else "[ 0, 5.0, 0 ]" for i in range(n)).encode() + b""" ] }
]
""")


def _flat_info(tmp_path, name: str, content, small: int = 300, large: int = 6000):
    from .complexity import assert_flat

    def make(n):
        path = tmp_path / f"{n}{name}"
        path.write_bytes(content(n))
        return path
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert_flat(make, lambda p: io.info(p), small=small, large=large, slack=40)


def test_acl_info_calls_do_not_grow_with_the_samples(tmp_path):
    _flat_info(tmp_path, ".acl.sjson", _acl_clip)
    info = io.info(tmp_path / "300.acl.sjson")
    assert (info.frames, info.channels) == (300, 6 + 3 + 3)


def test_amc_info_calls_do_not_grow_with_the_frames(tmp_path, corpus):
    import shutil
    frame = (corpus / "asfamc" / "zombie.amc").read_bytes().split(b"\n2\n")[0].split(b"\n1\n", 1)[1]
    head = b":FULLY-SPECIFIED\n:DEGREES\n"
    for n in (300, 6000):
        shutil.copyfile(corpus / "asfamc" / "zombie.asf", tmp_path / f"{n}.asf")
    _flat_info(tmp_path, ".amc", lambda n: head + b"".join(b"%d\n%s\n" % (i + 1, frame) for i in range(n)))
    assert io.info(tmp_path / "6000.amc").frames == 6000


def test_trc_info_calls_do_not_grow_with_the_rows(tmp_path):
    path = _long_trc(tmp_path, 1000)
    lines = path.read_bytes().split(b"\n")
    head, rows = lines[:6], [ln for ln in lines[6:] if ln.strip()]

    def content(n):
        body = [b"\t".join([b"%d" % (i + 1)] + row.split(b"\t")[1:]) for i, row in
                enumerate(rows * (n // len(rows) + 1))][:n]
        return b"\n".join(head + body) + b"\n"
    _flat_info(tmp_path, ".trc", content, small=1000, large=20000)
    with pytest.warns(MocaptermWarning, match="the header says 1000 frames, the file holds 20000"):
        assert io.info(tmp_path / "20000.trc").frames == 20000


# --- hostile input: read_info and a full read agree on which files they refuse -----------

from . import hostile_cases  # noqa: E402


@pytest.mark.parametrize("case", sorted(hostile_cases.CASES))
def test_read_info_and_a_full_read_agree_on_damaged_files(case, corpus, tmp_path):
    """Both refuse the file with the project's error, or both read it and agree."""
    fmt_name, path = hostile_cases.CASES[case](corpus, tmp_path)
    fmt = io.format_named(fmt_name)
    outcomes = []
    for call in (fmt.read, fmt.read_info):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", MocaptermWarning)
            try:
                call(path)
                outcomes.append("read")
            except FormatError as exc:
                outcomes.append("refused")
                assert exc.line is not None or exc.offset is not None, str(exc)
    assert outcomes[0] == outcomes[1], f"read {outcomes[0]}, read_info {outcomes[1]}"
    if outcomes[0] == "read":
        check_info(fmt, path)
