"""The renderer half of the kit: the built-in renderers pass it, and it catches defective
renderers (variants of the software renderer) with a message saying what was wrong."""

from __future__ import annotations

import numpy as np
import pytest

from mocapterm.render.soft import SoftRenderer
from mocapterm.testing import (ConformanceError, RendererConformance, check_available,
                               check_figure_in_picture, check_frames_differ,
                               check_orbit_changes_picture, check_renders_size,
                               run_renderer_checks, sample_clip)
from mocapterm.testing import renderers as kit

from .conftest import SAMPLE_DATA
from .plugin_support import fake_plugins  # noqa: F401

SCENE = kit.scene_of()
SIZE = kit.SIZES[0]


MARKERS = SAMPLE_DATA / "btk_motek_ballet.trc"      # a real marker take besides the kit's walk


class TestSoftConformance(RendererConformance):
    renderer_name = "soft"
    clips = (MARKERS,)


class TestGLConformance(RendererConformance):
    renderer_name = "gl"       # skipped with its reason where no EGL context can be made
    clips = (MARKERS,)


def test_the_kit_draws_a_real_clip_it_ships():
    assert sample_clip().is_file() and SCENE.n_frames == 60 and SCENE.kind == "skeleton"


def first_frame():
    return SCENE.frame(0, label=False), kit.camera_for(SCENE, SIZE)


@pytest.mark.parametrize("answer, message", [
    (lambda: 1 / 0, "available\\(\\) raised ZeroDivisionError"),
    (lambda: False, "available\\(\\) gave False"),
    (lambda: "", "available\\(\\) gave ''"),
])
def test_available_must_answer_true_or_a_reason(answer, message):
    class Moody(SoftRenderer):
        def available(self):
            return answer()
    with pytest.raises(ConformanceError, match=message):
        check_available(Moody())


@pytest.mark.parametrize("damage, message", [
    (lambda im: im.astype(np.float32) / 255, "expected a uint8 numpy array"),
    (lambda im: im[:, :, 0], r"gave shape \(120, 160\)"),
    (lambda im: im.transpose(1, 0, 2), r"gave shape \(160, 120, 3\)"),
    (lambda im: im.tolist(), "render gave list"),
])
def test_the_picture_must_be_uint8_rgb_of_the_asked_size(damage, message):
    class Bad(SoftRenderer):
        def render(self, frame, camera, size):
            return damage(super().render(frame, camera, size))
    frame, _ = first_frame()
    with pytest.raises(ConformanceError, match=message):
        check_renders_size(Bad(), frame, lambda size: kit.camera_for(SCENE, size), [SIZE])


def test_a_missing_figure_is_caught():
    class Empty(SoftRenderer):
        def render(self, frame, camera, size):
            return super().render(kit.without_figure(frame), camera, size)
    with pytest.raises(ConformanceError, match="the figure is missing"):
        check_figure_in_picture(Empty(), *first_frame(), SIZE)


def test_a_mirrored_picture_puts_the_figure_outside_its_box():
    class Mirrored(SoftRenderer):
        def render(self, frame, camera, size):
            return super().render(frame, camera, size)[:, ::-1].copy()
    with pytest.raises(ConformanceError, match="outside its projected box"):
        check_figure_in_picture(Mirrored(), *first_frame(), SIZE)


def test_a_renderer_stuck_on_one_pose_is_caught():
    class Frozen(SoftRenderer):
        def render(self, frame, camera, size):
            return super().render(SCENE.frame(0, label=False), camera, size)
    with pytest.raises(ConformanceError, match="frame 30 against frame 0 changed only 0 pixels"):
        check_frames_differ(Frozen(), SCENE)


def test_a_renderer_that_ignores_the_camera_is_caught():
    class Fixed(SoftRenderer):
        def render(self, frame, camera, size):
            return super().render(frame, kit.camera_for(SCENE, size), size)
    with pytest.raises(ConformanceError, match="orbiting the camera by 90 degrees changed only 0"):
        check_orbit_changes_picture(Fixed(), SCENE)


def test_an_unavailable_renderer_passes_when_it_says_why(fake_plugins):
    fake_plugins("nogpu", """
        from mocapterm.plugins import hookimpl

        class NoGPU:
            name = "nogpu"
            priority = 500
            description = "needs a GPU this machine lacks"
            def available(self):
                return "no GPU here"
            def render(self, frame, camera, size):
                raise RuntimeError("never called")

        @hookimpl
        def register_renderers(register):
            register(NoGPU())
        """)
    run_renderer_checks("nogpu")      # says why, and choosing it by name is refused with that


def test_a_choice_that_ignores_the_reason_is_caught(fake_plugins, monkeypatch):
    fake_plugins("nogpu2", """
        from mocapterm.plugins import hookimpl

        class NoGPU:
            name = "nogpu2"
            priority = -500
            description = "needs a GPU this machine lacks"
            def available(self):
                return "no GPU here"
            def render(self, frame, camera, size):
                raise RuntimeError("never called")

        @hookimpl
        def register_renderers(register):
            register(NoGPU())
        """)
    from mocapterm.errors import UsageError
    from mocapterm.render import renderer as core

    def vague(name=None, notice=None):
        raise UsageError("renderer trouble")
    monkeypatch.setattr(core, "choose_renderer", vague)
    with pytest.raises(ConformanceError, match="refused without its reason"):
        run_renderer_checks("nogpu2")
