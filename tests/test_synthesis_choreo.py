"""Choreography plans: parsing, clear errors, constraints honoured, fuzzed plans."""

from __future__ import annotations

import random
import time

import numpy as np
import pytest

from mocapterm.errors import FormatError, MocaptermError
from mocapterm.synthesis import SynthesisError
from mocapterm.synthesis.choreo import Plan, choreograph

from .conftest import CORPUS

BVH = CORPUS / "bvh"


def plan_text(*clips: str, options: str = "") -> str:
    parts = [f"[options]\n{options}\n"] if options else []
    parts += [f"[[clip]]\npath = \"{BVH / c}\"\n" if "=" not in c else f"[[clip]]\n{c}\n" for c in clips]
    return "\n".join(parts)


def run(text: str, tmp_path, name="plan.toml"):
    p = tmp_path / name
    p.write_text(text)
    return choreograph(Plan.load(p))


BANDAI = ["bandai_kick_normal_001.bvh", "bandai_bow_musical_001.bvh", "bandai_kick_normal_001.bvh"]


@pytest.mark.corpus
def test_a_plan_becomes_one_continuous_motion(tmp_path):
    motion, report = run(plan_text(*BANDAI, options='window = "auto"'), tmp_path)
    data = report.to_json()
    assert len(data["segments"]) == 3 and len(data["transitions"]) == 2
    starts = [s["output_start_frame"] for s in data["segments"]]
    assert starts == sorted(starts) and starts[0] == 0
    for seam in data["transitions"]:
        assert seam["metrics"]["seam_jerk_ratio"] <= 1.0
        w0, w1 = seam["output_window"]
        assert 0 < w0 < w1 <= motion.n_frames
    # Every segment plays at least min_segment (1 s by default) outside the windows.
    windows = [s["output_window"] for s in data["transitions"]]
    assert windows[0][0] >= 30 and windows[1][0] - windows[0][1] >= 30
    assert np.isfinite(motion.rotations).all() and motion.n_frames == report.frames


@pytest.mark.corpus
@pytest.mark.parametrize("method", ["crossfade", "inertialize"])
def test_every_seam_of_a_bandai_piece_is_smooth(tmp_path, method):
    """kick -> bow -> walk_happy -> walk-turn-left: the walk_happy -> walk-turn-left seam
    of the cheapest transition was rough (1.07) with any window that fits; with several
    candidates offered, a smooth one is taken."""
    clips = ["bandai_kick_normal_001.bvh", "bandai_bow_musical_001.bvh", "bandai_walk_happy_001.bvh",
             "bandai_walk-turn-left_masculine_001.bvh"]
    _, report = run(plan_text(*clips, options=f'window = "auto"\nmethod = "{method}"'), tmp_path)
    ratios = [seam.metrics["seam_jerk_ratio"] for seam in report.seams]
    assert len(ratios) == 3 and max(ratios) <= 1.0


@pytest.mark.corpus
def test_fixed_in_and_out_times_are_where_the_seams_are(tmp_path):
    a = f'path = "{BVH / BANDAI[0]}"\nout = "8s"'
    b = f'path = "{BVH / BANDAI[1]}"\nin = "1.5s"'
    motion, report = run(plan_text(a, b, options='window = "0.3s"'), tmp_path)
    t = report.seams[0].candidate
    assert abs(t.seam_a - 240) <= 1 and abs(t.seam_b - 45) <= 1


@pytest.mark.corpus
def test_tempo_puts_every_seam_on_a_beat(tmp_path):
    motion, report = run(plan_text(*BANDAI, options="tempo = 100"), tmp_path)
    beat = 60.0 / 100 * motion.fps                         # frames a beat
    for seam in report.seams:
        w0, w1 = seam.window
        middle = w0 + (w1 - w0) // 2
        assert abs(middle / beat - round(middle / beat)) * beat <= 1.0


@pytest.mark.corpus
def test_plans_name_relative_paths_from_their_folder(tmp_path):
    (tmp_path / "sub").mkdir()
    rel = "../" * len((tmp_path / "sub").parts) + str(BVH / BANDAI[0]).lstrip("/")
    plan = Plan.parse(f'[[clip]]\npath = "{rel}"\n', tmp_path / "sub" / "p.toml")
    assert plan.clips[0].path.resolve() == (BVH / BANDAI[0]).resolve()


@pytest.mark.parametrize("text,message", [
    ("", "lists no clips"),
    ('[[clip]]\nfile = "x.bvh"\n', "unknown key"),
    ('[[clip]]\npath = "x.bvh"\nin = "soon"\n', "clip 1.in: expected a duration"),
    ('[[clip]]\npath = "x.bvh"\nin = "3s"\nout = "2s"\n', "must come after in"),
    ('[options]\ntempo = 0\n[[clip]]\npath = "x.bvh"\n', "options.tempo"),
    ('[options]\ntempo = "fast"\n[[clip]]\npath = "x.bvh"\n', "options.tempo"),
    ('[options]\nwindow = "-1s"\n[[clip]]\npath = "x.bvh"\n', "window"),
    ('[options]\nwindow = 0\n[[clip]]\npath = "x.bvh"\n', "window"),
    ('[options]\nmethod = "morph"\n[[clip]]\npath = "x.bvh"\n', "no synthesizer named 'morph'"),
    ('[options]\ndecay = "spring"\n[[clip]]\npath = "x.bvh"\n', "unknown key(s) decay for method crossfade"),
    ('[options]\nmethod = "inertialize"\ndecay = "spring"\n[[clip]]\npath = "x.bvh"\n', None),
    ('[song]\n[[clip]]\npath = "x.bvh"\n', "unknown table"),
    ('[[clip]]\npath = "x.bvh"\nin = 1e400\n', "out of range"),
    ('[[clip]\npath = "x.bvh"\n', "not valid TOML"),
])
def test_bad_plans_say_what_is_wrong(text, message, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    if message is None:
        assert Plan.load(p).synth_options == {"decay": "spring"}
        return
    with pytest.raises(MocaptermError) as err:
        Plan.load(p)
    assert message in str(err.value) and str(p) in str(err.value) and "\n" not in str(err.value)


def test_toml_syntax_errors_carry_the_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('[options]\nmethod = "crossfade"\nwindow = = 3\n')
    with pytest.raises(FormatError) as err:
        Plan.load(p)
    assert err.value.line == 3


@pytest.mark.corpus
def test_a_missing_clip_is_named(tmp_path):
    with pytest.raises(SynthesisError, match=r"clip 2: no such file .*nowhere\.bvh"):
        run(plan_text(BANDAI[0], f'path = "{tmp_path / "nowhere.bvh"}"'), tmp_path)


@pytest.mark.corpus
def test_mismatched_skeletons_name_the_joints(tmp_path):
    with pytest.raises(SynthesisError, match=r"different skeletons: joints differ: .*only in the first"):
        run(plan_text(BANDAI[0], "60_01_scaled.bvh"), tmp_path)


@pytest.mark.corpus
def test_impossible_options_are_refused(tmp_path):
    with pytest.raises(SynthesisError, match="no room for a transition"):
        run(plan_text(*BANDAI[:2], options='min_segment = "100s"'), tmp_path)
    late = f'path = "{BVH / BANDAI[1]}"\nin = "900s"'
    with pytest.raises(SynthesisError, match="past the clip's end"):
        run(plan_text(BANDAI[0], late), tmp_path)


@pytest.mark.corpus
def test_one_clip_plans_cut_the_clip(tmp_path):
    clip = f'path = "{BVH / BANDAI[0]}"\nin = "1s"\nout = "3s"'
    motion, report = run(plan_text(clip), tmp_path)
    assert motion.n_frames == 60 and report.seams == []


def plan_mutations(raw: str, rng: random.Random):
    n = len(raw)
    yield raw[: rng.randrange(n)]                                           # truncated
    pos = rng.randrange(n)
    yield raw[:pos] + "".join(chr(rng.randrange(1, 0x3000)) for _ in range(6)) + raw[pos:]
    yield raw.replace("100", "1e999")                                       # huge numbers
    yield raw.replace('"auto"', "nan")                                      # NaN
    yield raw.replace('"auto"', "inf")
    yield raw.replace("]", "", 1)                                           # deleted delimiters
    yield raw.replace('"', "", 1)
    yield raw.replace("=", "", 1)
    yield raw.replace("[[clip]]", "[clip]", 1)
    yield raw.replace("tempo = 100", "tempo = 99999999999999999999")
    yield raw.replace("tempo = 100", "tempo = -5")
    yield raw.replace('"0.3s"', '"999999999s"')
    b = bytearray(raw.encode())
    for _ in range(10):
        b[rng.randrange(len(b))] = rng.randrange(32, 127)
    yield b.decode("ascii", "replace")


@pytest.mark.corpus
def test_fuzzed_plans_raise_only_project_errors(tmp_path):
    raw = plan_text(BANDAI[0], f'path = "{BVH / BANDAI[1]}"\nin = "auto"\nout = "auto"',
                    options='method = "crossfade"\nwindow = "0.3s"\ntempo = 100')
    rng = random.Random(6)
    for k in range(4):
        for m, text in enumerate(plan_mutations(raw, rng)):
            p = tmp_path / f"m{k}_{m}.toml"
            p.write_text(text, encoding="utf-8")
            start = time.monotonic()
            try:
                plan = Plan.load(p)
                if m in (0, 1, 12):          # the parsable damage also runs (short clips)
                    choreograph(plan)
            except MocaptermError as exc:
                assert "\n" not in str(exc)
            assert time.monotonic() - start < 20
    p = tmp_path / "binary.toml"
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(FormatError, match="not UTF-8"):
        Plan.load(p)


def test_the_plan_in_the_docs_loads(tmp_path):
    import re
    from pathlib import Path
    doc = (Path(__file__).parent.parent / "docs" / "synthesis.md").read_text()
    plan = tmp_path / "piece.toml"
    plan.write_text(re.search(r"```toml\n(.*?)```", doc, re.S).group(1))
    loaded = Plan.load(plan)
    assert len(loaded.clips) == 3 and loaded.tempo == 120
    assert loaded.clips[2].read == {"asf": "skeletons/12.asf"}
