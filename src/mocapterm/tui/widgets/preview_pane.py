"""PreviewPane: a frame around the preview player.

The player (and the renderer behind it) is imported and mounted on the first clip shown,
not at start-up: opening the library does not wait for it.
"""

from __future__ import annotations

from textual.containers import Container
from textual.widgets import Static


class PreviewPane(Container):
    """Holds a MotionView (``load(data)``, its own play/step/orbit/zoom keys)."""

    DEFAULT_CSS = """
    PreviewPane { height: 1fr; }
    PreviewPane > .preview-idle { color: $text-muted; padding: 1; }
    """

    def __init__(self, title: str = "", *, eager: bool = False, **kwargs):
        super().__init__(**kwargs)
        self.title = title
        self.eager = eager          # mount the player at once (screens other than the library)
        self.view = None

    def compose(self):
        yield Static(f"{self.title or 'preview'}: nothing shown yet", classes="preview-idle")

    def on_mount(self) -> None:
        if self.eager:
            self._ensure_view()

    @property
    def available(self) -> bool:
        return self.view is not None

    def _ensure_view(self) -> bool:
        """Mount the player on first use."""
        if self.view is None:
            from ...render.widget import MotionView
            self.remove_children()
            self.view = MotionView()
            self.mount(self.view)
        return True

    def show(self, data, joint_colors=None) -> None:
        """Show ``data`` (a Motion or Markers); ``joint_colors`` [J, 3] floats in 0..1."""
        if data is None or not self._ensure_view():
            return
        self.view.load(data)
        self.view.colors = joint_colors      # None: the player's own (left/right) colours
