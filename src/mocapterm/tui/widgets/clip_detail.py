"""ClipDetail: the metadata, validation messages, tags and note of the highlighted clip,
and its capture QA flags over time."""

from __future__ import annotations

from datetime import datetime, timezone

from rich.table import Table
from rich.text import Text
from textual.containers import VerticalScroll
from textual.widgets import Static

from ...library.catalog import Clip
from ...library.columns import format_duration, format_ratio, format_size
from ...text import printable
from .qa_chart import QAChart


def metadata_table(clip: Clip) -> Table:
    table = Table.grid(padding=(0, 1))
    table.add_column(style="bold", no_wrap=True)
    table.add_column(overflow="fold")
    count = ("joints", clip.joints) if clip.kind == "skeleton" else ("markers", clip.markers)
    rows = [
        ("path", printable(clip.path)), ("format", clip.format or "?"), ("kind", clip.kind or "?"),
        ("frames", clip.frames), ("fps", None if clip.fps is None else f"{clip.fps:g}"),
        ("duration", format_duration(clip.duration)), count, ("channels", clip.channels),
        ("units", clip.units), ("height", None if clip.height is None else f"{clip.height:.3g} {clip.units}"),
        ("up axis", clip.up_axis), ("size", format_size(clip.size)),
        ("skeleton", clip.skeleton), ("ratio", format_ratio(clip.ratio) + (f" ({clip.ratio_codec})" if clip.ratio_codec else "")),
        ("modified", _when(clip.mtime_ns)),
        ("status", "deleted from disk" if clip.deleted else ("validated" if clip.validated else "metadata read")),
    ]
    for key, value in rows:
        if value not in (None, ""):
            table.add_row(key, str(value))
    return table


def _when(mtime_ns: int | None) -> str | None:
    if not mtime_ns:
        return None
    return datetime.fromtimestamp(mtime_ns / 1e9, timezone.utc).strftime("%Y-%m-%d %H:%M UTC")


def messages_text(clip: Clip, warnings: list[str]) -> Text:
    text = Text()
    if clip.error:
        text.append("error: ", style="bold red")
        text.append(clip.error + "\n")
    for w in warnings:
        text.append("warning: ", style="bold yellow")
        text.append(w + "\n")
    if not text:
        text.append("no validation messages", style="dim")
    return text


def user_text(clip: Clip) -> Text:
    text = Text()
    text.append("tags: ", style="bold")
    text.append(" ".join(clip.tags) if clip.tags else "none (t to add)", style="" if clip.tags else "dim")
    text.append("\nnote: ", style="bold")
    text.append(clip.note if clip.note else "none (n to write one)", style="" if clip.note else "dim")
    return text


class ClipDetail(VerticalScroll):
    """Shows one clip; ``show(None)`` shows the empty state."""

    def compose(self):
        yield Static(id="detail-meta")
        yield Static(id="detail-user")
        yield Static(id="detail-messages")
        yield QAChart(id="detail-qa")

    def show(self, clip: Clip | None, details: dict | None = None) -> None:
        """Show a clip; ``details`` holds its joint names and warnings and, under "qa",
        the catalogue's QA of it (None when it has none yet)."""
        if clip is None:
            self.query_one("#detail-meta", Static).update(Text("no clip selected", style="dim"))
            self.query_one("#detail-user", Static).update("")
            self.query_one("#detail-messages", Static).update("")
            self.query_one(QAChart).display = False
            return
        chart = self.query_one(QAChart)
        chart.display = not clip.error
        chart.show((details or {}).get("qa"), clip.frames)
        self.query_one("#detail-meta", Static).update(metadata_table(clip))
        self.query_one("#detail-user", Static).update(user_text(clip))
        warnings = (details or {}).get("warnings", [])
        self.query_one("#detail-messages", Static).update(messages_text(clip, warnings))
        self.call_after_refresh(self._measure_again)

    def _measure_again(self) -> None:
        # Shown in the same moment as the first paint (a fresh archive's first scan), the parts
        # kept the height of "no clip selected" in a real terminal: one line of the table.
        for part in self.query(Static):
            part.refresh(layout=True)
