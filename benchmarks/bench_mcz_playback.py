"""Playing a .mcz straight from the file: time to the first frame, against decoding the
whole clip first (what `preview --play` and the TUI did before frames were decoded on demand).

    python benchmarks/bench_mcz_playback.py     # prints a Markdown table with ratios

The clip: a 10-minute take (72 320 frames at 120 fps, 31 joints) made of the first 640
frames of CMU 01_01 played 113 times, written with vbr at its defaults in 64-frame chunks
(every chunk decodes alone, so the file is a valid .mcz of that length). Timed from opening
the file to the first half-block frame's bytes (100 x 40 cells, software renderer), in a
fresh state each run; then 240 frames stepped through the clip in the player.
Target (issue 13): first frame < 100 ms for a 10-minute take.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

from common import CORPUS, ROOT, machine, ms, table

sys.path.insert(0, str(ROOT))

import mocapterm  # noqa: E402
from mocapterm.codecs import container, get_codec  # noqa: E402
from mocapterm.codecs.base import ClipHeader, Encoded  # noqa: E402
from mocapterm.render.player import Player  # noqa: E402
from mocapterm.render.scene import Scene  # noqa: E402
from mocapterm.render.soft import SoftRenderer  # noqa: E402

CELLS = (100, 40)
REPEATS = 113


def ten_minute_take(path: Path) -> int:
    take = mocapterm.load(CORPUS / "bvh" / "01_01.bvh").slice(0, 640)
    codec = get_codec("vbr")
    params = codec.resolve({})
    enc = codec.encode(take, params)
    header = ClipHeader.of(take)
    header.n_frames = take.n_frames * REPEATS
    long = Encoded(enc.codec_data, enc.chunks * REPEATS, enc.chunk_frames * REPEATS)
    path.write_bytes(container.pack(header, "vbr", params, long, motion=take))
    return header.n_frames


def first_frame(path: Path, lazy: bool, null: int) -> tuple[float, Player]:
    t = time.perf_counter()
    data = container.McZFile(path) if lazy else mocapterm.load(path)
    scene = Scene.from_data(data)
    player = Player(scene, SoftRenderer(), protocol="halfblock", cells=CELLS, out_fd=null, in_fd=null)
    os.write(null, player.render_frame())
    return time.perf_counter() - t, player


def stepping(player: Player, null: int) -> float:
    """Seconds a frame while stepping 240 frames 300 apart (a new chunk nearly every frame)."""
    t = time.perf_counter()
    for i in range(240):
        player.state.seek(300 * i)
        os.write(null, player.render_frame())
    return (time.perf_counter() - t) / 240


def main() -> None:
    null = os.open(os.devnull, os.O_WRONLY)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "ten_minutes.mcz"
        frames = ten_minute_take(path)
        first_frame(path, True, null)                           # imports and caches warm
        lazy = min(first_frame(path, True, null)[0] for _ in range(5))
        whole = min(first_frame(path, False, null)[0] for _ in range(2))
        _, player = first_frame(path, True, null)
        step = stepping(player, null)
        decoded = player.scene.points.decoded
    rows = [{"clip": f"{frames} frames ({frames / 120 / 60:.1f} min), {path.stat().st_size if path.exists() else 0}",
             "first frame, decoded on demand": ms(lazy), "first frame, whole clip decoded": ms(whole),
             "ratio": f"{whole / lazy:.0f}x", "a frame, stepping 300 apart": ms(step)}]
    rows[0]["clip"] = f"{frames} frames ({frames / 120 / 60:.1f} min)"
    print(f"# .mcz playback ({machine()})\n")
    print(table(rows, list(rows[0])))
    print(f"\nchunks decoded for the first frame and 240 steps: {decoded}")


if __name__ == "__main__":
    main()
