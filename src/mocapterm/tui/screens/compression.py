"""The Compression screen: pick codecs and parameters, run a report over the chosen clips or
the whole library in a worker (progress, cancel), read the results, the per-joint errors
and original beside decoded; export Markdown, CSV or JSON."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np

from textual import on, work
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import Screen
from textual.widgets import (Checkbox, DataTable, Footer, Input, Label, ProgressBar, RadioButton,
                             RadioSet, SelectionList, Static)

from ...errors import MocaptermError, UsageError
from ...text import printable
from ..export import cannot_write, export_report
from ..integrations import (Missing, codecs, field, report_exporters, report_jobs, report_runner,
                            roundtrip, write_container)
from ..widgets.error_chart import ErrorChart
from ..widgets.preview_pane import PreviewPane
from .dialogs import PromptDialog

COLUMNS = ("clip", "codec", "ratio", "bits", "max_error", "p99_error")
HEADINGS = {"clip": "clip", "codec": "codec", "ratio": "ratio", "bits": "bits/joint/sample",
            "max_error": "max cm", "p99_error": "p99 cm"}


def parse_params(text: str) -> dict:
    """'max_error=0.5 bits=12 mode=x' -> {'max_error': 0.5, 'bits': 12, 'mode': 'x'}."""
    out = {}
    for item in text.replace(",", " ").split():
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise UsageError(f"parameter {item!r}: expected name=value")
        for kind in (int, float):
            try:
                out[key] = kind(value)
                break
            except ValueError:
                continue
        else:
            out[key] = value
    return out


def params_by_codec(params: dict, chosen: list) -> dict:
    """Give each codec the parameters it declares; a name no chosen codec has is an error."""
    out, used = {}, set()
    for codec in chosen:
        declared = getattr(codec, "parameters", None)
        mine = {k: v for k, v in params.items() if declared is None or k in declared}
        out[codec.name] = mine
        used |= set(mine)
    unknown = sorted(set(params) - used)
    if unknown:
        raise UsageError(f"no chosen codec has a parameter {', '.join(unknown)}")
    return out


def normalize_row(row) -> dict:
    """A report row (a ReportRow of the codecs plugin), in the keys this screen shows."""
    data = row.to_json() if hasattr(row, "to_json") else row
    return {
        "clip": str(field(data, "path", default="")),
        "codec": str(field(data, "codec", default="")),
        "ratio": _float(field(data, "ratio_acl", "ratio")),
        "bits": _float(field(data, "bits_per_joint_sample")),
        "max_error": _float(field(data, "max_error_cm")),
        "p99_error": _float(field(data, "p99_error_cm")),
        "error": field(data, "error"),
    }


def _float(value):
    try:
        return None if value is None else float(value)
    except (TypeError, ValueError):
        return None


def error_colors(errors) -> np.ndarray:
    """Joint colours from green (no error) to red (the clip's largest), [J, 3] in 0..1."""
    errors = np.asarray(errors, float)
    share = errors / errors.max() if errors.size and errors.max() > 0 else np.zeros_like(errors)
    return np.stack([share, 1.0 - share, np.full_like(share, 0.2)], axis=1)


class CompressionScreen(Screen):
    # Not r or a: the preview player (focusable here) resets its view on r and orbits on a,
    # and a focused widget's key wins, so those would do one thing or the other by focus.
    BINDINGS = [
        Binding("g", "run", "Run report"),
        Binding("escape", "cancel", "Cancel run", tooltip="Cancel run (else leave the field)"),
        Binding("e", "export", "Export"),
        Binding("l", "scope_all", "Whole library", show=False),
    ]

    def __init__(self):
        super().__init__()
        self.rows: list[dict] = []          # shown (normalized)
        self.report_rows: list = []         # as the runner gave them (exported)
        self.params: dict = {}
        self.cancel_event: threading.Event | None = None
        self.outcome = ""                   # the last report's summary, kept across visits
        self.available = codecs()
        self.runner = report_runner()

    @property
    def session(self):
        return self.app.session

    def compose(self):
        yield Static("Compression", id="title")
        with Horizontal(id="comp"):
            with Vertical(id="comp-controls"):
                yield Label("Codecs")
                names = [] if isinstance(self.available, Missing) else [c.name for c in self.available]
                yield SelectionList[str](*[(n, n, i == 0) for i, n in enumerate(names)], id="codecs")
                yield Label("Parameters (name=value)")
                yield Input(placeholder="e.g. max_error=0.01", id="params")
                yield Label("Clips")
                with RadioSet(id="scope"):
                    yield RadioButton("chosen in the library", value=True, id="scope-chosen")
                    yield RadioButton("whole library", id="scope-all")
                yield Checkbox("write .mcz files", id="write-mcz")
            with Vertical(id="comp-results"):
                yield Static(id="comp-state")
                yield ProgressBar(id="comp-progress", show_eta=False)
                yield DataTable(id="results", cursor_type="row", zebra_stripes=True)
                with Horizontal(id="comp-bottom"):
                    yield ErrorChart(id="joint-chart")
                    yield PreviewPane("original", id="preview-original", eager=True)
                    yield PreviewPane("decoded", id="preview-decoded", eager=True)
        yield Footer()

    def on_mount(self) -> None:
        table = self.query_one("#results", DataTable)
        for key in COLUMNS:
            table.add_column(HEADINGS[key], key=key)
        self.query_one("#comp-progress").display = False
        self._describe()

    def on_screen_resume(self) -> None:
        if self.cancel_event is None:       # a running report keeps its line
            self._describe(self.outcome and f"{self.outcome} · {self._chosen()}")

    def _missing(self) -> Missing | None:
        for thing in (self.available, self.runner):
            if isinstance(thing, Missing):
                return thing
        return None

    def _describe(self, message: str = "") -> None:
        state = self.query_one("#comp-state", Static)
        missing = self._missing()
        state.set_class(bool(missing), "needs-plugin")
        if missing:
            state.update(f"{missing}. Install it, then reopen mocapterm.")
            return
        state.update(message or f"{self._chosen()} · g runs the report")

    def _chosen(self) -> str:
        chosen = len(self.app.selection)
        return f"{chosen} clip{'s' * (chosen != 1)} chosen"

    def _clips(self):
        if self.query_one("#scope-all", RadioButton).value:
            return [c for c in self.session.clips("kind:skeleton -has:error")]
        return [c for c in self.app.selection if c.kind == "skeleton" and not c.error]

    @on(Input.Submitted, "#params")
    def _params_done(self) -> None:
        self.action_run()           # g types into the field: enter runs from there

    def action_scope_all(self) -> None:
        self.query_one("#scope-all", RadioButton).value = True

    # --- running -------------------------------------------------------------------------

    def action_run(self) -> None:
        missing = self._missing()
        if missing:
            self.notify(str(missing), severity="warning")
            return
        if self.cancel_event is not None:
            self.notify("a report is running: esc cancels it", severity="warning")
            return
        names = list(self.query_one("#codecs", SelectionList).selected)
        chosen = [c for c in self.available if c.name in names]
        clips = self._clips()
        try:
            params = params_by_codec(parse_params(self.query_one("#params", Input).value), chosen)
        except UsageError as exc:
            self._describe(str(exc))
            return
        if not chosen or not clips:
            self._describe("choose at least one codec and one readable skeleton clip")
            return
        self.rows, self.report_rows, self.params = [], [], params
        self.query_one("#results", DataTable).clear()
        bar = self.query_one("#comp-progress", ProgressBar)
        bar.display = True
        bar.update(total=len(clips) * len(chosen), progress=0)
        self.cancel_event = threading.Event()
        self.app.cancel_on_exit.add(self.cancel_event)    # quitting mid-report stops it
        self._describe(f"running {', '.join(names)} over {len(clips)} clips… esc cancels")
        self._run(clips, names, params, self.query_one("#write-mcz", Checkbox).value)

    @work(thread=True, exclusive=True, group="report", exit_on_error=False)
    def _run(self, clips, names, params, write_mcz) -> None:
        paths = [str(self.session.file(c)) for c in clips]

        def progress(done, total, row=None):
            self.app.call_from_thread(self.query_one("#comp-progress", ProgressBar).update,
                                      progress=done, total=total)
        jobs = report_jobs(self.runner, len(paths) * len(names))     # the cores, as processes
        try:
            rows = list(self.runner(paths, names, params, progress=progress, cancel=self.cancel_event,
                                    **jobs))
        except MocaptermError as exc:
            self.app.call_from_thread(self._finished, None, str(exc))
            return
        note = self._write_containers(rows, params) if write_mcz else ""
        self.app.call_from_thread(self._finished, rows, note)

    def _write_containers(self, rows, params) -> str:
        """An .mcz beside each clip a codec compressed: NAME.CODEC.mcz; says how it went (the
        results stand even where the archive cannot be written)."""
        from ... import io
        written = 0
        for row in rows:
            data = normalize_row(row)
            if data["error"] or not data["clip"]:
                continue
            source = Path(data["clip"])
            target = source.with_name(f"{source.stem}.{data['codec']}.mcz")
            try:
                write_container(target, io.load(source), data["codec"], params.get(data["codec"], {}))
            except MocaptermError as exc:
                return f"{written} .mcz files written, then {exc}"
            except OSError as exc:
                return f"{written} .mcz files written, then {cannot_write(target, exc)}"
            written += 1
        return f"{written} .mcz files written"

    def _finished(self, rows, note: str) -> None:
        cancelled = bool(self.cancel_event and self.cancel_event.is_set())
        self.app.cancel_on_exit.discard(self.cancel_event)
        self.cancel_event = None
        self.query_one("#comp-progress").display = False
        if rows is None:
            self._describe(f"report failed: {note}")
            return
        self.report_rows = rows
        self.rows = [normalize_row(r) for r in rows]
        table = self.query_one("#results", DataTable)
        for r in self.rows:
            table.add_row(*[_show(Path(r[c]).name if c == "clip" else r[c]) for c in COLUMNS])
            self._remember_ratio(r)
        failed = sum(1 for r in self.rows if r["error"])
        n = len(self.rows)
        parts = [f"{n} result{'s' * (n != 1)}", f"{failed} failed" if failed else "",
                 "cancelled" if cancelled else "", note, "e exports"]
        self.outcome = " · ".join(p for p in parts if p)
        self._describe(self.outcome)

    def _remember_ratio(self, row: dict) -> None:
        if row["ratio"] is None or row["error"]:
            return
        try:
            rel = self.session.catalog.relative(row["clip"])
            self.session.set_ratio(rel, row["ratio"], row["codec"])
        except MocaptermError:
            pass    # a row for a file outside the archive: nothing to record

    def action_cancel(self) -> None:
        if self.cancel_event is not None:
            self.cancel_event.set()
            self._describe("cancelling…")
        elif isinstance(self.focused, Input):
            self.query_one("#codecs").focus()   # out of the field: g, 1-4 and q work again

    # --- results ---------------------------------------------------------------------------

    @on(DataTable.RowHighlighted, "#results")
    def _result_highlighted(self, event: DataTable.RowHighlighted) -> None:
        if 0 <= event.cursor_row < len(self.rows) and not self.rows[event.cursor_row]["error"]:
            self._compare(self.rows[event.cursor_row])

    @work(thread=True, exclusive=True, group="compare", exit_on_error=False)
    def _compare(self, row: dict) -> None:
        """Decode the clip again for the side-by-side view and the per-joint errors."""
        from ... import io
        try:
            original = io.load(row["clip"])
            decoded, per_joint = roundtrip(original, row["codec"], self.params.get(row["codec"], {}))
        except MocaptermError as exc:
            self.app.call_from_thread(self.notify, str(exc), severity="error")
            return
        self.app.call_from_thread(self._compared, original, decoded, per_joint)

    def _compared(self, original, decoded, per_joint) -> None:
        errors = dict(zip(original.skeleton.names, map(float, per_joint)))
        self.query_one(ErrorChart).show(errors, " cm")
        self.query_one("#preview-original", PreviewPane).show(original)
        self.query_one("#preview-decoded", PreviewPane).show(decoded, error_colors(per_joint))

    def _inputs(self) -> list:
        """What an export may not overwrite: the catalogue and the clips of the report."""
        clips = [r["clip"] for r in self.rows]
        return [self.session.catalog_path, *(c for c in clips if c)]

    def action_export(self) -> None:
        if not self.rows:
            self.notify("no results to export yet (g runs a report)", severity="warning")
            return

        def done(name: str | None) -> None:
            if not name:
                return
            target = self.session.root / name if not name.startswith(("/", "~")) else name
            writers = report_exporters()
            try:
                if isinstance(writers, Missing):
                    raise UsageError(str(writers))
                path = export_report(self.report_rows, target, writers, self._inputs())
            except MocaptermError as exc:
                self.notify(printable(str(exc)), severity="error")
                return
            except OSError as exc:
                self.notify(cannot_write(target, exc), severity="error")
                return
            self.notify(f"wrote {printable(path)}")

        self.app.push_screen(PromptDialog("Export the report to (.md, .csv or .json)",
                                          "compression-report.md"), done)


def _show(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return "" if value is None else str(value)
