"""SimilarDialog: the clips most like the highlighted one, best first; enter opens one."""

from __future__ import annotations

from textual.binding import Binding
from textual.containers import Vertical
from textual.screen import ModalScreen
from textual.widgets import Label, OptionList
from textual.widgets.option_list import Option


class SimilarDialog(ModalScreen):
    """Dismisses with the chosen match (a ``library.similar.Match``) or None."""

    DEFAULT_CSS = """
    SimilarDialog { align: center middle; }
    SimilarDialog > Vertical { width: 80%; max-width: 100; height: auto; max-height: 80%;
                               border: round $accent; background: $surface; padding: 0 1; }
    SimilarDialog OptionList { height: auto; max-height: 20; }
    """
    BINDINGS = [Binding("escape", "cancel", "Cancel")]

    def __init__(self, title: str, matches: list):
        super().__init__()
        self.title_text, self.matches = title, matches

    def compose(self):
        with Vertical():
            yield Label(self.title_text, id="similar-title")
            if self.matches:
                yield OptionList(*[Option(f"{m.score:.3f}  {m.path}  frames {m.start}:{m.end}", id=str(i))
                                   for i, m in enumerate(self.matches)], id="similar-list")
            else:
                yield Label("no similar clips in the catalogue", id="similar-none")
            yield Label("enter open · esc cancel", id="similar-hint")

    def on_option_list_option_selected(self, event: OptionList.OptionSelected) -> None:
        self.dismiss(self.matches[int(event.option.id)])

    def action_cancel(self) -> None:
        self.dismiss(None)
