"""The Library screen: the clip table with live filtering, the detail pane (metadata,
skeleton tree, validation messages, tags and note) and the live preview."""

from __future__ import annotations

import threading

from rich.text import Text
from textual import on, work
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.lazy import Lazy
from textual.screen import Screen
from textual.timer import Timer
from textual.widgets import Footer, Input, ProgressBar, Static, TabbedContent, TabPane

from ...errors import MocaptermError
from ...text import printable
from ..widgets.clip_detail import ClipDetail
from ..widgets.clip_table import ClipTable
from ..widgets.preview_pane import PreviewPane
from ..widgets.skeleton_tree import SkeletonTree
from .dialogs import PromptDialog
from .similar import SimilarDialog

FILTER_DELAY = 0.15     # s of quiet typing before the filter runs
LOAD_DELAY = 0.3        # s on a clip before its frames are read for the preview
FIRST_PAGE = 200        # clips shown at once on opening; the rest follow from a worker


class LibraryScreen(Screen):
    BINDINGS = [
        Binding("slash", "focus_filter", "Filter", tooltip="Filter: text or search syntax"),
        # esc leaves the player for the list (shown while the player has the keys), else
        # clears the filter: the first binding whose check_action allows it runs.
        Binding("escape", "back_to_list", "List", tooltip="Back to the clip list (from the player)"),
        Binding("escape", "clear_filter", "Clear filter", show=False, tooltip="Clear the filter"),
        Binding("t", "edit_tags", "Tags", tooltip="Edit tags"),
        Binding("n", "edit_note", "Note", show=False, tooltip="Edit the note"),
        Binding("d", "toggle_side", "Side pane", show=False, tooltip="Show or hide the side pane"),
        Binding("v", "next_tab", "Next tab", show=False, tooltip="Next tab of the side pane"),
        Binding("c", "compress", "Compress", tooltip="Compress the marked clips"),
        Binding("x", "transition", "Transition", show=False,
                tooltip="Transition between the marked clips"),
        Binding("u", "rescan", "Rescan", show=False, tooltip="Rescan the archive"),
        Binding("f", "similar", "Similar", show=False,   # 80 columns have no room left in the footer
                tooltip="List the clips most like this one and open one"),
    ]

    def __init__(self):
        super().__init__()
        self._filter_timer: Timer | None = None
        self._load_timer: Timer | None = None
        self._stop_scan = threading.Event()     # set when the app closes mid-scan
        self._play_when_loaded: int | None = None   # enter on a clip: focus the player
        self._failed_clip: int | None = None        # the clip whose read error was shown
        self.query_text = ""

    @property
    def session(self):
        return self.app.session

    def compose(self):
        yield Static(id="title")
        yield Input(placeholder="/ filter: words, format:bvh fps:>=60 duration:>10 tag:folk",
                    id="filter")
        yield Static(id="status")
        yield ProgressBar(id="scan-bar", show_eta=False)
        with Horizontal(id="main"):
            yield ClipTable(id="clips")
            with Vertical(id="side"):
                with TabbedContent(id="side-tabs"):
                    with TabPane("Details", id="tab-details"):
                        yield ClipDetail(id="detail")
                    with TabPane("Skeleton", id="tab-skeleton"):
                        yield Lazy(SkeletonTree(id="tree"))
                    with TabPane("Preview", id="tab-preview"):
                        yield Lazy(PreviewPane(id="preview"))
        yield Footer()

    def on_mount(self) -> None:
        self.query_one("#scan-bar").display = False
        # Text, not markup: a folder named "[red]x" is shown as it is
        self.query_one("#title", Static).update(Text(f"mocapterm · {printable(self.session.root.name)}"))
        self._first_page()
        self.query_one(ClipTable).focus()
        if self.app.scan_on_start:
            self.action_rescan()

    # --- the table -------------------------------------------------------------------------

    def _first_page(self) -> None:
        """Paint the first clips at once (in the table's order), then load them all."""
        table = self.query_one(ClipTable)
        order = f" sort:{'-' if table.sort_desc else ''}{table.sort_column}"
        table.set_clips(self.session.clips(order, limit=FIRST_PAGE))
        self._status()
        self._load_all()

    @work(thread=True, exclusive=True, group="list", exit_on_error=False)
    def _load_all(self) -> None:
        clips = self.session.clips(self.query_text)
        self.app.call_from_thread(self._show_all, clips)

    def _show_all(self, clips) -> None:
        table = self.query_one(ClipTable)
        if not self.query_text:     # typing began meanwhile: the filter has the last word
            table.set_clips(clips, table.current.id if table.current else None)
            self._status()

    def reload(self, keep: int | None = None) -> None:
        """Run the filter query again (after a scan, an edit, or typing)."""
        table = self.query_one(ClipTable)
        try:
            clips = self.session.clips(self.query_text)
        except MocaptermError as exc:
            self._status(str(exc), error=True)
            return
        current = table.current
        table.set_clips(clips, keep if keep is not None else (current.id if current else None))
        self._status()

    def _status(self, message: str = "", error: bool = False) -> None:
        table = self.query_one(ClipTable)
        total = self.session.catalog.count()
        clips = f"{total} clip{'s' * (total != 1)}"
        shown = f"{len(table.clips)} of {clips}" if self.query_text else clips
        marks = f" · {len(table.marked)} marked" if table.marked else ""
        text = message or f"{shown}{marks}"
        status = self.query_one("#status", Static)
        status.set_class(error, "error")
        status.update(text)

    @on(Input.Changed, "#filter")
    def _filter_changed(self, event: Input.Changed) -> None:
        if self._filter_timer is not None:
            self._filter_timer.stop()
        value = event.value
        self._filter_timer = self.set_timer(FILTER_DELAY, lambda: self._apply_filter(value))

    def _apply_filter(self, value: str) -> None:
        self.query_text = value.strip()
        self.reload()

    @on(Input.Submitted, "#filter")
    def _filter_done(self) -> None:
        if self._filter_timer is not None:
            self._filter_timer.stop()
        self._apply_filter(self.query_one("#filter", Input).value)
        self.query_one(ClipTable).focus()

    def action_focus_filter(self) -> None:
        self.query_one("#filter", Input).focus()

    def check_action(self, action: str, parameters: tuple) -> bool | None:
        # While the player has the keys, "esc List" takes the footer room of "/ Filter" (at
        # 80 columns Help and Quit must stay): esc first, then / filters.
        if action == "back_to_list":
            return self._player_focused()
        if action == "focus_filter":
            return not self._player_focused()
        return True

    def _player_focused(self) -> bool:
        preview = self._optional(PreviewPane)
        return preview is not None and preview.view is not None and self.focused is preview.view

    def action_back_to_list(self) -> None:
        """From the player back to the clip list, the filter kept."""
        self.query_one(ClipTable).focus()

    def action_clear_filter(self) -> None:
        box = self.query_one("#filter", Input)
        if box.value:
            box.value = ""
            self._apply_filter("")
        self.query_one(ClipTable).focus()

    # --- the highlighted clip ----------------------------------------------------------------

    @on(ClipTable.Highlighted)
    def _highlighted(self, event: ClipTable.Highlighted) -> None:
        clip = event.clip
        if clip is None or clip.id != self._failed_clip:
            self._failed_clip = None        # back on it later: said again
        detail = self.query_one(ClipDetail)
        detail.show(clip, self.session.details(clip) if clip else None)
        tree = self._optional(SkeletonTree)
        if clip is None:
            if tree is not None:
                tree.show_data(None)
            return
        if tree is not None:
            tree.show_names(self.session.details(clip)["joint_names"],
                            "joints" if clip.kind == "skeleton" else "markers")
        self._schedule_load(clip)

    def _schedule_load(self, clip) -> None:
        """Read the clip's frames once the cursor rests on it, if a pane shows them."""
        if self._load_timer is not None:
            self._load_timer.stop()
        side = self.query_one("#side")
        showing_frames = side.display and self.query_one(TabbedContent).active != "tab-details"
        if showing_frames and not clip.error and not clip.deleted:
            self._load_timer = self.set_timer(LOAD_DELAY, lambda: self._load(clip))

    @on(TabbedContent.TabActivated)
    def _tab_changed(self) -> None:
        clip = self.query_one(ClipTable).current
        if clip is not None:
            self._schedule_load(clip)

    @on(ClipTable.MarksChanged)
    def _marks(self) -> None:
        self._status()

    @on(ClipTable.Chosen)
    def _chosen(self, event: ClipTable.Chosen) -> None:
        self.query_one("#side").display = True
        self.query_one(TabbedContent).active = "tab-preview"
        self._play_when_loaded = event.clip.id
        self._load(event.clip)

    @work(thread=True, exclusive=True, group="load")
    def _load(self, clip) -> None:
        try:
            data = self.session.open_for_preview(clip)
        except MocaptermError as exc:
            self.app.call_from_thread(self._load_failed, clip, str(exc))
            return
        self.app.call_from_thread(self._loaded, clip, data)

    def _load_failed(self, clip, message: str) -> None:
        """Say it once for the clip under the cursor: resting on it, enter and the tab shown
        each read it."""
        if self._failed_clip != clip.id:
            self._failed_clip = clip.id
            self.notify(message, severity="error", timeout=6)

    def _loaded(self, clip, data) -> None:
        table = self.query_one(ClipTable)
        if table.current is None or table.current.id != clip.id:
            return          # the cursor moved on while the clip was read
        tree, preview = self._optional(SkeletonTree), self._optional(PreviewPane)
        if tree is not None:
            tree.show_data(data)
        if preview is not None:
            preview.show(data)
            if self._play_when_loaded == clip.id and preview.view is not None:
                preview.view.focus()        # its keys now: space plays, arrows step...
        self._play_when_loaded = None

    def on_descendant_focus(self) -> None:
        # The focused player's keys come first in the footer; Help and Quit then need the
        # room the palette hint takes at 80 columns (ctrl+p still opens the palette).
        playing = self._player_focused()
        self.query_one(Footer).show_command_palette = not playing
        self.refresh_bindings()     # "esc List" shows only while the player has the keys

    def _optional(self, cls):
        """A pane's widget, or None while it is still being mounted (they mount lazily)."""
        found = self.query(cls)
        return found.first() if found else None

    # --- editing -------------------------------------------------------------------------------

    def action_edit_tags(self) -> None:
        clip = self.query_one(ClipTable).current
        if clip is None:
            return

        def done(text: str | None) -> None:
            if text is None:
                return
            try:
                self.session.set_tags(clip, text.replace(",", " ").split())
            except MocaptermError as exc:
                self.notify(printable(str(exc)), severity="error")
                return
            self.reload(keep=clip.id)

        self.app.push_screen(PromptDialog(f"Tags of {printable(clip.name)} (space-separated)",
                                          " ".join(clip.tags)), done)

    def action_edit_note(self) -> None:
        clip = self.query_one(ClipTable).current
        if clip is None:
            return

        def done(text: str | None) -> None:
            if text is not None:
                self.session.set_note(clip, text)
                self.reload(keep=clip.id)

        self.app.push_screen(PromptDialog(f"Note on {printable(clip.name)}", clip.note, multiline=True), done)

    def action_next_tab(self) -> None:
        """Details -> Skeleton -> Preview -> Details (showing the side pane if hidden)."""
        self.query_one("#side").display = True
        tabs = self.query_one(TabbedContent)
        order = ["tab-details", "tab-skeleton", "tab-preview"]
        tabs.active = order[(order.index(tabs.active) + 1) % len(order)]

    def action_toggle_side(self) -> None:
        side = self.query_one("#side")
        side.display = not side.display

    # --- other screens ---------------------------------------------------------------------------

    def chosen_clips(self):
        table = self.query_one(ClipTable)
        marked = table.marked_clips()
        return marked or ([table.current] if table.current else [])

    def action_compress(self) -> None:
        self.app.selection = self.chosen_clips()
        self.app.switch_mode("compression")

    def action_transition(self) -> None:
        self.app.selection = self.chosen_clips()
        self.app.switch_mode("transition")

    # --- similar clips ---------------------------------------------------------------------------

    def action_similar(self) -> None:
        clip = self.query_one(ClipTable).current
        if clip is None or clip.error or clip.deleted:
            return
        self._status(f"looking for clips like {clip.name}…")
        self._find_similar(clip)

    @work(thread=True, exclusive=True, group="similar")
    def _find_similar(self, clip) -> None:
        def progress(done, total):     # clips not yet read in full are read first
            self.app.call_from_thread(self._status, f"reading clips for descriptors and QA: {done} of {total}…")
        try:
            matches = self.session.similar(clip, progress=progress)
        except MocaptermError as exc:
            self.app.call_from_thread(self._similar_failed, str(exc))
            return
        self.app.call_from_thread(self._similar_found, clip, matches)

    def _similar_failed(self, message: str) -> None:
        self._status()
        self.notify(message, severity="error", timeout=6)

    def _similar_found(self, clip, matches) -> None:
        self._status()
        self.reload(keep=clip.id)          # descriptors and QA may have just been read

        def opened(match) -> None:
            if match is not None:
                self.open_clip(match.path)

        self.app.push_screen(SimilarDialog(f"Clips like {clip.name}", matches), opened)

    def open_clip(self, path: str) -> None:
        """Put the cursor on a catalogued clip (clearing a filter that hides it) and preview it."""
        target = self.session.catalog.get(path)
        if target is None:
            return
        table = self.query_one(ClipTable)
        if target.id not in {c.id for c in table.clips}:
            self.query_one("#filter", Input).value = ""
            self.query_text = ""
            self.reload(keep=target.id)
        table.set_clips(table.clips, target.id)
        self._chosen(ClipTable.Chosen(table, target))

    # --- scanning --------------------------------------------------------------------------------

    def action_rescan(self) -> None:
        bar = self.query_one("#scan-bar", ProgressBar)
        bar.display = True
        bar.update(total=None, progress=0)
        self._status("scanning the archive…")
        self._scan()

    @work(thread=True, exclusive=True, group="scan")
    def _scan(self) -> None:
        def progress(done, total):
            self.app.call_from_thread(self.query_one("#scan-bar", ProgressBar).update,
                                      total=total or None, progress=done)
        try:
            report = self.session.rescan(progress, self._stop_scan)
        except MocaptermError as exc:
            self.app.call_from_thread(self._scanned, None, str(exc))
            return
        self.app.call_from_thread(self._scanned, report, "")

    def on_unmount(self) -> None:
        self._stop_scan.set()       # the scan keeps what it read; the next one resumes

    def _scanned(self, report, error: str) -> None:
        self.query_one("#scan-bar").display = False
        if report is None:
            self._status(error, error=True)
            return
        self.reload()
        if report.read or report.deleted:
            self.notify(f"scan: {report.new} new, {report.changed} changed, {report.deleted} "
                        f"deleted, {report.errors} with errors", timeout=4)
        if report.unreadable_folders:
            folders = report.unreadable_folders
            more = f" and {len(folders) - 1} more" if len(folders) > 1 else ""
            self.notify(f"scan could not list {printable(folders[0])}{more}; the clips "
                        "catalogued there are kept", severity="warning", timeout=8)
