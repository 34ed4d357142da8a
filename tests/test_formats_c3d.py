"""C3D: every corpus file, the four Eb015 encodings, the package's own frame reader as the
reference, the tolerated and the broken files, and write round trips."""

import warnings

import numpy as np
import pytest
from .conftest import corpus_files

from mocapterm import FormatError, io
from mocapterm.core.markers import Markers
from mocapterm.formats.c3d import read_c3d, read_c3d_info, write_c3d
from mocapterm.formats.c3d_params import dec_to_ieee, read_parameters

EB015 = ["sample01__Eb015pi.c3d", "sample01__Eb015pr.c3d", "sample01__Eb015sr.c3d",
         "sample01__Eb015vr.c3d"]
# frames, points, fps, units
EXPECTED = {
    "others__Gait.c3d": (487, 33, 100.0, "mm"),
    "others__MyCube.c3d": (1, 14, 50.0, "mm"),
    "others__mocap36.c3d": (1380, 36, 100.0, "mm"),
    "sample02__pc_int.c3d": (89, 36, 50.0, "mm"),
    "sample13__Dance.c3d": (499, 40, 65.0533447265625, "mm"),
    "sample13__golfswing.c3d": (514, 29, 107.5268783569336, "mm"),
    "sample20__phasespace_sample.c3d": (701, 40, 30.0, "mm"),
    "sample28__type1.C3D": (296, 28, 100.0, "mm"),
    **{name: (450, 26, 50.0, "mm") for name in EB015},
}
# The axis the body stands on, checked by eye on head and foot markers: POINT:Y_SCREEN's
# everywhere except the PhoeniX files (their Y_SCREEN is the default +Z, the data X-up)
# and the files without it (phasespace, type1: inferred).
UP = {"others__Gait.c3d": "z", "others__MyCube.c3d": "z", "others__mocap36.c3d": "z",
      "sample02__pc_int.c3d": "z", "sample13__Dance.c3d": "x", "sample13__golfswing.c3d": "x",
      "sample20__phasespace_sample.c3d": "z", "sample28__type1.C3D": "y",
      **{name: "z" for name in EB015}}
READABLE = [p for p in corpus_files("c3d", "*.c3d", "*.C3D") if p.name != "others__mocap36.c3d"]


def _reference(path):
    """Points as the c3d package's own (per-frame) reader gives them, gaps as NaN."""
    import c3d
    with open(path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        frames = np.array([p for _, p, _ in c3d.Reader(f).read_frames()])
    xyz = frames[..., :3].astype(np.float64)
    xyz[frames[..., 3] < 0] = np.nan
    return xyz


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_corpus_file(corpus, name):
    data = io.load(corpus / "c3d" / name)
    assert isinstance(data, Markers)
    assert (data.n_frames, data.n_markers, data.fps, data.units) == EXPECTED[name]
    info = io.info(corpus / "c3d" / name)
    assert (info.frames, info.markers, info.fps, info.units) == EXPECTED[name]
    assert info.marker_names == data.names


@pytest.mark.corpus
@pytest.mark.parametrize("path", READABLE, ids=lambda p: p.name)
def test_points_equal_the_packages_own_reader(path):
    data = read_c3d(path)
    ref = _reference(path)
    assert ref.shape == data.positions.shape
    # float32 in the file; the package multiplies in float32, we in float64
    assert np.allclose(data.positions, ref, atol=1e-3, rtol=1e-6, equal_nan=True)


@pytest.mark.corpus
@pytest.mark.parametrize("path", READABLE, ids=lambda p: p.name)
def test_parameters_equal_the_packages(path):
    """Every parameter the c3d package finds, with the same dimensions and bytes."""
    import c3d
    with open(path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ours = read_parameters(f, path, path.stat().st_size)
        f.seek(0)
        theirs = c3d.Reader(f)
    keys = {f"{g.name}:{name}": p for g in theirs.group_values() for name, p in g.param_items()}
    assert set(keys) == set(ours.params)
    for key, param in keys.items():
        assert ours.get(key).data == param.bytes and list(ours.get(key).dims) == list(param.dimensions), key
    assert ours.processor == theirs.proc_type


def test_dec_floats_match_the_package():
    import c3d
    raw = np.random.default_rng(0).integers(0, 256, 40_000, dtype=np.uint8).tobytes()
    ours, theirs = dec_to_ieee(raw), c3d.c3d.DEC_to_IEEE_BYTES(raw)
    normal = np.isfinite(theirs) & (np.abs(theirs) > 1e-37)   # they differ only below DEC's range
    assert normal.mean() > 0.9 and np.array_equal(ours[normal], theirs[normal])


def test_four_encodings_give_the_same_points(corpus):
    reads = {name: read_c3d(corpus / "c3d" / name) for name in EB015}
    ref = reads["sample01__Eb015pr.c3d"]
    for name, data in reads.items():
        assert data.names == ref.names and data.fps == ref.fps and data.units == ref.units
        assert np.array_equal(data.gaps(), ref.gaps()), name
        # the integer file stores multiples of POINT:SCALE (0.0833 mm)
        tol = 0.0834 if name.endswith("pi.c3d") else 1e-4
        assert np.nanmax(np.abs(data.positions - ref.positions)) <= tol, name
    assert reads["sample01__Eb015sr.c3d"].meta["c3d_processor"] == "MIPS"
    assert reads["sample01__Eb015vr.c3d"].meta["c3d_processor"] == "DEC"


def test_labels_units_and_up_axis(corpus):
    data = read_c3d(corpus / "c3d" / "sample01__Eb015pr.c3d")
    assert data.names[:3] == ["RFT1", "RFT2", "RFT3"] and data.up_axis == "z"
    assert 500 < data.height() < 2000          # millimetres: a person's legs and pelvis


@pytest.mark.parametrize("name", sorted(UP))
def test_up_axis_of_every_corpus_file(corpus, name):
    data = io.load(corpus / "c3d" / name)
    assert data.up_axis == UP[name] and io.info(corpus / "c3d" / name).up_axis == UP[name]
    overruled = [w for w in data.meta.get("warnings", []) if "POINT:Y_SCREEN says" in w]
    assert bool(overruled) == name.startswith("sample13__")
    # a standing body: its lowest markers are near the floor along the up axis
    up = data.positions[..., "xyz".index(data.up_axis)]
    assert np.nanpercentile(up, 1) > -0.05 * data.height()


def test_gaps_come_from_the_residual_word(corpus):
    data = read_c3d(corpus / "c3d" / "others__Gait.c3d")
    gaps = data.gaps()
    assert 0.3 < gaps.mean() < 0.9 and np.isfinite(data.positions[~gaps]).all()


def test_no_parameter_section_is_a_tolerated_read(corpus):
    data = io.load(corpus / "c3d" / "sample20__phasespace_sample.c3d")
    assert data.names[:2] == ["M1", "M2"] and data.fps == 30.0
    assert any("no parameter section" in w for w in data.meta["warnings"])


def test_known_bad_phoenix_files_read_with_warnings(corpus):
    for name in ("sample13__Dance.c3d", "sample13__golfswing.c3d"):
        data = io.load(corpus / "c3d" / name)
        assert any("DATA_START is 0" in w for w in data.meta["warnings"])
        assert data.meta["analog"]["channels"] > 0


def _repaired_mocap36(corpus, tmp_path):
    """mocap36.c3d with the description length byte OptiTrack left out of POINT:LABELS put
    back (at byte 1535, its next-offset one longer), a padding zero of the parameter section
    dropped so the data block stays where it was: a file the c3d package reads."""
    raw = bytearray((corpus / "c3d" / "others__mocap36.c3d").read_bytes())
    labels_offset_field = 0x275
    assert raw[labels_offset_field - 6:labels_offset_field] == b"LABELS"
    offset = int.from_bytes(raw[labels_offset_field:labels_offset_field + 2], "little")
    assert labels_offset_field + offset == 1535
    raw[labels_offset_field:labels_offset_field + 2] = (offset + 1).to_bytes(2, "little")
    data_start = (raw[16] + 256 * raw[17] - 1) * 512
    assert raw[data_start - 1] == 0
    fixed = raw[:1535] + b"\0" + raw[1535:data_start - 1] + raw[data_start:]
    path = tmp_path / "mocap36_fixed.c3d"
    path.write_bytes(bytes(fixed))
    return path


def test_mocap36_missing_description_byte_is_read(corpus, tmp_path):
    data = io.load(corpus / "c3d" / "others__mocap36.c3d")
    assert data.names[0] == "Skeleton_Hip2" and data.names[-1] == "Skeleton_RFoot2"
    assert "warnings" not in data.meta      # the next-offset is right: nothing to warn of
    ref = _reference(_repaired_mocap36(corpus, tmp_path))
    assert np.allclose(data.positions, ref, atol=1e-3, rtol=1e-6, equal_nan=True)
    assert 1500 < data.height() < 1900 and data.up_axis == "z"


def _eb015(corpus) -> bytearray:
    return bytearray((corpus / "c3d" / "sample01__Eb015pr.c3d").read_bytes())


def _record_offset(corpus, key: str) -> int:
    """Where the record of parameter `key` starts in Eb015pr.c3d."""
    path = corpus / "c3d" / "sample01__Eb015pr.c3d"
    with open(path, "rb") as f:
        return read_parameters(f, path, path.stat().st_size).get(key).offset


def test_a_bad_next_offset_falls_back_to_the_records_length(corpus, tmp_path):
    raw = _eb015(corpus)
    at = _record_offset(corpus, "POINT:USED")
    raw[at + 6:at + 8] = (30000).to_bytes(2, "little")   # far past the section
    path = tmp_path / "bad_offset.c3d"
    path.write_bytes(bytes(raw))
    data = io.load(path)
    assert any(f"byte {at + 6}: next-record offset 30000" in w for w in data.meta["warnings"])
    ref = read_c3d(corpus / "c3d" / "sample01__Eb015pr.c3d")
    assert data.names == ref.names
    assert np.array_equal(data.positions, ref.positions, equal_nan=True)


def test_a_corrupt_record_keeps_the_parameters_before_it(corpus, tmp_path):
    raw = _eb015(corpus)
    at = _record_offset(corpus, "POINT:LABELS")
    raw[at + 10] = 7                                       # no such parameter type
    path = tmp_path / "bad_type.c3d"
    path.write_bytes(bytes(raw))
    data = io.load(path)
    assert any(f"byte {at}: parameter record LABELS (type 7" in w for w in data.meta["warnings"])
    ref = read_c3d(corpus / "c3d" / "sample01__Eb015pr.c3d")
    assert data.names[0] == "M1" and data.positions.shape == ref.positions.shape
    assert np.array_equal(data.positions, ref.positions, equal_nan=True)


def test_an_impossible_header_data_block_falls_back_to_data_start(corpus, tmp_path):
    raw = _eb015(corpus)
    raw[16:18] = (0).to_bytes(2, "little")                 # the header's data block
    data = io.load(_write_c3d(tmp_path, raw))
    assert any("data block 0 is impossible; reading from POINT:DATA_START's block 11" in w
               for w in data.meta["warnings"])
    ref = read_c3d(corpus / "c3d" / "sample01__Eb015pr.c3d")
    assert np.array_equal(data.positions, ref.positions, equal_nan=True)


def _write_c3d(tmp_path, raw):
    path = tmp_path / "edited.c3d"
    path.write_bytes(bytes(raw))
    return path


@pytest.mark.parametrize("byte, value, message", [
    (0, 0, "parameter section at block 0"),
    (0, 200, "unknown processor type 67 in the parameter header at block 200"),
    (512 + 3, 99, "unknown processor type 99"),
])
def test_a_corrupt_header_is_one_clear_error(corpus, tmp_path, byte, value, message):
    raw = _eb015(corpus)
    raw[byte] = value
    path = tmp_path / "bad.c3d"
    path.write_bytes(bytes(raw))
    with pytest.raises(FormatError) as e:
        io.load(path)
    assert e.value.offset is not None and message in e.value.message
    assert "\n" not in str(e.value)


def test_not_a_c3d_file(tmp_path):
    p = tmp_path / "x.c3d"
    p.write_bytes(b"HIERARCHY\n" * 100)
    with pytest.raises(FormatError) as e:
        read_c3d(p)
    assert e.value.offset == 1


def test_a_file_cut_in_its_header_says_so(corpus, tmp_path):
    p = tmp_path / "cut.c3d"
    p.write_bytes((corpus / "c3d" / "sample01__Eb015pr.c3d").read_bytes()[:300])
    with pytest.raises(FormatError) as e:
        read_c3d(p)
    assert str(e.value) == f"{p}: byte 300: truncated: the file ends inside the 512-byte C3D header"


def test_truncated_data_reads_what_is_there(corpus, tmp_path):
    raw = (corpus / "c3d" / "sample01__Eb015pr.c3d").read_bytes()
    short = tmp_path / "short.c3d"
    short.write_bytes(raw[: len(raw) // 2])
    data = io.load(short)
    assert 0 < data.n_frames < 450 and any("450 frames" in w for w in data.meta["warnings"])
    full = read_c3d(corpus / "c3d" / "sample01__Eb015pr.c3d")
    assert np.array_equal(data.positions, full.positions[: data.n_frames], equal_nan=True)


@pytest.mark.parametrize("name", ["sample01__Eb015sr.c3d", "others__Gait.c3d",
                                  "sample28__type1.C3D"])
def test_write_round_trip(corpus, tmp_path, name):
    data = read_c3d(corpus / "c3d" / name)
    out = tmp_path / "out.c3d"
    io.save(data, out)
    back = read_c3d(out)
    assert back.names == data.names and back.fps == pytest.approx(data.fps)
    assert back.units == data.units and back.up_axis == data.up_axis
    assert np.array_equal(back.gaps(), data.gaps())
    assert np.allclose(back.positions, data.positions, atol=1e-3, equal_nan=True)


def test_write_converts_units_and_keeps_gaps(tmp_path):
    pos = np.array([[[1.0, 2.0, 3.0], [np.nan] * 3]])
    write_c3d(Markers(["A", "B"], 24.0, pos, "in", "y"), tmp_path / "m.c3d")
    back = read_c3d(tmp_path / "m.c3d")
    assert back.units == "mm" and back.up_axis == "y"
    assert np.allclose(back.positions[0, 0], [25.4, 50.8, 76.2]) and back.gaps()[0, 1]


def test_info_decodes_only_a_sample(corpus):
    info = read_c3d_info(corpus / "c3d" / "sample20__phasespace_sample.c3d")
    assert info.frames == 701 and info.markers == 40 and info.kind == "markers"


def test_a_file_cut_before_its_data_is_an_error_not_an_empty_take(corpus, tmp_path):
    raw = (corpus / "c3d" / "sample01__Eb015pr.c3d").read_bytes()
    cut = tmp_path / "cut.c3d"
    cut.write_bytes(raw[:1200])                 # inside the parameter section
    with pytest.raises(FormatError, match=r"truncated: the header says 450 frames") as e:
        io.load(cut)
    assert e.value.offset == 1200
