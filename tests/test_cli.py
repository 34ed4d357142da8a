"""The core commands: info, convert, validate, plugins; one-line errors; --debug."""

import json
import os
import subprocess
import sys

import pytest
from click.testing import CliRunner

from mocapterm.cli import cli

from .conftest import CORPUS, SAMPLE_DATA

REST = CORPUS / "bvh" / "rest.bvh"


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def mocapterm(*args, env=None):
    """The installed console entry, as a user runs it (a real process, real stderr)."""
    return subprocess.run([sys.executable, "-m", "mocapterm", *map(str, args)],
                          capture_output=True, text=True, timeout=120, env=env)


@pytest.mark.corpus
def test_info_json_is_the_documented_contract():
    res = run("info", "--json", REST, CORPUS / "bvh" / "Boxing_Toes.bvh")
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert [d["path"] for d in data] == [str(REST), str(CORPUS / "bvh" / "Boxing_Toes.bvh")]
    d = data[0]
    assert {"path", "format", "kind", "frames", "fps", "duration_s", "joints", "joint_names",
            "channels", "units", "height", "size_bytes", "skeleton", "up_axis", "warnings"} <= set(d)
    assert (d["format"], d["kind"], d["frames"], d["fps"], d["joints"], d["channels"]) == \
        ("bvh", "skeleton", 1, 24.0, 31, 96)
    assert d["joint_names"][0] == "Hips" and d["size_bytes"] == REST.stat().st_size
    assert data[1]["frames"] == 3069 and data[1]["duration_s"] == pytest.approx(30.69)


def test_info_walks_directories_and_prints_a_table():
    res = run("info", SAMPLE_DATA)
    assert res.exit_code == 0
    assert "angry_walk.bvh" in res.output and "1096" in res.output


@pytest.mark.corpus
def test_info_reports_bad_files_and_exits_1(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT a\n{\n")
    res = run("info", "--json", REST, bad)
    assert res.exit_code == 1
    data = json.loads(res.output)
    assert "error" in data[1] and str(bad) in data[1]["error"]


@pytest.mark.corpus
def test_info_table_prints_each_bad_file_as_one_error_line_on_stderr(tmp_path):
    bad = tmp_path / ("a_rather_long_folder_name_" * 3) / "empty_take_with_a_long_name.trc"
    bad.parent.mkdir()
    bad.write_text("")
    proc = mocapterm("info", REST, bad, env={**os.environ, "COLUMNS": "80"})
    assert proc.returncode == 1 and "rest.bvh" in proc.stdout
    assert proc.stderr == f"error: {bad}:1: empty file, expected a TRC header ('PathFileType ...')\n"


@pytest.mark.corpus
def test_convert_round_trips_and_refuses_unknown_targets(tmp_path):
    out = tmp_path / "out.bvh"
    res = run("convert", REST, out)
    assert res.exit_code == 0 and out.exists()
    res = run("convert", REST, tmp_path / "out.unknownext")
    assert res.exit_code != 0 and "error:" in res.output
    assert not (tmp_path / "out.unknownext").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["out.bvh"]   # no temporary left behind


@pytest.mark.corpus
def test_validate_prints_one_line_a_bad_file(tmp_path):
    good = tmp_path / "good.bvh"
    good.write_bytes(REST.read_bytes())
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\n"
                   "Frames: 1\nFrame Time: 0.1\nabc\n")
    proc = mocapterm("validate", tmp_path)
    assert proc.returncode == 1
    assert proc.stdout.strip() == f"{bad}:10: expected a number, found 'abc'"
    assert mocapterm("validate", good).returncode == 0
    res = run("validate", "--json", tmp_path)
    assert [r["ok"] for r in json.loads(res.output)] == [False, True]


@pytest.mark.corpus
def test_validate_lists_tolerated_problems_as_warnings():
    proc = mocapterm("validate", CORPUS / "bvh" / "Boxing_Toes.bvh")
    assert proc.returncode == 0 and "warning: the header says 3069 frames" in proc.stdout


def test_user_errors_are_one_line_and_debug_shows_the_traceback(tmp_path):
    bad = tmp_path / "x.bvh"
    bad.write_bytes(b"\x00\x01garbage")
    proc = mocapterm("convert", bad, tmp_path / "y.bvh")
    assert proc.returncode == 1
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("error: ") and "Traceback" not in proc.stderr
    proc = mocapterm("--debug", "convert", bad, tmp_path / "y.bvh")
    assert proc.returncode == 1 and "Traceback" in proc.stderr


def test_plugins_json_lists_builtins_and_what_they_register():
    res = run("plugins", "--json")
    data = json.loads(res.output)
    bvh = next(p for p in data["plugins"] if p["name"] == "mocapterm.formats.bvh")
    assert bvh["builtin"] and bvh["registers"]["formats"] == ["bvh"] and "register_formats" in bvh["hooks"]
    assert data["failures"] == []


@pytest.mark.corpus
def test_a_path_runs_the_default_command(tmp_path, monkeypatch):
    from mocapterm import cli as cli_module
    from mocapterm.cli import MocaptermGroup
    import click
    monkeypatch.setattr(cli_module, "_interactive", lambda: True)
    seen = []
    group = MocaptermGroup()
    group.add_command(click.Command("info", callback=lambda paths: seen.append(("info", paths)),
                                    params=[click.Argument(["paths"], nargs=-1)]))
    CliRunner().invoke(group, [str(tmp_path)])
    assert seen == [("info", (str(tmp_path),))]
    group.add_command(click.Command("open", callback=lambda paths: seen.append(("open", paths)),
                                    params=[click.Argument(["paths"], nargs=-1)]))
    CliRunner().invoke(group, [str(tmp_path)])
    CliRunner().invoke(group, [])
    assert seen[1:] == [("open", (str(tmp_path),)), ("open", ())]
    assert cli.default_command() in ("open", "info")
    # a file, several paths, or no terminal (a pipe, a script): the browser cannot help; info
    CliRunner().invoke(group, [str(REST)])
    CliRunner().invoke(group, [str(tmp_path), str(tmp_path)])
    monkeypatch.setattr(cli_module, "_interactive", lambda: False)
    CliRunner().invoke(group, [str(tmp_path)])
    assert seen[3:] == [("info", (str(REST),)), ("info", (str(tmp_path),) * 2), ("info", (str(tmp_path),))]


def test_open_without_a_terminal_is_one_error_line(tmp_path):
    res = run("open", tmp_path, "--no-scan")
    assert (res.exit_code, res.output) == (1, "error: open needs a terminal (stdin and stdout); "
                                              f"for a listing: mocapterm info {tmp_path}\n")


@pytest.mark.corpus
def test_an_output_that_cannot_be_created_is_one_error_line(tmp_path, monkeypatch):
    def refuse(*args, **kwargs):   # a read-only folder (root ignores the permission bits)
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(os, "mkdir", refuse)
    res = run("convert", REST, tmp_path / "x.bvh")
    assert (res.exit_code, res.output) == (1, f"error: {tmp_path / 'x.bvh'}: cannot write here (Permission denied)\n")


@pytest.mark.corpus
def test_an_unknown_unit_is_one_error_line():
    res = run("info", REST, "--units", "parsecs")
    assert res.exit_code == 1 and res.output.startswith("error: unknown length unit 'parsecs' (expected one of m,")


@pytest.mark.corpus
def test_a_pipe_is_never_read(tmp_path):
    """A FIFO named like a motion file would block a reader for ever: walks skip it, and
    naming it is one error line."""
    os.mkfifo(tmp_path / "pipe.bvh")
    (tmp_path / "rest.bvh").write_bytes(REST.read_bytes())
    for args, code in ((["validate", tmp_path], 0), (["info", "--json", tmp_path], 0),
                       (["info", tmp_path / "pipe.bvh"], 1), (["convert", tmp_path / "pipe.bvh", tmp_path / "x.trc", "--from", "bvh"], 1)):
        proc = subprocess.run([sys.executable, "-m", "mocapterm", *map(str, args)],
                              capture_output=True, text=True, timeout=20)
        assert proc.returncode == code, (args, proc.stderr)
        if code:
            assert proc.stderr.endswith(f"error: {tmp_path / 'pipe.bvh'}: not a regular file (a pipe or a device), expected a motion file\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe.bvh", "rest.bvh"]


def test_ctrl_c_is_one_line_and_exit_status_130():
    from mocapterm.cli import MocaptermGroup
    import click

    def interrupted():
        raise KeyboardInterrupt
    group = MocaptermGroup()
    group.add_command(click.Command("long", callback=interrupted))
    res = CliRunner().invoke(group, ["long"])
    assert (res.exit_code, res.output) == (130, "error: interrupted\n")


def test_help_and_version():
    assert "convert" in run("--help").output
    assert run("--version").output.startswith("mocapterm, version")


@pytest.mark.corpus
def test_info_table_keeps_one_line_a_file_at_80_columns(tmp_path, monkeypatch):
    """Paths relative to the folder named; an over-long one loses its middle, never folds."""
    monkeypatch.setenv("COLUMNS", "80")
    deep = tmp_path / ("a_rather_long_folder_name_" * 3) / "sub"
    deep.mkdir(parents=True)
    names = [deep / "take_with_a_long_name_that_goes_on_and_on.bvh", tmp_path / "[red]rest.bvh",
             tmp_path / "short.bvh"]
    for p in names:
        p.write_bytes(REST.read_bytes())
    res = run("info", tmp_path)
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert max(len(line.rstrip()) for line in lines) <= 80, res.stdout
    rows = [line for line in lines if " bvh " in line]
    assert len(rows) == 3 and str(tmp_path) not in "".join(rows)
    shown = sorted(row.split()[0] for row in rows)
    assert shown[0] == "[red]rest.bvh" and shown[2] == "short.bvh"     # a name is not markup
    long_name = shown[1]
    assert long_name.startswith("a_rather") and "…" in long_name and long_name.endswith("_on.bvh")
    assert lines[0].strip().endswith(tmp_path.name + os.sep)    # the title: what paths are under
    data = json.loads(run("info", "--json", tmp_path).stdout)
    assert sorted(d["path"] for d in data) == sorted(map(str, names))


@pytest.mark.corpus
def test_info_table_of_files_is_relative_to_their_common_parent(tmp_path, monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    for sub in ("a", "b"):
        (tmp_path / sub).mkdir()
        (tmp_path / sub / "x.bvh").write_bytes(REST.read_bytes())
    res = run("info", tmp_path / "a" / "x.bvh", tmp_path / "b" / "x.bvh")
    rows = [line.split()[0] for line in res.stdout.splitlines() if " bvh " in line]
    assert rows == [os.path.join("a", "x.bvh"), os.path.join("b", "x.bvh")]
