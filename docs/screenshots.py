"""Make the TUI screenshots of docs/tui.md (SVG, Textual's own screenshots).

    python docs/screenshots.py

Runs the app headless on a copy of sample_data/ (plus one broken file) with every installed
plugin, drives it with keys as a user would, and writes docs/images/tui-*.svg. The snapshot
tests (tests/test_tui_snapshots.py) are separate: they pin the plugin set so they never
change with what is installed.
"""

from __future__ import annotations

import asyncio
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
IMAGES = ROOT / "docs" / "images"

from mocapterm.tui.app import MocaptermApp  # noqa: E402
from tests.tui_helpers import make_archive  # noqa: E402


async def until(pilot, predicate, timeout: float = 20.0):
    for _ in range(int(timeout / 0.1)):
        if predicate():
            return
        await pilot.pause(0.1)


async def settle(app, pilot, seconds: float = 0.3):
    await pilot.pause(seconds)
    await app.workers.wait_for_complete()
    await pilot.pause(seconds)


async def shoot(archive: Path, name: str, size, steps):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=size) as pilot:
        await settle(app, pilot)
        await steps(app, pilot)
        await settle(app, pilot)
        app.save_screenshot(str(IMAGES / f"tui-{name}.svg"))
    print(f"docs/images/tui-{name}.svg")


def keys(*pressed):
    async def steps(app, pilot):
        await pilot.press(*pressed)
    return steps


async def playing(app, pilot):
    from mocapterm.render.widget import MotionView
    await pilot.press("down", "enter")
    await settle(app, pilot)
    view = app.screen.query_one(MotionView)
    await until(pilot, lambda: view.renders > 0)
    shown = view.renders
    view.action_seek(400)
    await until(pilot, lambda: view.renders > shown)


async def report(app, pilot):
    await pilot.press("down", "c")
    await pilot.pause(0.2)
    chooser = app.screen.query_one("#codecs")
    chooser.deselect_all()
    chooser.select("thesis")
    await pilot.press("g")
    await settle(app, pilot)
    app.screen.query_one("#results").focus()
    await settle(app, pilot, 1.0)


async def transition(app, pilot):
    await pilot.press("3", "f")
    await settle(app, pilot, 0.5)
    await pilot.press("p")
    await settle(app, pilot, 1.0)


async def main():
    IMAGES.mkdir(exist_ok=True)
    archive = make_archive(Path(tempfile.mkdtemp()))
    await shoot(archive, "library-80x24", (80, 24), keys("down"))
    await shoot(archive, "library_filtered-80x24", (80, 24), keys("slash", *"walk", "enter"))
    await shoot(archive, "library-120x40", (120, 40), keys("down"))
    await shoot(archive, "preview-120x40", (120, 40), playing)
    await shoot(archive, "compression-120x40", (120, 40), report)
    await shoot(archive, "transition-120x40", (120, 40), transition)
    await shoot(archive, "plugins-80x24", (80, 24), keys("4"))
    await shoot(archive, "help-80x24", (80, 24), keys("question_mark"))


if __name__ == "__main__":
    asyncio.run(main())
