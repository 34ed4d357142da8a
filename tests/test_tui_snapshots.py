"""Snapshots of every screen at 80x24 and 120x40 (fixed data, fixed mtimes, no clocks).

The plugin list is pinned to the built-ins of this project (an application context of
their own) so the pictures do not change as other plugins are installed. Update with
``pytest tests/test_tui_snapshots.py --snapshot-update`` and look at the SVGs.
"""

from __future__ import annotations

import pytest

from mocapterm.tui.app import MocaptermApp
from .tui_helpers import fixed_context, make_archive

SIZES = [(80, 24), (120, 40)]
SCREENS = {
    "library": ["down"],
    "library_filtered": ["slash", *"walk", "enter", "_"],
    "compression": ["2"],
    "transition": ["3"],
    "plugins": ["4"],
    "help": ["question_mark"],
}


@pytest.fixture
def app(tmp_path):
    return MocaptermApp(make_archive(tmp_path), scan_on_start=False, context=fixed_context())


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
@pytest.mark.parametrize("screen", list(SCREENS))
def test_screen_snapshot(snap_compare, app, screen, size):
    assert snap_compare(app, press=SCREENS[screen], terminal_size=size)
