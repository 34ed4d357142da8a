"""C3D files of segment rotations and no points (the ROTATION group, markerless output such
as Theia3D's) read as a skeleton motion. The test files are written by ezc3d (which reads
them too) from the world poses of a real capture: CMU 01_01's segments, in millimetres,
with Theia3D's segment names."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from mocapterm import io
from mocapterm.core import quat
from mocapterm.testing import check_info

ezc3d = pytest.importorskip("ezc3d")

# Theia3D's segment names for the CMU joints that start them.
SEGMENTS = {"pelvis_4X4": "Hips", "l_thigh_4X4": "LeftUpLeg", "l_shank_4X4": "LeftLeg",
            "l_foot_4X4": "LeftFoot", "r_thigh_4X4": "RightUpLeg", "r_shank_4X4": "RightLeg",
            "r_foot_4X4": "RightFoot", "torso_4X4": "Spine1", "head_4X4": "Head",
            "l_uarm_4X4": "LeftArm", "r_uarm_4X4": "RightArm"}
FRAMES = 240


def _world_poses(corpus):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        src = io.load(corpus / "bvh" / "01_01.bvh").slice(0, FRAMES)
    pos, rot = src.world()
    idx = [src.skeleton.index(j) for j in SEGMENTS.values()]
    to_mm = {"cm": 10.0, "m": 1000.0, "in": 25.4}.get(src.skeleton.units, 1.0)
    return src, pos[:, idx] * to_mm, rot[:, idx]


def write_rotations_c3d(path, positions, rotations, fps, reliability=None):
    """A C3D with no points and a ROTATION group (ezc3d's writer)."""
    frames, segments = positions.shape[:2]
    m = np.zeros((4, 4, segments, frames))
    m[:3, :3] = quat.to_matrix(rotations).transpose(2, 3, 1, 0)      # [F, S, 3, 3] -> [3, 3, S, F]
    m[:3, 3] = positions.transpose(2, 1, 0)
    m[3, 3] = 1.0
    if reliability is not None:
        m[:, :, reliability.T < 0] = np.nan      # ezc3d writes NaN matrices for missing ones
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [float(fps)]
    c.add_parameter("POINT", "UNITS", ["mm"])
    c["data"]["points"] = np.zeros((4, 0, frames))
    c["data"]["rotations"] = m
    c.add_parameter("ROTATION", "LABELS", list(SEGMENTS))
    c.add_parameter("ROTATION", "RATE", [float(fps)])
    c.write(str(path))


@pytest.fixture()
def theia(corpus, tmp_path):
    src, pos, rot = _world_poses(corpus)
    path = tmp_path / "theia.c3d"
    write_rotations_c3d(path, pos, rot, src.fps)
    return path, pos, rot, src.fps


def test_rotations_read_as_a_skeleton_motion(theia):
    path, pos, rot, fps = theia
    motion = io.load(path)
    assert motion.skeleton.names == list(SEGMENTS)
    assert (motion.n_frames, motion.fps, motion.skeleton.units, motion.skeleton.up_axis) == (FRAMES, fps, "mm", "z")
    world_pos, world_rot = motion.world()
    np.testing.assert_allclose(world_pos, pos, atol=1e-2)        # float32 in the file
    assert np.degrees(quat.angle(world_rot, rot)).max() < 1e-3


def test_rotations_match_what_ezc3d_reads(theia):
    path = theia[0]
    mats = ezc3d.c3d(str(path))["data"]["rotations"]           # [4, 4, S, F]
    motion = io.load(path)
    np.testing.assert_allclose(quat.to_matrix(motion.rotations), mats[:3, :3].transpose(3, 2, 0, 1), atol=1e-6)
    np.testing.assert_allclose(motion.translations, mats[:3, 3].transpose(2, 1, 0), atol=1e-3)


def test_read_info_agrees_with_a_full_read(theia):
    check_info(io.format_named("c3d"), theia[0])
    info = io.info(theia[0])
    assert (info.kind, info.frames, info.joints) == ("skeleton", FRAMES, len(SEGMENTS))


def test_missing_samples_hold_the_last_pose(corpus, tmp_path):
    src, pos, rot = _world_poses(corpus)
    reliability = np.zeros(pos.shape[:2])
    reliability[100:120, 1] = -1                 # the left thigh lost for 20 frames
    path = tmp_path / "gaps.c3d"
    write_rotations_c3d(path, pos, rot, src.fps, reliability)
    motion = io.load(path)
    assert motion.meta["c3d_missing_samples"] == 20
    np.testing.assert_allclose(motion.translations[100:120, 1], np.repeat(pos[99:100, 1], 20, axis=0), atol=1e-2)
    np.testing.assert_allclose(motion.translations[120, 1], pos[120, 1], atol=1e-2)
    assert np.isfinite(motion.rotations).all()
