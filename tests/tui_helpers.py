"""Fixed data for the TUI tests and snapshots: the sample clips, a broken file, fixed mtimes."""

from __future__ import annotations

import io
import os
import shutil
from pathlib import Path

from rich.console import Console

from mocapterm.library import scan

FIXED_MTIME_NS = 1_700_000_000 * 10**9      # 2023-11-14 22:13 UTC: no clock in the snapshots
SAMPLE_DATA = Path(__file__).resolve().parents[1] / "sample_data"


def make_archive(parent: Path, name: str = "sample_data") -> Path:
    """A copy of sample_data/ plus one broken BVH, scanned, with fixed mtimes."""
    root = parent / name
    root.mkdir(parents=True)
    for f in sorted(SAMPLE_DATA.glob("*.bvh")):
        shutil.copyfile(f, root / f.name)
    (root / "broken_take.bvh").write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    for f in root.iterdir():
        os.utime(f, ns=(FIXED_MTIME_NS, FIXED_MTIME_NS))
    scan(root, workers=1)
    return root


def fixed_context(extra: tuple[str, ...] = ()):
    """An application context with this project's built-in plugins only (plus ``extra``
    module names), independent of what else is installed: pass it to MocaptermApp."""
    from mocapterm.plugins.manager import BUILTIN_PLUGINS
    from mocapterm.services import AppContext
    return AppContext(builtins=BUILTIN_PLUGINS + tuple(extra), entry_points=False)


def text_of(widget) -> str:
    """What a Static shows, as plain text (rich tables included)."""
    console = Console(width=200, file=io.StringIO(), record=True)
    console.print(widget.content)
    return console.export_text().rstrip("\n")


async def settle(app, pilot, seconds: float = 0.1):
    """Let timers fire and workers finish."""
    await pilot.pause(seconds)
    await app.workers.wait_for_complete()
    await pilot.pause()
