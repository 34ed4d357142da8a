"""What is particular to the wire renderer: lines where the bones project, the near plane
and the picture's edges, and the cost of a picture."""

import numpy as np
import pytest

from mocapterm.render.camera import Camera
from mocapterm.render.palette import Palette
from mocapterm.render.scene import Frame, Ground
from mocapterm.testing import python_lines

import mocapterm_wire
from mocapterm_wire import WireRenderer
from mocapterm_wire.wireframe import clip_to_box

PALETTE = Palette()
WHITE = (1.0, 1.0, 1.0)
# A camera on +Z looking at the origin: world x is picture x, world y picture up.
FRONT = Camera(yaw=0.0, pitch=0.0, distance=4.0, fov=40.0)


def frame_of(a, b, radius=0.01, ground_at=-100.0):
    a, b = np.asarray(a, np.float32).reshape(-1, 3), np.asarray(b, np.float32).reshape(-1, 3)
    none = np.zeros((0, 3), np.float32)
    ground = Ground(ground_at, (0.0, 0.0), 1.0, 0.5, 1.0, none, none, np.zeros(0, np.float32))
    return Frame(0, 0.0, 1, a, b, np.full(len(a), radius, np.float32),
                 np.tile(np.float32(WHITE), (len(a), 1)), ground, PALETTE)


def lit(image):
    return (image.astype(int) - np.round(np.array(PALETTE.background) * 255)).max(axis=-1) > 40


def test_a_horizontal_bone_is_a_horizontal_line_through_the_centre():
    image = WireRenderer().render(frame_of([-1, 0, 0], [1, 0, 0]), FRONT, (101, 61))
    rows, cols = np.nonzero(lit(image))
    assert set(rows) <= {29, 30, 31}
    assert cols.min() < 30 and cols.max() > 70 and set(range(cols.min(), cols.max() + 1)) <= set(cols)


def test_a_joint_is_a_dot_at_its_projection():
    image = WireRenderer().render(frame_of([0.5, 0.5, 0], [0.5, 0.5, 0], radius=0.05), FRONT, (100, 100))
    rows, cols = np.nonzero(lit(image))
    focal = FRONT.focal(100)
    assert abs(cols.mean() - (50 + 0.5 / 4 * focal)) < 1.5 and abs(rows.mean() - (50 - 0.5 / 4 * focal)) < 1.5
    assert 3 <= len(rows) <= 40


def test_the_nearer_bone_is_drawn_over_the_farther():
    near_red = frame_of([[-1, 0, 1], [0, -1, -1]], [[1, 0, 1], [0, 1, -1]])
    near_red.color[0] = (1.0, 0.0, 0.0)
    centre = WireRenderer().render(near_red, FRONT, (81, 81))[40, 40]
    assert centre[0] > 200 and centre[1] < 60


@pytest.mark.parametrize("a, b", [
    ([0, 0, 3.99], [0, 0, -10]),        # from just in front of the eye to far behind the target
    ([0, 0, 10], [0, 0, 20]),           # wholly behind the eye
    ([-1e6, 0, 0], [1e6, 0, 0]),        # far beyond the picture's edges
    ([np.nan, 0, 0], [1, 0, 0]),        # a bone with a missing end
    ([np.nan, 0, 0], [np.nan, 0, 0]),   # a joint with no position
])
def test_bones_crossing_the_eye_or_the_edges_are_cut_not_crashed(a, b):
    image = WireRenderer().render(frame_of(a, b), FRONT, (64, 48))
    assert image.shape == (48, 64, 3)


def test_clip_to_box_cuts_and_drops():
    p = np.array([[-10.0, 5], [2, 2], [20, 20]])
    q = np.array([[10.0, 5], [3, 3], [30, 30]])
    p2, q2, t0, t1, ok = clip_to_box(p, q, (0, 0), (10, 10))
    assert ok.tolist() == [True, True, False]
    np.testing.assert_allclose(p2[0], [0, 5]) and np.testing.assert_allclose(q2[0], [10, 5])
    np.testing.assert_allclose([t0[1], t1[1]], [0, 1])


def test_no_python_loop_over_bones():
    few = frame_of(np.zeros((10, 3)), np.ones((10, 3)))
    many = frame_of(np.zeros((1000, 3)), np.ones((1000, 3)))
    folder = mocapterm_wire.__file__.rsplit("/", 1)[0]
    small = python_lines(lambda: WireRenderer().render(few, FRONT, (64, 48)), under=folder)
    large = python_lines(lambda: WireRenderer().render(many, FRONT, (64, 48)), under=folder)
    assert large <= small + 5
