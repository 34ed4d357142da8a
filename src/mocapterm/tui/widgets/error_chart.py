"""ErrorChart: a horizontal bar a joint, its length the joint's error (max or p99)."""

from __future__ import annotations

from rich.text import Text
from textual.widgets import Static

BARS = " ▏▎▍▌▋▊▉█"


def bar(value: float, top: float, width: int) -> str:
    """A bar of ``width`` cells filled to value/top, in eighths of a cell."""
    if top <= 0 or width <= 0:
        return ""
    eighths = int(round(max(0.0, min(1.0, value / top)) * width * 8))
    full, rest = divmod(eighths, 8)
    return "█" * full + (BARS[rest] if rest else "")


VALUE_WIDTH = 11        # " 2.35e-05 cm"


def chart_text(errors: dict[str, float], unit: str = "", width: int = 40) -> Text:
    """One line a joint, worst first, fitting ``width`` cells: name, bar, value."""
    text = Text()
    if not errors:
        text.append("no per-joint errors for this row", style="dim")
        return text
    name_width = max(4, min(14, width // 3))
    bar_width = max(0, width - name_width - 1 - VALUE_WIDTH)   # 0: values only
    gap = " " if bar_width else ""                             # after the bar
    value_width = max(0, width - name_width - 1 - bar_width - len(gap))
    top = max(errors.values())
    for name, value in sorted(errors.items(), key=lambda kv: -kv[1]):
        share = value / top if top else 0.0
        style = "red" if share > 0.75 else "yellow" if share > 0.4 else "green"
        text.append(name[:name_width].ljust(name_width) + " ")
        text.append(bar(value, top, bar_width).ljust(bar_width), style=style)
        value_text = f"{value:.3g}{unit}"
        if len(value_text) > value_width:                      # a narrow pane: no unit
            value_text = f"{value:.3g}"
        text.append(gap + value_text[:value_width] + "\n")
    return text


class ErrorChart(Static):
    errors: dict[str, float] | None = None
    unit = ""

    def show(self, errors: dict[str, float] | None, unit: str = "") -> None:
        self.errors, self.unit = errors, unit
        self._draw()

    def on_resize(self) -> None:
        if self.errors is not None:     # drawn to fit its width: again when that changes
            self._draw()

    def _draw(self) -> None:
        width = self.content_size.width or 40
        self.update(chart_text(self.errors or {}, self.unit, width))
