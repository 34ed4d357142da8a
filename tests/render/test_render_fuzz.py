"""Fuzzing what the preview reads: mutated real files through `mocapterm preview`,
degenerate geometry through both renderers, garbage terminal replies and --camera text.
Only the project's one-line errors may come out, in bounded time."""

import time

import numpy as np
import pytest
from click.testing import CliRunner

import mocapterm
from mocapterm.cli import cli
from mocapterm.core.markers import Markers
from mocapterm.render import CameraSpec, Scene, auto_camera, draw
from mocapterm.render.gl import GLRenderer
from mocapterm.render.soft import SoftRenderer
from mocapterm.render.terminal.detect import parse_reply

from ..conftest import CORPUS, SAMPLE_DATA

RENDERERS = [GLRenderer(), SoftRenderer()]


def mutations(data: bytes, rng, n: int):
    """Truncations, garbage bytes, huge numbers, NaN text, deleted delimiters."""
    motion_at = data.find(b"MOTION")
    for i in range(n):
        kind = i % 6
        b = bytearray(data)
        if kind == 0:
            b = b[: int(rng.integers(1, len(b)))]
        elif kind == 1:
            at = int(rng.integers(0, len(b) - 8))
            b[at:at + 8] = bytes(rng.integers(0, 256, 8).tolist())
        elif kind == 2:
            at = int(rng.integers(motion_at, len(b) - 1))
            b[at:at] = b" 1e308 -9e307 "
        elif kind == 3:
            at = int(rng.integers(motion_at, len(b) - 1))
            b[at:at] = b" nan inf -inf "
        elif kind == 4:
            for ch in (b"{", b"}", b"\n"):
                at = b.find(ch, int(rng.integers(0, len(b))))
                if at >= 0:
                    del b[at]
        else:
            at = int(rng.integers(0, motion_at))
            b[at:at] = b"\x00\xff" * 4
        yield kind, bytes(b)


@pytest.mark.corpus
def test_mutated_files_give_a_picture_or_one_line(tmp_path):
    rng = np.random.default_rng(2024)
    sources = [CORPUS / "bvh" / "walk-cycle.bvh", SAMPLE_DATA / "xia_angry_walk.bvh"]
    runner = CliRunner()
    for source in sources:
        for i, (kind, data) in enumerate(mutations(source.read_bytes(), rng, 18)):
            path = tmp_path / f"m{i}.bvh"
            path.write_bytes(data)
            out = tmp_path / f"m{i}.png"
            start = time.monotonic()
            res = runner.invoke(cli, ["preview", str(path), "--png", str(out), "--size", "64x48",
                                      "--frame", "0"])
            assert time.monotonic() - start < 20, f"mutation {kind} took too long"
            if res.exit_code == 0:
                assert out.exists()
            else:
                assert res.exit_code == 1, (kind, res.output, res.exception)
                line = res.stderr.strip()
                assert line.startswith("error: ") and "\n" not in line, (kind, line)
                assert "internal error" not in line, (kind, line)
                assert not out.exists()


def _motion_like(base, positions_scale=1.0, nan_frames=(), n=5):
    m = base.take(np.arange(n) % base.n_frames)
    m.translations[:, 0] *= positions_scale
    for f in nan_frames:
        m.rotations[f, 1:] = np.nan
    return m


@pytest.mark.parametrize("case", ["huge", "nan", "tiny", "single", "all_nan_markers", "one_marker",
                                  "empty_markers"])
def test_degenerate_geometry_still_renders(case):
    base = mocapterm.load(SAMPLE_DATA / "xia_angry_walk.bvh")
    if case == "huge":
        data = _motion_like(base, 1e30)
    elif case == "nan":
        data = _motion_like(base, nan_frames=(1, 2, 3))
    elif case == "tiny":
        data = _motion_like(base, 1e-30)
        data.skeleton.offsets *= 1e-30
    elif case == "single":
        data = base.take([0])
    elif case == "all_nan_markers":
        data = Markers(["a", "b"], 30.0, np.full((4, 2, 3), np.nan))
    elif case == "one_marker":
        data = Markers(["a"], 30.0, np.zeros((3, 1, 3)))
    else:
        data = Markers([], 30.0, np.zeros((3, 0, 3)))
    scene = Scene.from_data(data)
    assert np.isfinite(scene.figure_size) and scene.figure_size > 0
    assert np.isfinite(scene.bounds).all() or case == "huge"
    for renderer in RENDERERS:
        for index in range(min(scene.n_frames, 3)):
            img = draw(renderer, scene, auto_camera(scene, (48, 36)), index, (48, 36),
                       trail=0 if scene.points.shape[1] else None)
            assert img.shape == (36, 48, 3) and img.dtype == np.uint8


def test_garbage_terminal_replies():
    rng = np.random.default_rng(11)
    real = [b"\x1b[?62;4;6;22c", b"\x1b_Gi=31;OK\x1b\\\x1b[?62c"]
    for _ in range(3000):
        if rng.random() < 0.5:
            data = bytes(rng.integers(0, 256, rng.integers(0, 64)).tolist())
        else:
            r = bytearray(real[int(rng.integers(0, 2))])
            del r[int(rng.integers(0, len(r)))]
            r[int(rng.integers(0, len(r)))] = int(rng.integers(0, 256))
            data = bytes(r)
        assert parse_reply(data) in (None, "sixel", "kitty")


def test_garbage_camera_text():
    rng = np.random.default_rng(5)
    alphabet = list("0123456789.,-+xeEnaif ")
    for _ in range(3000):
        text = "".join(rng.choice(alphabet, rng.integers(0, 14)).tolist())
        try:
            spec = CameraSpec.parse(text)
        except ValueError:
            continue
        assert spec.scale > 0 and (spec.distance is None or spec.distance > 0)
        assert spec.pitch is None or abs(spec.pitch) <= 89
