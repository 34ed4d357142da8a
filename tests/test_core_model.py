"""Skeleton, Motion, Markers, units and forward kinematics."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import mocapterm
from mocapterm.core import Markers, Motion, Skeleton, kinematics, quat, units
from mocapterm.errors import MocaptermError

from .complexity import assert_flat
from .conftest import corpus_files


def chain_skeleton(n=4, units_="cm"):
    return Skeleton([f"j{i}" for i in range(n)], [-1] + list(range(n - 1)),
                    np.tile([0.0, 10.0, 0.0], (n, 1)), {n - 1: np.array([0.0, 5.0, 0.0])}, units=units_)


def random_motion(sk, frames=20, seed=0):
    rng = np.random.default_rng(seed)
    rot = quat.normalize(rng.normal(size=(frames, sk.n_joints, 4)))
    trans = np.broadcast_to(sk.offsets, (frames, sk.n_joints, 3)).copy()
    trans[:, 0] = rng.normal(size=(frames, 3))
    return Motion(sk, 30.0, rot, trans)


@st.composite
def skeletons(draw):
    n = draw(st.integers(1, 12))
    parents = [-1] + [draw(st.integers(0, j - 1)) for j in range(1, n)]
    offs = np.array([draw(st.tuples(*[st.floats(-50, 50)] * 3)) for _ in range(n)])
    return Skeleton([f"b{j}" for j in range(n)], parents, offs)


@settings(max_examples=60)
@given(sk=skeletons())
def test_fk_of_identity_pose_is_the_rest_pose(sk):
    rot = quat.identity((3, sk.n_joints))
    trans = np.broadcast_to(sk.offsets, (3, sk.n_joints, 3))
    pos, wrot = kinematics.forward_arrays(sk.parents, rot, trans)
    assert np.allclose(pos, sk.rest_positions()[None], atol=1e-9)
    assert np.allclose(wrot, quat.identity((3, sk.n_joints)))


def matrix_fk_frame(motion, f):
    """An independent FK: 4x4 homogeneous matrices chained joint by joint for one frame."""
    sk = motion.skeleton
    world = []
    for j in range(sk.n_joints):
        m = np.eye(4)
        m[:3, :3] = quat.to_matrix(motion.rotations[f, j])
        m[:3, 3] = motion.translations[f, j]
        world.append(m if sk.parents[j] < 0 else world[sk.parents[j]] @ m)
    return np.array([w[:3, 3] for w in world])


@pytest.mark.corpus
@pytest.mark.parametrize("path", corpus_files("bvh", "94_01.bvh", "samba_dancing.bvh",
                                              "Brekel_*.bvh", "bandai_walk_happy_001.bvh"),
                         ids=lambda p: p.name)
def test_fk_matches_an_independent_matrix_chain(path):
    m = mocapterm.load(path)
    pos = m.world_positions()
    for f in (0, m.n_frames // 2, m.n_frames - 1):
        assert np.allclose(pos[f], matrix_fk_frame(m, f), atol=1e-9 * max(1, m.skeleton.rest_height()))


@pytest.mark.corpus
def test_fk_matches_pybvh_on_cmu_dance():
    pybvh = pytest.importorskip("pybvh")
    path = corpus_files("bvh", "94_01.bvh")[0]
    ours = mocapterm.load(path).world_positions()
    theirs = np.asarray(pybvh.read_bvh_file(path).joint_positions())
    assert np.allclose(ours, theirs, atol=1e-9)


@pytest.mark.corpus
@pytest.mark.parametrize("with_scales", [False, True])
def test_c_accelerator_and_numpy_fk_agree(with_scales):
    if kinematics._c_fk is None:
        pytest.skip("the C accelerator is not built here")
    m = mocapterm.load(corpus_files("bvh", "94_01.bvh")[0]).slice(0, 400)
    sc = np.random.default_rng(2).uniform(0.5, 2, m.translations.shape) if with_scales else None
    c = kinematics.forward_arrays(m.skeleton.parents, m.rotations, m.translations, sc, use_c=True)
    n = kinematics.forward_arrays(m.skeleton.parents, m.rotations, m.translations, sc, use_c=False)
    assert np.allclose(c[0], n[0], atol=1e-10) and np.allclose(c[1], n[1], atol=1e-12)


def test_fk_with_scales_scales_child_offsets():
    sk = chain_skeleton(3)
    m = random_motion(sk, 5)
    m.rotations[:] = quat.identity((5, 3))
    m.translations[:, 0] = 0
    m.scales = np.ones((5, 3, 3))
    m.scales[:, 0] = 2.0
    pos = m.world_positions()
    assert np.allclose(pos[:, 1], [0, 20, 0]) and np.allclose(pos[:, 2], [0, 40, 0])


def test_end_sites_follow_their_joint():
    sk = chain_skeleton(3)
    m = random_motion(sk)
    p = m.world_positions(include_end_sites=True)
    pos, rot = m.world()
    assert p.shape == (m.n_frames, 4, 3)
    assert np.allclose(p[:, 3], pos[:, 2] + quat.rotate(rot[:, 2], [0, 5, 0]))


def test_fk_makes_no_python_loop_over_frames():
    sk = chain_skeleton(6)
    assert_flat(lambda n: random_motion(sk, n), lambda m: m.world_positions(include_end_sites=True))


def test_motion_slicing_concatenation_and_copy():
    m = random_motion(chain_skeleton(), 30)
    a, b = m.slice(0, 10), m.slice(10)
    c = Motion.concatenate([a, b])
    assert np.array_equal(c.rotations, m.rotations) and c.n_frames == 30
    assert m.time_slice(0.5, 1.0).n_frames == 15
    d = m.copy()
    d.rotations[:] = 0
    assert not np.array_equal(d.rotations, m.rotations)


def test_concatenate_rejects_other_skeletons_naming_joints():
    m = random_motion(chain_skeleton(3))
    other = Skeleton(["j0", "x1", "j2"], [-1, 0, 1], np.zeros((3, 3)))
    n = Motion(other, 30.0, m.rotations, m.translations)
    with pytest.raises(MocaptermError, match="j1"):
        Motion.concatenate([m, n])
    with pytest.raises(MocaptermError, match="fps"):
        Motion.concatenate([m, Motion(m.skeleton, 60.0, m.rotations, m.translations)])


def test_resample_keeps_keys_and_slerps_between():
    m = random_motion(chain_skeleton(), 41)
    down = m.resample(7.5)                     # every 4th frame of the 30 fps take
    assert down.n_frames == 11
    assert np.allclose(np.abs(np.sum(down.rotations * m.rotations[::4], -1)), 1)
    up = m.resample(60.0)
    assert up.n_frames == 81
    mid = quat.slerp(m.rotations[3], m.rotations[4], 0.5)
    assert np.allclose(np.abs(np.sum(up.rotations[7] * mid, -1)), 1)
    assert np.allclose(up.translations[7], (m.translations[3] + m.translations[4]) / 2)


def test_skeleton_validates_its_arrays():
    with pytest.raises(ValueError):
        Skeleton(["a", "b"], [1, -1], np.zeros((2, 3)))      # parent after child
    with pytest.raises(ValueError):
        Skeleton(["a", "a"], [-1, 0], np.zeros((2, 3)))
    sk = chain_skeleton()
    assert sk.signature() == chain_skeleton().signature()
    assert sk.children(0) == [1] and sk.roots == [0] and list(sk.depths()) == [0, 1, 2, 3]


@pytest.mark.parametrize("height,unit", [(1.72, "m"), (172.0, "cm"), (1700.0, "mm"),
                                         (67.0, "in"), (30.0, "cmu"), (0.05, "unknown"),
                                         (float("nan"), "unknown")])
def test_unit_inference_from_height(height, unit):
    assert units.infer_from_height(height) == unit


def test_units_convert_and_reject_unknown_names():
    assert units.scale("cm", "m") == 0.01 and units.scale("Millimeters", "cm") == 0.1
    with pytest.raises(ValueError):
        units.canonical("furlong")


def test_markers_basics_and_from_motion():
    m = random_motion(chain_skeleton(), 12)
    mk = Markers.from_motion(m)
    assert mk.n_markers == 5 and mk.names[-1] == "j3_end" and mk.units == "cm"
    pos = mk.positions.copy()
    pos[2, 1, 0] = np.nan
    gappy = Markers(mk.names, 30.0, pos)
    assert np.isnan(gappy.positions[2, 1]).all() and gappy.gaps().sum() == 1
    assert gappy.slice(0, 4).n_frames == 4
    assert gappy.resample(60).n_frames == 23
