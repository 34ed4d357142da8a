"""QAChart: a clip's capture QA flags over time (one row a kind) and listed one a line."""

from __future__ import annotations

from rich.text import Text
from textual.widgets import Static

from .error_chart import bar

KIND_STYLES = {"nan": "red", "pop": "red", "teleport": "red", "frozen": "yellow",
               "skate": "yellow", "gap": "magenta", "tpose": "cyan"}
MAX_LISTED = 8          # flags listed under the chart; `mocapterm qa` lists them all


def timeline_text(qa: dict | None, frames: int | None, width: int = 40) -> Text:
    """Rows ``kind |....##....|`` (a cell is a stretch of frames, marked where a flag of that
    kind covers it), the share of frames flagged as a bar, then the first flags listed."""
    text = Text()
    if qa is None:
        text.append("QA: not read yet (scan --validate)", style="dim")
        return text
    flags = qa.get("flags", [])
    if not flags:
        text.append("QA: no flags", style="dim")
        if qa.get("gaps") is not None:
            text.append(" (no marker gaps)", style="dim")
        return text
    frames = max(int(frames or 0), max(f["end"] for f in flags), 1)
    kinds = sorted({f["kind"] for f in flags})
    label = max(len(k) for k in kinds)
    cells = max(4, width - label - 3 - 8)
    text.append("QA" + (f" · gaps {qa['gaps']:.1%}" if qa.get("gaps") else "") + "\n", style="bold")
    for kind in kinds:
        row = [False] * cells
        covered = 0
        for f in (f for f in flags if f["kind"] == kind):
            a = min(cells - 1, f["start"] * cells // frames)
            b = max(a + 1, min(cells, -(-f["end"] * cells // frames)))
            row[a:b] = [True] * (b - a)
            covered += f["end"] - f["start"]
        style = KIND_STYLES.get(kind, "")
        text.append(kind.ljust(label) + " ")
        text.append("".join("█" if r else "·" for r in row), style=style)
        share = min(1.0, covered / frames)
        text.append(" " + bar(share, 1.0, 4).ljust(4) + f"{share:>4.0%}\n", style=style)
    for f in flags[:MAX_LISTED]:
        who = f.get("joint") or f.get("marker") or "body"
        text.append(f"{f['kind']} ", style=KIND_STYLES.get(f["kind"], ""))
        text.append(f"{who} {f['start']}:{f['end']}\n")
    if len(flags) > MAX_LISTED:
        text.append(f"… {len(flags) - MAX_LISTED} more (mocapterm qa FILE)\n", style="dim")
    return text


class QAChart(Static):
    """Drawn to fit its width; ``show(qa, frames)`` with the catalogue's QA of a clip."""

    DEFAULT_CSS = """
    QAChart { height: auto; margin-top: 1; }
    """

    qa: dict | None = None
    frames: int | None = None

    def show(self, qa: dict | None, frames: int | None) -> None:
        self.qa, self.frames = qa, frames
        self._draw()

    def on_resize(self) -> None:
        self._draw()

    def _draw(self) -> None:
        self.update(timeline_text(self.qa, self.frames, self.content_size.width or 40))
