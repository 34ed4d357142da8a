"""Keys at 80 columns: the footer shows the essential ones whole (the rest are in the help
screen and the command palette), no screen key is shadowed by the preview player it holds,
and a report uses the cores."""

from __future__ import annotations

import pytest
from textual.widgets._footer import FooterKey

from mocapterm.tui.app import MocaptermApp
from mocapterm.tui.integrations import Missing, motion_view_class, report_jobs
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
    view = motion_view_class()
    if isinstance(view, Missing):
        pytest.skip("the preview plugin is not installed")
    player = {k.strip() for b in view.BINDINGS for k in b.key.split(",")}
    own = {k.strip() for b in screen.BINDINGS for k in b.key.split(",")}
    assert not (player & own - {"escape"})


@pytest.mark.asyncio
async def test_run_report_works_with_the_preview_focused(archive, monkeypatch):
    if isinstance(motion_view_class(), Missing):
        pytest.skip("the preview plugin is not installed")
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
async def test_a_report_runs_on_the_cores(archive, monkeypatch):
    calls = []

    def runner(paths, codecs, params, progress=None, cancel=None, jobs=1):
        calls.append(jobs)
        rows = []
        for i, path in enumerate(paths):
            rows += fake_report([path], codecs, params)
            progress(i + 1, len(paths))
        return rows

    with_codecs(monkeypatch, runner)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("2", "l", "g")       # the whole library
        await settle(app, pilot, 0.3)
        assert calls == [report_jobs(runner, len(app.screen.rows))["jobs"]]
        assert calls[0] >= 1 and "results" in text_of(app.screen.query_one("#comp-state"))


def test_report_jobs():
    import os
    cores = len(os.sched_getaffinity(0))
    assert report_jobs(lambda paths, codecs, params, jobs=1: None, 100) == {"jobs": cores}
    assert report_jobs(lambda paths, codecs, params, jobs=1: None, 1) == {"jobs": 1}
    assert report_jobs(lambda paths, codecs, params, progress=None: None, 100) == {}


@pytest.mark.asyncio
async def test_quitting_mid_report_cancels_it(archive, monkeypatch):
    """A report's process pool would hold the exit until its clips are measured."""
    import threading
    seen: list[threading.Event] = []

    def runner(paths, codecs, params, progress=None, cancel=None, jobs=1):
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
