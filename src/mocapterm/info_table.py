"""The table `mocapterm info` prints: one line a file, whatever the terminal's width.

Paths are shown relative to a base (the folder named, or the common parent of the files
named; the table's title says which), with control characters escaped (``text.printable``:
a name never moves the cursor or splits its row), and in a terminal a path still too long
for its column loses its middle ("walks/…/take_03.bvh"), so rows never fold onto several
lines. Piped, the console is wide (``text.output_console``) and every path is whole.
"""

from __future__ import annotations

import os

from rich import box
from rich.cells import cell_len
from rich.console import Console
from rich.table import Table
from rich.text import Text

from .text import output_console, printable

ELLIPSIS = "…"
MIN_FILE_WIDTH = 16
_GAP = 2        # a cell's right padding plus the (blank) column divider of SIMPLE_HEAD


def display_base(named: list[str], files: list[str]) -> str | None:
    """The folder the table's paths are relative to: the one folder named, else the common
    parent of the files; None when they share nothing but the filesystem root."""
    if len(named) == 1 and os.path.isdir(named[0]):
        return os.path.abspath(named[0])
    if not files:
        return None
    try:
        base = os.path.commonpath([os.path.dirname(os.path.abspath(f)) for f in files])
    except ValueError:          # different drives
        return None
    return None if base == os.path.dirname(base) else base


def shown_path(path: str, base: str | None) -> str:
    """``path`` relative to ``base``; without one, relative to the working folder when
    inside it, else as given."""
    try:
        rel = os.path.relpath(path, base) if base else os.path.relpath(path)
    except ValueError:
        return path
    return rel if base or not rel.startswith("..") else path


def middle_ellipsis(text: str, width: int) -> str:
    """``text`` cut to ``width`` terminal cells by dropping its middle (the end, the file's
    name, keeps the larger share)."""
    if cell_len(text) <= width:
        return text
    if width <= 1:
        return ELLIPSIS[:width]
    head_cells = (width - 1) // 3
    head = _fit(text, head_cells)
    tail = _fit(text[::-1], width - 1 - cell_len(head))[::-1]
    return head + ELLIPSIS + tail


def _fit(text: str, cells: int) -> str:
    """The longest prefix of ``text`` at most ``cells`` wide."""
    out, used = [], 0
    for ch in text:
        used += cell_len(ch)
        if used > cells:
            break
        out.append(ch)
    return "".join(out)


def print_info_table(results: list[dict], base: str | None, console: Console | None = None) -> None:
    """The rows of `info` (ClipInfo.to_json() objects, or {"path", "error"}); the height is
    the rest pose's, in the file's units."""
    console = console or output_console()
    cols = ["format", "frames", "fps", "secs", "joints", "units", "height"]
    rows = [_cells(r, cols) for r in results]
    others = sum(max([len(c)] + [cell_len(row[i].plain) for row in rows]) for i, c in enumerate(cols))
    width = max(MIN_FILE_WIDTH, console.width - others - _GAP * len(cols))
    table = Table(box=box.SIMPLE_HEAD, show_edge=False, header_style="bold", pad_edge=False,
                  padding=(0, 1, 0, 0))
    table.add_column("file", no_wrap=True, overflow="ellipsis", max_width=width)
    for col in cols:
        table.add_column(col, no_wrap=True, justify="left" if col in ("format", "units") else "right")
    for r, row in zip(results, rows):
        table.add_row(Text(middle_ellipsis(printable(shown_path(r["path"], base)), width)), *row)
    title = _title(base, console.width)
    if title is not None:   # a line of its own: a table's title would fold at the table's width
        console.print(title, style="bold", no_wrap=True, overflow="crop")
    console.print(table)


def _title(base: str | None, width: int) -> Text | None:
    """The folder the paths are under; none when it is the working folder."""
    shown = shown_path(base, None) if base else "."
    return None if shown == "." else Text(middle_ellipsis(printable(shown) + os.sep, width))


def _cells(r: dict, cols: list[str]) -> list[Text]:
    """One file's cells after its name (plain Text: a name is never read as markup)."""
    if "error" in r:
        return [Text("error", style="red")] + [Text("")] * (len(cols) - 1)
    # Marker files count markers in the joints column, marked "mk".
    count = Text(str(r["joints"])) if r["kind"] == "skeleton" else Text(f"{r['markers']} mk", style="dim")
    cells = [Text(r["format"]), Text(str(r["frames"])), Text(f"{r['fps']:g}"),
             Text(f"{r['duration_s']:.2f}"), count, Text(r["units"])]
    height = r.get("height")
    return cells + [Text(f"{height:.3g}" if isinstance(height, (int, float)) else "")]
