"""BVH reader and writer, on every corpus file and on hand-made edge cases."""

import os
import random
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import mocapterm
from mocapterm.errors import FormatError, MocaptermError, MocaptermWarning
from mocapterm.formats import bvh
from mocapterm.textnum import parse_floats

from .complexity import assert_flat
from .conftest import CORPUS, corpus_files

BVH_FILES = corpus_files("bvh", "*.bvh")

# frames (rows read), fps, joints: what the corpus README and the files' headers say.
EXPECTED = {
    "01_01.bvh": (2752, 120, 31), "01_03.bvh": (4511, 120, 31), "05_20-daz.bvh": (1096, 120, 43),
    "05_20-mb.bvh": (1096, 120, 31), "94_01.bvh": (3602, 120, 31), "Boxing_Toes.bvh": (3070, 100, 21),
    "Brekel_03_11_2016_15_47_42_body1.bvh": (120, 30, 49), "walk-cycle.bvh": (42, 24, 19),
    "samba_dancing.bvh": (717, 30, 53), "Swagger.bvh": (581, 120, 22), "Swagger2.bvh": (1, 120, 22),
    "131_01.bvh": (994, 120, 31), "scaled_131_01.bvh": (995, 120, 31), "angry_13_000.bvh": (140, 120, 31),
    "neutral_01_000.bvh": (327, 120, 31), "rest.bvh": (1, 24, 31), "60_01_scaled.bvh": (2242, 120, 43),
    "61_01_scaled.bvh": (2242, 120, 43), "bandai_walk_happy_001.bvh": (213, 30, 22),
    "t-pose.bvh": (1, 30, 53),
}


@pytest.mark.corpus
def test_the_corpus_is_here():
    assert len(BVH_FILES) >= 20, f"expected the BVH corpus in {CORPUS}"


@pytest.mark.corpus
@pytest.mark.parametrize("path", BVH_FILES, ids=lambda p: p.name)
def test_every_corpus_bvh_loads_with_the_right_shape(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MocaptermWarning)
        m = mocapterm.load(path)
    if path.name in EXPECTED:
        assert (m.n_frames, m.fps, m.n_joints) == EXPECTED[path.name]
    assert np.all(np.isfinite(m.rotations)) and np.allclose(np.linalg.norm(m.rotations, axis=-1), 1)
    assert m.skeleton.units != "unknown"


@pytest.mark.corpus
@pytest.mark.parametrize("path", BVH_FILES, ids=lambda p: p.name)
def test_round_trip_reproduces_channels_and_world_positions(path, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MocaptermWarning)
        a = mocapterm.load(path)
    out = tmp_path / "out.bvh"
    mocapterm.save(a, out)
    b = mocapterm.load(out)
    assert b.channels == a.channels and b.skeleton.names == a.skeleton.names
    assert np.abs(bvh.channel_values(b) - bvh.channel_values(a)).max() < 1e-5
    # And against the numbers in the original file, not only our reading of them.
    raw = open(path, "rb").read()
    start = bvh._parse_motion_header(raw, bvh._split_motion(raw, path)[1], path)[2]
    original = parse_floats(raw, start)[0].reshape(a.n_frames, -1)
    order = bvh.dfs_order(a.skeleton.parents)
    assert order == list(range(a.n_joints))
    assert np.abs(bvh.channel_values(b) - original).max() < 1e-5
    h = a.skeleton.rest_height()
    assert np.abs(b.world_positions(True) - a.world_positions(True)).max() < 1e-6 * h


@pytest.mark.corpus
@pytest.mark.parametrize("path", BVH_FILES, ids=lambda p: p.name)
def test_metadata_path_agrees_with_a_full_read(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MocaptermWarning)
        full = mocapterm.ClipInfo.of(mocapterm.load(path), "bvh", path)
        fast = mocapterm.info(path)
    expected_frames = 3069 if path.name == "Boxing_Toes.bvh" else full.frames   # the header's count
    assert fast.frames == expected_frames
    for key in ("fps", "joints", "joint_names", "channels", "units", "skeleton", "height"):
        assert getattr(fast, key) == pytest.approx(getattr(full, key)), key


@pytest.mark.corpus
def test_header_count_that_disagrees_warns_and_reads_the_rows():
    path = CORPUS / "bvh" / "Boxing_Toes.bvh"
    with pytest.warns(MocaptermWarning, match="3069 frames, the data has 3070"):
        m = mocapterm.load(path)
    assert m.n_frames == 3070
    assert any("3069" in w for w in m.meta["warnings"])


@pytest.mark.corpus
def test_metadata_path_does_not_believe_an_impossible_frame_count(tmp_path):
    raw = (CORPUS / "bvh" / "rest.bvh").read_bytes().replace(b"Frames: 1", b"Frames: 99999999999")
    p = tmp_path / "claims.bvh"
    p.write_bytes(raw)
    with pytest.warns(MocaptermWarning, match="99999999999 frames, the data has 1"):
        assert mocapterm.info(p).frames == 1


def test_keywords_in_any_case(tmp_path):
    p = tmp_path / "case.bvh"
    p.write_text("hierarchy\nRoot a\n{\nOffset 0 0 0\nChannels 3 xposition yposition zposition\n"
                 "End site\n{\noffset 0 1 0\n}\n}\nmotion\nframes: 1\nframe time: 0.1\n1 2 3\n")
    m = mocapterm.load(p)
    assert m.channels == [("Xposition", "Yposition", "Zposition")] and 0 in m.skeleton.end_sites


@pytest.mark.corpus
def test_malformed_tpose_is_read_tolerantly_with_warnings():
    with pytest.warns(MocaptermWarning) as rec:
        m = mocapterm.load(CORPUS / "bvh" / "t-pose.bvh")
    text = " ".join(str(w.message) for w in rec)
    assert "JOINT used for a root" in text and "End Site" in text
    assert m.n_frames == 1 and "Site" not in m.skeleton.names and len(m.skeleton.end_sites) == 13


@pytest.mark.corpus
def test_mixed_rotation_orders_are_kept_per_joint(tmp_path):
    m = mocapterm.load(CORPUS / "bvh" / "samba_dancing.bvh")
    orders = set(m.rotation_orders())
    assert len(orders) >= 5
    mocapterm.save(m, tmp_path / "s.bvh")
    assert mocapterm.load(tmp_path / "s.bvh").rotation_orders() == m.rotation_orders()


HAND = """HIERARCHY\r
ROOT Beta:Hips.001\r
{\r
\tOFFSET 0 10 0\r
\tCHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\r
\tJOINT left-leg\r
\t{\r
\t\tOFFSET  1   -5\t0\r
\t\tCHANNELS 3 Xposition Zrotation Xrotation\r
\t\tEnd Site\r
\t\t{\r
\t\t\tOFFSET 0 -5 0\r
\t\t}\r
\t}\r
\tJOINT arm with spaces\r
\t{\r
\t\tOFFSET 0 5 0\r
\t\tCHANNELS 0\r
\t}\r
}\r
MOTION\r
Frames:\t2\r
Frame Time:\t3.3333333e-02\r
1 2 3 90 0 0 0.5 10 20\r
4 5 6 0 45 0 1.5 -10 30\r
"""


def test_hand_made_edge_cases(tmp_path):
    p = tmp_path / "edge.bvh"
    p.write_bytes(HAND.encode())
    m = mocapterm.load(p)
    assert m.skeleton.names == ["Beta:Hips.001", "left-leg", "arm with spaces"]
    assert m.fps == 30 and m.n_frames == 2 and m.n_channels == 9
    assert np.allclose(m.translations[:, 0], [[1, 2, 3], [4, 5, 6]])
    assert np.allclose(m.translations[:, 1], [[0.5, -5, 0], [1.5, -5, 0]])   # X channel, offset Y/Z
    assert m.rotation_orders()[1] == "ZXY"
    q = m.rotations[0, 0]
    assert np.allclose(np.abs(q), [np.cos(np.pi / 4), 0, np.sin(np.pi / 4), 0])   # 90 deg about Y
    assert np.allclose(m.rotations[:, 2], [1, 0, 0, 0])
    mocapterm.save(m, tmp_path / "back.bvh", precision=8, exact_channels=True)
    again = mocapterm.load(tmp_path / "back.bvh")
    assert again.channels == m.channels
    assert np.allclose(bvh.channel_values(again), bvh.channel_values(m), atol=1e-7)


def test_multiple_roots_and_zero_frames(tmp_path):
    text = ("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n}\n"
            "ROOT b\n{\nOFFSET 1 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n}\n"
            "MOTION\nFrames: 0\nFrame Time: 0.01\n")
    p = tmp_path / "two.bvh"
    p.write_text(text)
    m = mocapterm.load(p)
    assert m.skeleton.roots == [0, 1] and m.n_frames == 0
    mocapterm.save(m, tmp_path / "two_out.bvh")
    assert mocapterm.load(tmp_path / "two_out.bvh").skeleton.roots == [0, 1]


BAD = [
    ("no HIERARCHY", "ROOT a\n{\n}\n", 1, "HIERARCHY"),
    ("no motion", "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n}\n", None, "MOTION"),
    ("missing brace", "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n"
                      "MOTION\nFrames: 1\nFrame Time: 0.1\n1\n", 6, "'}'"),
    ("bad channel", "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Wrotation\n}\n"
                    "MOTION\nFrames: 1\nFrame Time: 0.1\n1\n", 5, "channel name"),
    ("bad offset", "HIERARCHY\nROOT a\n{\nOFFSET 0 x 0\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n", 4, "OFFSET y"),
    ("bad frame time", "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 1\nFrame Time: -1\n", 8,
     "positive frame time"),
    ("bad number", "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation Yrotation\n}\n"
                   "MOTION\nFrames: 2\nFrame Time: 0.1\n1 2\n3 4x\n", 11, "'4x'"),
    ("short row", "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation Yrotation\n}\n"
                  "MOTION\nFrames: 2\nFrame Time: 0.1\n1 2\n3\n", 11, "expected 2 values"),
    ("nan", "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation Yrotation\n}\n"
            "MOTION\nFrames: 2\nFrame Time: 0.1\n1 2\n3 nan\n", 11, "'nan'"),
    ("infinite", "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation Yrotation\n}\n"
                 "MOTION\nFrames: 2\nFrame Time: 0.1\n1 2\n3 1e999\n", 11, "finite"),
    ("end site channels", "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nEnd Site\n{\nOFFSET 0 1 0\n"
                          "CHANNELS 1 Xrotation\n}\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n", 8, "End Site"),
]


@pytest.mark.parametrize("name,text,line,expect", BAD, ids=[b[0] for b in BAD])
def test_bad_files_name_the_line_and_what_was_expected(tmp_path, name, text, line, expect):
    p = tmp_path / "bad.bvh"
    p.write_text(text)
    with pytest.raises(FormatError) as err:
        mocapterm.load(p)
    msg = str(err.value)
    assert msg.startswith(str(p)) and expect in msg and "\n" not in msg
    if line is not None:
        assert err.value.line == line, msg


def mutations(raw: bytes, rng: random.Random):
    """Damaged variants of a real file: the kinds of damage archives really hold."""
    n = len(raw)
    yield raw[: rng.randrange(n)]                                            # truncated
    pos = rng.randrange(n)
    yield raw[:pos] + bytes(rng.randrange(256) for _ in range(8)) + raw[pos:]  # garbage bytes
    yield raw.replace(b"0.", b"1e999", 3)                                     # huge numbers
    yield raw.replace(b" 0", b" nan", 2)                                      # NaN text
    yield raw.replace(b"}", b"", 1)                                           # a deleted brace
    yield raw.replace(b"{", b"", 1)
    yield raw.replace(b"CHANNELS 3", b"CHANNELS 99999999", 1)                 # absurd count
    yield raw.replace(b"Frames:", b"Frames: 99999999999 ", 1)
    b = bytearray(raw)
    for _ in range(20):
        b[rng.randrange(n)] = rng.randrange(256)                              # bit rot
    yield bytes(b)


SMALL = [p for p in BVH_FILES if os.path.getsize(p) < 400_000]


@pytest.mark.corpus
@pytest.mark.parametrize("path", SMALL, ids=lambda p: p.name)
def test_fuzzed_real_files_raise_only_format_errors(path, tmp_path):
    rng = random.Random(path.name)
    raw = path.read_bytes()
    for k, data in enumerate(mutations(raw, rng)):
        p = tmp_path / f"m{k}.bvh"
        p.write_bytes(data)
        start = time.monotonic()
        for read in (mocapterm.load, mocapterm.info):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", MocaptermWarning)
                    read(p)
            except MocaptermError as exc:
                assert "\n" not in str(exc)
        assert time.monotonic() - start < 10, "a damaged file must not hang the reader"


def test_number_parsers_agree(tmp_path):
    rng = np.random.default_rng(5)
    vals = np.concatenate([rng.normal(0, 100, 3000), rng.normal(0, 1e-6, 500), [0, -0.0, 1e22, 5e-324]])
    text = "\n".join(" ".join(f"{v:{fmt}}" for v in row) for row, fmt in
                     zip(np.array_split(vals, 50), ["g", ".6f", ".17g", "e", ".3e"] * 10)).encode()
    fast = parse_floats(text, use_c=None)
    slow = parse_floats(text, use_c=False)
    assert np.array_equal(fast[0], slow[0]) and fast[1:] == slow[1:]
    assert np.array_equal(fast[0], np.array(text.split(), dtype=float))


def _same_motion(a, b, huge_rows: int = 0):
    assert a.channels == b.channels and a.n_frames == b.n_frames
    assert np.array_equal(a.translations, b.translations)
    assert np.array_equal(a.euler_hint, b.euler_hint)
    assert np.allclose(a.rotations[huge_rows:], b.rotations[huge_rows:], rtol=0, atol=2e-15)
    # numpy reduces angles of 10^7 degrees and more less exactly than the C pass
    assert np.allclose(a.rotations[:huge_rows], b.rotations[:huge_rows], rtol=0, atol=1e-8)


@pytest.mark.corpus
@pytest.mark.parametrize("name", ["94_01.bvh", "samba_dancing.bvh", "05_20-daz.bvh", "t-pose.bvh"])
def test_accelerated_and_numpy_loads_agree(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MocaptermWarning)
        _same_motion(bvh.read_bvh(CORPUS / "bvh" / name), bvh.read_bvh(CORPUS / "bvh" / name, use_c=False))


def test_accelerated_and_numpy_euler_agree_for_every_order_and_any_angle(tmp_path):
    """All six orders, partial rotation channels, positions on a child, and angles far
    outside one turn (the C pass reduces them itself; beyond 2^20 rad it calls libm)."""
    orders = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]
    text = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    for k, o in enumerate(orders):
        text += f"JOINT j{k}\n{{\nOFFSET 1 2 3\nCHANNELS 3 " + " ".join(f"{a}rotation" for a in o) + "\n"
    text += "JOINT p\n{\nOFFSET 4 5 6\nCHANNELS 3 Yposition Xrotation Zrotation\n}\n" + "}\n" * (len(orders) + 1)
    rng = np.random.default_rng(3)
    n_chan = 6 + 3 * len(orders) + 3
    values = rng.uniform(-400, 400, (60, n_chan))
    values[:5] *= 1e5                    # far outside one turn
    values[5, 3:] = [1e9, -3e8, 2e6] + [720.0, -180.0, 90.0, 45.0] * 5 + [0.0]   # libm range, exact turns
    rows = "\n".join(" ".join(f"{v:.9g}" for v in r) for r in values)
    p = tmp_path / "orders.bvh"
    p.write_text(text + f"MOTION\nFrames: {len(values)}\nFrame Time: 0.01\n{rows}\n")
    a, b = bvh.read_bvh(p), bvh.read_bvh(p, use_c=False)
    assert a.rotation_orders()[1:7] == orders
    _same_motion(a, b, huge_rows=6)
    assert np.allclose(a.translations[:, -1], np.stack([np.full(60, 4.0), values[:, -3], np.full(60, 6.0)], 1))


BLOCK_HEAD = ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation "
              "Xrotation Yrotation\nJOINT c\n{\nOFFSET 0 1 0\nCHANNELS 2 Yrotation Xposition\nEnd Site\n"
              "{\nOFFSET 0 1 0\n}\n}\n}\nMOTION\nFrames: 3\nFrame Time: 0.01\n")
BLOCKS = {
    "clean": "1 2 3 10 20 30 5 6\n4 5 6 40 50 60 7 8\n-1 -2 -3 -4 -5 -6 -7 -8\n",
    "crlf, tabs, blank lines, no final newline": "1 2 3 10 20 30 5 6\r\n\r\n4\t5 6 40 50 60 7 8\n  \n-1 -2 -3 -4 -5 -6 -7 -8",
    "fewer rows than the header": "1 2 3 10 20 30 5 6\n",
    "more rows than the header": "1 2 3 10 20 30 5 6\n" * 5,
    "a short line": "1 2 3 10 20 30 5 6\n4 5 6 40 50 60 7\n-1 -2 -3 -4 -5 -6 -7 -8\n",
    "a long line": "1 2 3 10 20 30 5 6 9\n4 5 6 40 50 60 7 8\n-1 -2 -3 -4 -5 -6 -7 -8\n",
    "a frame over two lines": "1 2 3 10\n20 30 5 6\n4 5 6 40 50 60 7 8\n-1 -2 -3 -4 -5 -6 -7 -8\n",
    "not a number": "1 2 3 10 20 30 5 6\n4 5 6 4x0 50 60 7 8\n",
    "nan": "1 2 3 10 20 30 5 6\n4 5 6 nan 50 60 7 8\n",
    "overflow": "1 2 3 10 20 30 5 6\n4 5 6 1e999 50 60 7 8\n",
    "a bad last token": "1 2 3 10 20 30 5 6\n4 5 6 40 50 60 7 8e",
}


@pytest.mark.parametrize("block", BLOCKS, ids=str)
def test_single_pass_and_two_pass_reads_agree(block, tmp_path, monkeypatch):
    """The single C pass (text to quaternions a line at a time) hands every block that is not
    clean to the two-pass path, so both give the same motion, warning or error."""
    p = tmp_path / "b.bvh"
    p.write_text(BLOCK_HEAD + BLOCKS[block])

    def outcome():
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                m = bvh.read_bvh(p)
            except FormatError as exc:
                return str(exc), None
        return [str(w.message) for w in caught], m

    single = outcome()
    monkeypatch.setattr(bvh, "_c_frames", None)
    two = outcome()
    assert single[0] == two[0]
    if single[1] is not None:
        _same_motion(single[1], two[1])
        assert np.array_equal(single[1].rotations, two[1].rotations)
    if block == "clean":
        assert single[1].n_frames == 3 and np.allclose(single[1].translations[:, 1, 0], [6, 8, -8])


def test_a_header_claiming_a_billion_frames_allocates_for_the_rows_there_are(tmp_path):
    p = tmp_path / "lie.bvh"
    p.write_text(BLOCK_HEAD.replace("Frames: 3", "Frames: 1000000000") + BLOCKS["clean"])
    with pytest.warns(MocaptermWarning, match="the header says 1000000000 frames, the data has 3"):
        m = bvh.read_bvh(p)
    assert m.n_frames == 3
    block = m.rotations.base
    assert block is None or block.size <= 10 * 3 * 2     # 3 frames of 2 joints, not a billion


NO_ACCELERATOR = """
import sys
sys.modules["mocapterm._speedups"] = None          # as if no C compiler had been there
import numpy as np
from mocapterm import textnum
from mocapterm.core import kinematics
from mocapterm.formats import bvh
assert not textnum.ACCELERATED and bvh._c_frames is None and kinematics._c_fk is None
m = bvh.read_bvh(sys.argv[1])
np.save(sys.argv[2], np.concatenate([m.rotations.ravel(), m.translations.ravel(), m.world_positions().ravel()]))
"""


@pytest.mark.corpus
def test_without_the_c_extension_a_load_gives_the_same_motion(tmp_path):
    """The import fallbacks themselves: a process where mocapterm._speedups cannot be
    imported reads a corpus file to the same motion and world positions."""
    path = CORPUS / "bvh" / "samba_dancing.bvh"
    out = tmp_path / "numpy.npy"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(Path(mocapterm.__file__).parents[1]),
                                                                      os.environ.get("PYTHONPATH")]))}
    done = subprocess.run([sys.executable, "-c", NO_ACCELERATOR, str(path), str(out)], env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    m = bvh.read_bvh(path)
    ours = np.concatenate([m.rotations.ravel(), m.translations.ravel(), m.world_positions().ravel()])
    np.testing.assert_allclose(np.load(out, allow_pickle=False), ours, rtol=0, atol=1e-9)


def synthetic_bvh(frames: int) -> bytes:
    header = ("HIERARCHY\nROOT h\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition "
              "Zrotation Xrotation Yrotation\nJOINT c\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation "
              "Yrotation Xrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\n")
    rows = "\n".join("1 2 3 10 20 30 5 6 7" for _ in range(frames))
    return (header + f"MOTION\nFrames: {frames}\nFrame Time: 0.01\n" + rows + "\n").encode()


def test_reader_and_writer_make_no_python_loop_over_frames(tmp_path):
    def make(n):
        p = tmp_path / f"s{n}.bvh"
        p.write_bytes(synthetic_bvh(n))
        return p
    assert_flat(make, bvh.read_bvh)
    assert_flat(make, lambda p: bvh.read_bvh(p, use_c=False))   # the numpy fallback too
    motions = {n: bvh.read_bvh(make(n)) for n in (10, 2000)}
    assert_flat(lambda n: motions[n], lambda m: bvh.write_bvh(m, tmp_path / "w.bvh"), large=2000, slack=40)


@pytest.mark.corpus
def test_sniffing_opens_a_misnamed_file(tmp_path):
    p = tmp_path / "clip.dat"
    p.write_bytes((CORPUS / "bvh" / "rest.bvh").read_bytes())
    assert mocapterm.detect(p).name == "bvh"
    assert mocapterm.load(p).n_joints == 31


def test_binary_junk_is_named_in_printable_ascii(tmp_path):
    p = tmp_path / "junk.bvh"
    p.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe garbage")
    with pytest.raises(FormatError) as e:
        mocapterm.load(p)
    text = str(e.value)
    assert "expected HIERARCHY" in text and text.isascii() and text.isprintable()
    assert "\\x89PNG" in text


# --- joints without channels (CMU's lhipjoint, rhipjoint from ASF/AMC) ------------------------

def _amc_motion(corpus):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return mocapterm.load(corpus / "asfamc" / "backflip.amc")


def test_joints_without_channels_get_three_zero_rotations(corpus, tmp_path):
    """pybvh (and loaders that take 3 rotation channels a joint) refuse CHANNELS 0."""
    import pybvh
    m = _amc_motion(corpus)
    empty = [j for j, c in enumerate(m.channels) if not c]
    assert [m.skeleton.names[j] for j in empty] == ["lhipjoint", "rhipjoint"]
    mocapterm.save(m, tmp_path / "padded.bvh")
    text = (tmp_path / "padded.bvh").read_text()
    assert "CHANNELS 0" not in text
    again = mocapterm.load(tmp_path / "padded.bvh")
    assert all(again.channels[j] == ("Zrotation", "Yrotation", "Xrotation") for j in empty)
    assert np.allclose(again.euler_hint[:, empty], 0)     # three zero rotations
    np.testing.assert_allclose(again.world_positions(), m.world_positions(), atol=1e-4)
    read = pybvh.read_bvh_file(tmp_path / "padded.bvh")
    assert [n.name for n in read.nodes if not n.is_end_site()][:4] == m.skeleton.names[:4]


def test_exact_channels_keeps_channels_0(corpus, tmp_path):
    m = _amc_motion(corpus)
    mocapterm.save(m, tmp_path / "exact.bvh", exact_channels=True)
    assert (tmp_path / "exact.bvh").read_text().count("CHANNELS 0") == 2
    assert mocapterm.load(tmp_path / "exact.bvh").channels == m.channels
