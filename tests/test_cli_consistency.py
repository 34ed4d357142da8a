"""The command line behaves the same everywhere: mistyped commands, -h, --json, --debug,
lengths with units, whole values through a pipe, and file names that hold control
characters shown escaped."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from mocapterm.cli import cli
from mocapterm.errors import UsageError

from .conftest import SAMPLE_DATA

WALK = SAMPLE_DATA / "xia_angry_walk.bvh"
# ESC starts a terminal sequence (here: red), a newline would split a row or a line.
EVIL = "evil\x1b[31mred\nsplit.bvh"


def run(*args, **kwargs):
    return CliRunner().invoke(cli, [str(a) for a in args], **kwargs)


def piped(*args, cwd=None):
    """A real process whose standard output is a pipe, with no $COLUMNS to obey."""
    env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")}
    return subprocess.run([sys.executable, "-m", "mocapterm", *map(str, args)], capture_output=True,
                          text=True, timeout=120, env=env, cwd=cwd)


# --- commands ---------------------------------------------------------------------------------

def test_a_mistyped_command_is_named_with_the_nearest(tmp_path):
    res = run("infos", tmp_path)
    assert res.exit_code == 2
    assert res.output == "error: no such command 'infos'; did you mean 'info'?\n"
    res = run("compres", tmp_path)
    assert "did you mean 'compress'" in res.output
    res = run("zzzz")
    assert res.exit_code == 2 and res.output.startswith("error: no such command or file 'zzzz'")


def test_a_real_path_still_runs_the_default_command(tmp_path, monkeypatch):
    shutil.copyfile(WALK, tmp_path / "infos")           # a file that happens to look like a typo
    monkeypatch.chdir(tmp_path)
    res = run("infos", "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)[0]["frames"] == 140
    res = run("missing.bvh")                              # a path that is not there: info says so
    assert res.exit_code == 2 and "does not exist" in res.output


def test_search_takes_dash_h_like_every_command(tmp_path):
    for command in ("search", "info", "convert", "tag", "note"):
        res = run(command, "-h")
        assert res.exit_code == 0 and res.output.startswith("Usage:"), (command, res.output)
    res = run("search", "--catalog", tmp_path / "none.sqlite", "-has:error")  # still a negated filter
    assert "Usage:" not in res.output


def test_debug_works_after_the_command_name(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT x {\n")
    quiet = run("validate", bad)
    assert "Traceback" not in quiet.output
    for args in (["--debug", "convert", bad, tmp_path / "x.trc"], ["convert", bad, tmp_path / "x.trc", "--debug"]):
        res = run(*args)
        assert res.exception is not None and not isinstance(res.exception, SystemExit), args
    res = run("convert", bad, tmp_path / "x.trc", "--", "--debug")    # after --: an argument
    assert res.exit_code == 2


# --- --json -------------------------------------------------------------------------------------

def test_convert_and_decompress_print_json(tmp_path):
    res = run("convert", WALK, tmp_path / "w.trc", "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data == {"input": str(WALK), "output": str(tmp_path / "w.trc"), "format": "trc",
                    "kind": "markers", "frames": 140}
    assert run("compress", WALK, "-o", tmp_path / "w.mcz").exit_code == 0
    res = run("decompress", tmp_path / "w.mcz", "-o", tmp_path / "d.bvh", "--frames", "0:10", "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout) == {"input": str(tmp_path / "w.mcz"), "output": str(tmp_path / "d.bvh"),
                                      "format": "bvh", "frames": 10}


def test_note_prints_json(tmp_path):
    archive = tmp_path / "archive"
    archive.mkdir()
    shutil.copyfile(WALK, archive / "walk.bvh")
    catalog = tmp_path / "c.sqlite"
    assert run("scan", archive, "--catalog", catalog).exit_code == 0
    res = run("note", archive / "walk.bvh", "angry, fast", "--catalog", catalog, "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout) == {"path": "walk.bvh", "note": "angry, fast"}
    res = run("note", archive / "walk.bvh", "--catalog", catalog, "--json")
    assert json.loads(res.stdout)["note"] == "angry, fast"
    res = run("note", archive / "walk.bvh", "--clear", "--catalog", catalog, "--json")
    assert json.loads(res.stdout)["note"] == ""


# --- lengths ------------------------------------------------------------------------------------

def test_lengths_need_a_unit_and_say_what_is_wrong():
    from mocapterm.core.units import parse_length
    assert parse_length("0.01cm") == pytest.approx(0.01)
    assert parse_length("0.1 mm") == pytest.approx(0.01)
    assert parse_length("1e-4m") == pytest.approx(0.01)
    assert parse_length("0.5in", "mm") == pytest.approx(12.7)
    for text, says in (("0.01", "give the unit, e.g. 0.01cm"), ("-1cm", "a length must be positive"),
                       ("0cm", "a length must be positive"), ("0.01parsec", "unknown unit 'parsec'"),
                       ("fast", "expected a number and a unit"), ("infcm", "expected a number")):
        with pytest.raises(ValueError, match=says) as info:
            parse_length(text, option="--max-error")
        assert str(info.value).startswith(f"--max-error {text!r}: ")
        if says != "a length must be positive":
            assert "m, dm, cm, mm, in, ft" in str(info.value)


@pytest.mark.parametrize("value, says", [("0.01", "give the unit"), ("-1cm", "must be positive"),
                                         ("0.01parsec", "unknown unit 'parsec' (units: m, dm, cm, mm, in, ft)")])
def test_max_error_is_refused_in_one_line(tmp_path, value, says):
    for args in (["compress", WALK, "-o", tmp_path / "x.mcz"], ["report", WALK, "--codec", "vbr"]):
        res = run(*args, "--max-error", value)
        assert res.exit_code == 1 and res.output.startswith(f"error: --max-error '{value}': ")
        assert says in res.output and len(res.output.strip().splitlines()) == 1
    assert not (tmp_path / "x.mcz").exists()


def test_the_length_parser_lives_in_core_units():
    from mocapterm.codecs import commands
    from mocapterm.core import units
    assert commands.parse_length_cm is units.parse_length_cm
    with pytest.raises(UsageError):
        units.parse_length_cm("0.01")


# --- piped output -------------------------------------------------------------------------------

@pytest.fixture
def deep(tmp_path) -> Path:
    """A clip whose path is far wider than 80 columns."""
    folder = tmp_path / ("a_long_folder_name_for_the_archive_" * 3) / "and_a_subfolder_too"
    folder.mkdir(parents=True)
    clip = folder / "a_take_whose_name_is_long_enough_to_be_cut_at_eighty_columns.bvh"
    shutil.copyfile(WALK, clip)
    return clip


def test_info_through_a_pipe_prints_whole_paths_and_the_height(deep, tmp_path):
    shutil.copyfile(WALK, tmp_path / "walk.bvh")
    proc = piped("info", tmp_path)
    assert proc.returncode == 0, proc.stderr
    rows = [line for line in proc.stdout.splitlines() if " bvh " in line]
    assert len(rows) == 2 and all("…" not in row for row in rows)
    assert str(deep.relative_to(tmp_path)) in proc.stdout
    header = next(line for line in proc.stdout.splitlines() if line.startswith("file "))
    assert header.split()[-1] == "height" and rows[0].split()[-1] == "25"   # as README says


def test_search_through_a_pipe_prints_whole_paths(deep, tmp_path):
    catalog = tmp_path / "c.sqlite"
    assert run("scan", tmp_path, "--catalog", catalog).exit_code == 0
    proc = piped("search", "--catalog", catalog, "take")
    assert proc.returncode == 0, proc.stderr
    assert str(deep.relative_to(tmp_path)) in proc.stdout


def test_plugins_through_a_pipe_never_folds_a_name():
    proc = piped("plugins")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    row = next(line for line in lines if line.lstrip().startswith("mocapterm.formats.bvh"))
    assert "formats: bvh" in row                          # the whole row on one line
    assert max(map(len, lines)) > 80


# --- control characters in names ----------------------------------------------------------------

def test_printable_escapes_control_characters():
    from mocapterm.text import printable
    assert printable(EVIL) == "evil\\x1b[31mred\\nsplit.bvh"
    assert printable("tab\there\r\x7f\x85\u2028\u202e") == "tab\\there\\r\\x7f\\x85\\u2028\\u202e"
    assert printable("walk é 漢字 a b.bvh") == "walk é 漢字 a b.bvh"
    assert printable(os.fsdecode(b"bad\xff.bvh")) == "bad\\xff.bvh"     # not UTF-8
    assert printable(Path("x\n.bvh")) == "x\\n.bvh"


@pytest.fixture
def evil(tmp_path) -> Path:
    folder = tmp_path / "archive"
    folder.mkdir()
    shutil.copyfile(WALK, folder / EVIL)
    (folder / "bad\x1b]0;pwned\x07.bvh").write_text("HIERARCHY\nROOT x {\n")
    return folder


def _clean(text: str):
    assert "\x1b" not in text and "\x07" not in text, repr(text)


def test_info_and_errors_escape_names(evil):
    proc = piped("info", evil)
    _clean(proc.stdout + proc.stderr)
    assert "evil\\x1b[31mred\\nsplit.bvh" in proc.stdout
    rows = [line for line in proc.stdout.splitlines() if "evil" in line]
    assert len(rows) == 1 and " bvh " in rows[0]           # one row, not split by the newline
    errors = proc.stderr.strip().splitlines()
    assert len(errors) == 1 and "bad\\x1b]0;pwned\\x07.bvh" in errors[0]
    proc = piped("validate", evil)
    _clean(proc.stdout + proc.stderr)
    proc = piped("convert", evil / EVIL, evil / EVIL)        # an error line naming it
    _clean(proc.stderr)
    assert proc.stderr.count("\n") == 1 and "same file" in proc.stderr


def test_search_escapes_names(evil, tmp_path):
    catalog = tmp_path / "c.sqlite"
    proc = piped("scan", evil, "--catalog", catalog)       # the bad file: recorded, exit 1
    _clean(proc.stderr)
    assert proc.returncode == 1, proc.stderr
    assert "evil\\x1b[31mred\\nsplit.bvh: new: bvh" in proc.stderr
    proc = piped("search", "--catalog", catalog)
    _clean(proc.stdout)
    rows = [line for line in proc.stdout.splitlines() if "evil" in line or "split.bvh" in line]
    assert len(rows) == 1 and "evil\\x1b[31mred\\nsplit.bvh" in rows[0]


@pytest.mark.asyncio
async def test_the_tui_escapes_names(evil):
    from mocapterm.library import scan
    from mocapterm.tui.app import MocaptermApp
    from mocapterm.tui.widgets.clip_table import ClipTable
    from .tui_helpers import settle, text_of
    scan(evil, workers=1)
    app = MocaptermApp(evil, scan_on_start=False)
    async with app.run_test(size=(120, 30)) as pilot:
        table = app.screen.query_one(ClipTable)
        for _ in range(50):
            await pilot.pause(0.1)
            if len(table.clips) == 2:
                break
        lines = [table.render_line(y).text for y in range(table.size.height)]
        shown = "\n".join(lines)
        _clean(shown)
        assert "evil\\x1b[31mred\\n" in shown, lines     # escaped (and cut to its column)
        while table.current is not None and "evil" not in table.current.name:
            await pilot.press("down")
        await settle(app, pilot, 0.3)
        meta = text_of(app.screen.query_one("#detail-meta"))
        _clean(meta)
        assert "evil\\x1b[31mred\\nsplit.bvh" in meta.replace("\n", "")
