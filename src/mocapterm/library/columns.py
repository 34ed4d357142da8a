"""How catalogue values read in tables (the CLI's and the TUI's)."""

from __future__ import annotations

from ..text import printable


def format_duration(seconds: float | None) -> str:
    """12.5 -> '12.50s', 754 -> '12:34'."""
    if seconds is None:
        return ""
    if seconds < 60:
        return f"{seconds:.2f}s"
    minutes, secs = divmod(int(round(seconds)), 60)
    return f"{minutes}:{secs:02d}"


def format_size(size: int | None) -> str:
    """Bytes in binary units, three significant figures: 1536 -> '1.50K'."""
    if size is None:
        return ""
    value = float(size)
    for unit in ("B", "K", "M", "G"):
        if value < 1024 or unit == "G":
            return f"{int(value)}B" if unit == "B" else f"{value:.3g}{unit}"
        value /= 1024
    return f"{value:.3g}T"   # pragma: no cover


def format_ratio(ratio: float | None) -> str:
    return "" if ratio is None else f"{ratio:.1f}x"


def shortened(text: str, limit: int = 80) -> str:
    """Text to show in a one-line message: its control characters escaped and, beyond
    ``limit`` characters, its middle cut ("/very/lo...name.bvh")."""
    text = printable(text)
    if len(text) <= limit:
        return text
    head = (limit - 1) * 2 // 3
    return text[:head] + "\u2026" + text[len(text) - (limit - 1 - head):]


def fit_columns(header: list[str], rows: list[list[str]], right: frozenset[int] = frozenset(),
                width: int | None = None, shrink: tuple[tuple[int, int], ...] = (),
                keep_end: frozenset[int] = frozenset()) -> list[list[str]]:
    """The header and rows padded into columns two spaces apart, each as wide as its
    widest cell (``right``: the columns aligned right). With ``width`` (a terminal's),
    ``shrink``'s (column, narrowest) steps narrow columns in that order until a line fits
    (never below the header); a cut cell ends in "..." or, in ``keep_end`` columns, starts with it
    ("...sub/take.bvh"). Without ``width`` every value is whole. Control characters are
    escaped. Linear in the cells: one pass to measure, one to pad."""
    table = [[printable(cell) for cell in header]]
    table += [[printable(cell) for cell in row] for row in rows]
    widths = [max(len(row[k]) for row in table) for k in range(len(header))]
    for k, narrowest in shrink if width is not None else ():
        over = sum(widths) + 2 * (len(widths) - 1) - width
        if over <= 0:
            break
        widths[k] = max(len(table[0][k]), min(widths[k], narrowest), widths[k] - over)
    return [[_fit(cell, widths[k], k in right, k in keep_end) for k, cell in enumerate(row)]
            for row in table]


def _fit(cell: str, width: int, right: bool, keep_end: bool) -> str:
    if len(cell) > width:
        cell = "\u2026" + cell[len(cell) - width + 1:] if keep_end else cell[:width - 1] + "\u2026"
    return cell.rjust(width) if right else cell.ljust(width)
