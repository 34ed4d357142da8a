"""mocapterm-wire: a renderer that draws the skeleton as a wireframe, bones as lines and
joints as dots, with numpy only.

mocapterm loads this module through the entry point "wire" (group "mocapterm") and calls
its hooks; this one registers one renderer. See wireframe.py for the renderer itself.
"""

from mocapterm.plugins import hookimpl

from .wireframe import WireRenderer

__all__ = ["WireRenderer"]
__version__ = "0.1.0"


@hookimpl
def register_renderers(register):
    register(WireRenderer())
