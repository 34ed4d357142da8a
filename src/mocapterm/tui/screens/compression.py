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

from ...codecs.params import parse_params, split_items
from ...codecs.report import EXPORTERS, ReportRow, roundtrip
from ...errors import MocaptermError
from ...services.compression import compress_task, report as run_report
from ..export import cannot_write, export_report
from ..widgets.error_chart import ErrorChart
from ..widgets.preview_pane import PreviewPane
from .dialogs import PromptDialog

COLUMNS = ("clip", "codec", "ratio", "bits", "max_error", "p99_error")
HEADINGS = {"clip": "clip", "codec": "codec", "ratio": "ratio", "bits": "bits/joint/sample",
            "max_error": "max cm", "p99_error": "p99 cm"}


def installed_codecs(ctx) -> list:
    """The codecs the context's plugins registered (one a name)."""
    return list(ctx.registry("codecs"))


def write_container(target: Path, source: Path, codec: str, params: dict) -> None:
    """``source`` compressed by ``codec`` into the .mcz file ``target`` (atomically)."""
    compress_task(str(source), str(target), codec, params, {})


def normalize_row(row: ReportRow) -> dict:
    """A report row in the keys this screen shows (figures of a failed row are None)."""
    ok = row.error is None
    return {"clip": row.path, "codec": row.codec,
            "ratio": row.ratio_acl if ok else None,
            "bits": row.bits_per_joint_sample if ok else None,
            "max_error": row.max_error_cm if ok else None,
            "p99_error": row.p99_error_cm if ok else None,
            "error": row.error}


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
        self.codecs: dict = {}              # name -> codec, filled in compose

    @property
    def session(self):
        return self.app.session

    def compose(self):
        yield Static("Compression", id="title")
        with Horizontal(id="comp"):
            with Vertical(id="comp-controls"):
                yield Label("Codecs")
                self.codecs = {c.name: c for c in installed_codecs(self.app.context)}
                names = sorted(self.codecs)
                yield SelectionList[str](*[(n, n, i == 0) for i, n in enumerate(names)], id="codecs")
                yield Label("Parameters (name=value)")
                yield Input(placeholder="e.g. max_error=0.01 vbr.chunk_frames=32", id="params")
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

    def _describe(self, message: str = "") -> None:
        self.query_one("#comp-state", Static).update(message or f"{self._chosen()} · g runs the report")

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
        if self.cancel_event is not None:
            self.notify("a report is running: esc cancels it", severity="warning")
            return
        names = list(self.query_one("#codecs", SelectionList).selected)
        clips = self._clips()
        try:
            params = parse_params(split_items(self.query_one("#params", Input).value), names,
                                  where="parameter", lookup=self.codecs.__getitem__)
            for name in names:
                self.codecs[name].resolve(params[name])     # bad values said before any work
        except MocaptermError as exc:
            self._describe(str(exc))
            return
        if not names or not clips:
            self._describe("choose at least one codec and one readable skeleton clip")
            return
        self.rows, self.report_rows, self.params = [], [], params
        self.query_one("#results", DataTable).clear()
        bar = self.query_one("#comp-progress", ProgressBar)
        bar.display = True
        bar.update(total=len(clips) * len(names), progress=0)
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
        try:
            rows = run_report(self.app.context, paths, names, params, progress=progress,
                              cancel=self.cancel_event)
        except MocaptermError as exc:
            self.app.call_from_thread(self._finished, None, str(exc))
            return
        note = self._write_containers(rows, params) if write_mcz else ""
        self.app.call_from_thread(self._finished, rows, note)

    def _write_containers(self, rows, params) -> str:
        """An .mcz beside each clip a codec compressed: NAME.CODEC.mcz; says how it went (the
        results stand even where the archive cannot be written)."""
        written = 0
        for row in rows:
            if row.error or not row.path:
                continue
            source = Path(row.path)
            target = source.with_name(f"{source.stem}.{row.codec}.mcz")
            try:
                write_container(target, source, row.codec, params.get(row.codec, {}))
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

    def action_export(self) -> None:
        if not self.rows:
            self.notify("no results to export yet (g runs a report)", severity="warning")
            return

        def done(name: str | None) -> None:
            if not name:
                return
            target = self.session.root / name if not name.startswith(("/", "~")) else name
            try:
                path = export_report(self.report_rows, target, EXPORTERS)
            except MocaptermError as exc:
                self.notify(str(exc), severity="error")
                return
            except OSError as exc:
                self.notify(cannot_write(target, exc), severity="error")
                return
            self.notify(f"wrote {path}")

        self.app.push_screen(PromptDialog("Export the report to (.md, .csv or .json)",
                                          "compression-report.md"), done)


def _show(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return "" if value is None else str(value)
