"""The catalogue's commands on hostile sizes: a path too long for the system, a tag the size
of a paragraph, a query of thousands of words, a table of thousands of rows. Each is one
error line or bounded work; the work is counted, not timed."""

from __future__ import annotations

import json
import shutil

import pytest
from click.testing import CliRunner

from mocapterm.cli import cli
from mocapterm.errors import UsageError
from mocapterm.library import Catalog, parse_query
from mocapterm.library.catalog import MAX_TAG_LENGTH
from mocapterm.library.columns import fit_columns
from mocapterm.library.commands import _print_clips
from mocapterm.library.query import MAX_TERMS

from .complexity import python_calls


@pytest.fixture
def archive(tmp_path, sample_data, monkeypatch):
    root = tmp_path / "archive"
    root.mkdir()
    for f in sample_data.glob("*.bvh"):
        shutil.copyfile(f, root / f.name)
    monkeypatch.chdir(root)
    assert CliRunner().invoke(cli, ["scan", str(root)]).exit_code == 0
    return root


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_a_path_too_long_for_the_system_is_one_line(archive):
    for args in (["tag", "a" * 10_000, "--add", "x"], ["note", "a/" * 3000, "text"],
                 ["tag", "xia_angry_walk.bvh/inside", "--add", "x"]):
        res = invoke(*args)
        assert res.exit_code == 1 and res.output.count("\n") == 1, res.output
        assert "internal error" not in res.output and len(res.output) < 200, res.output
        assert res.output.startswith("error: ")
    assert "File name too long" in invoke("tag", "a" * 10_000, "--add", "x").output


def test_tags_have_a_length_limit(archive):
    ok = "t" * MAX_TAG_LENGTH
    res = invoke("tag", "xia_angry_walk.bvh", "--add", ok, "--json")
    assert res.exit_code == 0 and json.loads(res.output)["xia_angry_walk.bvh"] == [ok]
    res = invoke("tag", "xia_angry_walk.bvh", "--add", "t" * 10_000)
    assert res.exit_code == 1 and res.output == (
        f"error: tag {'t' * 20}... is 10000 characters long, more than {MAX_TAG_LENGTH}\n")
    assert invoke("tag", "xia_angry_walk.bvh", "--remove", ok).exit_code == 0


def test_a_query_of_thousands_of_words_is_refused_and_repeats_count_once(tmp_path):
    with pytest.raises(UsageError, match="characters long, more than"):
        parse_query(" ".join(f"w{i}" for i in range(2000)))
    with pytest.raises(UsageError, match=f"has {MAX_TERMS + 1} terms, more than {MAX_TERMS}"):
        parse_query(" ".join(f"w{i}" for i in range(MAX_TERMS + 1)))
    assert len(parse_query(" ".join(["walk"] * 500)).terms) == 1
    with pytest.raises(UsageError, match="a filter's values a,b,c count one each"):
        parse_query("tag:" + ",".join(f"t{i}" for i in range(500)))
    cat = Catalog(tmp_path / "c.sqlite", tmp_path, create=True)   # sqlite never sees more
    cat.record([{"path": "walk.bvh", "name": "walk", "format": "bvh", "fps": 30.0}])
    assert [c.path for c in cat.search(" ".join(["walk", "fps:30"] * 300))] == ["walk.bvh"]
    cat.close()


def _clips(n: int, tmp_path) -> list:
    cat = Catalog(tmp_path / f"c{n}.sqlite", tmp_path, create=True)
    cat.record([{"path": f"folder{i % 7}/take_{i:05d}.bvh", "name": f"take_{i:05d}", "format": "bvh",
                 "kind": "skeleton", "frames": 100 + i, "fps": 120.0, "duration": (100 + i) / 120,
                 "joints": 31, "size": 10_000 + i} for i in range(n)])
    clips = cat.search("")
    cat.close()
    return clips


def test_the_search_table_costs_a_few_calls_a_row(tmp_path, capsys):
    small, large = _clips(50, tmp_path), _clips(1000, tmp_path)
    a = python_calls(_print_clips, small)
    b = python_calls(_print_clips, large)
    per_row = (b - a) / (len(large) - len(small))
    assert per_row < 100, f"{per_row:.0f} Python calls a row"
    lines = capsys.readouterr().out.splitlines()
    assert lines[-1] == "1000 clips" and lines[-2].startswith("folder6/take_00993.bvh")


def test_piped_tables_keep_whole_values_and_terminals_get_fitted_ones():
    header = ["path", "format", "tags"]
    rows = [["a/very/long/folder/name/take.bvh", "bvh", "folk dance"], ["b.bvh", "trc", ""]]
    whole = fit_columns(header, rows)
    assert [c.rstrip() for c in whole[1]] == rows[0]
    fitted = fit_columns(header, rows, width=30, shrink=((0, 12), (2, 4)), keep_end=frozenset({0}))
    assert all(len("  ".join(r)) <= 30 for r in fitted)
    assert fitted[1][0].startswith("\u2026") and fitted[1][0].endswith("take.bvh")
    escaped = fit_columns(header, [["evil\x1b[2J\nname.bvh", "bvh", ""]])
    assert "\x1b" not in "".join(escaped[1]) and "\n" not in "".join(escaped[1])
