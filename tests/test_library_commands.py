"""The catalogue's commands through the CLI: scan, search, tag, note, and their errors."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from mocapterm.cli import cli


def sample_takes(root: Path, sample_data: Path) -> Path:
    """``root``, made, holding a copy of every BVH take of sample_data."""
    root.mkdir()
    for f in sample_data.glob("*.bvh"):
        shutil.copyfile(f, root / f.name)
    return root


@pytest.fixture
def archive(tmp_path, sample_data):
    root = sample_takes(tmp_path / "archive", sample_data)
    (root / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n")
    return root


def run(*args, cwd=None, ok=True):
    result = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)
    if ok:
        assert result.exit_code == 0, result.output
    return result


def scan(*args, failed=True):
    """`mocapterm scan`: the archive's broken.bvh is recorded with its error, and the exit
    status is then 1."""
    result = run("scan", *args, ok=False)
    assert result.exit_code == (1 if failed else 0), result.output
    return result


def json_lines(text: str) -> tuple[list[dict], dict]:
    """`scan --json`: one object a file, then the scan's report (``summary`` true)."""
    objects = [json.loads(line) for line in text.splitlines()]
    assert objects[-1].pop("summary") is True and all("summary" not in o for o in objects[:-1])
    return objects[:-1], objects[-1]


def test_scan_then_search_json(archive, monkeypatch):
    files, out = json_lines(scan(archive, "--json").stdout)
    assert (out["found"], out["new"], out["errors"]) == (3, 3, 1)
    assert sorted((f["path"], f["status"], f["change"]) for f in files) == [
        (str(archive / "broken.bvh"), "failed", "new"),
        (str(archive / "cmu_05_20_modern_dance.bvh"), "done", "new"),
        (str(archive / "xia_angry_walk.bvh"), "done", "new")]
    monkeypatch.chdir(archive)
    clips = json.loads(run("search", "--json").output)
    assert [c["path"] for c in clips] == ["broken.bvh", "cmu_05_20_modern_dance.bvh", "xia_angry_walk.bvh"]
    walk = json.loads(run("search", "walk", "fps:>=60", "--json").output)
    assert [c["path"] for c in walk] == ["xia_angry_walk.bvh"]
    assert walk[0]["joint_names"][0] == "Hips" and walk[0]["file"] == str(archive / "xia_angry_walk.bvh")
    broken = json.loads(run("search", "has:error", "--json").output)
    assert "missing '}'" in broken[0]["error"] or "MOTION" in broken[0]["error"]
    files, again = json_lines(scan(archive, "--json", failed=False).stdout)
    assert again["unchanged"] == 3 and again["new"] == 0
    assert [f["status"] for f in files] == ["skipped"] * 3


def test_negated_filters_are_not_options(archive, monkeypatch):
    scan(archive)
    monkeypatch.chdir(archive)
    out = json.loads(run("search", "-has:error", "--json").output)
    assert len(out) == 2


def test_tag_and_note(archive, monkeypatch):
    scan(archive)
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
        scan(tmp_path)
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 1
    assert result.output.startswith(message) and result.output.count("\n") == 1, result.output


def test_catalog_option_and_env(archive, tmp_path, monkeypatch):
    cat = tmp_path / "elsewhere.sqlite"
    scan(archive, "--catalog", cat)
    assert not (archive / ".mocapterm").exists()
    monkeypatch.chdir(tmp_path)
    assert len(json.loads(run("search", "--catalog", cat, "--json").output)) == 3
    monkeypatch.setenv("MOCAPTERM_CATALOG", str(cat))
    assert len(json.loads(run("search", "bvh", "--json").output)) == 3
    run("tag", archive / "broken.bvh", "--add", "fixme")
    assert json.loads(run("search", "tag:fixme", "--json").output)[0]["path"] == "broken.bvh"


def test_the_scan_hint_names_the_catalogue_so_it_runs_from_anywhere(archive, tmp_path, monkeypatch):
    catalog = tmp_path / "elsewhere.sqlite"
    out = scan(archive, "--catalog", catalog, "--workers", "1").output
    hint = out.splitlines()[-1].strip()
    assert hint == f"list them with: mocapterm search --catalog {catalog} has:error"
    monkeypatch.chdir(tmp_path)
    broken = json.loads(run(*hint.split()[4:], "--json").output)
    assert [c["path"] for c in broken] == ["broken.bvh"]


def test_note_refuses_text_and_clear_together(archive, tmp_path):
    catalog = tmp_path / "c.sqlite"
    scan(archive, "--catalog", catalog, "--workers", "1")
    clip = archive / "xia_angry_walk.bvh"
    run("note", clip, "kept", "--catalog", catalog)
    res = run("note", clip, "new text", "--clear", "--catalog", catalog, ok=False)
    assert (res.exit_code, res.output) == (1, "error: note: give TEXT or --clear, not both\n")
    assert run("note", clip, "--catalog", catalog).output == "kept\n"


def test_tagging_a_folder_without_clips_says_so(archive, tmp_path):
    catalog = tmp_path / "c.sqlite"
    scan(archive, "--catalog", catalog, "--workers", "1")
    (archive / "empty").mkdir()
    res = run("tag", archive / "empty", "--add", "x", "--catalog", catalog, ok=False)
    assert (res.exit_code, res.output) == (1, f"error: {archive / 'empty'}: no catalogued clips under this folder\n")


# --- scan as a batch: per-file lines, summary, exit status, --json, --fail-fast, resume ----------

@pytest.fixture
def good_archive(tmp_path, sample_data):
    return sample_takes(tmp_path / "good", sample_data)


def test_scan_exits_0_when_every_file_reads_and_1_when_one_fails(good_archive, archive):
    ok = scan(good_archive, "--workers", "1", failed=False)
    assert "2 done, 0 failed, 0 skipped" in ok.stderr
    assert "error:" not in ok.stderr
    bad = scan(archive, "--workers", "1")
    assert "2 done, 1 failed, 0 skipped" in bad.stderr
    [error] = [line for line in bad.stderr.splitlines() if line.startswith("error: ")]
    assert error.startswith(f"error: {archive / 'broken.bvh'}: ")


def test_piped_scan_prints_a_line_a_file_read_then_the_summary_and_report(archive):
    lines = scan(archive, "--workers", "1").stderr.splitlines()
    walk, dance = archive / "xia_angry_walk.bvh", archive / "cmu_05_20_modern_dance.bvh"
    assert f"{walk}: new: bvh, 140 frames" in lines and f"{dance}: new: bvh, 1096 frames" in lines
    summary = next(i for i, line in enumerate(lines) if " done, " in line)
    assert summary == 3, lines                      # after the three files' lines
    assert lines[summary + 1].startswith("3 files: 3 new, 0 changed, 0 touched, 0 unchanged")


def test_an_unchanged_rescan_prints_no_file_lines_but_counts_them_skipped(archive):
    scan(archive, "--workers", "1")
    (archive / "xia_angry_walk.bvh").touch()         # touched only: the hash decides, skipped
    lines = scan(archive, "--workers", "1", failed=False).stderr.splitlines()
    assert lines[0].startswith("0 done, 0 failed, 3 skipped"), lines
    assert lines[1].startswith("3 files: 0 new, 0 changed, 1 touched, 2 unchanged"), lines
    assert len(lines) == 2, lines


def test_scan_json_gives_an_object_a_file_then_the_report(archive):
    result = scan(archive, "--json", "--workers", "1")
    files, report = json_lines(result.stdout)
    assert len(files) == report["found"] == 3
    statuses = [f["status"] for f in files]
    assert statuses.count("failed") == report["errors"] == 1
    assert statuses.count("done") == report["new"] - report["errors"] == 2
    [failed] = [f for f in files if f["status"] == "failed"]
    assert failed["path"] == str(archive / "broken.bvh") and "line 4" in failed["error"]
    assert report["error_paths"] == ["broken.bvh"] and report["interrupted"] is False
    assert "2 done, 1 failed, 0 skipped" in result.stderr          # the summary line: stderr
    files, report = json_lines(scan(archive, "--json", failed=False).stdout)
    assert [f["change"] for f in files] == ["unchanged"] * 3 and report["unchanged"] == 3


def test_fail_fast_stops_at_the_first_failing_file_and_a_rerun_goes_on(good_archive):
    for name in ("bad1.bvh", "bad2.bvh", "bad3.bvh"):
        (good_archive / name).write_text("HIERARCHY\nROOT Hips\n{\n")
    failed_in_turn = []
    for _ in range(3):
        files, report = json_lines(scan(good_archive, "--json", "--fail-fast", "--workers", "1").stdout)
        [failed] = [f["path"] for f in files if f["status"] == "failed"]
        failed_in_turn.append(failed)
        assert report["errors"] == 1 and report["interrupted"] == (len(files) < 5)
    assert sorted(failed_in_turn) == [str(good_archive / f"bad{i}.bvh") for i in (1, 2, 3)]
    last = scan(good_archive, "--fail-fast", "--workers", "1", failed=False)   # the good ones
    assert "0 failed" in last.stderr and "stopped early" not in last.stderr
    files, report = json_lines(scan(good_archive, "--json", failed=False).stdout)
    assert report["unchanged"] == 5 and [f["status"] for f in files] == ["skipped"] * 5


def test_fail_fast_leaves_the_files_after_the_failure_for_the_next_scan(good_archive):
    (good_archive / "bad.bvh").write_text("HIERARCHY\nROOT Hips\n{\n")
    files, report = json_lines(scan(good_archive, "--json", "--fail-fast", "--workers", "1").stdout)
    assert [f["status"] for f in files][-1] == "failed"            # nothing after it
    left = 3 - len(files)
    assert report["interrupted"] == (left > 0) and report["new"] == len(files)
    rerun = scan(good_archive, "--workers", "1", failed=False)
    assert f"{left} done, 0 failed, {len(files)} skipped" in rerun.stderr


@pytest.mark.parametrize("raised, status, word", [("KeyboardInterrupt", 130, "interrupted"),
                                                   ("Terminated", 143, "terminated")])
def test_an_interrupted_scan_exits_130_or_143_and_the_next_one_resumes(
        tmp_path, corpus, monkeypatch, raised, status, word):
    """ctrl+c (or SIGTERM) as the third batch comes back: the two batches committed are
    kept and counted, the JSON report says interrupted, and the next scan reads only the rest."""
    from mocapterm import signals
    from mocapterm.library import scanner
    from .conftest import corpus_files
    root = tmp_path / "takes"
    root.mkdir()
    for f in corpus_files("bvh", "*.bvh")[:8]:
        shutil.copyfile(f, root / f.name)
    record, calls = scanner._record, []

    def interrupted_third(*args):
        calls.append(1)
        if len(calls) == 3:
            raise getattr(signals, raised, KeyboardInterrupt)()
        return record(*args)

    monkeypatch.setattr(scanner, "BATCH", 2)
    monkeypatch.setattr(scanner, "_record", interrupted_third)
    first = run("scan", root, "--json", "--workers", "1", ok=False)
    assert first.exit_code == status, first.output
    objects = [json.loads(line) for line in first.stdout.splitlines()]
    assert len(objects) == 5 and objects[-1]["summary"] and objects[-1]["interrupted"]
    assert objects[-1]["new"] == 4 and all(o["status"] == "done" for o in objects[:-1])
    assert f"error: {word}; run the same command again to go on" in first.stderr
    assert "4 done, 0 failed, 0 skipped (stopped early: 4 not run)" in first.stderr
    monkeypatch.setattr(scanner, "_record", record)
    files_again, again = json_lines(run("scan", root, "--json", "--workers", "1").stdout)
    assert (again["new"], again["unchanged"], again["interrupted"]) == (4, 4, False)
    assert sorted(f["status"] for f in files_again) == ["done"] * 4 + ["skipped"] * 4
