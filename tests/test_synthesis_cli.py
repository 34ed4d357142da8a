"""mocapterm transition / choreo / graph: outputs, JSON reports, one-line errors, plugins."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

import mocapterm
from mocapterm.cli import cli
from mocapterm.core.motion import Motion
from mocapterm.plugins import BUILTIN_PLUGINS, hookimpl, reload_plugins
from mocapterm.synthesis import find_transitions, make_transition

from .conftest import CORPUS, corpus_files

BVH = CORPUS / "bvh"
SALSA = (BVH / "60_01_scaled.bvh", BVH / "61_01_scaled.bvh")
KICK, BOW = BVH / "bandai_kick_normal_001.bvh", BVH / "bandai_bow_musical_001.bvh"


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.mark.corpus
def test_transition_writes_the_motion_and_a_json_report(tmp_path):
    out = tmp_path / "joined.bvh"
    res = run("transition", *SALSA, "-o", out, "--json", "--candidates", "3")
    assert res.exit_code == 0, res.output
    report = json.loads(res.output)
    assert [s["method"] for s in report["seams"]] == ["crossfade", "cut", "linear"]
    assert len(report["candidates"]) == 3 and report["picked"] == 1
    assert all(s["picked"] == 1 for s in report["seams"])
    ours = report["seams"][0]["metrics"]
    assert ours["seam_jerk_ratio"] <= 1.0 and ours["foot_skating_cm_s"] <= ours["source_foot_skating_cm_s"]
    motion = mocapterm.load(out)
    assert motion.n_frames == report["frames"]


@pytest.mark.corpus
def test_transition_table_and_report_file(tmp_path):
    out, rep = tmp_path / "t.bvh", tmp_path / "t.json"
    res = run("transition", KICK, BOW, "-o", out, "--method", "inertialize", "--decay", "spring",
              "--window", "0.4s", "--report", rep)
    assert res.exit_code == 0, res.output
    assert "inertialize" in res.output and "jerk ratio" in res.output
    report = json.loads(rep.read_text())
    assert report["seams"][0]["window_s"] == pytest.approx(0.4, abs=1 / 30)
    assert report["picked"] == 1 and report["seams"][0]["picked"] == 1


@pytest.mark.corpus
def test_transition_pick_names_the_candidate_used(tmp_path):
    out = tmp_path / "t.bvh"
    res = run("transition", KICK, BOW, "-o", out, "--pick", "2", "--json")
    assert res.exit_code == 0, res.output
    report = json.loads(res.output)
    assert report["picked"] == 2 and report["seams"][0]["picked"] == 2
    assert report["seams"][0]["transition"]["cost_cm"] == report["candidates"][1]["cost_cm"]


@pytest.mark.corpus
def test_transition_preview_strip(tmp_path):
    from PIL import Image
    from mocapterm.synthesis.preview import seam_strip
    out, png = tmp_path / "t.bvh", tmp_path / "seam.png"
    res = run("transition", KICK, BOW, "-o", out, "--window", "0.3s", "--preview", png, "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["preview"] == str(png)
    with Image.open(png) as image:
        assert image.size == (6 * 240, 320)
    motion = mocapterm.load(out)
    strip = seam_strip(motion, (60, 69), tiles=3, size=(64, 96), trail="Foot_L")
    assert strip.shape == (96, 3 * 64, 3) and strip.std() > 0


@pytest.mark.corpus
def test_transition_errors_are_one_line_and_leave_no_output(tmp_path):
    out = tmp_path / "never.bvh"
    res = run("transition", SALSA[0], KICK, "-o", out)
    assert res.exit_code == 1
    assert res.output.startswith("error: ") and "joints differ" in res.output
    assert res.output.count("\n") == 1 and "Traceback" not in res.output
    assert not out.exists() and not list(tmp_path.iterdir())
    res = run("transition", KICK, BOW, "-o", out, "--decay", "spring")
    assert res.exit_code == 1 and "--decay applies to inertialize" in res.output
    res = run("transition", KICK, BOW, "-o", out, "--window", "soon")
    assert res.exit_code == 2 and "expected a duration" in res.output
    res = run("transition", KICK, BOW, "-o", out, "--method", "morph")
    assert res.exit_code == 1 and "installed: " in res.output


@pytest.mark.corpus
def test_a_report_in_a_missing_folder_fails_before_the_motion_is_written(tmp_path):
    plan = tmp_path / "piece.toml"
    plan.write_text(f'[[clip]]\npath = "{KICK}"\n\n[[clip]]\npath = "{BOW}"\n')
    out, rep = tmp_path / "x.bvh", tmp_path / "missing" / "r.json"
    for args in (["transition", KICK, BOW, "--window", "0.3s"], ["choreo", plan]):
        res = run(*args, "-o", out, "--report", rep)
        assert res.exit_code == 1 and res.output.endswith(f"error: {rep}: the folder {rep.parent} does not exist (create it first)\n")
        assert not out.exists()


@pytest.mark.corpus
def test_unknown_foot_joints_are_one_line(tmp_path):
    plan = tmp_path / "piece.toml"
    plan.write_text(f'[options]\nfeet = ["Foot_L", "lFoot"]\n[[clip]]\npath = "{KICK}"\n[[clip]]\npath = "{BOW}"\n')
    for args in (["transition", KICK, BOW, "--feet", "Foot_L,lFoot"], ["choreo", plan]):
        res = run(*args, "-o", tmp_path / "x.bvh")
        assert res.exit_code == 1 and "internal error" not in res.output
        assert res.output.startswith("error: feet: no joint named 'lFoot' (joints: joint_Root, Hips, ")
        assert not (tmp_path / "x.bvh").exists()


@pytest.mark.corpus
def test_what_the_clips_of_a_plan_cannot_do_names_the_plan(tmp_path):
    plan = tmp_path / "piece.toml"
    plan.write_text(f'[[clip]]\npath = "{KICK}"\nout = "99s"\n[[clip]]\npath = "{BOW}"\n')
    res = run("choreo", plan, "-o", tmp_path / "x.bvh")
    assert res.exit_code == 1
    assert res.output == f"error: {plan}: clip 1: out at 99 s is past the clip's end (11.9333 s)\n"
    plan.write_text(f'[[clip]]\npath = "{tmp_path / "gone.bvh"}"\n[[clip]]\npath = "{BOW}"\n')
    res = run("choreo", plan, "-o", tmp_path / "x.bvh")
    assert res.output == f"error: {plan}: clip 1: no such file {tmp_path / 'gone.bvh'}\n"   # named once


@pytest.mark.corpus
def test_a_graph_without_transitions_under_the_threshold_says_so(tmp_path):
    res = run("graph", "build", KICK, "--threshold", "1", "-o", tmp_path / "g.json")
    assert res.exit_code == 1 and "nan" not in res.output
    assert res.output == "error: no transition under 1 cm found: raise --threshold\n"


def test_a_graph_file_missing_a_key_names_the_key(tmp_path):
    g = tmp_path / "g.json"
    g.write_text('{"format": "mocapterm-motion-graph", "version": 1}')
    res = run("graph", "walk", g, "--seconds", "1", "-o", tmp_path / "w.bvh")
    assert res.output == f"error: {g}: not a mocapterm-motion-graph file: the key 'fps' is missing\n"


@pytest.mark.corpus
def test_a_real_process_prints_no_traceback(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "mocapterm", "transition", str(KICK), str(SALSA[1]),
                           "-o", str(tmp_path / "x.bvh")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().startswith("error:") and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.corpus
def test_choreo_writes_motion_and_report(tmp_path):
    plan = tmp_path / "piece.toml"
    plan.write_text(f'[options]\ntempo = 100\n\n[[clip]]\npath = "{KICK}"\n\n[[clip]]\npath = "{BOW}"\n')
    out, rep = tmp_path / "piece.bvh", tmp_path / "piece.json"
    res = run("choreo", plan, "-o", out, "--report", rep)
    assert res.exit_code == 0, res.output
    report = json.loads(rep.read_text())
    assert len(report["segments"]) == 2 and report["tempo_bpm"] == 100
    assert mocapterm.load(out).n_frames == report["frames"]
    res = run("choreo", plan, "-o", out, "--json")
    assert json.loads(res.output)["frames"] == report["frames"]


def test_choreo_bad_plan_is_one_line(tmp_path):
    plan = tmp_path / "bad.toml"
    plan.write_text('[[clip]]\npath = "missing.bvh"\n[[clip]]\npath = "also-missing.bvh"\n')
    res = run("choreo", plan, "-o", tmp_path / "x.bvh")
    assert res.exit_code == 1 and "no such file" in res.output and res.output.count("\n") == 1


@pytest.mark.corpus
def test_graph_build_and_walk(tmp_path):
    files = corpus_files("bvh", "bandai_*.bvh")
    g = tmp_path / "g.json"
    res = run("graph", "build", *files, "-o", g, "--threshold", "30", "--json")
    assert res.exit_code == 0, res.output
    summary = json.loads(res.output)
    assert summary["nodes"] > 2 and summary["transitions"] > 0
    out = tmp_path / "walk.bvh"
    res = run("graph", "walk", g, "--seconds", "8", "--seed", "2", "-o", out, "--json")
    assert res.exit_code == 0, res.output
    report = json.loads(res.output)
    assert mocapterm.load(out).n_frames == report["frames"] == 240
    res = run("graph", "walk", g, "--seconds", "8", "--visit", "nothing", "-o", tmp_path / "w2.bvh")
    assert res.exit_code == 1 and "--visit nothing" in res.output
    res = run("graph", "walk", tmp_path / "walk.bvh", "-o", tmp_path / "w3.bvh")
    assert res.exit_code == 1 and "not JSON" in res.output


@pytest.mark.parametrize("args", [["transition"], ["choreo"], ["graph"], ["graph", "build"], ["graph", "walk"]])
def test_help(args):
    res = run(*args, "--help")
    assert res.exit_code == 0 and "Usage" in res.output


def test_plugins_lists_the_synthesizers():
    res = run("plugins", "--json")
    data = json.loads(res.output)
    synth = next(p for p in data["plugins"] if p["name"] == "mocapterm.synthesis.plugin")
    assert set(synth["registers"]["synthesizers"]) >= {"crossfade", "inertialize", "linear", "cut"}
    assert "register_commands" in synth["hooks"]


class Freeze:
    """A third-party synthesizer: hold A's first window frame, then jump to B."""

    name = "freeze"
    description = "hold A's pose through the window"
    parameters = {}

    def blend(self, a, b, transition, **options):
        k = transition.window
        frames = a.take(np.full(k, transition.frame_a))
        return Motion(a.skeleton, a.fps, frames.rotations, frames.translations, a.channels)


@hookimpl
def register_synthesizers(register):
    register(Freeze())


@pytest.mark.corpus
def test_a_third_party_synthesizer_plugs_in():
    reload_plugins(builtins=BUILTIN_PLUGINS + (__name__,), entry_points=False)
    try:
        a, b = mocapterm.load(KICK), mocapterm.load(BOW)
        cand = find_transitions(a, b, n=1)[0]
        motion, report = make_transition(a, b, cand, "freeze", window_s=0.3, cleanup=False)
        t = report.candidate
        assert np.allclose(motion.rotations[t.frame_a:t.frame_a + t.window], a.rotations[t.frame_a])
    finally:
        reload_plugins()


def _amcs_alone(tmp_path, n=2):
    """Copies of 02_01.amc in a folder without its skeleton (12.asf, given with --asf)."""
    amcs = [tmp_path / f"take{k}.amc" for k in range(n)]
    for amc in amcs:
        amc.write_bytes((CORPUS / "asfamc" / "02_01.amc").read_bytes())
    return amcs


ASF = CORPUS / "asfamc" / "12.asf"


@pytest.mark.corpus
def test_choreo_reads_every_clip_with_the_reader_options(tmp_path):
    a, b = _amcs_alone(tmp_path)
    plan = tmp_path / "piece.toml"
    plan.write_text(f'[[clip]]\npath = "{a.name}"\nout = 1.5\n\n[[clip]]\npath = "{b.name}"\nin = 0.5\n')
    res = run("choreo", plan, "-o", tmp_path / "x.bvh")
    assert res.exit_code == 1 and "--asf PATH" in res.output and res.output.count("\n") == 1
    res = run("choreo", plan, "-o", tmp_path / "x.bvh", "--json", "--asf", ASF)
    assert res.exit_code == 0, res.output
    assert len(json.loads(res.stdout)["segments"]) == 2


@pytest.mark.corpus
def test_graph_build_and_walk_read_every_clip_with_the_reader_options(tmp_path):
    amcs, g = _amcs_alone(tmp_path), tmp_path / "g.json"
    res = run("graph", "build", *amcs, "-o", g, "--json")
    assert res.exit_code == 1 and "--asf PATH" in res.output
    res = run("graph", "build", *amcs, "-o", g, "--json", "--asf", ASF)
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["transitions"] > 0
    walk = ("graph", "walk", g, "--seconds", "3", "--seed", "1", "-o", tmp_path / "w.bvh")
    res = run(*walk)
    assert res.exit_code == 1 and "--asf PATH" in res.output
    res = run(*walk, "--json", "--asf", ASF)
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["frames"] == 360


@pytest.mark.parametrize("args", [["report"], ["choreo"], ["graph", "build"], ["graph", "walk"]])
def test_clip_reading_commands_take_read_options(args):
    text = run(*args, "--help").output
    assert "--read-option KEY=VALUE" in text and "--asf" in text


@pytest.mark.corpus
def test_a_plan_clip_names_its_own_reader_options(tmp_path):
    """read = { asf = ... } in a [[clip]], a path relative to the plan's folder."""
    a, b = _amcs_alone(tmp_path)
    (tmp_path / "skel").mkdir()
    (tmp_path / "skel" / "12.asf").write_bytes(ASF.read_bytes())
    plan = tmp_path / "piece.toml"
    clip = '[[clip]]\npath = "{}"\nread = {{ asf = "skel/12.asf" }}\n'
    plan.write_text(clip.format(a.name) + 'out = 1.5\n\n' + clip.format(b.name) + 'in = 0.5\n')
    res = run("choreo", plan, "-o", tmp_path / "x.bvh", "--json")
    assert res.exit_code == 0, res.output
    assert len(json.loads(res.stdout)["segments"]) == 2
    plan.write_text(f'[[clip]]\npath = "{a.name}"\nread = {{ asf = true }}\n')
    res = run("choreo", plan, "-o", tmp_path / "x.bvh")
    assert res.exit_code == 1 and "clip 1.read: expected a table of reader options" in res.output
    assert res.output.count("\n") == 1
