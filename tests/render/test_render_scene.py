"""The scene built from real clips: which links are bones, the joint that carries the
figure, the ground under the feet, radii, up axes."""

import warnings

import numpy as np
import pytest

import mocapterm
from mocapterm.core.kinematics import bones
from mocapterm.render.scene import Scene, nice_spacing, to_y_up

from ..conftest import SAMPLE_DATA, corpus_files


def dropped(path):
    motion = mocapterm.load(path)
    scene = Scene.from_data(motion)
    sk = motion.skeleton
    names = sk.names + [f"{sk.names[j]}_end" for j in sk.end_sites]
    rest = sk.rest_positions(include_end_sites=True)
    drawn = {tuple(link) for link in scene.links.tolist()}
    out = {(names[p], names[c]) for p, c in bones(sk).tolist()
           if (p, c) not in drawn and np.linalg.norm(rest[c] - rest[p]) > 1e-6}
    return scene, out


def test_helper_links_are_not_bones(corpus):
    scene, out = dropped(corpus / "bvh" / "bandai_walk_happy_001.bvh")
    assert out == {("joint_Root", "Hips")}, "the floor reference root carries the hips"
    assert scene.names[scene.root_index] == "Hips", "following tracks the hips, not the floor root"
    scene, out = dropped(SAMPLE_DATA / "ase_motion_capture_rom.ase")
    assert out == {("Bip01", "Bip01 Schritte")}, "the Biped's footsteps helper"
    for name in ("Brekel_03_11_2016_15_47_42_body1.bvh", "walk-cycle.bvh", "01_01.bvh"):
        assert dropped(corpus / "bvh" / name)[1] == set(), f"{name}: every bone drawn"


def test_the_ground_is_under_the_feet_of_every_corpus_clip(corpus):
    paths = [p for p in corpus_files("bvh", "*.bvh") if p.name != "t-pose.bvh"]
    paths += [SAMPLE_DATA / "ase_motion_capture_rom.ase", SAMPLE_DATA / "btk_eb015pr.c3d",
              SAMPLE_DATA / "btk_motek_ballet.trc"]
    for path in paths:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")         # header/data disagreements the readers note
            scene = Scene.from_data(mocapterm.load(path))
        lowest = np.nanmin(scene.points[..., 1], axis=1)
        below = lowest < scene.ground.height - 0.02 * scene.figure_size
        assert below.mean() <= 0.02, f"{path.name}: the figure sinks into the ground"
        standing = np.median(lowest) - scene.ground.height
        assert standing < 0.15 * scene.figure_size, f"{path.name}: the figure floats"


def test_radii_are_thin_for_fingers_and_joints_fatter_than_bones(corpus):
    motion = mocapterm.load(corpus / "bvh" / "samba_dancing.bvh")
    scene = Scene.from_data(motion)
    names = scene.names
    link_r = dict(zip((names[c] for c in scene.links[:, 1] if c < len(names)), scene.link_radius))
    assert link_r["Beta:LeftHandIndex2"] < 0.5 * link_r["Beta:LeftForeArm"]
    joint = {n: scene.point_radius[i] for i, n in enumerate(names)}
    assert joint["Beta:LeftForeArm"] > link_r["Beta:LeftForeArm"]


@pytest.mark.parametrize("up", ["x", "y", "z"])
def test_to_y_up_is_a_rotation_taking_up_to_y(up):
    axis = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}[up]
    assert np.allclose(to_y_up(np.array(axis, float), up), [0, 1, 0])
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(2, 3))
    ra, rb = to_y_up(a, up), to_y_up(b, up)
    assert np.isclose(ra @ rb, a @ b) and np.allclose(np.cross(ra, rb), to_y_up(np.cross(a, b), up))
    with pytest.raises(ValueError):
        to_y_up(a, "w")


@pytest.mark.parametrize("x, want", [(42.5, 50), (0.3, 0.5), (7, 10), (1.0, 1.0), (0.0, 1.0), (float("nan"), 1.0)])
def test_grid_spacing(x, want):
    assert nice_spacing(x) == pytest.approx(want)


@pytest.mark.corpus
def test_a_clip_without_frames_makes_an_empty_scene():
    """The browser builds the scene of any clip it lists; one of no frames must not crash
    it (the skeleton's end sites still count as points)."""
    import mocapterm
    from mocapterm.render import Scene
    from ..conftest import CORPUS
    motion = mocapterm.load(CORPUS / "bvh" / "walk-cycle.bvh").slice(0, 0)
    scene = Scene.from_data(motion)
    assert scene.n_frames == 0 and len(scene.point_radius) == motion.n_joints + len(motion.skeleton.end_sites)
