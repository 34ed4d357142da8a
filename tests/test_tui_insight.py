"""The Library screen's insight: the detail pane lists a clip's QA flags and plots them
over time; `f` lists the similar clips and enter opens one."""

from __future__ import annotations

import shutil

import pytest

from mocapterm.library import scan
from mocapterm.tui.app import MocaptermApp
from mocapterm.tui.screens.similar import SimilarDialog
from mocapterm.tui.widgets.clip_table import ClipTable
from mocapterm.tui.widgets.qa_chart import QAChart, timeline_text

from .tui_helpers import text_of


@pytest.fixture
def archive(tmp_path, corpus):
    root = tmp_path / "archive"
    root.mkdir()
    for rel in ("bvh/05_20-daz.bvh", "bvh/05_20-mb.bvh", "bvh/bandai_walk_happy_001.bvh"):
        shutil.copyfile(corpus / rel, root / rel.split("/")[1])
    scan(root, workers=1, validate=True)
    return root


async def _on(pilot, app, name: str):
    table = app.screen.query_one(ClipTable)
    for _ in range(len(table.clips)):
        if table.current is not None and table.current.path == name:
            return
        await pilot.press("down")
    raise AssertionError(f"{name} is not in the table")


@pytest.mark.asyncio
async def test_the_detail_pane_plots_the_flags(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.pause(0.2)
        await _on(pilot, app, "05_20-mb.bvh")
        await pilot.pause(0.2)
        shown = text_of(app.screen.query_one(QAChart))
        assert "tpose" in shown and "pop" in shown and "LeftUpLeg" in shown
        assert "█" in shown                       # the timeline marks where the flags are


def test_the_timeline_marks_the_flagged_frames():
    qa = {"kinds": ["pop"], "gaps": None,
          "flags": [{"kind": "pop", "joint": "LeftKnee", "start": 50, "end": 60, "detail": {}}]}
    text = timeline_text(qa, 100, width=30).plain.splitlines()
    row = next(line for line in text if line.startswith("pop "))
    cells = row.split(" ")[1]
    assert cells.index("█") == len(cells) // 2 and cells.count("█") >= 1
    assert "not read yet" in timeline_text(None, 100).plain


@pytest.mark.asyncio
async def test_f_lists_similar_clips_and_enter_opens_one(archive):
    app = MocaptermApp(archive, scan_on_start=False)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.pause(0.2)
        await _on(pilot, app, "05_20-daz.bvh")
        await pilot.press("f")
        for _ in range(100):
            await pilot.pause(0.1)
            if isinstance(app.screen, SimilarDialog):
                break
        assert isinstance(app.screen, SimilarDialog)
        assert app.screen.matches[0].path == "05_20-mb.bvh"     # the same take, other skeleton
        await pilot.press("enter")
        await pilot.pause(0.3)
        assert app.screen.query_one(ClipTable).current.path == "05_20-mb.bvh"
