"""TRC: the corpus files (good and broken), gaps, tolerated header mismatches, round trips."""

import numpy as np
import pytest

from mocapterm import FormatError, io
from mocapterm.core.markers import Markers
from mocapterm.formats.trc import read_trc, read_trc_info, write_trc

# frames, markers, fps, units, up axis (as the data shows it)
EXPECTED = {
    "Anto.trc": (128, 34, 100.0, "mm", "z"),
    "Gait.trc": (487, 105, 100.0, "mm", "z"),
    "Knee.trc": (200, 71, 200.0, "mm", None),
    "MOTEK__T.trc": (89, 41, 30.0, "mm", "y"),
    "MOTEK__ballet_reduced.trc": (100, 41, 30.0, "mm", "y"),
    "Res16bits.trc": (100, 44, 100.0, "mm", "z"),
    "pyomeca_markers.trc": (93, 51, 100.0, "mm", "z"),
}


def _read(path):
    """The data and the warnings the reader gave (io.load keeps them in meta)."""
    data = io.load(path)
    return data, data.meta.get("warnings", [])


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_corpus_file(corpus, name):
    data, _ = _read(corpus / "trc" / name)
    frames, markers, fps, units, up = EXPECTED[name]
    assert isinstance(data, Markers)
    assert (data.n_frames, data.n_markers, data.fps, data.units) == (frames, markers, fps, units)
    if up:
        assert data.up_axis == up
    assert data.meta["source_format"] == "trc"
    info = io.info(corpus / "trc" / name)
    assert (info.frames, info.markers, info.fps, info.units) == (frames, markers, fps, units)
    assert info.marker_names == data.names


def test_gaps_are_nan(corpus):
    data, _ = _read(corpus / "trc" / "Gait.trc")
    gaps = data.gaps()
    assert gaps[0, :33].all()                  # the named markers' first row is empty cells
    assert 0.1 < gaps.mean() < 0.95
    assert np.isfinite(data.positions[~gaps]).all()


def test_values_match_the_text(corpus):
    data, _ = _read(corpus / "trc" / "Anto.trc")
    first = (corpus / "trc" / "Anto.trc").read_bytes().split(b"\n")[6].split(b"\t")
    assert data.positions[0, 0].tolist() == [float(x) for x in first[2:5]]
    assert data.names[:2] == ["R.Poignee", "R.Dossier"]


def test_header_that_claims_more_frames(corpus):
    data, msgs = _read(corpus / "trc" / "pyomeca_markers.trc")
    assert data.n_frames == 93
    assert any("652 frames" in m and "93" in m for m in msgs)
    assert data.names[0] == "ASISl"


def test_unnamed_columns_read_with_a_warning(corpus):
    data, msgs = _read(corpus / "trc" / "Gait.trc")
    assert data.names[:2] == ["R.Shoulder", "R.Offset"] and data.names[33] == "M34"
    assert any("names 33" in m for m in msgs)


@pytest.mark.parametrize("name,line,words", [("Empty.trc", 1, "empty file"),
                                             ("Truncated.trc", 3, "ends in the header")])
def test_broken_files(corpus, name, line, words):
    with pytest.raises(FormatError) as e:
        io.load(corpus / "trc" / name)
    assert e.value.line == line and words in e.value.message
    assert str(e.value).startswith(str(corpus / "trc" / name) + f":{line}:")


def test_bad_cell_names_line_and_cell(tmp_path, corpus):
    lines = (corpus / "trc" / "MOTEK__T.trc").read_bytes().split(b"\n")
    cells = lines[9].split(b"\t")
    cells[1] = b"x1.5"
    lines[9] = b"\t".join(cells)
    bad = tmp_path / "bad.trc"
    bad.write_bytes(b"\n".join(lines))
    with pytest.raises(FormatError) as e:
        read_trc(bad)
    assert e.value.line == 10 and "'x1.5'" in e.value.message


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_round_trip_is_exact_at_the_printed_precision(corpus, tmp_path, name):
    data, _ = _read(corpus / "trc" / name)
    out = tmp_path / "out.trc"
    io.save(data, out)
    back, _ = _read(out)
    assert back.names == data.names and back.fps == data.fps and back.units == data.units
    assert np.array_equal(back.positions, data.positions, equal_nan=True)
    assert back.meta["first_frame"] == data.meta["first_frame"]


def test_write_rounds_to_the_precision(tmp_path):
    pos = np.array([[[1.23456789, -2.5, 1e-9]], [[np.nan, np.nan, np.nan]]])
    m = Markers(["A"], 60.0, pos, "m", "y")
    write_trc(m, tmp_path / "p.trc", precision=3)
    back = read_trc(tmp_path / "p.trc")
    assert back.positions[0, 0].tolist() == [1.235, -2.5, 0.0] and back.gaps()[1, 0]
    text = (tmp_path / "p.trc").read_text()
    assert "-0.000" not in text and "nan" not in text


def test_units_other_tools_do_not_read_become_mm(tmp_path):
    m = Markers(["A"], 30.0, np.ones((2, 1, 3)), "in", "y")
    write_trc(m, tmp_path / "i.trc")
    back = read_trc(tmp_path / "i.trc")
    assert back.units == "mm" and np.allclose(back.positions, 25.4)


def test_comma_and_space_delimited(tmp_path):
    head = ["PathFileType{d}4{d}(X/Y/Z){d}x.trc",
            "DataRate{d}CameraRate{d}NumFrames{d}NumMarkers{d}Units",
            "50{d}50{d}2{d}2{d}m",
            "Frame#{d}Time{d}A{d}{d}{d}B",
            "{d}{d}X1{d}Y1{d}Z1{d}X2{d}Y2{d}Z2", ""]
    rows = ["1{d}0{d}1{d}2{d}3{d}4{d}5{d}6", "2{d}0.02{d}1{d}2{d}3{d}4{d}5{d}7"]
    for d in (",", "\t"):
        p = tmp_path / "d.trc"
        p.write_text("\n".join(head + rows).format(d=d) + "\n")
        data = read_trc(p)
        assert data.positions[1, 1].tolist() == [4, 5, 7] and data.names == ["A", "B"]
    p.write_text("\n".join(head + rows).format(d=" ").replace("A   B", "A B") + "\n")
    assert read_trc(p).positions.shape == (2, 2, 3)


def test_info_reads_the_header_and_a_sample(corpus):
    info = read_trc_info(corpus / "trc" / "Gait.trc")
    full = read_trc(corpus / "trc" / "Gait.trc")
    assert info.frames == full.n_frames and info.markers == full.n_markers


def test_bvh_to_trc_joint_positions(corpus, tmp_path):
    motion = io.load(corpus / "bvh" / "walk-cycle.bvh")
    io.save_as(motion, tmp_path / "walk.trc")
    back = read_trc(tmp_path / "walk.trc")
    expected = Markers.from_motion(motion)
    assert back.names == expected.names and back.n_frames == motion.n_frames
    assert np.allclose(back.positions, expected.positions, atol=1e-5)


# --- variants real tools write, made by editing corpus files -------------------------------
# Anto.trc: tab-delimited with CRLF (BTK); pyomeca_markers.trc: comma-delimited with a blank
# line after the header (OpenSim style) and a wrong NumFrames.
VARIANT_SOURCES = ["Anto.trc", "pyomeca_markers.trc"]


def _lines(raw: bytes):
    newline = b"\r\n" if b"\r\n" in raw else b"\n"
    delim = b"\t" if b"\t" in raw.split(newline)[0] else b","
    return raw.split(newline), newline, delim


def _edit_rows(raw: bytes, edit, header_too=False) -> bytes:
    """Every line from the names line on (or every line) through edit(cells, index)."""
    lines, newline, delim = _lines(raw)
    out = [delim.join(edit(line.split(delim), i)) if (i >= 3 or header_too) and line else line
           for i, line in enumerate(lines)]
    return newline.join(out)


def _variant(raw: bytes, kind: str) -> bytes:
    lines, newline, delim = _lines(raw)
    if kind == "lf":                          # Unix newlines
        return b"\n".join(lines)
    if kind == "trailing":                    # Cortex, Nexus: a delimiter or two after each line
        return newline.join(line + delim * 2 if line else line for line in lines)
    if kind == "no_frame_time":               # marker columns only
        return _edit_rows(raw, lambda c, i: c[2:])
    if kind == "no_frame":                    # Time, then the markers
        return _edit_rows(raw, lambda c, i: c[1:])
    if kind == "blank_line":                  # an empty line between header and rows
        return newline.join(lines[:5] + [b""] + lines[5:])
    if kind == "padded":                      # cells padded with spaces (fixed-width writers)
        return _edit_rows(raw, lambda c, i: [b"  " + x + b" " if x and i >= 5 else x for x in c])
    raise AssertionError(kind)


def _write(tmp_path, raw, name="v.trc"):
    path = tmp_path / name
    path.write_bytes(raw)
    return path


@pytest.mark.parametrize("source", VARIANT_SOURCES)
@pytest.mark.parametrize("kind", ["lf", "trailing", "no_frame_time", "no_frame", "blank_line",
                                  "padded"])
def test_variants_give_the_same_points(corpus, tmp_path, source, kind):
    raw = (corpus / "trc" / source).read_bytes()
    ref = read_trc(corpus / "trc" / source)
    data = read_trc(_write(tmp_path, _variant(raw, kind)))
    assert data.names == ref.names and data.fps == ref.fps and data.units == ref.units
    assert np.array_equal(data.positions, ref.positions, equal_nan=True)
    assert data.meta["trc_decimals"] == ref.meta["trc_decimals"]
    assert data.meta["first_frame"] == (1 if kind.startswith("no_frame") else ref.meta["first_frame"])


@pytest.mark.parametrize("source", VARIANT_SOURCES)
def test_empty_cells_and_short_rows_are_gaps(corpus, tmp_path, source):
    raw = (corpus / "trc" / source).read_bytes()
    ref = read_trc(corpus / "trc" / source)
    first_row = 6        # both have an empty line (pyomeca: of empty cells) after the header

    def blank(cells, i):
        k = i - first_row
        if 0 <= k < 10:
            cells[2 + 3 * 2:2 + 3 * 3] = [b"", b"", b""]      # marker 3 missing: empty cells
        if 10 <= k < 20:
            cells = cells[:-3]                             # the last marker left off the row
        return cells

    data = read_trc(_write(tmp_path, _edit_rows(raw, blank)))
    expected = ref.positions.copy()
    expected[:10, 2] = np.nan
    expected[10:20, -1] = np.nan
    assert np.array_equal(data.positions, expected, equal_nan=True)
    assert data.up_axis == ref.up_axis


def test_spaced_rows_under_a_tab_delimited_header(corpus, tmp_path):
    raw = (corpus / "trc" / "Anto.trc").read_bytes()
    ref = read_trc(corpus / "trc" / "Anto.trc")
    assert not ref.gaps().any()
    lines, newline, _ = _lines(raw)
    rows = [b" ".join(c for c in line.split(b"\t") if c) for line in lines[5:]]
    data = read_trc(_write(tmp_path, newline.join(lines[:5] + rows)))
    assert data.names == ref.names
    assert np.array_equal(data.positions, ref.positions, equal_nan=True)


def test_space_delimited_rows(corpus, tmp_path):
    """Columns aligned with spaces (no gaps can be written so): the same numbers."""
    raw = (corpus / "trc" / "MOTEK__T.trc").read_bytes()
    ref = read_trc(corpus / "trc" / "MOTEK__T.trc")
    assert not ref.gaps().any()
    lines, newline, _ = _lines(raw)
    names = lines[3].split(b"\t")
    lines[3] = b" ".join(c for c in names if c)
    spaced = [b" ".join(c for c in line.split(b"\t") if c) if i != 3 else line
              for i, line in enumerate(lines)]
    data = read_trc(_write(tmp_path, newline.join(spaced)))
    assert data.names == ref.names
    assert np.array_equal(data.positions, ref.positions, equal_nan=True)


@pytest.mark.parametrize("unit", ["m", "cm", "mm", "meters", "MM"])
def test_header_units(corpus, tmp_path, unit):
    raw = (corpus / "trc" / "Anto.trc").read_bytes()
    lines, newline, delim = _lines(raw)
    cells = lines[2].split(delim)
    cells[4] = unit.encode()
    lines[2] = delim.join(cells)
    data = io.load(_write(tmp_path, newline.join(lines)))
    assert data.units == {"meters": "m", "MM": "mm"}.get(unit, unit)
    assert "units_inferred" not in data.meta           # the header's word, not a guess
    ref = read_trc(corpus / "trc" / "Anto.trc")
    assert np.array_equal(data.positions, ref.positions, equal_nan=True)


def test_names_line_without_frame_or_markers_is_refused(corpus, tmp_path):
    raw = (corpus / "trc" / "Anto.trc").read_bytes()
    lines, newline, delim = _lines(raw)
    lines[4] = b"garbage" + delim + lines[4]            # no X1 Y1 Z1 line under the names
    lines[3] = delim.join(lines[3].split(delim)[2:])
    with pytest.raises(FormatError) as e:
        read_trc(_write(tmp_path, newline.join(lines)))
    assert e.value.line == 4 and "'Frame#'" in e.value.message


def test_markers_without_frames_write_and_read_back(corpus, tmp_path):
    empty = io.load(corpus / "trc" / "Knee.trc").slice(0, 0)
    io.save(empty, tmp_path / "none.trc")
    back = io.load(tmp_path / "none.trc")
    assert back.n_frames == 0 and back.names == empty.names
