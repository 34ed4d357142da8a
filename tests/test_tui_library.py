"""Pilot tests of the Library screen: list, filter, select, preview, tags, notes, sort, rescan."""

from __future__ import annotations

import shutil

import pytest

from mocapterm.tui.app import MocaptermApp
from mocapterm.tui.screens.library import FILTER_DELAY, LibraryScreen
from mocapterm.tui.widgets.clip_table import ClipTable
from mocapterm.tui.widgets.skeleton_tree import SkeletonTree
from .tui_helpers import SAMPLE_DATA, make_archive, settle, text_of

pytestmark = pytest.mark.asyncio


@pytest.fixture
def archive(tmp_path):
    return make_archive(tmp_path)


def table(app) -> ClipTable:
    return app.screen.query_one(ClipTable)


def status(app) -> str:
    return text_of(app.screen.query_one("#status"))


async def test_library_lists_the_archive(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        assert isinstance(app.screen, LibraryScreen)
        assert [c.name for c in table(app).clips] == ["broken_take", "cmu_05_20_modern_dance", "xia_angry_walk"]
        assert status(app) == "3 clips"
        assert app.focused is table(app)


@pytest.mark.slow
async def test_filter_as_you_type_with_the_search_syntax(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("slash", *"walk")
        await pilot.pause(FILTER_DELAY + 0.2)
        assert [c.name for c in table(app).clips] == ["xia_angry_walk"]
        assert status(app) == "1 of 3 clips"
        await pilot.press("ctrl+u", *"has:error", "enter")
        await pilot.pause(0.1)
        assert [c.name for c in table(app).clips] == ["broken_take"]
        assert app.focused is table(app)
        await pilot.press("slash", "ctrl+u", *"fps:fast")
        await pilot.pause(FILTER_DELAY + 0.2)
        assert "expected a number" in status(app)        # shown, not raised
        await pilot.press("escape")
        await pilot.pause(0.1)
        assert len(table(app).clips) == 3


async def test_select_shows_details_and_loads_the_skeleton(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("down")
        await settle(app, pilot, 0.5)
        detail = text_of(app.screen.query_one("#detail-meta"))
        assert "cmu_05_20_modern_dance.bvh" in detail and "1096" in detail
        assert app.session._loaded == {}             # the Details tab needs no frames
        await pilot.press("v")                        # the Skeleton tab: the clip is read
        await settle(app, pilot, 0.5)
        assert app.screen.query_one("#side-tabs").active == "tab-skeleton"
        tree = app.screen.query_one(SkeletonTree)
        assert str(tree.root.label).startswith("31 joints")
        await pilot.press("up")
        await settle(app, pilot, 0.5)
        messages = text_of(app.screen.query_one("#detail-messages"))
        assert messages.startswith("error:")


async def test_enter_plays_the_clip_in_the_preview(archive):
    from mocapterm.render.widget import MotionView
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("end", "enter")
        await settle(app, pilot, 0.3)
        view = app.screen.query_one(MotionView)
        for _ in range(100):
            if view.renders:
                break
            await pilot.pause(0.1)
        assert view.renders > 0 and app.focused is view
        assert view.scene is not None
        await pilot.press("space")
        assert view.playing
        await pilot.pause(0.3)
        await pilot.press("space")
        assert not view.playing
        await pilot.press("home")              # a slow machine may have played to the end
        frame = view.frame
        await pilot.press("right", "right")
        assert frame == 0 and view.frame == 2
        await pilot.press("escape")                    # back to the table
        assert app.focused is table(app)


@pytest.mark.slow
async def test_edit_tags_and_note(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("end", "t", *"folk angry", "enter")
        await pilot.pause(0.1)
        clip = app.session.catalog.get("xia_angry_walk.bvh")
        assert clip.tags == ["angry", "folk"]
        await pilot.press("n", *"good take", "ctrl+s")
        await pilot.pause(0.1)
        assert app.session.catalog.get("xia_angry_walk.bvh").note == "good take"
        assert "folk" in text_of(app.screen.query_one("#detail-user"))
        await pilot.press("t", "ctrl+u", *"bad,tag!", "enter")   # commas split, '!' is fine
        await pilot.pause(0.1)
        assert app.session.catalog.get("xia_angry_walk.bvh").tags == ["bad", "tag!"]
        await pilot.press("t", "escape")
        await pilot.pause(0.1)
        assert isinstance(app.screen, LibraryScreen)


async def test_sort_and_marks(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("s")                       # next column: format (errors first)
        assert table(app).sort_column == "format"
        await pilot.press("s")                       # duration
        assert [c.name for c in table(app).clips] == ["xia_angry_walk", "cmu_05_20_modern_dance", "broken_take"]
        await pilot.press("S")                       # longest first, no duration still last
        assert [c.name for c in table(app).clips] == ["cmu_05_20_modern_dance", "xia_angry_walk", "broken_take"]
        await pilot.press("home", "space", "space")   # marks move the cursor on
        assert len(table(app).marked) == 2 and "2 marked" in status(app)
        await pilot.press("c")
        await pilot.pause(0.1)
        assert app.current_mode == "compression"
        assert {c.name for c in app.selection} == {"cmu_05_20_modern_dance", "xia_angry_walk"}


async def test_rescan_picks_up_new_files(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        shutil.copyfile(SAMPLE_DATA / "xia_angry_walk.bvh", archive / "copy_walk.bvh")
        await pilot.press("u")
        await settle(app, pilot, 0.3)
        assert len(table(app).clips) == 4 and status(app) == "4 clips"


async def test_a_clip_gone_from_disk_is_reported_not_raised(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        (archive / "xia_angry_walk.bvh").unlink()
        await pilot.press("end", "enter")
        await settle(app, pilot, 0.3)
        assert app.is_running
        assert any("no such file" in str(n.message) for n in app._notifications)


async def test_table_draws_only_visible_lines(tmp_path):
    """Opening 10,000 clips costs the lines on screen, not a line per clip."""
    from mocapterm.library.catalog import Clip
    clips = [Clip(i, f"c/{i:05d}.bvh", f"{i:05d}", "bvh", "skeleton", 100, 30.0, 3.3, 31)
             for i in range(10_000)]
    app = MocaptermApp(make_archive(tmp_path), scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        t = table(app)
        calls = []
        original = t.render_line
        t.render_line = lambda y: calls.append(y) or original(y)
        t.set_clips(clips)
        await pilot.pause(0.2)
        assert 0 < len(calls) <= 4 * t.size.height
        await pilot.press("end")
        await pilot.pause(0.1)
        assert t.current.name == "09999"


async def test_a_rescan_warns_of_a_folder_it_cannot_list(archive, monkeypatch):
    import os
    from mocapterm.library import scanner
    (archive / "private").mkdir()
    shutil.copyfile(SAMPLE_DATA / "xia_angry_walk.bvh", archive / "private" / "walk.bvh")
    real_scandir = os.scandir

    def scandir(path):
        if os.path.basename(path) == "private":
            raise PermissionError(13, "Permission denied", path)
        return real_scandir(path)

    monkeypatch.setattr(scanner.os, "scandir", scandir)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("u")
        await settle(app, pilot, 0.3)
        messages = [str(n.message) for n in app._notifications]
        assert any("could not list" in m and m.count("private") == 1 and "kept" in m for m in messages), messages
