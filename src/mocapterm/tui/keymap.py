"""The key map, read from the bindings themselves (the help screen and docs/tui.md show it)."""

from __future__ import annotations


def _keys(binding) -> str:
    names = {"slash": "/", "question_mark": "?", "asterisk": "*", "space": "space",
             "escape": "esc", "pageup": "PgUp", "pagedown": "PgDn", "plus": "+",
             "equals_sign": "=", "minus": "-"}
    return ", ".join(names.get(k.strip(), k.strip()) for k in binding.key.split(","))


def key_map() -> list[tuple[str, list[tuple[str, str]]]]:
    """[(where, [(keys, what)])] for the app, each screen and the widgets with keys."""
    from .app import MocaptermApp
    from ..render.widget import MotionView
    from .screens.compression import CompressionScreen
    from .screens.library import LibraryScreen
    from .screens.plugins import PluginsScreen
    from .screens.transition import TransitionScreen
    from .widgets.clip_table import ClipTable
    groups = [("Everywhere", MocaptermApp), ("Library", LibraryScreen), ("Clip table", ClipTable),
              ("Compression", CompressionScreen), ("Transition", TransitionScreen),
              ("Plugins", PluginsScreen), ("Preview (when focused)", MotionView)]
    out = []
    for where, cls in groups:
        rows = []
        for b in getattr(cls, "BINDINGS", []):
            if isinstance(b, tuple):
                key, action, desc = (list(b) + [""])[:3]
                rows.append((key, desc or action))
            else:
                rows.append((_keys(b), b.tooltip or b.description or b.action))
        if rows:
            out.append((where, rows))
    return out


def markdown() -> str:
    """The key map as the Markdown table docs/tui.md carries (a test keeps them equal)."""
    lines = ["| where | keys | does |", "|---|---|---|"]
    for where, rows in key_map():
        for i, (keys, what) in enumerate(rows):
            lines.append(f"| {where if i == 0 else ''} | `{keys}` | {what} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(markdown(), end="")
