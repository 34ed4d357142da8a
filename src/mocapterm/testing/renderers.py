"""Conformance checks of a renderer plugin (what docs/plugins.md promises a renderer does).

A renderer (``mocapterm.render.renderer.Renderer``) says whether it works here with
``available()`` (True, or a string saying why not) and draws ``render(frame, camera, size)``
as uint8 RGB [height, width, 3]. The checks draw frames of a real clip (the kit ships a
60-frame walk, ``sample_clip()``) with the camera ``mocapterm preview`` would use, and
find the figure by comparing the picture with the same frame drawn without its capsules.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from .errors import ConformanceError, time_limit

RENDER_SECONDS = 20.0
SIZES = ((160, 120), (97, 61))       # a terminal-sized picture and an odd, wide one
MIN_FIGURE_SHARE = 0.002             # the figure covers at least this share of the picture
MIN_CHANGED_SHARE = 0.001            # another pose or view changes at least this share
BOX_MARGIN_PX = 3                    # anti-aliasing and line widths around the figure's box

DATA = Path(__file__).parent / "data"


def sample_clip() -> Path:
    """A real clip the kit ships: the first 60 frames of a walk (BSD, see data/README.md)."""
    return DATA / "xia_angry_walk_60.bvh"


def resolve_renderer(renderer):
    """A renderer from itself or from its (possibly qualified) name."""
    if isinstance(renderer, str):
        from ..plugins import get_registry
        return get_registry("renderers").get(renderer)
    return renderer


def scene_of(clip=None):
    """A Scene of a clip (a path, a Motion or Markers; default the kit's sample)."""
    from ..io import load
    from ..render.scene import Scene
    if clip is None or isinstance(clip, (str, Path)):
        clip = load(clip or sample_clip())
    return Scene.from_data(clip)


def camera_for(scene, size, frame: int = 0):
    """The camera ``mocapterm preview`` uses: the whole clip in view, three-quarter yaw."""
    from ..render.framing import auto_camera
    return auto_camera(scene, size, frame=frame)


# --- the checks ---------------------------------------------------------------------------

def check_available(renderer) -> bool:
    """``available()`` never raises and gives True or a non-empty reason; True if usable."""
    renderer = resolve_renderer(renderer)
    try:
        ok = renderer.available()
    except Exception as exc:
        raise ConformanceError(f"{renderer.name}: available() raised {type(exc).__name__}: {exc}; "
                               "it must return True or a string saying why not") from exc
    if ok is True:
        return True
    if not isinstance(ok, str) or not ok.strip():
        raise ConformanceError(f"{renderer.name}: available() gave {ok!r}; expected True or a "
                               "non-empty string saying why it cannot run here")
    return False


def check_unavailable_is_refused(renderer) -> None:
    """An unavailable renderer asked for by name is a one-line UsageError with its reason."""
    from ..errors import UsageError
    from ..plugins import get_registry
    from ..render.renderer import choose_renderer, reset_choice
    renderer = resolve_renderer(renderer)
    reason = renderer.available()
    reg = get_registry("renderers")
    if reason is True or renderer.name not in reg or reg.get(renderer.name) is not renderer:
        return              # usable, or not the one its name gives: nothing to refuse
    reset_choice()
    try:
        choose_renderer(renderer.name, notice=None)
    except UsageError as exc:
        if reason not in str(exc):
            raise ConformanceError(f"{renderer.name}: refused without its reason: {exc}") from exc
        return
    finally:
        reset_choice()
    raise ConformanceError(f"{renderer.name}: unavailable ({reason}) but chosen by name")


def render(renderer, frame, camera, size) -> np.ndarray:
    """``renderer.render`` checked: uint8 RGB of the asked size, drawn in bounded time."""
    width, height = size
    with time_limit(RENDER_SECONDS, f"{renderer.name} render"):
        image = renderer.render(frame, camera, size)
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8:
        raise ConformanceError(f"{renderer.name}: render gave {type(image).__name__} "
                               f"{getattr(image, 'dtype', '')}; expected a uint8 numpy array")
    if image.shape != (height, width, 3):
        raise ConformanceError(f"{renderer.name}: render at {width}x{height} gave shape "
                               f"{image.shape}; expected ({height}, {width}, 3)")
    return image


def without_figure(frame):
    """The frame with no capsules (the ground and its shadows stay): its background."""
    none = np.zeros((0, 3), np.float32)
    return replace(frame, a=none, b=none, radius=np.zeros(0, np.float32), color=none)


def figure_mask(renderer, frame, camera, size) -> np.ndarray:
    """Pixels where the frame differs from the same frame without its figure."""
    image = render(renderer, frame, camera, size)
    empty = render(renderer, without_figure(frame), camera, size)
    return np.abs(image.astype(np.int16) - empty).max(axis=-1) > 8


def figure_box(frame, camera, size) -> tuple[int, int, int, int]:
    """Pixel box (x0, y0, x1, y1) of the capsules' ends and radii seen by the camera."""
    width, height = size
    ends = np.concatenate([frame.a, frame.b]).astype(float)
    radius = np.concatenate([frame.radius, frame.radius]).astype(float)
    clip = np.c_[ends, np.ones(len(ends))] @ camera.view_projection(width, height).T
    w = clip[:, 3]
    if (w <= camera.near).any():
        raise ConformanceError("the figure reaches behind the camera; use a camera that shows it")
    x = (clip[:, 0] / w + 1) / 2 * width
    y = (1 - clip[:, 1] / w) / 2 * height
    r = radius * camera.focal(height) / w + BOX_MARGIN_PX
    return (int(np.floor((x - r).min())), int(np.floor((y - r).min())),
            int(np.ceil((x + r).max())), int(np.ceil((y + r).max())))


def check_renders_size(renderer, frame, camera_of, sizes=SIZES) -> None:
    """uint8 RGB [height, width, 3] at every asked size (``camera_of(size)`` frames it)."""
    renderer = resolve_renderer(renderer)
    for size in sizes:
        render(renderer, frame, camera_of(size), size)


def check_figure_in_picture(renderer, frame, camera, size) -> None:
    """The figure is drawn (enough pixels differ from the picture without it), and where the
    camera sees it: inside the box of its projected capsules."""
    renderer = resolve_renderer(renderer)
    mask = figure_mask(renderer, frame, camera, size)
    width, height = size
    drawn = int(mask.sum())
    if drawn < MIN_FIGURE_SHARE * width * height:
        raise ConformanceError(f"{renderer.name}: the figure is missing: {drawn} of {width}x{height} "
                               "pixels differ from the picture without it")
    x0, y0, x1, y1 = figure_box(frame, camera, size)
    ys, xs = np.nonzero(mask)
    outside = int(((xs < x0) | (xs >= x1) | (ys < y0) | (ys >= y1)).sum())
    if outside > 0.02 * drawn:
        raise ConformanceError(f"{renderer.name}: {outside} of the figure's {drawn} pixels lie "
                               f"outside its projected box x {x0}..{x1}, y {y0}..{y1} (a wrong "
                               "projection, flipped axes or aspect?)")


def check_pictures_differ(renderer, first, second, what: str, min_share=MIN_CHANGED_SHARE) -> None:
    """Two (frame, camera, size) views give pictures that differ in enough pixels."""
    renderer = resolve_renderer(renderer)
    a, b = render(renderer, *first), render(renderer, *second)
    changed = int((np.abs(a.astype(np.int16) - b).max(axis=-1) > 8).sum())
    if changed < min_share * a.shape[0] * a.shape[1]:
        raise ConformanceError(f"{renderer.name}: {what} changed only {changed} pixels")


def check_frames_differ(renderer, scene, size=SIZES[0]) -> None:
    """The first and the middle frame of a clip give different pictures."""
    camera = camera_for(scene, size)
    first, middle = scene.frame(0, label=False), scene.frame(scene.n_frames // 2, label=False)
    check_pictures_differ(renderer, (first, camera, size), (middle, camera, size),
                          f"frame {middle.index} against frame 0")


def check_orbit_changes_picture(renderer, scene, size=SIZES[0], degrees: float = 90.0) -> None:
    """Orbiting the camera changes the picture, and the figure stays in it."""
    camera = camera_for(scene, size)
    frame = scene.frame(0, label=False)
    turned = camera.orbited(degrees)
    check_pictures_differ(renderer, (frame, camera, size), (frame, turned, size),
                          f"orbiting the camera by {degrees:g} degrees")
    check_figure_in_picture(renderer, frame, turned, size)


def run_renderer_checks(renderer, clip=None) -> None:
    """Every renderer check on one clip (default the kit's sample); an unavailable renderer
    passes when it says so cleanly."""
    renderer = resolve_renderer(renderer)
    if not check_available(renderer):
        check_unavailable_is_refused(renderer)
        return
    scene = scene_of(clip)
    frame = scene.frame(0, label=False)
    check_renders_size(renderer, frame, lambda size: camera_for(scene, size))
    for size in SIZES:
        check_figure_in_picture(renderer, frame, camera_for(scene, size), size)
    check_frames_differ(renderer, scene)
    check_orbit_changes_picture(renderer, scene)
