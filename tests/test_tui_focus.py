"""After enter the player has the keys; the footer says esc gives them back to the list, the
help screen lists each key once, and a save never writes over a clip."""

from __future__ import annotations

import pytest
from textual.widgets._footer import FooterKey

from mocapterm.tui.app import MocaptermApp
from mocapterm.tui.keymap import key_map
from mocapterm.tui.widgets.clip_table import ClipTable
from .tui_helpers import make_archive, settle


@pytest.fixture
def archive(tmp_path):
    return make_archive(tmp_path)


def shown_keys(app) -> dict[str, str]:
    """description -> key of the footer keys shown whole."""
    width = app.size.width
    return {k.description: k.key for k in app.screen.query(FooterKey)
            if k.region.width and k.region.right <= width}


async def _player_focused(app, pilot):
    from mocapterm.render.widget import MotionView
    await pilot.press("end", "enter")            # the last clip: a walk that loads
    await settle(app, pilot, 0.3)
    view = app.screen.query_one(MotionView)
    for _ in range(100):
        if app.focused is view:
            break
        await pilot.pause(0.1)
    assert app.focused is view
    return view


@pytest.mark.asyncio
async def test_the_footer_says_esc_returns_to_the_list_while_the_player_has_the_keys(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot, 0.2)
        assert "List" not in shown_keys(app)          # on the list: esc clears the filter
        await _player_focused(app, pilot)
        for _ in range(50):
            await pilot.pause(0.1)
            if "List" in shown_keys(app):
                break
        assert shown_keys(app).get("List") == "escape"


@pytest.mark.asyncio
async def test_esc_gives_the_keys_back_to_the_list_and_keeps_the_filter(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("slash", *"walk", "enter")
        await settle(app, pilot, 0.4)
        table = app.screen.query_one(ClipTable)
        assert len(table.clips) == 1
        await _player_focused(app, pilot)
        await pilot.press("escape")
        assert app.focused is table
        assert app.screen.query_one("#filter").value == "walk" and len(table.clips) == 1
        await pilot.press("escape")                    # on the list: esc clears the filter
        await settle(app, pilot, 0.3)
        assert app.screen.query_one("#filter").value == "" and len(table.clips) > 1


@pytest.mark.asyncio
async def test_the_arrows_move_the_list_again_after_esc(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(80, 24)) as pilot:
        await settle(app, pilot, 0.2)
        await _player_focused(app, pilot)
        table = app.screen.query_one(ClipTable)
        first = table.current.id
        await pilot.press("up")                      # the player's: zoom, the list stays
        assert table.current.id == first
        await pilot.press("escape", "up")
        assert table.current.id != first


def test_the_help_lists_each_key_once():
    rows = [row for _, group in key_map() for row in group]
    orbit = [keys for keys, what in rows if what == "Orbit"]
    assert orbit == ["w / s / a / d"]
    for _, group in key_map():
        whats = [what for _, what in group]
        assert len(whats) == len(set(whats)), whats


@pytest.mark.asyncio
async def test_the_transition_save_never_writes_over_a_clip(archive, monkeypatch):
    from mocapterm.tui.screens import transition
    from .test_tui_screens import answer, with_fake_synthesis
    with_fake_synthesis(monkeypatch)
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("3")
        await pilot.pause(0.1)
        screen = app.screen
        clip_a = screen._clips[screen.query_one("#clip-a").value]
        source = app.session.file(clip_a)
        before = source.read_bytes()
        await pilot.press("g")
        await settle(app, pilot, 0.3)
        await pilot.press("p")
        await settle(app, pilot, 0.3)
        await answer(app, pilot, "e", clip_a.path)
        await pilot.pause(0.2)
        assert source.read_bytes() == before
        assert any("same file as the input" in str(n.message) for n in app._notifications)
