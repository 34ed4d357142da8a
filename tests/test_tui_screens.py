"""Pilot tests of the Compression, Transition, Plugins and Help screens and the palette.

Until the codecs and synthesis plugins land, their screens are driven through stand-ins
with the documented call shapes (run_report(paths, codecs, params, progress=, cancel=),
find_transitions(a, b, n, window_s), make_transition(a, b, candidate)) over real clips;
the "needs the X plugin" state is tested as it is shown.
"""

from __future__ import annotations

import csv
import json
import threading
from types import SimpleNamespace

import numpy as np
import pytest

from mocapterm import io
from mocapterm.core.motion import Motion
from mocapterm.tui.app import MocaptermApp
from mocapterm.tui.screens import compression, transition
from mocapterm.tui.screens.help import HelpScreen
from .tui_helpers import fixed_context, make_archive, settle, text_of

pytestmark = pytest.mark.asyncio


@pytest.fixture
def archive(tmp_path):
    return make_archive(tmp_path)


async def answer(app, pilot, key: str, text: str) -> None:
    """Open a prompt with ``key`` and answer it (the typing itself is tested elsewhere)."""
    await pilot.press(key)
    await pilot.pause(0.05)
    app.screen.query_one("#dialog-field").value = text
    await pilot.press("enter")
    await pilot.pause(0.1)


class FakeRow:
    """The codecs plugin's ReportRow as the screen reads it (to_json keys)."""

    def __init__(self, **data):
        self.data = data
        self.__dict__.update(data)

    def to_json(self):
        return dict(self.data)


def fake_report(paths, codecs, params, progress=None, cancel=None):
    """run_report's call shape; numbers measured on the real files (float32 frames / 8)."""
    rows = []
    total = len(paths) * len(codecs)
    for path in paths:
        motion = io.load(path)
        for codec in codecs:
            scale = float(params[codec].get("scale", 1))
            rows.append(FakeRow(path=path, codec=codec, ratio_acl=8.0, bits_per_joint_sample=4.0,
                                max_error_cm=1.0 * scale, p99_error_cm=0.9 * scale, error=None,
                                joints=motion.skeleton.n_joints))
            if progress:
                progress(len(rows), total, rows[-1])
    return rows


def fake_roundtrip(motion, codec_name, params):
    errors = np.linspace(0.1, 1.0, motion.skeleton.n_joints) * float(params.get("scale", 1))
    return motion, errors


FAKE_WRITERS = {".md": lambda rows: "| clip | codec |\n" + "".join(
                    f"| {r.data['path']} | {r.data['codec']} |\n" for r in rows),
                ".json": lambda rows: json.dumps([r.to_json() for r in rows]),
                ".csv": lambda rows: "codec\n" + "".join(r.data["codec"] + "\n" for r in rows)}


def with_codecs(monkeypatch, runner=fake_report):
    """Two fake codecs that take ``scale``, a fake report runner (called with the app's
    context), round trip and export writers."""
    codec = lambda name: SimpleNamespace(name=name, parameters={"scale": None},  # noqa: E731
                                         resolve=lambda params: params)
    monkeypatch.setattr(compression, "installed_codecs", lambda ctx: [codec("thesis"), codec("vbr")])
    monkeypatch.setattr(compression, "run_report", lambda ctx, *args, **kwargs: runner(*args, **kwargs))
    monkeypatch.setattr(compression, "roundtrip", fake_roundtrip)
    monkeypatch.setattr(compression, "EXPORTERS", FAKE_WRITERS)


async def test_report_runs_and_exports(archive, monkeypatch):
    with_codecs(monkeypatch)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("end", "space", "c")
        await pilot.pause(0.1)
        screen = app.screen
        screen.query_one("#params").value = "scale=2"
        await pilot.press("g")
        await settle(app, pilot, 0.2)
        assert [(r["clip"].rsplit("/", 1)[-1], r["codec"]) for r in screen.rows] == [("xia_angry_walk.bvh", "thesis")]
        row = screen.rows[0]
        assert row["max_error"] == pytest.approx(2.0)          # the parameter reached the codec
        table = screen.query_one("#results")
        assert table.row_count == 1
        screen.query_one("#results").focus()                   # row 0 compared
        await settle(app, pilot, 0.2)
        chart = text_of(screen.query_one("#joint-chart"))
        assert "Hips" in chart and "2 cm" in chart
        assert app.session.catalog.get("xia_angry_walk.bvh").ratio == pytest.approx(8.0)
        await pilot.press("e", "ctrl+u", *"report.md", "enter")
        for name in ("report.csv", "report.json"):
            await answer(app, pilot, "e", name)
        assert "thesis" in (archive / "report.md").read_text()
        assert list(csv.DictReader((archive / "report.csv").open()))[0]["codec"] == "thesis"
        assert json.loads((archive / "report.json").read_text())[0]["ratio_acl"] == pytest.approx(8.0)
        written = []
        monkeypatch.setattr(compression, "write_container", lambda *args: written.append(args))
        screen.query_one("#write-mcz").value = True
        await pilot.press("g")
        await settle(app, pilot, 0.2)
        assert [(w[0].name, w[2], w[3]) for w in written] == [("xia_angry_walk.thesis.mcz", "thesis", {"scale": "2"})]
        assert "1 .mcz files written" in text_of(screen.query_one("#comp-state"))
        await answer(app, pilot, "e", "report.txt")                  # refused, shown
        await pilot.pause(0.1)
        assert app.is_running and not (archive / "report.txt").exists()


async def test_report_over_the_whole_library_can_be_cancelled(archive, monkeypatch):
    started = threading.Event()

    def slow(paths, codecs, params, progress=None, cancel=None):
        started.set()
        done = []
        for path in paths:
            if cancel.wait(5):
                break
            done += fake_report([path], codecs, params)
        return done

    with_codecs(monkeypatch, slow)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("2", "l", "g")     # whole library, run
        await pilot.pause(0.1)
        assert started.wait(5)
        await pilot.press("g")                        # a second run is refused while one runs
        await pilot.press("escape")
        await settle(app, pilot, 0.2)
        assert "cancelled" in text_of(app.screen.query_one("#comp-state"))
        assert app.screen.rows == []


def fake_find(a, b, n, window_s):
    """Candidates from real pose distances (root-relative rotations), best first."""
    ra = a.rotations[:, 1:].reshape(a.n_frames, -1)
    rb = b.rotations[:, 1:].reshape(b.n_frames, -1)
    cost = np.abs(ra[:, None, :] - rb[None, :, :]).sum(-1)
    best = np.argsort(cost, axis=None)[:n]
    return [SimpleNamespace(frame_a=int(i), frame_b=int(j), window=None, cost=float(cost.flat[k]))
            for k, (i, j) in zip(best, zip(*np.unravel_index(best, cost.shape)))]


def fake_make(a, b, candidate, method="crossfade"):
    i, j = candidate.frame_a, candidate.frame_b
    take = lambda m, s: Motion(m.skeleton, m.fps, m.rotations[s], m.translations[s], m.channels)  # noqa: E731
    joined = Motion(a.skeleton, a.fps, np.concatenate([take(a, slice(0, i + 1)).rotations, take(b, slice(j, None)).rotations]),
                    np.concatenate([a.translations[:i + 1], b.translations[j:]]), a.channels)
    return joined, SimpleNamespace(window=(i, i + 1), metrics={"seam_jerk_ratio": 1.25, "method": method})


def with_fake_synthesis(monkeypatch):
    monkeypatch.setattr(transition, "find_transitions", fake_find)
    monkeypatch.setattr(transition, "make_transition", fake_make)


async def test_transition_finds_previews_and_saves(archive, monkeypatch):
    with_fake_synthesis(monkeypatch)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("3")
        await pilot.pause(0.1)
        screen = app.screen
        a = screen.query_one("#clip-a").value
        b = screen.query_one("#clip-b").value
        assert a != b and {screen._clips[a].name, screen._clips[b].name} == {"cmu_05_20_modern_dance", "xia_angry_walk"}
        assert "broken_take" not in {c.name for c in screen._clips.values()}     # only readable skeletons
        await pilot.press("g")
        await settle(app, pilot, 0.3)
        assert screen.query_one("#candidates").row_count == 5
        await pilot.press("p")
        await settle(app, pilot, 0.3)
        assert screen.result is not None and screen.result.n_frames > 1
        assert "seam jerk ratio 1.25" in text_of(screen.query_one("#trans-state"))
        await answer(app, pilot, "e", "seam.bvh")
        await pilot.pause(0.2)
        saved = io.load(archive / "seam.bvh")
        assert saved.n_frames == screen.result.n_frames


async def test_plugins_screen_lists_plugins_and_failures(archive):
    app = MocaptermApp(archive, scan_on_start=False, context=fixed_context(("mocapterm.no_such_plugin",)))
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("4")
        await pilot.pause(0.1)
        listing = text_of(app.screen.query_one("#plugins-table"))
        assert "mocapterm.formats.bvh" in listing and "formats: bvh" in listing
        problems = text_of(app.screen.query_one("#plugins-problems"))
        assert "failed mocapterm.no_such_plugin (import)" in problems


async def test_help_lists_every_binding(archive):
    from mocapterm.tui.keymap import key_map
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("question_mark")
        await pilot.pause(0.1)
        assert isinstance(app.screen, HelpScreen)
        shown = text_of(app.screen.query_one("#help Static:last-of-type"))
        for where, rows in key_map():
            for keys, what in rows:
                assert what in shown
        await pilot.press("escape")
        assert not isinstance(app.screen, HelpScreen)


async def test_command_palette_reaches_the_screens(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("ctrl+p")
        await pilot.pause(0.2)
        await pilot.press(*"Go to Plugins")
        await pilot.pause(0.5)
        await pilot.press("enter")
        await pilot.pause(0.3)
        assert app.current_mode == "plugins"


async def test_report_with_the_installed_codecs(archive):
    """The real codecs plugin: thesis on a sample clip, exports by its writers, an .mcz."""
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("end", "space", "c")
        await pilot.pause(0.1)
        screen = app.screen
        chooser = screen.query_one("#codecs")
        chooser.deselect_all()
        chooser.select("thesis")
        screen.query_one("#params").value = "chunk_keys=128"
        screen.query_one("#write-mcz").value = True
        await pilot.press("g")
        await settle(app, pilot, 0.3)
        [row] = screen.rows
        assert row["codec"] == "thesis" and row["error"] is None and row["ratio"] > 2
        assert 0 < row["max_error"] < 5                      # cm, ACL's virtual-vertex error
        await settle(app, pilot, 0.3)                          # the decoded clip for the chart
        assert "cm" in text_of(screen.query_one("#joint-chart"))
        decoded = screen.query_one("#preview-decoded").view
        assert decoded.scene is not None and decoded.colors.shape == (31, 3)   # joints by error
        assert screen.query_one("#preview-original").view.colors is None
        mcz = archive / "xia_angry_walk.thesis.mcz"
        assert io.load(mcz).n_frames == io.load(archive / "xia_angry_walk.bvh").n_frames
        await answer(app, pilot, "e", "real.csv")
        await pilot.pause(0.2)
        first = next(csv.DictReader((archive / "real.csv").open()))
        assert first["codec"] == "thesis" and float(first["ratio_acl"]) == pytest.approx(row["ratio"])
        assert app.session.catalog.get("xia_angry_walk.bvh").ratio == pytest.approx(row["ratio"])
        screen.query_one("#params").value = "no_such=1"
        await pilot.press("g")
        await pilot.pause(0.1)
        assert "no codec of thesis takes no_such" in text_of(screen.query_one("#comp-state"))


async def test_transition_with_the_installed_synthesis(archive):
    """The real synthesis plugin: candidates between the two samples (one CMU skeleton),
    the seam played from just before the transition, the result saved and read back."""
    from mocapterm.render.widget import MotionView
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("3")
        await pilot.pause(0.2)
        screen = app.screen
        assert screen.query_one("#method").value == "crossfade"
        await pilot.press("g")
        await settle(app, pilot, 0.3)
        assert screen.query_one("#candidates").row_count == 5
        costs = [c.cost for c in screen.candidates]
        assert costs == sorted(costs) and costs[0] > 0
        await pilot.press("p")
        await settle(app, pilot, 0.5)
        assert screen.result is not None
        assert "seam jerk ratio" in text_of(screen.query_one("#trans-state"))
        view = screen.query_one(MotionView)
        assert 0 < view.frame <= screen.candidates[0].frame_a
        await answer(app, pilot, "e", "joined.bvh")
        assert io.load(archive / "joined.bvh").n_frames == screen.result.n_frames
