"""The TUI's small pieces: bars, the error chart's fit, the clip table's column layout."""

from __future__ import annotations

import numpy as np
import pytest

from mocapterm.codecs.params import parse_params, split_items
from mocapterm.tui.screens.compression import error_colors
from mocapterm.tui.widgets.clip_table import COLUMNS, fit, layout
from mocapterm.tui.widgets.error_chart import bar, chart_text
from mocapterm.errors import UsageError


def test_bars_fill_in_eighths():
    assert bar(1.0, 1.0, 4) == "████"
    assert bar(0.5, 1.0, 4) == "██"
    assert bar(1 / 8, 1.0, 4) == "▌" and bar(1 / 16, 1.0, 4) == "▎"
    assert bar(0.0, 1.0, 4) == "" and bar(1.0, 0.0, 4) == ""


@pytest.mark.parametrize("width", [17, 30, 80])
def test_chart_lines_fit_the_width_worst_first(width):
    errors = {"RightHandIndex1": 2.3e-5, "Hips": 1e-6, "LeftFoot": 1.2e-5}
    lines = chart_text(errors, " cm", width).plain.splitlines()
    assert all(len(line) <= width for line in lines)
    assert lines[0].startswith("Right") and lines[-1].startswith("Hips")


@pytest.mark.parametrize("width", [40, 48, 60, 80, 120])
def test_columns_fit_and_drop_by_priority(width):
    cols = layout(COLUMNS, width)
    used = sum(w for _, w in cols) + len(cols) - 1
    assert used <= width
    kept = {c.key for c, _ in cols}
    assert {"name", "duration"} <= kept
    dropped = [c for c in COLUMNS if c.key not in kept]
    assert all(c.priority >= max((k.priority for k, _ in cols if k.priority < c.priority), default=0)
               for c in dropped)
    if width >= 80:
        assert len(kept) == len(COLUMNS)


def test_fit_truncates_with_an_ellipsis():
    assert fit("cmu_05_20_modern_dance", 10, False) == "cmu_05_20…"
    assert fit("31", 4, True) == "  31"


def test_codec_parameters_go_to_the_codecs_that_declare_them():
    """The TUI's field and the CLI's --param share one grammar (mocapterm.codecs.params)."""
    class Codec:
        def __init__(self, name, params):
            self.name, self.parameters = name, params
    chosen = {c.name: c for c in [Codec("vbr", {"max_error": 0, "chunk_frames": 0}),
                                  Codec("thesis", {"chunk_keys": 0, "chunk_frames": 0})]}
    parse = lambda text: parse_params(split_items(text), list(chosen), lookup=chosen.__getitem__)  # noqa: E731
    assert parse("max_error=0.02, chunk_keys=128") == {"vbr": {"max_error": "0.02"},
                                                       "thesis": {"chunk_keys": "128"}}
    assert parse("vbr.chunk_frames=32") == {"vbr": {"chunk_frames": "32"}, "thesis": {}}
    with pytest.raises(UsageError, match="no codec of vbr, thesis takes bits"):
        parse("bits=3")
    with pytest.raises(UsageError, match="expects key=value"):
        parse("max_error")


def test_error_colours_run_green_to_red():
    c = error_colors(np.array([0.0, 0.5, 1.0]))
    assert c.shape == (3, 3) and np.allclose(c[0], [0, 1, 0.2]) and np.allclose(c[2], [1, 0, 0.2])
    assert np.allclose(error_colors(np.zeros(2))[:, 0], 0)
