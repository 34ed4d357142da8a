"""`mocapterm preview`: PNG and GIF files, a frame in the terminal, one-line errors,
the software fallback with its notice."""

import json
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from mocapterm.cli import cli
from mocapterm.render import renderer as renderer_mod
from mocapterm.render.gl import GLRenderer

from ..conftest import CORPUS, SAMPLE_DATA

DANCE = SAMPLE_DATA / "cmu_05_20_modern_dance.bvh"
WALK = SAMPLE_DATA / "xia_angry_walk.bvh"


def run(*args):
    renderer_mod.reset_choice()
    return CliRunner().invoke(cli, [str(a) for a in args])


def mocapterm(*args):
    return subprocess.run([sys.executable, "-m", "mocapterm", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def test_png_and_gif_with_json_report(tmp_path):
    png, gif = tmp_path / "f.png", tmp_path / "a.gif"
    res = run("preview", DANCE, "--time", "2.5", "--png", png, "--gif", gif, "--from", "1",
              "--to", "2", "--fps", "10", "--size", "160x120", "--json")
    assert res.exit_code == 0, res.output
    report = json.loads(res.stdout)
    assert report["frame"] == 300 and report["time_s"] == 2.5 and report["renderer"] == "gl"
    assert report["gif"] == {"path": str(gif), "frames": 10, "fps": 10.0}
    pic = Image.open(png)
    assert pic.size == (160, 120) and pic.mode == "RGB"
    anim = Image.open(gif)
    assert anim.size == (160, 120) and anim.n_frames == 10
    assert anim.info["duration"] == 100
    first = np.asarray(anim.convert("RGB"))
    anim.seek(9)
    assert np.any(np.asarray(anim.convert("RGB")) != first), "the GIF should move"


def test_camera_and_label_options_change_the_picture(tmp_path):
    a, b, c = (tmp_path / f"{n}.png" for n in "abc")
    assert run("preview", WALK, "--png", a, "--size", "120x90").exit_code == 0
    assert run("preview", WALK, "--png", b, "--size", "120x90", "--camera", "90,30,2x").exit_code == 0
    assert run("preview", WALK, "--png", c, "--size", "120x90", "--no-label", "--follow",
               "--trail", "root").exit_code == 0
    pa, pb, pc = (np.asarray(Image.open(p)) for p in (a, b, c))
    assert np.any(pa != pb) and np.any(pa != pc)


def test_still_frame_in_the_terminal():
    res = run("preview", WALK, "--frame", "10", "--size", "40x12", "--protocol", "halfblock")
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert len(lines) == 13 and "\u2580" in res.stdout and "\x1b[38;2;" in res.stdout
    assert lines[-1].endswith("frame 10/139  0.08 s  gl")
    res = run("preview", WALK, "--size", "20x6", "--protocol", "sixel")
    assert res.exit_code == 0 and res.stdout_bytes.startswith(b"\x1bPq")
    res = run("preview", WALK, "--size", "20x6", "--protocol", "kitty")
    assert res.exit_code == 0 and res.stdout_bytes.startswith(b"\x1b_G")


def test_falls_back_to_software_with_a_notice(tmp_path, monkeypatch):
    monkeypatch.setattr(GLRenderer, "available", lambda self: "cannot create an EGL context (test)")
    png = tmp_path / "soft.png"
    res = run("preview", WALK, "--png", png, "--size", "80x60", "--json")
    assert res.exit_code == 0, res.output
    assert res.stderr.strip() == ("notice: gl renderer unavailable: cannot create an EGL context "
                                  "(test); using the soft renderer")
    assert json.loads(res.stdout)["renderer"] == "soft" and png.exists()
    res = run("preview", WALK, "--png", png, "--renderer", "gl")
    assert res.exit_code == 1 and "renderer gl is not available" in res.stderr


@pytest.mark.parametrize("args, message", [
    (["--frame", "140"], "--frame 140 is outside the clip (frames 0 to 139)"),
    (["--frame", "-1"], "--frame -1 is outside"),
    (["--time", "99"], "--time 99 is outside the clip"),
    (["--frame", "1", "--time", "0"], "give --frame or --time, not both"),
    (["--camera", "a,b"], "--camera takes numbers"),
    (["--camera", "0,120"], "pitch must be within"),
    (["--size", "12"], "--size takes WxH"),
    (["--size", "0x10", "--png", "{out}"], "each side must be 1 to"),
    (["--size", "99999x10", "--png", "{out}"], "each side must be 1 to"),
    (["--trail", "Tail"], "--trail: no joint or marker named 'Tail'"),
    (["--gif", "{out}", "--fps", "0"], "--fps must be above 0"),
    (["--gif", "{out}", "--from", "0.5", "--to", "0.2"], "--from/--to must satisfy"),
    (["--gif", "{out}", "--from", "50"], "past the end of the clip"),
    (["--gif", "{out}", "--from", "nan"], "--from/--to must satisfy"),
    (["--renderer", "povray"], "no renderer named 'povray'"),
    (["--play"], "--play needs a terminal"),
])
def test_bad_arguments_give_one_line_and_no_file(tmp_path, args, message):
    out = tmp_path / "out.gif"
    res = run("preview", WALK, *[a.replace("{out}", str(out)) for a in args])
    assert res.exit_code == 1, res.output
    line = res.stderr.strip()
    assert "\n" not in line and line.startswith("error: ") and "Traceback" not in line
    if message:
        assert message in line
    assert not out.exists() and not list(tmp_path.iterdir())


def test_gif_frame_count_is_bounded(tmp_path, monkeypatch):
    from mocapterm.render import command
    monkeypatch.setattr(command, "MAX_GIF_FRAMES", 20)
    res = run("preview", WALK, "--gif", tmp_path / "a.gif", "--fps", "50")
    assert res.exit_code == 1 and "the GIF would have 59 frames (at most 20)" in res.stderr
    assert not list(tmp_path.iterdir())


@pytest.mark.corpus
def test_a_bad_file_is_one_line_from_a_real_process(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_bytes((CORPUS / "bvh" / "walk-cycle.bvh").read_bytes()[:900])
    res = mocapterm("preview", bad, "--png", tmp_path / "x.png")
    assert res.returncode == 1
    assert res.stderr.count("\n") == 1 and res.stderr.startswith(f"error: {bad}")
    assert not (tmp_path / "x.png").exists()


def test_a_gif_interrupted_is_one_line_and_leaves_no_file(tmp_path, monkeypatch):
    from mocapterm.render import command
    drawn = []

    def picture(*args):
        if drawn:
            raise KeyboardInterrupt
        drawn.append(1)
        return np.zeros((12, 16, 3), np.uint8)
    monkeypatch.setattr(command, "_picture", picture)
    res = run("preview", WALK, "--gif", tmp_path / "a.gif", "--size", "16x12")
    assert (res.exit_code, res.output) == (130, "error: interrupted\n")
    assert not list(tmp_path.iterdir())


@pytest.mark.corpus
def test_a_clip_without_frames_is_one_error_line(tmp_path):
    text = (CORPUS / "bvh" / "walk-cycle.bvh").read_text()
    clip = tmp_path / "none.bvh"
    clip.write_text(text[:text.index("Frames:")] + "Frames: 0\nFrame Time: 0.04\n")
    res = run("preview", clip, "--png", tmp_path / "x.png")
    assert (res.exit_code, res.output) == (1, f"error: {clip}: the file has no frames to show\n")
