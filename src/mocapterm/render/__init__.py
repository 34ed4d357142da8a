"""Previews: skeletons and markers rendered offscreen and shown in the terminal.

- ``Scene`` (scene.py): a Motion or Markers as capsules, frame by frame; ``Camera``
  (camera.py) and ``auto_camera`` / ``CameraSpec`` (framing.py) to look at it.
- Renderers are plugins (``register_renderers``): ``gl`` (moderngl, EGL; gl.py) and
  ``soft`` (numpy; soft.py), chosen by ``choose_renderer`` (renderer.py).
- ``terminal``: half-block, sixel and kitty output and protocol detection; ``player``:
  the interactive ``--play`` loop; ``widget.MotionView``: the Textual widget.

Names are imported on first use, so loading the plugin (every CLI start) stays cheap.
"""

from .._lazy import lazy_exports

_EXPORTS = {
    "Camera": ".camera", "CameraSpec": ".framing", "auto_camera": ".framing",
    "Renderer": ".renderer", "choose_renderer": ".renderer", "draw": ".renderer",
    "renderers": ".renderer", "Frame": ".scene", "Scene": ".scene",
}
__getattr__, __all__ = lazy_exports(__name__, _EXPORTS)
