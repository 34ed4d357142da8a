"""Alignment, blend space and the built-in synthesizers."""

from __future__ import annotations

import numpy as np
import pytest

import mocapterm
from mocapterm.core import quat
from mocapterm.synthesis import Candidate, get_synthesizer, synthesizer_names
from mocapterm.synthesis.alignment import (align, from_blend_space, root_chain, to_blend_space,
                                           trajectory_joint)
from mocapterm.synthesis.base import Synthesizer
from mocapterm.synthesis.blending import quintic_decay, smooth_weights, spring_decay


@pytest.fixture(scope="module")
def salsa(corpus):
    return mocapterm.load(corpus / "bvh" / "60_01_scaled.bvh").slice(0, 600)


@pytest.fixture(scope="module")
def bandai(corpus):
    return mocapterm.load(corpus / "bvh" / "bandai_walk_happy_001.bvh")


def test_builtins_are_registered_synthesizers():
    assert {"crossfade", "linear", "inertialize", "cut"} <= set(synthesizer_names())
    for name in ("crossfade", "linear", "inertialize", "cut"):
        synth = get_synthesizer(name)
        assert isinstance(synth, Synthesizer) and synth.description and isinstance(synth.parameters, dict)


def test_trajectory_joint_finds_the_moving_joint(salsa, bandai):
    assert salsa.skeleton.names[trajectory_joint(salsa)] == "hip"                 # the root itself
    assert bandai.skeleton.names[trajectory_joint(bandai)] == "Hips"              # below a static root
    assert [bandai.skeleton.names[j] for j in root_chain(bandai.skeleton, trajectory_joint(bandai))] == \
        ["joint_Root", "Hips"]


@pytest.mark.parametrize("clip", ["salsa", "bandai"])
def test_blend_space_round_trips(clip, request):
    m = request.getfixturevalue(clip)
    chain = root_chain(m.skeleton, trajectory_joint(m))
    rot, pos = to_blend_space(m, chain)
    world_pos, world_rot = m.world()
    assert np.allclose(pos[:, chain[-1]], world_pos[:, chain[-1]])
    back_rot, back_pos = from_blend_space(rot, pos, chain)
    assert np.allclose(back_pos, m.translations, atol=1e-9)
    assert np.allclose(np.abs(np.sum(back_rot * m.rotations, -1)), 1.0, atol=1e-9)


def test_align_turns_about_up_and_moves_on_the_floor(bandai):
    moved = align(bandai, np.pi / 2, (10.0, 0.0, 5.0))
    p0, p1 = bandai.world_positions(), moved.world_positions()
    assert np.allclose(p0[..., 1], p1[..., 1])                           # heights unchanged
    expected = quat.rotate(quat.from_axis_angle(np.array([0, 1.0, 0]), np.pi / 2), p0) + [10.0, 0, 5.0]
    assert np.allclose(p1, expected, atol=1e-9)


def test_smooth_weights_are_flat_at_both_ends():
    w = smooth_weights(30)
    assert 0 < w[0] < 0.01 and 0.99 < w[-1] < 1 and np.all(np.diff(w) > 0)
    assert np.allclose(w + w[::-1], 1.0)


@pytest.mark.parametrize("method", ["crossfade", "linear", "inertialize", "cut"])
def test_blending_a_clip_with_itself_gives_it_back(salsa, method):
    t = Candidate(200, 200, 0.0, 36)
    frames = get_synthesizer(method).blend(salsa, salsa, t)
    assert frames.n_frames == 36
    assert np.allclose(frames.world_positions(), salsa.slice(200, 236).world_positions(), atol=1e-9)


def test_crossfade_goes_from_a_to_b(salsa):
    a, b = salsa, align(salsa, 0.0, (0.0, 0.0, 0.0))
    b.rotations[:, 5:] = quat.mul(quat.from_axis_angle(np.array([1.0, 0, 0]), 0.3), b.rotations[:, 5:])
    t = Candidate(100, 300, 0.0, 30)
    out = get_synthesizer("crossfade").blend(a, b, t)
    d_a = np.linalg.norm(out.world_positions() - a.slice(100, 130).world_positions(), axis=-1).mean(1)
    d_b = np.linalg.norm(out.world_positions() - b.slice(300, 330).world_positions(), axis=-1).mean(1)
    assert d_a[0] < d_b[0] and d_b[-1] < d_a[-1]


def test_inertialization_starts_on_a_and_keeps_its_velocity(salsa):
    a = salsa
    b = align(salsa, 0.05, (0.02, 0.0, 0.0))
    t = Candidate(150, 350, 0.0, 36)
    out = get_synthesizer("inertialize").blend(a, b, t)
    pa = a.world_positions()
    po = out.world_positions()
    assert np.allclose(po[0], pa[150], atol=1e-9)                 # the switch frame shows A
    # The step into the first frame carries on A's velocity (first order).
    assert np.abs((po[1] - po[0]) - (pa[151] - pa[150])).max() < 0.02
    # By the window's end the output is B's.
    assert np.abs(po[-1] - b.world_positions()[350 + 35]).max() < 0.01


def test_quintic_decay_meets_bollos_conditions():
    x0, v0 = np.array([1.0, -2.0, 0.5]), np.array([-0.5, 3.0, 1.0])
    t1 = 0.5
    dt = 1e-5
    x = quintic_decay(x0, v0, np.array([0.0, dt, t1 - dt, t1]), t1)
    assert np.allclose(x[0], x0)
    assert np.allclose((x[1] - x[0]) / dt, v0, atol=1e-3)
    assert np.allclose(x[-1], 0.0) and np.allclose(x[-2], 0.0, atol=1e-9)


def test_quintic_decay_can_start_with_an_acceleration():
    x0, v0, a0 = np.array([1.0, -2.0]), np.array([-0.5, 3.0]), np.array([4.0, -1.0])
    t1, dt = 0.5, 1e-3
    x = quintic_decay(x0, v0, np.array([-dt, 0.0, dt, t1 - 2 * dt, t1 - dt, t1]), t1, a0)
    assert np.allclose(x[1], x0) and np.allclose((x[2] - x[0]) / (2 * dt), v0, atol=1e-3)
    assert np.allclose((x[2] - 2 * x[1] + x[0]) / dt ** 2, a0, atol=1e-2)
    assert np.allclose(x[-3:], 0.0, atol=1e-5) and x[-1].tolist() == [0.0, 0.0]    # a triple zero


def test_inertialization_keeps_as_acceleration_at_the_switch(bandai):
    """The switch adds no acceleration step: the output's second difference there is A's
    (up to the decay's own jerk, small over a 1 s window), unlike Bollo's curve."""
    a = bandai
    b = align(bandai, 0.3, (5.0, 0.0, -3.0))
    t = Candidate(40, 120, 0.0, 30)
    frames = get_synthesizer("inertialize").blend(a, b, t)
    out = np.concatenate([a.world_positions()[38:40], frames.world_positions()[:2]])
    own = a.world_positions()[38:42]
    acc = lambda p: p[2:] - 2 * p[1:-1] + p[:-2]  # noqa: E731
    jump = np.abs(acc(out) - acc(own)).max()
    bollo = get_synthesizer("inertialize").blend(a, b, t, decay="bollo").world_positions()[:2]
    jump_bollo = np.abs(acc(np.concatenate([a.world_positions()[38:40], bollo])) - acc(own)).max()
    assert np.allclose(out[2], own[2], atol=1e-9)         # the switch frame shows A
    assert jump < 0.25 * jump_bollo


def test_spring_decay_is_critically_damped():
    x = spring_decay(np.array([1.0]), np.array([0.0]), np.linspace(0, 0.3, 50), 0.3)
    assert x[0, 0] == 1.0 and np.all(np.diff(x[:, 0]) <= 1e-12) and x[-1, 0] < 0.01


def test_cut_switches_at_the_middle(salsa):
    b = align(salsa, 0.0, (1.0, 0.0, 0.0))
    out = get_synthesizer("cut").blend(salsa, b, Candidate(100, 100, 0.0, 10))
    assert np.allclose(out.world_positions()[:5], salsa.slice(100, 105).world_positions())
    assert np.allclose(out.world_positions()[5:], b.slice(105, 110).world_positions())


def test_unknown_method_lists_the_installed_ones():
    with pytest.raises(mocapterm.PluginError, match="crossfade"):
        get_synthesizer("morph")


def test_bad_decay_is_a_usage_error(salsa):
    with pytest.raises(mocapterm.UsageError, match="decay"):
        get_synthesizer("inertialize").blend(salsa, salsa, Candidate(10, 10, 0.0, 5), decay="cubic")
