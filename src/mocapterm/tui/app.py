"""MocaptermApp: the archive browser. Modes: library, compression, transition, plugins."""

from __future__ import annotations

import threading
from functools import partial

from textual.app import App, SystemCommand
from textual.binding import Binding
from textual.worker import Worker, WorkerState

from ..services.context import AppContext, active
from .screens.help import HelpScreen
from .screens.library import LibraryScreen
from .session import ArchiveSession

MODE_TITLES = {"library": "Library", "compression": "Compression", "transition": "Transition",
               "plugins": "Plugins"}


class MocaptermApp(App):
    CSS_PATH = "app.tcss"
    TITLE = "mocapterm"
    MODES = {"library": LibraryScreen, "compression": lambda: _compression_screen(),
             "transition": lambda: _transition_screen(), "plugins": lambda: _plugins_screen()}
    DEFAULT_MODE = "library"
    # The footer keeps to what fits 80 columns beside a screen's own keys; the rest are in
    # the help screen (tooltip: the longer text) and the command palette.
    BINDINGS = [
        Binding("1", "switch_mode('library')", "Library", show=False),
        Binding("2", "switch_mode('compression')", "Compress", show=False),
        Binding("3", "switch_mode('transition')", "Transition", show=False),
        Binding("4", "switch_mode('plugins')", "Plugins", show=False),
        Binding("question_mark,f1", "help", "Help", tooltip="Help: every key"),
        Binding("q", "quit", "Quit"),
        Binding("ctrl+p", "command_palette", "Palette", show=False),
    ]

    def __init__(self, archive, catalog=None, *, scan_on_start: bool = True,
                 context: AppContext | None = None):
        super().__init__()
        self.context = context or active()      # plugins, registries, the job runner
        self.session = ArchiveSession(archive, catalog, self.context)
        self.scan_on_start = scan_on_start
        self.selection: list = []      # clips the library passes to the other screens
        # Long work that takes a cancel event (reports, scans), set on exit: the job runner
        # then stops its workers instead of finishing the files in their hands.
        self.cancel_on_exit: set[threading.Event] = set()

    def exit(self, *args, **kwargs) -> None:
        for event in list(self.cancel_on_exit):
            event.set()
        super().exit(*args, **kwargs)

    def action_help(self) -> None:
        if not isinstance(self.screen, HelpScreen):
            self.push_screen(HelpScreen())

    def get_system_commands(self, screen):
        """The palette offers every mode and every key-bound action of the screen shown."""
        yield from super().get_system_commands(screen)
        for mode, title in MODE_TITLES.items():
            yield SystemCommand(f"Go to {title}", f"switch to the {title} screen",
                                partial(self.switch_mode, mode))
        yield SystemCommand("Help: keys", "every key of every screen", self.action_help)
        for node in _binding_nodes(screen):
            for binding in getattr(node, "BINDINGS", []):
                if isinstance(binding, Binding) and binding.description:
                    yield SystemCommand(binding.tooltip or binding.description, f"key {binding.key}",
                                        partial(node.run_action, binding.action))

    def on_worker_state_changed(self, event: Worker.StateChanged) -> None:
        """A bug in a worker is shown, never a crash (project errors are handled in place)."""
        if event.state == WorkerState.ERROR and event.worker.error is not None:
            err = event.worker.error
            self.notify(f"{type(err).__name__}: {err}", title="internal error", severity="error",
                        timeout=10)


def _binding_nodes(screen) -> list:
    """The screen and the focused widget with its ancestors below the screen: whose keys
    work now (the footer hides some of them; the palette offers them all)."""
    nodes, node = [screen], screen.focused
    while node is not None and node is not screen:
        nodes.append(node)
        node = node.parent
    return nodes


# Screens other than the library are imported when first shown (a faster start).

def _compression_screen():
    from .screens.compression import CompressionScreen
    return CompressionScreen()


def _transition_screen():
    from .screens.transition import TransitionScreen
    return TransitionScreen()


def _plugins_screen():
    from .screens.plugins import PluginsScreen
    return PluginsScreen()
