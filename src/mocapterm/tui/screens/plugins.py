"""The Plugins screen: installed plugins, what each registers, and load errors."""

from __future__ import annotations

from rich.table import Table
from rich.text import Text
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import Screen
from textual.widgets import Footer, Static


def plugins_table(report: dict) -> Table:
    table = Table(expand=True, header_style="bold", show_edge=False)
    table.add_column("plugin", no_wrap=True, ratio=2)
    table.add_column("source", ratio=1)
    table.add_column("registers", ratio=3)
    for p in report["plugins"]:
        source = "built-in" if p["builtin"] else f"{p['distribution'] or '?'} {p['version'] or ''}".strip()
        regs = "; ".join(f"{kind}: {', '.join(names)}" for kind, names in p["registers"].items() if names)
        hooks = [h for h in p["hooks"] if h == "register_commands"]
        table.add_row(p["name"], source, regs or ("commands" if hooks else "—"))
    return table


def problems_text(report: dict) -> Text:
    text = Text()
    for f in report["failures"]:
        text.append("failed ", style="bold red")
        text.append(f"{f['plugin']} ({f['stage']}): {f['error']}\n")
    for kind, clashes in report["clashes"].items():
        for name, who in clashes.items():
            text.append("clash ", style="bold yellow")
            text.append(f"{kind[:-1]} {name!r}: {' > '.join(who)} (the first wins)\n")
    if not text:
        text.append("every plugin loaded; no name clashes", style="dim")
    return text


class PluginsScreen(Screen):
    BINDINGS = [Binding("r", "refresh", "Reload list")]

    def compose(self):
        yield Static("Plugins", id="title")
        with VerticalScroll(id="plugins"):
            yield Static(id="plugins-table")
            yield Static(id="plugins-problems")
        yield Footer()

    def on_mount(self) -> None:
        self.action_refresh()

    def action_refresh(self) -> None:
        from ...plugins.report import plugin_report
        report = plugin_report(self.app.context)
        self.query_one("#plugins-table", Static).update(plugins_table(report))
        self.query_one("#plugins-problems", Static).update(problems_text(report))
