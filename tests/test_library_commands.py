"""The catalogue's commands through the CLI: scan, search, tag, note, and their errors."""

from __future__ import annotations

import json
import shutil

import pytest
from click.testing import CliRunner

from mocapterm.cli import cli


@pytest.fixture
def archive(tmp_path, sample_data):
    root = tmp_path / "archive"
    root.mkdir()
    for f in sample_data.glob("*.bvh"):
        shutil.copyfile(f, root / f.name)
    (root / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n")
    return root


def run(*args, cwd=None, ok=True):
    result = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)
    if ok:
        assert result.exit_code == 0, result.output
    return result


def test_scan_then_search_json(archive, monkeypatch):
    out = json.loads(run("scan", archive, "--json").output)
    assert (out["found"], out["new"], out["errors"]) == (3, 3, 1)
    monkeypatch.chdir(archive)
    clips = json.loads(run("search", "--json").output)
    assert [c["path"] for c in clips] == ["broken.bvh", "cmu_05_20_modern_dance.bvh", "xia_angry_walk.bvh"]
    walk = json.loads(run("search", "walk", "fps:>=60", "--json").output)
    assert [c["path"] for c in walk] == ["xia_angry_walk.bvh"]
    assert walk[0]["joint_names"][0] == "Hips" and walk[0]["file"] == str(archive / "xia_angry_walk.bvh")
    broken = json.loads(run("search", "has:error", "--json").output)
    assert "missing '}'" in broken[0]["error"] or "MOTION" in broken[0]["error"]
    again = json.loads(run("scan", archive, "--json").output)
    assert again["unchanged"] == 3 and again["new"] == 0


def test_negated_filters_are_not_options(archive, monkeypatch):
    run("scan", archive)
    monkeypatch.chdir(archive)
    out = json.loads(run("search", "-has:error", "--json").output)
    assert len(out) == 2


def test_tag_and_note(archive, monkeypatch):
    run("scan", archive)
    walk = archive / "xia_angry_walk.bvh"
    assert json.loads(run("tag", archive, "--add", "samples", "--json").output)[
        "xia_angry_walk.bvh"] == ["samples"]
    run("tag", walk, "--add", "walk", "--add", "angry", "--remove", "samples")
    assert run("tag", walk).output.strip() == "xia_angry_walk.bvh: angry walk"
    run("note", walk, "retargeted to the CMU skeleton")
    assert run("note", walk).output.strip() == "retargeted to the CMU skeleton"
    monkeypatch.chdir(archive)
    found = json.loads(run("search", "tag:angry", "retargeted", "--json").output)
    assert [c["path"] for c in found] == ["xia_angry_walk.bvh"]
    run("note", walk, "--clear")
    assert run("note", walk).output == ""


@pytest.mark.parametrize("args, message", [
    (["search", "fps:fast"], "error: search: fps:fast at column 1"),
    (["search", "walk"], "error: no catalogue found"),
    (["tag", "nowhere.bvh", "--add", "x"], "error: no catalogue found"),
])
def test_errors_are_one_line(tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("MOCAPTERM_CATALOG", raising=False)
    if "fps:fast" in args:
        (tmp_path / "a.bvh").write_text("")
        run("scan", tmp_path)
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 1
    assert result.output.startswith(message) and result.output.count("\n") == 1, result.output


def test_catalog_option_and_env(archive, tmp_path, monkeypatch):
    cat = tmp_path / "elsewhere.sqlite"
    run("scan", archive, "--catalog", cat)
    assert not (archive / ".mocapterm").exists()
    monkeypatch.chdir(tmp_path)
    assert len(json.loads(run("search", "--catalog", cat, "--json").output)) == 3
    monkeypatch.setenv("MOCAPTERM_CATALOG", str(cat))
    assert len(json.loads(run("search", "bvh", "--json").output)) == 3
    run("tag", archive / "broken.bvh", "--add", "fixme")
    assert json.loads(run("search", "tag:fixme", "--json").output)[0]["path"] == "broken.bvh"


def test_the_scan_hint_names_the_catalogue_so_it_runs_from_anywhere(archive, tmp_path, monkeypatch):
    catalog = tmp_path / "elsewhere.sqlite"
    out = run("scan", archive, "--catalog", catalog, "--workers", "1").output
    hint = out.splitlines()[-1].strip()
    assert hint == f"list them with: mocapterm search --catalog {catalog} has:error"
    monkeypatch.chdir(tmp_path)
    broken = json.loads(run(*hint.split()[4:], "--json").output)
    assert [c["path"] for c in broken] == ["broken.bvh"]


def test_note_refuses_text_and_clear_together(archive, tmp_path):
    catalog = tmp_path / "c.sqlite"
    run("scan", archive, "--catalog", catalog, "--workers", "1")
    clip = archive / "xia_angry_walk.bvh"
    run("note", clip, "kept", "--catalog", catalog)
    res = run("note", clip, "new text", "--clear", "--catalog", catalog, ok=False)
    assert (res.exit_code, res.output) == (1, "error: note: give TEXT or --clear, not both\n")
    assert run("note", clip, "--catalog", catalog).output == "kept\n"


def test_tagging_a_folder_without_clips_says_so(archive, tmp_path):
    catalog = tmp_path / "c.sqlite"
    run("scan", archive, "--catalog", catalog, "--workers", "1")
    (archive / "empty").mkdir()
    res = run("tag", archive / "empty", "--add", "x", "--catalog", catalog, ok=False)
    assert (res.exit_code, res.output) == (1, f"error: {archive / 'empty'}: no catalogued clips under this folder\n")
