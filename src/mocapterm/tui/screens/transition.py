"""The Transition screen: clip A, then a clip B with the same skeleton, the best transition
candidates and their costs, a preview of the seam, and saving the result."""

from __future__ import annotations

from textual import on, work
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import Screen
from textual.widgets import DataTable, Footer, Input, Label, Select, Static

from ...errors import MocaptermError, UsageError
from ...synthesis import find_transitions, make_transition, synthesizer_names
from ..export import cannot_write
from ..widgets.preview_pane import PreviewPane
from .dialogs import PromptDialog

MAX_OPTIONS = 500       # clips offered in a picker (the library filter narrows the rest)
SEAM_LEAD_S = 0.5       # the seam preview starts this long before the transition


SEAM_METRICS = ("seam_jerk_ratio", "pose_jump_cm", "foot_skating_cm_s")   # shown first


def seam_summary(metrics: dict, count: int = 3) -> str:
    """'seam jerk ratio 0.636 · pose jump cm 7.38 · ...': the telling numbers first."""
    keys = [k for k in SEAM_METRICS if k in metrics] + [k for k in metrics if k not in SEAM_METRICS]
    numbers = [(k, metrics[k]) for k in keys if isinstance(metrics[k], (int, float))][:count]
    return " · ".join(f"{k.replace('_', ' ')} {v:.3g}" for k, v in numbers)


def candidate_row(c) -> dict:
    return {"frame_a": c.frame_a, "frame_b": c.frame_b, "window": c.window, "cost": c.cost}


class TransitionScreen(Screen):
    BINDINGS = [
        # As on the Compression screen, g runs and e writes: f and s belong to the seam's
        # player (follow, orbit), whose keys win while it has the focus.
        Binding("g", "find", "Find transitions"),
        Binding("p", "preview", "Preview seam"),
        Binding("e", "save", "Save result"),
        Binding("escape", "leave_field", "Leave the field", show=False),
    ]

    def __init__(self):
        super().__init__()
        self.candidates: list = []
        self.result = None
        self._clips: dict[int, object] = {}
        self._filled_for: list[int] | None = None   # the library's choice the pickers show

    @property
    def session(self):
        return self.app.session

    def compose(self):
        yield Static("Transition", id="title")
        with Horizontal(id="trans"):
            with Vertical(id="trans-controls"):
                yield Label("Clip A")
                yield Select([], id="clip-a", prompt="choose clip A")
                yield Label("Clip B (same skeleton)")
                yield Select([], id="clip-b", prompt="choose clip B")
                yield Label("Method")
                methods = synthesizer_names()
                yield Select([(m, m) for m in methods], id="method", allow_blank=False,
                             value="crossfade" if "crossfade" in methods else methods[0])
                yield Label("Candidates · window (s)")
                with Horizontal(id="trans-numbers"):
                    yield Input("5", id="count", type="integer")
                    yield Input("0.5", id="window", type="number")
            with Vertical(id="trans-results"):
                yield Static(id="trans-state")
                yield DataTable(id="candidates", cursor_type="row", zebra_stripes=True)
                yield PreviewPane("seam", id="seam", eager=True)
        yield Footer()

    def on_mount(self) -> None:
        table = self.query_one("#candidates", DataTable)
        for label in ("#", "frame A", "frame B", "window", "cost (cm)"):
            table.add_column(label)
        self._fill_a()

    def on_screen_resume(self) -> None:
        if self._filled_for != self._selection_ids():
            self._fill_a()          # a new choice in the library; else keep the pair and results

    def _selection_ids(self) -> list[int]:
        return [c.id for c in self.app.selection]

    @on(Input.Submitted, "#count, #window")
    def _numbers_done(self) -> None:
        self.action_find()          # g types into the field: enter finds from there

    def _state(self, text: str = "") -> None:
        self.query_one("#trans-state", Static).update(
            text or "choose A and B, then g finds the best transitions")

    def _fill_a(self) -> None:
        self._filled_for = self._selection_ids()
        chosen = [c for c in self.app.selection if c.kind == "skeleton" and not c.error]
        pool = chosen or self.session.clips("kind:skeleton -has:error")[:MAX_OPTIONS]
        self._clips.update({c.id: c for c in pool})
        select = self.query_one("#clip-a", Select)
        select.set_options([(c.path, c.id) for c in pool])
        if pool:
            select.value = pool[0].id
        self._state()

    @on(Select.Changed, "#clip-a")
    def _a_changed(self, event: Select.Changed) -> None:
        clip = self._clips.get(event.value)
        select_b = self.query_one("#clip-b", Select)
        if clip is None:
            select_b.set_options([])
            return
        partners = self.session.same_skeleton(clip)[:MAX_OPTIONS]
        self._clips.update({c.id: c for c in partners})
        select_b.set_options([(c.path, c.id) for c in partners])
        others = [c for c in partners if c.id != clip.id]
        if partners:
            select_b.value = (others or partners)[0].id

    def _pair(self):
        a = self._clips.get(self.query_one("#clip-a", Select).value)
        b = self._clips.get(self.query_one("#clip-b", Select).value)
        return a, b

    def action_find(self) -> None:
        a, b = self._pair()
        if a is None or b is None:
            self._state("choose clip A and clip B first")
            return
        try:
            count = max(1, int(self.query_one("#count", Input).value or 5))
            window = float(self.query_one("#window", Input).value or 0.5)
        except ValueError:
            self._state("candidates must be a whole number and the window a number of seconds")
            return
        self._state(f"searching {a.name} → {b.name}…")
        self._find(a, b, count, window)

    @work(thread=True, exclusive=True, group="transition", exit_on_error=False)
    def _find(self, a, b, count, window) -> None:
        try:
            motion_a, motion_b = self.session.load(a), self.session.load(b)
            found = list(find_transitions(motion_a, motion_b, count, window))
        except MocaptermError as exc:
            self.app.call_from_thread(self._state, f"no transition: {exc}")
            return
        self.app.call_from_thread(self._found, found, a, b)

    def _found(self, found, a, b) -> None:
        self.candidates = found
        table = self.query_one("#candidates", DataTable)
        table.clear()
        for i, c in enumerate(found, 1):
            row = candidate_row(c)
            cost = row["cost"]
            table.add_row(str(i), str(row["frame_a"]), str(row["frame_b"]), str(row["window"] or ""),
                          f"{cost:.4g}" if isinstance(cost, (int, float)) else str(cost))
        self._state(f"{len(found)} candidates for {a.name} → {b.name} · p previews, e saves")
        if found:
            table.focus()

    def action_preview(self) -> None:
        if not self.candidates:
            self.notify("no candidates yet (g finds them)", severity="warning")
            return
        row = self.query_one("#candidates", DataTable).cursor_row
        a, b = self._pair()
        method = self.query_one("#method", Select).value
        options = {} if method is Select.NULL else {"method": method}
        self._make(a, b, self.candidates[max(0, row)], options)

    @work(thread=True, exclusive=True, group="transition", exit_on_error=False)
    def _make(self, a, b, candidate, options) -> None:
        try:
            motion, report = make_transition(self.session.load(a), self.session.load(b),
                                             candidate, **options)
        except MocaptermError as exc:
            self.app.call_from_thread(self._state, f"cannot make the transition: {exc}")
            return
        self.app.call_from_thread(self._made, motion, report)

    def _made(self, motion, report) -> None:
        self.result = motion
        pane = self.query_one("#seam", PreviewPane)
        pane.show(motion)
        if pane.view is not None:
            pane.view.action_seek(max(0, int(report.window[0]) - int(motion.fps * SEAM_LEAD_S)))
        shown = seam_summary(report.metrics or {})
        self._state(f"result: {motion.n_frames} frames{' · ' + shown if shown else ''} · e saves it")

    def action_leave_field(self) -> None:
        if isinstance(self.focused, Input):
            self.query_one("#clip-a").focus()   # out of the field: g, 1-4 and q work again

    def action_save(self) -> None:
        if self.result is None:
            self.notify("preview a candidate first (p)", severity="warning")
            return
        a, b = self._pair()

        def done(name: str | None) -> None:
            if not name:
                return
            from ... import io
            target = self.session.root / name if not name.startswith(("/", "~")) else name
            try:
                io.save(self.result, target)
            except (MocaptermError, UsageError) as exc:
                self.notify(str(exc), severity="error")
                return
            except OSError as exc:
                self.notify(cannot_write(target, exc), severity="error")
                return
            self.notify(f"wrote {target}; u in the library adds it to the catalogue")

        self.app.push_screen(PromptDialog("Save the transition as", f"{a.name}_to_{b.name}.bvh"), done)
