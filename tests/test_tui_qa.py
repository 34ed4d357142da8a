"""Defects found using the TUI as an archivist would (80x24, keys only), each kept fixed."""

from __future__ import annotations

import pytest

from mocapterm.tui.app import MocaptermApp
from mocapterm.tui.widgets.error_chart import chart_text
from .test_tui_screens import with_codecs
from .tui_helpers import make_archive, settle, text_of

@pytest.fixture
def archive(tmp_path):
    return make_archive(tmp_path)


@pytest.mark.asyncio
async def test_a_long_state_message_is_shown_whole_at_80x24(archive, monkeypatch):
    with_codecs(monkeypatch)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("2", "g")                 # nothing chosen: a long message
        await pilot.pause(0.1)
        state = app.screen.query_one("#comp-state")
        message = text_of(state)
        assert "skeleton clip" in message
        assert state.content_size.width * state.content_size.height >= len(message)


@pytest.mark.parametrize("width", [12, 14, 16])
def test_chart_lines_fit_a_narrow_pane(width):
    errors = {"RightHandIndex1": 2.6e-5, "Hips": 1e-6}
    lines = chart_text(errors, " cm", width).plain.splitlines()
    assert all(len(line) <= width for line in lines)
    assert lines[0].startswith("Rig") and "2.6e-05" in lines[0]


@pytest.mark.asyncio
async def test_results_message_survives_leaving_the_screen(archive, monkeypatch):
    with_codecs(monkeypatch)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("end", "c", "g")
        await settle(app, pilot, 0.2)
        assert "1 result " in text_of(app.screen.query_one("#comp-state")) + " "
        await pilot.press("1", "2")
        await pilot.pause(0.1)
        state = text_of(app.screen.query_one("#comp-state"))
        assert "1 result" in state and "e exports" in state


def detail(app) -> str:
    return text_of(app.screen.query_one("#detail-meta"))


@pytest.mark.asyncio
async def test_the_detail_pane_follows_a_filter_that_changes_the_first_clip(archive):
    from mocapterm.tui.screens.library import FILTER_DELAY
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        assert "broken_take.bvh" in detail(app)                # the cursor on the first row
        await pilot.press("slash", *"walk", "enter")
        await pilot.pause(FILTER_DELAY + 0.1)
        assert "xia_angry_walk.bvh" in detail(app)             # the first row is another clip


@pytest.mark.asyncio
async def test_the_detail_pane_fills_in_when_the_first_scan_reads_the_clip(tmp_path):
    from .tui_helpers import SAMPLE_DATA
    import shutil
    root = tmp_path / "fresh"
    root.mkdir()
    shutil.copyfile(SAMPLE_DATA / "xia_angry_walk.bvh", root / "xia_angry_walk.bvh")
    app = MocaptermApp(root)                                   # never scanned
    async with app.run_test(size=(80, 24)) as pilot:
        for _ in range(50):
            await settle(app, pilot, 0.1)
            if app.screen.query_one("#scan-bar").display is False:
                break
        assert "frames" in detail(app) and "140" in detail(app)
        assert app.screen.query_one("#detail-meta").size.height > 5     # shown, not cut to a line


@pytest.mark.asyncio
async def test_enter_in_the_parameters_runs_the_report(archive, monkeypatch):
    with_codecs(monkeypatch)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("end", "c")
        await pilot.pause(0.1)
        app.screen.query_one("#params").focus()
        await pilot.press(*"scale=2", "enter")                 # g would type into the field
        await settle(app, pilot, 0.2)
        assert [r["max_error"] for r in app.screen.rows] == [2.0]


def with_transitions(monkeypatch):
    from mocapterm.tui.screens import transition
    from .test_tui_screens import with_fake_synthesis
    with_fake_synthesis(monkeypatch)


@pytest.mark.asyncio
async def test_enter_in_a_number_field_finds_transitions(archive, monkeypatch):
    with_transitions(monkeypatch)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("3")
        await pilot.pause(0.1)
        app.screen.query_one("#count").focus()
        await pilot.press("ctrl+u", "3", "enter")
        await settle(app, pilot, 0.3)
        assert app.screen.query_one("#candidates").row_count == 3


@pytest.mark.asyncio
async def test_the_chosen_pair_and_its_candidates_survive_leaving_the_screen(archive, monkeypatch):
    with_transitions(monkeypatch)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("3")
        await pilot.pause(0.1)
        screen = app.screen
        pair = screen._pair()
        screen.query_one("#clip-a").value, screen.query_one("#clip-b").value = pair[1].id, pair[0].id
        await pilot.pause(0.1)
        await pilot.press("g")
        await settle(app, pilot, 0.3)
        before = text_of(screen.query_one("#trans-state"))
        assert "candidates" in before
        await pilot.press("1", "3")
        await pilot.pause(0.1)
        assert [c.id for c in screen._pair()] == [pair[1].id, pair[0].id]
        assert text_of(screen.query_one("#trans-state")) == before


@pytest.mark.asyncio
async def test_a_long_list_has_no_horizontal_scrollbar(tmp_path):
    import shutil
    from mocapterm.library import scan
    from .tui_helpers import SAMPLE_DATA
    root = tmp_path / "many"
    root.mkdir()
    for i in range(30):                                         # more clips than lines
        shutil.copyfile(SAMPLE_DATA / "xia_angry_walk.bvh", root / f"take_{i:02}.bvh")
    scan(root, workers=1)
    app = MocaptermApp(root, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        table = app.screen.query_one("#clips")
        assert table.show_vertical_scrollbar and not table.show_horizontal_scrollbar


async def answer(app, pilot, key: str, text: str) -> None:
    await pilot.press(key)
    await pilot.pause(0.05)
    app.screen.query_one("#dialog-field").value = text
    await pilot.press("enter")
    await pilot.pause(0.1)


def notices(app) -> str:
    return " ".join(str(n.message) for n in app._notifications)


UNWRITABLE = "/proc/mocapterm-qa"     # a folder no one can create files in (a read-only archive)


@pytest.mark.asyncio
async def test_exporting_into_a_folder_that_cannot_be_written_is_shown(archive, monkeypatch):
    with_codecs(monkeypatch)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("end", "c", "g")
        await settle(app, pilot, 0.2)
        await answer(app, pilot, "e", f"{UNWRITABLE}.md")
        assert app.is_running and "cannot write" in notices(app)


@pytest.mark.asyncio
async def test_saving_a_transition_where_it_cannot_be_written_is_shown(archive, monkeypatch):
    with_transitions(monkeypatch)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("3", "g")
        await settle(app, pilot, 0.3)
        await pilot.press("p")
        await settle(app, pilot, 0.3)
        await answer(app, pilot, "e", f"{UNWRITABLE}.bvh")
        assert app.is_running and "cannot write" in notices(app)


@pytest.mark.asyncio
async def test_mcz_files_that_cannot_be_written_keep_the_results(archive, monkeypatch):
    from mocapterm.tui.screens import compression
    with_codecs(monkeypatch)

    def refuse(path, *args):
        raise PermissionError(13, "Permission denied", str(path))
    monkeypatch.setattr(compression, "write_container", refuse)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("end", "c")
        await pilot.pause(0.1)
        app.screen.query_one("#write-mcz").value = True
        await pilot.press("g")
        await settle(app, pilot, 0.2)
        state = text_of(app.screen.query_one("#comp-state"))
        assert len(app.screen.rows) == 1 and "cannot write" in state and "Permission denied" in state


@pytest.mark.asyncio
@pytest.mark.parametrize("screen_key, field, after", [("2", "#params", "#codecs"),
                                                      ("3", "#count", "#clip-a")])
async def test_esc_leaves_a_text_field_so_the_screen_keys_work_again(archive, monkeypatch,
                                                                    screen_key, field, after):
    with_codecs(monkeypatch)
    with_transitions(monkeypatch)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press(screen_key)
        await pilot.pause(0.1)
        app.screen.query_one(field).focus()
        await pilot.press("escape")
        await pilot.pause(0.05)
        assert app.focused is app.screen.query_one(after)
        await pilot.press("1")                                  # a screen key again, not typed
        await pilot.pause(0.1)
        assert app.current_mode == "library"


@pytest.mark.asyncio
async def test_help_and_quit_stay_in_the_footer_while_the_player_has_the_keys(archive):
    from .test_tui_keys import footer_keys
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("end", "enter")                      # plays it: the player has the keys
        for _ in range(30):
            await settle(app, pilot, 0.1)
            if "Play/pause" in {k.description for k in app.screen.query("FooterKey")}:
                break
        await pilot.pause(0.2)
        shown = footer_keys(app)
        assert {"Play/pause", "Help", "Quit"} <= set(shown)
        palette = shown.get("Palette")                          # docked over the right end
        assert palette is None or all(shown[d].right - 1 <= palette.x for d in ("Help", "Quit"))
        app.screen.query_one("#clips").focus()                 # the table again: the hint is back
        await pilot.pause(0.2)
        assert app.screen.query_one("Footer").show_command_palette


@pytest.mark.asyncio
async def test_an_archive_of_one_clip_says_1_clip(tmp_path):
    import shutil
    from mocapterm.library import scan
    from .tui_helpers import SAMPLE_DATA
    root = tmp_path / "one"
    root.mkdir()
    shutil.copyfile(SAMPLE_DATA / "xia_angry_walk.bvh", root / "take.bvh")
    scan(root, workers=1)
    app = MocaptermApp(root, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot)
        assert text_of(app.screen.query_one("#status")) == "1 clip"


@pytest.mark.asyncio
async def test_a_clip_gone_from_disk_is_reported_once(archive):
    from mocapterm.tui.screens.library import LOAD_DELAY
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        (archive / "xia_angry_walk.bvh").unlink()               # after the scan catalogued it
        await pilot.press("v")                                  # Skeleton: frames read on rest
        await pilot.press("end")
        await pilot.pause(LOAD_DELAY / 2)
        await pilot.press("enter")                              # and read again to play it
        await settle(app, pilot, LOAD_DELAY + 0.3)
        assert notices(app).count("no such file") == 1
