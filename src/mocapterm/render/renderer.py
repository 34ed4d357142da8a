"""The Renderer protocol, and choosing a renderer among the registered ones.

A renderer plugin registers an object with ``name``, ``priority`` (higher is preferred),
``description``, ``available()`` (True, or a string that says why it cannot run here) and
``render(frame, camera, size)`` returning a uint8 RGB array [height, width, 3].
``choose_renderer()`` takes the highest-priority available one and says in one line when
it had to fall back.
"""

from __future__ import annotations

import sys
from typing import Callable, Protocol, runtime_checkable

import numpy as np

from ..errors import UsageError
from ..plugins import get_registry
from .camera import Camera
from .scene import Frame, Scene


@runtime_checkable
class Renderer(Protocol):
    name: str
    priority: int
    description: str

    def available(self) -> "bool | str":
        """True when this renderer works here, else the reason it does not."""

    def render(self, frame: Frame, camera: Camera, size: tuple[int, int]) -> np.ndarray:
        """The frame seen by the camera: uint8 RGB [height, width, 3]."""


def renderers() -> list[Renderer]:
    """Registered renderers, preferred first."""
    return sorted(get_registry("renderers"), key=lambda r: -int(getattr(r, "priority", 0)))


def _stderr_notice(text: str) -> None:
    print(f"notice: {text}", file=sys.stderr, flush=True)


def choose_renderer(name: str | None = None,
                    notice: Callable[[str], None] | None = _stderr_notice) -> Renderer:
    """The renderer called ``name``, or with ``None``/"auto" the best available one.

    A named renderer that cannot run raises UsageError with the reason; in auto mode each
    unavailable better renderer is skipped with one ``notice`` line (once a process).
    """
    from ..services.context import active
    key = name or "auto"
    return active().chosen_renderer(key, lambda: _named(key) if key != "auto" else _best(notice))


def _named(name: str) -> Renderer:
    renderer = get_registry("renderers").get(name)
    ok = renderer.available()
    if ok is not True:
        raise UsageError(f"renderer {name} is not available: {ok}")
    return renderer


def _best(notice) -> Renderer:
    skipped = []
    for renderer in renderers():
        ok = renderer.available()
        if ok is True:
            if skipped and notice:
                notice(f"{'; '.join(skipped)}; using the {renderer.name} renderer")
            return renderer
        skipped.append(f"{renderer.name} renderer unavailable: {ok}")
    raise UsageError("no renderer is available: " + ("; ".join(skipped) or "none installed"))


def reset_choice() -> None:
    """Forget the renderers the active context chose (after plugins changed; tests)."""
    from ..services.context import active
    active().forget_renderers()


def draw(renderer: Renderer, scene: Scene, camera: Camera, index: int, size: tuple[int, int],
         colors=None, trail: int | None = None, overlay: bool = False) -> np.ndarray:
    """Frame ``index`` of the scene as an RGB array (the camera follows the root if set),
    with the frame/time label written in when ``overlay``."""
    frame = scene.frame(index, colors=colors, trail=trail, label=overlay)
    image = renderer.render(frame, camera.resolved(scene.root_track, index), size)
    if overlay and frame.label:
        from .overlay import write_label
        image = write_label(image, frame.label, frame.palette.text)
    return image
