"""``mocapterm preview``: a frame in the terminal, PNG and GIF files, or the player."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import click
import numpy as np

from ..cli_read_options import read_option_flags
from ..errors import UsageError
from ..text import printable

PICTURE_DEFAULT = (640, 480)
MAX_PIXELS_SIDE = 4096
MAX_CELLS_SIDE = 1000
MAX_GIF_FRAMES = 3000
GIF_MAX_FPS = 50.0


@click.command()
@click.argument("file", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--frame", "frame_index", type=int, help="Frame to show, from 0 (default 0).")
@click.option("--time", "time_s", type=float, help="Time to show, in seconds (instead of --frame).")
@click.option("--size", help="WxH: pixels of --png/--gif pictures (default 640x480); "
                             "COLSxROWS cells in the terminal (default: fit the window).")
@click.option("--camera", "camera_text", metavar="YAW,PITCH,DIST",
              help="Degrees and a distance in file units or like 1.5x (times the fitted one); "
                   "empty parts stay automatic, e.g. '0,10' or ',,2x'.")
@click.option("--follow", is_flag=True, help="The camera follows the root.")
@click.option("--trail", metavar="NAME", help="Draw this joint's (or marker's) path; 'root' for the root.")
@click.option("--sticks", is_flag=True, help="Markers: draw sticks to each one's nearest neighbours.")
@click.option("--protocol", type=click.Choice(["auto", "halfblock", "sixel", "kitty"]), default="auto",
              show_default=True, help="Terminal picture protocol.")
@click.option("--renderer", "renderer_name", default="auto", show_default=True,
              help="gl, soft, a plugin's renderer (see mocapterm plugins), or auto: the best "
                   "that works here (a notice says when it falls back).")
@click.option("--png", type=click.Path(dir_okay=False, path_type=Path),
              help="Write the frame as a PNG (- for standard output).")
@click.option("--gif", type=click.Path(dir_okay=False, path_type=Path),
              help="Write an animated GIF (- for standard output).")
@click.option("--fps", type=float, help="GIF frames a second (default: the clip's, at most 25).")
@click.option("--from", "from_s", type=float, help="GIF start in seconds (default 0).")
@click.option("--to", "to_s", type=float, help="GIF end in seconds (default: the end).")
@click.option("--no-label", is_flag=True, help="No frame/time label in PNG and GIF pictures.")
@click.option("--play", is_flag=True, help="Play in the terminal (keys shown on screen; Q quits).")
@click.option("--format", "format_name", help="Read FILE as this format instead of detecting it.")
@click.option("--json", "as_json", is_flag=True, help="Print what was written as JSON.")
@read_option_flags
def preview(file, frame_index, time_s, size, camera_text, follow, trail, sticks, protocol,
            renderer_name, png, gif, fps, from_s, to_s, no_label, play, format_name, as_json,
            read_options):
    """Render FILE (skeleton or markers) offscreen: show a frame in the terminal, write a
    PNG or GIF, or --play it.

    Player keys: W/A/S/D orbit, Up/Down zoom, Left/Right step, space play/pause,
    Home/End first/last frame, +/- speed, R reset camera, F follow root, T trail,
    I/J/K/L pan, Q quit.

    JSON keys: file, renderer, frame, time_s, png, gif ({path, frames, fps}), played
    ({frames_drawn, fps, bytes_per_frame, protocol}).
    """
    from .. import io
    from ..outputs import check_outputs, inputs_of, is_stdout
    from .framing import CameraSpec
    from .renderer import choose_renderer

    if frame_index is not None and time_s is not None:
        raise UsageError("give --frame or --time, not both")
    inputs = inputs_of(file, read_options=read_options)
    check_outputs([png, gif], inputs)     # before the read and the rendering
    if as_json and any(p is not None and is_stdout(p) for p in (png, gif)):
        raise UsageError("--json and a picture on - (standard output) both print there; choose one")
    if play and not (os.isatty(0) and os.isatty(1)):
        raise UsageError("--play needs a terminal (stdin and stdout)")
    data = _open(file, format_name, read_options)
    if data.n_frames == 0:   # before the scene, which needs a frame to place the figure
        raise UsageError(f"{file}: the file has no frames to show")
    scene = _scene(data, sticks)
    index = _frame(scene, frame_index, time_s)
    trail_index = _trail(scene, trail)
    try:
        spec = CameraSpec.parse(camera_text, follow=follow)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    renderer = choose_renderer(None if renderer_name == "auto" else renderer_name)
    report = {"file": str(file), "renderer": renderer.name, "frame": index,
              "time_s": round(index / scene.fps, 6)}
    pixels = _size(size, MAX_PIXELS_SIDE, "--size") if (png or gif) and size else PICTURE_DEFAULT
    if png:
        _write_png(png, renderer, scene, spec, index, pixels, trail_index, not no_label, inputs)
        report["png"] = str(png)
    if gif:
        report["gif"] = _write_gif(gif, renderer, scene, spec, pixels, trail_index, not no_label,
                                   fps, from_s, to_s, inputs)
    if play:
        report["played"] = _play(scene, renderer, spec, protocol, trail_index, index,
                                 _size(size, MAX_CELLS_SIDE, "--size") if size and not (png or gif) else None)
    elif not (png or gif):
        cells = _size(size, MAX_CELLS_SIDE, "--size") if size else None
        _show_still(scene, renderer, spec, protocol, trail_index, index, cells, file)
    if as_json:
        click.echo(json.dumps(report, indent=2))


# --- arguments -----------------------------------------------------------------------------
def _open(file, format_name, read_options):
    """The file's data; a format that can (.mcz) opens it as frames decoded on demand, so
    the first frame shows without a whole-clip decode."""
    from .. import io
    fmt = io.format_named(format_name) if format_name else io.detect(file)
    opener = getattr(fmt, "open_frames", None)
    if opener is not None and not read_options:
        return opener(file)
    return io.load(file, format_name, **read_options)


def _scene(data, sticks: bool):
    from ..core.markers import Markers
    from .framing import marker_sticks
    from .scene import Scene
    if isinstance(data, Markers):
        pairs = marker_sticks(data.names, data.positions) if sticks else None
        return Scene.from_markers(data, sticks=pairs)
    return Scene.from_data(data)


def _frame(scene, frame_index, time_s) -> int:
    last = scene.n_frames - 1
    if scene.n_frames == 0:
        raise UsageError("the file has no frames to show")
    if time_s is not None:
        if not (np.isfinite(time_s) and 0 <= time_s <= scene.duration):
            raise UsageError(f"--time {time_s:g} is outside the clip (0 to {scene.duration:.3f} s)")
        return scene.frame_at(time_s)
    index = 0 if frame_index is None else frame_index
    if not 0 <= index <= last:
        raise UsageError(f"--frame {index} is outside the clip (frames 0 to {last})")
    return index


def _trail(scene, name: str | None) -> int | None:
    if name is None:
        return None
    if name == "root" and scene.root_index >= 0:
        return scene.root_index
    if name in scene.names:
        return scene.names.index(name)
    sample = ", ".join(scene.names[:8]) + (", ..." if len(scene.names) > 8 else "")
    raise UsageError(f"--trail: no joint or marker named {name!r} (names: {sample})")


def _size(text: str, limit: int, option: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise UsageError(f"{option} takes WxH, e.g. 640x480, got {text!r}") from None
    if not (1 <= w <= limit and 1 <= h <= limit):
        raise UsageError(f"{option} {w}x{h}: each side must be 1 to {limit}")
    return w, h


# --- outputs -------------------------------------------------------------------------------
def _picture(renderer, scene, spec, index, pixels, trail, label, camera=None):
    from .renderer import draw
    camera = camera or spec.camera(scene, pixels, frame=index)
    return draw(renderer, scene, camera, index, pixels, trail=trail, overlay=label)


def _write_png(path: Path, renderer, scene, spec, index, pixels, trail, label, inputs):
    from PIL import Image

    from ..io import atomic_output
    image = _picture(renderer, scene, spec, index, pixels, trail, label)
    with atomic_output(path, inputs, stdout_name="stdout.png") as tmp:
        Image.fromarray(image).save(tmp, format="PNG", optimize=True)


def _gif_frames(scene, fps, from_s, to_s) -> tuple[np.ndarray, float]:
    fps = min(scene.fps, 25.0) if fps is None else fps
    if not (np.isfinite(fps) and 0 < fps <= GIF_MAX_FPS):
        raise UsageError(f"--fps must be above 0 and at most {GIF_MAX_FPS:g}, got {fps:g}")
    start = 0.0 if from_s is None else from_s
    stop = scene.duration if to_s is None else to_s
    if np.isfinite(start) and start >= scene.duration:
        raise UsageError(f"--from {start:g} is past the end of the clip ({scene.duration:.3f} s)")
    if not (np.isfinite(start) and np.isfinite(stop) and 0 <= start < stop):
        raise UsageError(f"--from/--to must satisfy 0 <= from < to, got {start:g} and {stop:g}")
    times = np.arange(start, min(stop, scene.duration), 1.0 / fps)
    if len(times) > MAX_GIF_FRAMES:
        raise UsageError(f"the GIF would have {len(times)} frames (at most {MAX_GIF_FRAMES}): "
                         "use --from/--to or a lower --fps")
    return np.array([scene.frame_at(t) for t in times.tolist()], np.intp), fps


def _write_gif(path: Path, renderer, scene, spec, pixels, trail, label, fps, from_s, to_s,
               inputs) -> dict:
    from PIL import Image
    from rich.progress import Progress

    from ..io import atomic_output
    frames, fps = _gif_frames(scene, fps, from_s, to_s)
    camera = spec.camera(scene, pixels, frame=int(frames[0]))
    console = _stderr_console()   # no bar (nor its closing newline) where stderr is no terminal
    with Progress(transient=True, console=console, disable=not console.is_terminal) as progress:
        task = progress.add_task(f"GIF {printable(path.name)}", total=len(frames))

        def pictures():
            for i in frames.tolist():
                image = _picture(renderer, scene, spec, i, pixels, trail, label, camera)
                progress.advance(task)
                yield Image.fromarray(image)

        seq = pictures()
        first = next(seq)
        with atomic_output(path, inputs, stdout_name="stdout.gif") as tmp:
            first.save(tmp, format="GIF", save_all=True, append_images=seq,
                       duration=int(round(1000.0 / fps)), loop=0, disposal=1)
    return {"path": str(path), "frames": len(frames), "fps": fps}


def _stderr_console():
    from rich.console import Console
    return Console(stderr=True)


def _play(scene, renderer, spec, protocol, trail, index, cells) -> dict:
    from .player import Player
    from .terminal import detect_protocol
    chosen = detect_protocol(protocol, 0, 1)
    stats = Player(scene, renderer, protocol=chosen, camera=spec, trail=trail, cells=cells,
                   start_frame=index).run()
    return {"frames_drawn": stats.frames_drawn, "fps": round(stats.fps, 2),
            "bytes_per_frame": round(stats.bytes_per_frame, 1), "protocol": chosen}


def _show_still(scene, renderer, spec, protocol, trail, index, cells, file):
    """One frame printed at the cursor, fitted to the window, and a caption line."""
    from .renderer import draw
    from .terminal import encode_halfblock, encode_kitty, encode_sixel, layout, terminal_size
    from .terminal import detect_protocol
    tty = os.isatty(1)
    chosen = detect_protocol(protocol, 0 if os.isatty(0) else None, 1 if tty else None)
    term = terminal_size(1 if tty else None)
    lay = layout(chosen, term, cells, reserve_rows=2)
    camera = spec.camera(scene, (lay.width, lay.height), lay.pixel_aspect, index)
    image = draw(renderer, scene, camera, index, (lay.width, lay.height), trail=trail)
    out = sys.stdout.buffer
    if chosen == "halfblock":
        out.write(encode_halfblock(image).encode())
    elif chosen == "sixel":
        out.write(encode_sixel(image) + b"\n")
    else:
        out.write(encode_kitty(image, lay.cols, lay.rows) + b"\n" * lay.rows)
    out.write(f"{printable(file)}  frame {index}/{scene.n_frames - 1}  {index / scene.fps:.2f} s  "
              f"{renderer.name}\n".encode())
    out.flush()
