"""ClipTable: the library's list of clips, drawn line by line (Textual's line API).

Only the visible lines are rendered, so 10,000 or 100,000 clips open as fast as ten: no
per-row measuring. Columns have fixed widths (the name column takes what is left) and
drop out by priority when the terminal is narrow. Sorting is in memory; marks (space)
choose the clips a compression report runs over.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from rich.segment import Segment
from textual import events
from textual.binding import Binding
from textual.geometry import Size
from textual.message import Message
from textual.reactive import reactive
from textual.scroll_view import ScrollView
from textual.strip import Strip

from ...library.catalog import Clip
from ...library.columns import format_duration, format_ratio, format_size
from ...text import printable


def _count(c: Clip):
    return c.joints if c.kind == "skeleton" else c.markers


@dataclass(frozen=True)
class Column:
    key: str
    label: str
    width: int                       # 0: takes the width that is left (at least min_width)
    right: bool
    text: Callable[[Clip], str]
    sort_key: Callable[[Clip], tuple[bool, Any]]     # (value missing, value)
    priority: int                    # lower stays longer as the terminal narrows
    min_width: int = 0


def _num(value) -> tuple[bool, Any]:
    return (value is None, value or 0)


COLUMNS = (
    Column("name", "name", 0, False, lambda c: printable(c.name), lambda c: (False, c.name.lower()), 0, 12),
    Column("format", "fmt", 5, False, lambda c: "ERR" if c.error else (c.format or ""),
           lambda c: (False, (c.error is None, c.format or "")), 1),
    Column("duration", "dur", 8, True, lambda c: format_duration(c.duration), lambda c: _num(c.duration), 0),
    Column("fps", "fps", 5, True, lambda c: "" if c.fps is None else f"{c.fps:g}", lambda c: _num(c.fps), 2),
    Column("joints", "jnt", 4, True, lambda c: "" if _count(c) is None else str(_count(c)),
           lambda c: _num(_count(c)), 2),
    Column("size", "size", 6, True, lambda c: format_size(c.size), lambda c: _num(c.size), 3),
    Column("ratio", "ratio", 6, True, lambda c: format_ratio(c.ratio), lambda c: _num(c.ratio), 4),
    Column("tags", "tags", 0, False, lambda c: printable(" ".join(c.tags)), lambda c: (not c.tags, " ".join(c.tags)), 5, 6),
)
GAP = 1


def fit(text: str, width: int, right: bool) -> str:
    if len(text) > width:
        return text[:max(0, width - 1)] + "…" if width > 0 else ""
    return text.rjust(width) if right else text.ljust(width)


def layout(columns, width: int) -> list[tuple[Column, int]]:
    """The columns that fit in ``width`` and their widths (flexible ones share the rest)."""
    chosen = list(columns)
    while chosen:
        fixed = sum(c.width or c.min_width for c in chosen) + GAP * (len(chosen) - 1)
        if fixed <= width or len(chosen) == 1:
            break
        chosen.remove(max(chosen, key=lambda c: c.priority))
    spare = max(0, width - sum(c.width or c.min_width for c in chosen) - GAP * (len(chosen) - 1))
    flex = [c for c in chosen if not c.width]
    out = []
    for c in chosen:
        w = c.width
        if not w:
            share = spare // len(flex) + (spare % len(flex) if c is flex[0] else 0)
            w = c.min_width + share
        out.append((c, w))
    return out


class ClipTable(ScrollView, can_focus=True):
    """The clips of the library; the cursor row is the clip the other panes show."""

    COMPONENT_CLASSES = {"clip-table--header", "clip-table--cursor", "clip-table--marked",
                         "clip-table--error", "clip-table--deleted"}
    DEFAULT_CSS = """
    ClipTable { background: $surface; overflow-x: hidden; }  /* columns fit the width */
    ClipTable > .clip-table--header { text-style: bold; background: $panel; }
    ClipTable > .clip-table--cursor { background: $accent 40%; }
    ClipTable:focus > .clip-table--cursor { background: $accent; color: $text; }
    ClipTable > .clip-table--marked { color: $warning; text-style: bold; }
    ClipTable > .clip-table--error { color: $error; }
    ClipTable > .clip-table--deleted { color: $text-muted; text-style: strike; }
    """
    BINDINGS = [
        Binding("up,k", "move(-1)", "Up", show=False),
        Binding("down,j", "move(1)", "Down", show=False),
        Binding("pageup", "page(-1)", "Page up", show=False),
        Binding("pagedown", "page(1)", "Page down", show=False),
        Binding("home", "jump(0)", "First", show=False),
        Binding("end", "jump(-1)", "Last", show=False),
        Binding("enter", "choose", "Preview", tooltip="Preview the clip"),
        Binding("space", "mark", "Mark", tooltip="Mark or unmark the clip"),
        Binding("asterisk", "mark_all", "Mark all", show=False),
        Binding("s", "sort_next", "Sort", show=False, tooltip="Sort by the next column"),
        Binding("S", "sort_reverse", "Reverse", show=False, tooltip="Reverse the sort"),
    ]

    cursor: reactive[int] = reactive(0, always_update=True)

    class Highlighted(Message):
        def __init__(self, table: "ClipTable", clip: Clip | None):
            super().__init__()
            self.table, self.clip = table, clip

    class Chosen(Message):
        def __init__(self, table: "ClipTable", clip: Clip):
            super().__init__()
            self.table, self.clip = table, clip

    class MarksChanged(Message):
        def __init__(self, table: "ClipTable", marked: set[int]):
            super().__init__()
            self.table, self.marked = table, marked

    def __init__(self, *, id: str | None = None, classes: str | None = None):
        super().__init__(id=id, classes=classes)
        self.clips: list[Clip] = []
        self.marked: set[int] = set()
        self.sort_column = "name"
        self.sort_desc = False

    # --- data ------------------------------------------------------------------------------

    def set_clips(self, clips: list[Clip], keep: int | None = None) -> None:
        """Show these clips (sorted by the current column); keep the cursor on clip ``keep``."""
        self.clips = clips
        self._sort()
        ids = [c.id for c in self.clips]
        self.virtual_size = Size(self.size.width, len(self.clips) + 1)
        self.cursor = ids.index(keep) if keep in ids else 0
        self.refresh()

    def _sort(self) -> None:
        """Sort by the current column, either way; clips without a value always go last."""
        column = next(c for c in COLUMNS if c.key == self.sort_column)
        keyed = [(column.sort_key(c), c) for c in self.clips]
        have = sorted(((k[1], c.path, c) for k, c in keyed if not k[0]),
                      key=lambda t: t[:2], reverse=self.sort_desc)
        lack = sorted((c.path, c) for k, c in keyed if k[0])
        self.clips = [t[2] for t in have] + [t[1] for t in lack]

    @property
    def current(self) -> Clip | None:
        return self.clips[self.cursor] if 0 <= self.cursor < len(self.clips) else None

    def sort_by(self, key: str, descending: bool | None = None) -> None:
        keep = self.current.id if self.current else None
        if descending is None:
            descending = not self.sort_desc if key == self.sort_column else False
        self.sort_column, self.sort_desc = key, descending
        self.set_clips(self.clips, keep)

    def marked_clips(self) -> list[Clip]:
        return [c for c in self.clips if c.id in self.marked]

    # --- drawing ---------------------------------------------------------------------------

    def _layout(self):
        scrollbar = self.styles.scrollbar_size_vertical if self.show_vertical_scrollbar else 0
        return layout(COLUMNS, max(1, self.size.width - 1 - scrollbar))   # 1: the mark column

    def render_line(self, y: int) -> Strip:
        width = self.size.width
        cols = self._layout()
        if y == 0:
            return self._header(cols, width)
        index = int(self.scroll_offset.y) + y - 1
        if index >= len(self.clips):
            return Strip.blank(width, self.rich_style)
        clip = self.clips[index]
        text = " ".join(fit(c.text(clip), w, c.right) for c, w in cols)
        style = self.rich_style
        if clip.deleted:
            style += self.get_component_rich_style("clip-table--deleted")
        elif clip.error:
            style += self.get_component_rich_style("clip-table--error")
        if clip.id in self.marked:
            style += self.get_component_rich_style("clip-table--marked")
        if index == self.cursor:
            style += self.get_component_rich_style("clip-table--cursor")
        mark = "●" if clip.id in self.marked else " "
        return Strip([Segment(mark + text[:width - 1].ljust(width - 1), style)], width)

    def _header(self, cols, width: int) -> Strip:
        arrow = "▼" if self.sort_desc else "▲"
        cells = []
        for c, w in cols:
            label = c.label + (arrow if c.key == self.sort_column else "")
            cells.append(fit(label, w, c.right))
        style = self.rich_style + self.get_component_rich_style("clip-table--header")
        return Strip([Segment((" " + " ".join(cells))[:width].ljust(width), style)], width)

    def on_resize(self, event: events.Resize) -> None:
        self.virtual_size = Size(event.size.width, len(self.clips) + 1)

    # --- cursor ----------------------------------------------------------------------------

    def watch_cursor(self, old: int, new: int) -> None:
        if self.clips:
            clamped = max(0, min(new, len(self.clips) - 1))
            if clamped != new:
                self.cursor = clamped
                return
        self._scroll_to_cursor()
        self.refresh()
        self.post_message(self.Highlighted(self, self.current))

    def _scroll_to_cursor(self) -> None:
        visible = max(1, self.size.height - 1)
        top = int(self.scroll_offset.y)
        if self.cursor < top:
            self.scroll_to(y=self.cursor, animate=False)
        elif self.cursor >= top + visible:
            self.scroll_to(y=self.cursor - visible + 1, animate=False)

    def action_move(self, delta: int) -> None:
        self.cursor = max(0, min(self.cursor + delta, len(self.clips) - 1))

    def action_page(self, direction: int) -> None:
        self.action_move(direction * max(1, self.size.height - 2))

    def action_jump(self, where: int) -> None:
        self.cursor = 0 if where == 0 else max(0, len(self.clips) - 1)

    def action_choose(self) -> None:
        if self.current:
            self.post_message(self.Chosen(self, self.current))

    def action_mark(self) -> None:
        clip = self.current
        if clip is None:
            return
        self.marked ^= {clip.id}
        self.post_message(self.MarksChanged(self, self.marked))
        self.action_move(1)

    def action_mark_all(self) -> None:
        shown = {c.id for c in self.clips}
        self.marked = set() if shown <= self.marked else self.marked | shown
        self.refresh()
        self.post_message(self.MarksChanged(self, self.marked))

    def action_sort_next(self) -> None:
        keys = [c.key for c, _ in self._layout()]
        nxt = keys[(keys.index(self.sort_column) + 1) % len(keys)] if self.sort_column in keys else keys[0]
        self.sort_by(nxt, descending=False)

    def action_sort_reverse(self) -> None:
        self.sort_by(self.sort_column, not self.sort_desc)

    def on_click(self, event: events.Click) -> None:
        if event.y == 0:
            x = 1
            for c, w in self._layout():
                if x <= event.x < x + w + GAP:
                    self.sort_by(c.key)
                    return
                x += w + GAP
            return
        index = int(self.scroll_offset.y) + event.y - 1
        if 0 <= index < len(self.clips):
            self.cursor = index
            if event.chain >= 2:
                self.action_choose()
