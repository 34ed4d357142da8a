"""The formats through the CLI: info --json, convert between kinds, validate's one-line errors."""

import json

import numpy as np
import pytest
from click.testing import CliRunner
from .conftest import corpus_files

from mocapterm import MocaptermError, io
from mocapterm.cli import cli

AREA_FILES = (corpus_files("trc", "*.trc") + corpus_files("c3d", "*.c3d", "*.C3D")
              + corpus_files("ase", "*.ase", "*.ASE") + corpus_files("asfamc", "*.asf", "*.amc"))


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def test_info_json_agrees_with_a_full_read(corpus):
    result = run("info", "--json", *AREA_FILES)
    rows = {r["path"]: r for r in json.loads(result.output)}
    assert len(rows) == len(AREA_FILES) and result.exit_code == 1      # broken files are there
    readable = 0
    for path in AREA_FILES:
        row = rows[str(path)]
        try:
            data = io.load(path)
        except MocaptermError as exc:
            assert row["error"] == str(exc)
            continue
        readable += 1
        count = data.n_joints if row["kind"] == "skeleton" else data.n_markers
        assert (row["frames"], row["fps"], row["units"]) == (data.n_frames, data.fps,
                                                            data.skeleton.units if row["kind"] == "skeleton" else data.units)
        assert count == (row["joints"] if row["kind"] == "skeleton" else row["markers"])
    assert readable >= len(AREA_FILES) - 5


CONVERSIONS = [
    ("ase/MotionCaptureROM.ase", [".bvh", ".glb", ".gltf", ".trc", ".c3d"]),
    ("asfamc/backflip.amc", [".bvh", ".glb", ".trc"]),
    ("bvh/walk-cycle.bvh", [".trc", ".c3d", ".glb"]),
    ("c3d/sample01__Eb015vr.c3d", [".trc", ".c3d"]),
    ("trc/pyomeca_markers.trc", [".c3d", ".trc"]),
]


@pytest.mark.parametrize("source,targets", CONVERSIONS, ids=[c[0] for c in CONVERSIONS])
def test_convert(corpus, tmp_path, source, targets):
    data = io.load(corpus / source)
    for ext in targets:
        out = tmp_path / ("out" + ext)
        result = run("convert", corpus / source, out)
        assert result.exit_code == 0, result.output
        if ext in (".glb", ".gltf"):
            assert out.stat().st_size > 1000
            continue
        back = io.load(out)
        assert back.n_frames == data.n_frames
        if ext in (".trc", ".c3d") and hasattr(data, "skeleton"):
            assert back.n_markers == data.n_joints + len(data.skeleton.end_sites)


def test_markers_do_not_become_a_skeleton(corpus, tmp_path):
    result = CliRunner().invoke(cli, ["convert", str(corpus / "trc" / "Anto.trc"), str(tmp_path / "x.bvh")])
    assert result.exit_code == 1
    assert result.output.strip().count("\n") == 0 and "does not write markers" in result.output
    assert result.output.startswith(f"error: {tmp_path / 'x.bvh'}: ")   # the file it concerns
    assert not list(tmp_path.iterdir())


def test_validate_prints_one_line_a_bad_file(corpus):
    result = CliRunner().invoke(cli, ["validate", str(corpus / "trc"), str(corpus / "c3d"),
                                      str(corpus / "ase"), str(corpus / "asfamc")])
    assert result.exit_code == 1
    errors = [ln for ln in result.output.splitlines() if ln and ": warning: " not in ln
              and not ln.endswith(" bad")]
    names = {ln.split(":")[0].rsplit("/", 1)[-1] for ln in errors}
    assert {"Empty.trc", "Truncated.trc", "02_01.amc"} <= names
    assert "Traceback" not in result.output


def test_c3d_to_trc_keeps_the_points(corpus, tmp_path):
    run("convert", corpus / "c3d" / "sample01__Eb015sr.c3d", tmp_path / "eb.trc")
    a = io.load(corpus / "c3d" / "sample01__Eb015sr.c3d")
    b = io.load(tmp_path / "eb.trc")
    assert b.names == a.names and b.units == a.units
    assert np.allclose(a.positions, b.positions, atol=1e-5, equal_nan=True)


@pytest.mark.parametrize("source,expected", [
    ("trc/Anto.trc", "trc"), ("c3d/sample01__Eb015sr.c3d", "c3d"), ("ase/anim.ASE", "ase"),
    ("asfamc/12.asf", "asf"), ("asfamc/zombie.amc", "amc")])
def test_misnamed_files_are_sniffed_by_content(corpus, tmp_path, source, expected):
    misnamed = tmp_path / "capture.dat"
    misnamed.write_bytes((corpus / source).read_bytes())
    assert io.detect(misnamed).name == expected


def test_plugins_lists_the_formats():
    result = run("plugins", "--json")
    registered = {name for p in json.loads(result.output)["plugins"]
                  for name in p["registers"].get("formats", [])}
    assert {"ase", "trc", "c3d", "asf", "amc", "glb", "gltf"} <= registered


def test_directories_skip_write_only_exports(corpus, tmp_path):
    motion = io.load(corpus / "bvh" / "walk-cycle.bvh")
    io.save(motion, tmp_path / "walk.bvh")
    io.save(motion, tmp_path / "walk.glb")
    result = run("info", "--json", tmp_path)
    assert [r["format"] for r in json.loads(result.output)] == ["bvh"] and result.exit_code == 0


def _amc_alone(corpus, tmp_path):
    """02_01.amc in a directory without its skeleton."""
    amc = tmp_path / "02_01.amc"
    amc.write_bytes((corpus / "asfamc" / "02_01.amc").read_bytes())
    return amc


def test_asf_option_reads_an_amc_whose_skeleton_is_elsewhere(corpus, tmp_path):
    amc, asf = _amc_alone(corpus, tmp_path), corpus / "asfamc" / "12.asf"
    alone = CliRunner().invoke(cli, ["info", str(amc)])
    assert alone.exit_code == 1 and "--asf PATH" in alone.output
    rows = json.loads(run("info", "--json", "--asf", asf, amc).output)
    assert rows[0]["frames"] == 343 and rows[0]["fps"] == 120.0
    rows = json.loads(run("info", "--json", "--read-option", f"asf={asf}",
                          "--read-option", "fps=60", amc).output)
    assert rows[0]["frames"] == 343 and rows[0]["fps"] == 60.0
    run("convert", "--asf", asf, amc, tmp_path / "out.bvh")
    direct = io.load(amc, asf=asf)
    assert io.load(tmp_path / "out.bvh").n_frames == direct.n_frames
    result = run("validate", "--asf", asf, amc)
    assert result.exit_code == 0


@pytest.mark.parametrize("args, message", [
    (["--read-option", "asf"], "--read-option expects KEY=VALUE, got 'asf'"),
    (["--read-option", "fps=1", "--read-option", "fps=2"], "--read-option fps given twice"),
    (["--read-option", "fps=fast"], "read option fps='fast': expected a number"),
    (["--read-option", "speed=2"], "format amc takes no read option 'speed' (it takes: asf, fps)"),
])
def test_read_option_errors_are_one_line(corpus, tmp_path, args, message):
    amc = corpus / "asfamc" / "02_01.amc"
    result = CliRunner().invoke(cli, ["convert", *args, str(amc), str(tmp_path / "x.bvh")])
    assert result.exit_code != 0 and message in result.output
    assert "Traceback" not in result.output


def test_an_option_the_format_does_not_take_is_refused(corpus):
    with pytest.raises(MocaptermError, match="format bvh takes no read option 'asf'"):
        io.load(corpus / "bvh" / "walk-cycle.bvh", asf="x.asf")


@pytest.mark.parametrize("command", ["info", "convert", "validate", "preview", "compress", "transition"])
def test_motion_reading_commands_take_read_options(command):
    text = run(command, "--help").output
    assert "--read-option KEY=VALUE" in text and "--asf" in text


def test_a_written_file_carries_its_own_name_and_errors_name_the_target(corpus, tmp_path):
    """Writers get a temporary path; what they put in the file or in an error is the
    target's name, never the temporary one."""
    out = tmp_path / "knee.trc"
    assert CliRunner().invoke(cli, ["convert", str(corpus / "trc" / "Knee.trc"), str(out)]).exit_code == 0
    assert out.read_text().splitlines()[0] == "PathFileType\t4\t(X/Y/Z)\tknee.trc"
    empty = io.load(corpus / "trc" / "Knee.trc").slice(0, 0)
    with pytest.raises(MocaptermError) as e:
        io.save(empty, tmp_path / "none.c3d")
    assert str(e.value).startswith(f"{tmp_path / 'none.c3d'}: ") and ".tmp" not in str(e.value)
    assert [p.name for p in tmp_path.iterdir()] == ["knee.trc"]
