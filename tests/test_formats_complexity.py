"""The readers do their per-frame work in numpy: the Python calls a read makes do not grow
with the frame count (a Python loop over frames would multiply them)."""

import re
import warnings

import numpy as np

from mocapterm.core import quat

from mocapterm.core.markers import Markers
from mocapterm.formats.asfamc import read_amc
from mocapterm.formats.ase import read_ase
from mocapterm.formats.c3d import read_c3d, write_c3d
from mocapterm.formats.trc import read_trc

from .complexity import assert_flat


def flat(tmp_path, write, read, small: int = 1, large: int = 16, slack: int = 40):
    """assert_flat over files: write(path, n) makes an input n times longer."""
    def make(n):
        path = tmp_path / f"in{n}"
        write(path, n)
        return path
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert_flat(make, read, small=small, large=large, slack=slack)


def test_trc(corpus, tmp_path):
    lines = (corpus / "trc" / "Anto.trc").read_bytes().split(b"\n")
    head, rows = lines[:6], [ln for ln in lines[6:] if ln.strip()]
    flat(tmp_path, lambda p, n: p.write_bytes(b"\n".join(head + rows * n)), read_trc)


def test_c3d(tmp_path):
    rng = np.random.default_rng(0)

    def write(path, n):
        pos = rng.normal(size=(100 * n, 20, 3)) * 500
        pos[rng.random(pos.shape[:2]) < 0.1] = np.nan
        write_c3d(Markers([f"M{i}" for i in range(20)], 100.0, pos, "mm", "z"), path)
    flat(tmp_path, write, read_c3d)


def _longer_ase(text: str, times: int) -> str:
    """The scene played `times` times over: every sample repeated at later ticks."""
    last = int(re.search(r"\*SCENE_LASTFRAME (\d+)", text).group(1))
    span = (last + 1) * 160

    def repeat(m):
        lines = m.group(2).strip("\n").split("\n")
        out = []
        for k in range(times):
            for ln in lines:
                word, tick, rest = ln.split(None, 2)
                out.append(f"\t\t\t{word} {int(tick) + k * span}\t{rest}")
        return m.group(1) + "\n" + "\n".join(out) + "\n" + m.group(3)
    text = re.sub(r"(\*CONTROL_\w+_TRACK \{)\n(.*?)(\n\t\t\})", repeat, text, flags=re.S)
    return text.replace(f"*SCENE_LASTFRAME {last}", f"*SCENE_LASTFRAME {(last + 1) * times - 1}")


def test_ase(corpus, tmp_path):
    text = (corpus / "ase" / "CameraRollAnimWithChildObject.ase").read_text()
    (tmp_path / "x.ase").write_text(_longer_ase(text, 16))
    assert read_ase(tmp_path / "x.ase").n_frames == 16 * 301
    # relative rotations accumulate in a doubling scan: its calls grow with log2(samples)
    flat(tmp_path, lambda p, n: p.write_text(_longer_ase(text, n)), read_ase, slack=150)


def test_amc(corpus, tmp_path):
    raw = (corpus / "asfamc" / "backflip.amc").read_text()
    head, body = raw.split(":DEGREES\n", 1)
    asf = corpus / "asfamc" / "backflip.asf"
    # Euler angles become quaternions in cache-sized blocks (quat._BLOCK angle triples, a
    # dozen calls each): a loop over blocks of frames x joints, not over frames.
    samples = read_amc(corpus / "asfamc" / "backflip.amc", asf).rotations.shape[:2]
    blocks = 16 * samples[0] * samples[1] // quat._BLOCK + 1
    flat(tmp_path, lambda p, n: p.write_text(head + ":DEGREES\n" + body * n),
         lambda p: read_amc(p, asf), slack=40 + 12 * blocks)
