"""Derived copies of corpus clips for the insight tests: trimmed, resampled, noisy,
converted to another format, and the corpus' own second skeleton of take 05_20."""

from __future__ import annotations

import warnings

import numpy as np

from mocapterm import io
from mocapterm.core import quat, units
from mocapterm.core.markers import Markers

from .conftest import CORPUS

# Corpus clips of at least 4 s that a joint map names, across formats and skeletons.
SOURCES = ("bvh/01_01.bvh", "bvh/01_03.bvh", "bvh/05_20-daz.bvh", "bvh/05_20-mb.bvh",
           "bvh/131_01.bvh", "bvh/60_01_scaled.bvh", "bvh/61_01_scaled.bvh", "bvh/94_01.bvh",
           "bvh/Boxing_Toes.bvh", "bvh/samba_dancing.bvh", "bvh/bandai_kick_normal_001.bvh",
           "bvh/bandai_walk_happy_001.bvh", "bvh/bandai_bow_musical_001.bvh",
           "bvh/bandai_walk-turn-left_masculine_001.bvh", "bvh/Swagger.bvh",
           "asfamc/zombie.amc", "acl/27_06.acl.sjson", "acl/13_07.acl.sjson",
           "acl/104_30.acl.sjson", "ase/MotionCaptureROM.ase", "trc/Gait.trc")
OTHER_SKELETON = {"bvh/05_20-daz.bvh": "bvh/05_20-mb.bvh", "bvh/05_20-mb.bvh": "bvh/05_20-daz.bvh"}


def load(rel: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return io.load(CORPUS / rel)


def trimmed(data, share: float = 0.2):
    """The clip without ``share`` of its frames (three quarters of them at the start);
    returns it and the source frame it starts at."""
    start = int(round(data.n_frames * share * 0.75))
    stop = data.n_frames - int(round(data.n_frames * share * 0.25))
    return data.slice(start, stop), start


def resampled(data, fps: float = 30.0):
    return data.resample(fps) if hasattr(data, "resample") else data


def noisy(data, cm: float = 0.5, seed: int = 0):
    """0.5 cm of Gaussian noise on positions; on a skeleton, on the root's position and the
    equivalent on the rotations (0.3 degrees a joint and axis)."""
    rng = np.random.default_rng(seed)
    out = data.copy()
    if isinstance(data, Markers):
        out.positions = out.positions + rng.normal(0, cm * units.scale("cm", data.units), out.positions.shape)
        return out
    out.translations[:, 0] += rng.normal(0, cm * units.scale("cm", data.skeleton.units), out.translations[:, 0].shape)
    aa = rng.normal(0, np.radians(0.3), out.rotations.shape[:-1] + (3,))
    angle = np.linalg.norm(aa, axis=-1, keepdims=True)
    dq = np.concatenate([np.cos(angle / 2), np.sin(angle / 2) * aa / np.maximum(angle, 1e-12)], axis=-1)
    out.rotations = quat.mul(out.rotations, dq)
    out.euler_hint = None
    return out


def converted(data, rel: str, folder):
    """The clip saved in another format and read back: BVH to ACL SJSON, the rest to BVH;
    markers to C3D."""
    if isinstance(data, Markers):
        path = folder / (rel.replace("/", "_") + ".c3d")
    elif rel.endswith(".bvh"):
        path = folder / (rel.replace("/", "_") + ".acl.sjson")
    else:
        path = folder / (rel.replace("/", "_") + ".bvh")
    io.save(data, path)
    return load_path(path)


def load_path(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return io.load(path)


def derived(rel: str, data, folder) -> list[tuple[str, object, float]]:
    """(kind, clip, where the copy starts in the source in 30 Hz frames) for one source."""
    out = []
    t, start = trimmed(data)
    out.append(("trimmed", t, start * 30.0 / data.fps))
    if data.fps != 30:
        out.append(("resampled", resampled(data), 0.0))
    out.append(("noisy", noisy(data), 0.0))
    out.append(("converted", converted(data, rel, folder), 0.0))
    if rel in OTHER_SKELETON:
        out.append(("other skeleton", load(OTHER_SKELETON[rel]), 0.0))
    return out
