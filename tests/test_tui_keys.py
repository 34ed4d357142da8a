"""Keys at 80 columns: the footer shows the essential ones whole (the rest are in the help
screen and the command palette), no screen key is shadowed by the preview player it holds,
and a report uses the cores."""

from __future__ import annotations

import pytest
from textual.widgets._footer import FooterKey

from mocapterm.tui.app import MocaptermApp
from mocapterm.render.widget import MotionView
from mocapterm.tui.screens import compression, transition
from .test_tui_screens import fake_report, with_codecs
from .tui_helpers import make_archive, settle, text_of

ESSENTIAL = {"library": {"Filter", "Preview", "Mark", "Compress", "Help", "Quit"},
             "compression": {"Run report", "Cancel run", "Export", "Help", "Quit"},
             "transition": {"Find transitions", "Preview seam", "Save result", "Help", "Quit"},
             "plugins": {"Reload list", "Help", "Quit"}}


@pytest.fixture
def archive(tmp_path):
    return make_archive(tmp_path)


def footer_keys(app) -> dict[str, object]:
    """description -> region of the footer keys shown whole on the screen."""
    width = app.size.width
    return {k.description: k.region for k in app.screen.query(FooterKey)
            if k.region.width and k.region.right <= width}


@pytest.mark.asyncio
async def test_the_essential_keys_fit_80_columns(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        for key, mode in (("1", "library"), ("2", "compression"), ("3", "transition"), ("4", "plugins")):
            await pilot.press(key)
            for _ in range(50):                 # a loaded machine lays the footer out late
                await pilot.pause(0.1)
                shown = footer_keys(app)
                if app.current_mode == mode and ESSENTIAL[mode] <= set(shown):
                    break
            assert ESSENTIAL[mode] <= set(shown), (mode, sorted(shown))
            palette = shown.get("Palette")      # docked on the right: over a key's trailing pad only
            assert palette is None or all(r.right - 1 <= palette.x for d, r in shown.items() if d != "Palette")


@pytest.mark.asyncio
async def test_hidden_keys_are_in_the_palette(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause(0.2)
        titles = {c.title for c in app.get_system_commands(app.screen)}
        # the screen's hidden keys, the focused table's, and the modes
        assert {"Edit the note", "Rescan the archive", "Sort by the next column",
                "Reverse the sort", "Go to Compression"} <= titles


@pytest.mark.parametrize("screen", [compression.CompressionScreen, transition.TransitionScreen])
def test_no_screen_key_is_shadowed_by_the_player(screen):
    """A focused widget's key wins: the player's keys must not be the screen's own there."""
    player = {k.strip() for b in MotionView.BINDINGS for k in b.key.split(",")}
    own = {k.strip() for b in screen.BINDINGS for k in b.key.split(",")}
    assert not (player & own - {"escape"})


@pytest.mark.asyncio
async def test_run_report_works_with_the_preview_focused(archive, monkeypatch):
    with_codecs(monkeypatch)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("end", "space", "c")
        await pilot.pause(0.2)
        app.screen.query_one("#preview-original").view.focus()
        await pilot.press("g")
        await settle(app, pilot, 0.2)
        assert len(app.screen.rows) == 1


@pytest.mark.asyncio
async def test_a_report_runs_on_the_apps_job_runner(archive, monkeypatch):
    """The screen hands the report to the app's context, whose runner uses every core."""
    calls = []

    def runner(ctx, paths, codecs, params, progress=None, cancel=None):
        calls.append(ctx)
        rows = []
        for i, path in enumerate(paths):
            rows += fake_report([path], codecs, params)
            progress(i + 1, len(paths))
        return rows

    with_codecs(monkeypatch)
    monkeypatch.setattr(compression, "run_report", runner)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("2", "l", "g")       # the whole library
        await settle(app, pilot, 0.3)
        assert calls == [app.context] and app.context.runner.jobs is None    # one a core
        assert "results" in text_of(app.screen.query_one("#comp-state"))


@pytest.mark.asyncio
async def test_quitting_mid_report_cancels_it(archive, monkeypatch):
    """A report's process pool would hold the exit until its clips are measured."""
    import threading
    seen: list[threading.Event] = []

    def runner(paths, codecs, params, progress=None, cancel=None):
        seen.append(cancel)
        cancel.wait(10)
        return []

    with_codecs(monkeypatch, runner)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("2", "l", "g")
        await pilot.pause(0.2)
        assert seen and not seen[0].is_set()
        await pilot.press("q")
    assert seen[0].is_set()
