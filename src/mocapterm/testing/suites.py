"""The kit as pytest base classes, and the format checks by name.

``format_checks(fmt)`` names the checks that apply to a format (a reader is needed for
sniffing and reading damaged files, a writer too for the round trip), and
``run_format_check(name, fmt, samples, directory)`` runs one over every sample. The
project's own tests parametrize over them for every built-in format; plugin authors
subclass ``FormatConformance``, ``CodecConformance`` and ``RendererConformance``.
"""

from __future__ import annotations

import os
from pathlib import Path

from . import codecs as C
from . import formats as F
from . import renderers as R
from .errors import ConformanceError
from .loaded import check_loaded
from .synthetic import synthetic_data, synthetic_motion

FORMAT_CHECKS = ("registered", "sniff_accepts", "sniff_rejects", "round_trip",
                 "round_trip_synthetic", "truncated", "garbage", "info")


def format_checks(fmt) -> list[str]:
    """The checks of FORMAT_CHECKS that apply to this format."""
    fmt = F.resolve(fmt)
    needs_reader = {"sniff_accepts", "round_trip", "truncated", "garbage", "info"}
    needs_both = {"round_trip", "round_trip_synthetic"}
    out = []
    for check in FORMAT_CHECKS:
        if check in needs_reader and not fmt.can_read:
            continue
        if check in needs_both and not (fmt.can_read and fmt.can_write):
            continue
        out.append(check)
    return out


def check_registered(fmt) -> None:
    """The format is installed, and its plugin loaded without any recorded failure."""
    fmt = F.resolve(fmt)
    from ..io import formats
    check_loaded("formats", formats().entry_of(fmt).qualified)


def written_samples(fmt, directory) -> list[Path]:
    """Files the format writes from synthetic data, one a kind it writes."""
    from ..io import save
    fmt = F.resolve(fmt)
    out = []
    for kind in fmt.writes:
        path = Path(directory) / f"synthetic-{kind}{fmt.extensions[0] if fmt.extensions else ''}"
        save(synthetic_data(kind), path, fmt)
        out.append(path)
    return out


def run_format_check(check: str, fmt, samples=(), directory=None, *, foreign=(),
                     rel_tol: float | None = None, rot_tol_deg: float | None = None) -> None:
    """Run one named check over every sample (files written from synthetic data when the
    format writes and no sample is given). ``directory`` holds the files the check makes."""
    fmt = F.resolve(fmt)
    if check not in format_checks(fmt):
        raise ConformanceError(f"{fmt.name}: check {check!r} does not apply (or does not exist); "
                               f"it has {', '.join(format_checks(fmt))}")
    directory = Path(directory)
    if check == "registered":
        return check_registered(fmt)
    if check == "round_trip_synthetic":
        for kind in fmt.writes:
            F.check_round_trip(fmt, synthetic_data(kind), _fresh(directory, check, kind),
                               rel_tol=rel_tol, rot_tol_deg=rot_tol_deg)
        return None
    if check == "sniff_rejects":
        others = list(foreign) + F.foreign_samples(fmt, _fresh(directory, "foreign"))
        for other in others:
            F.check_sniff_rejects(fmt, other)
        return None
    samples = [Path(s) for s in samples] or (written_samples(fmt, _fresh(directory, "samples"))
                                             if fmt.can_write else [])
    if not samples:
        raise ConformanceError(f"{fmt.name}: check {check!r} needs sample files of the format")
    for i, sample in enumerate(samples):
        work = _fresh(directory, check, str(i))
        if check == "sniff_accepts":
            F.check_sniff_accepts(fmt, sample)
        elif check == "round_trip":
            F.check_round_trip(fmt, sample, work, rel_tol=rel_tol, rot_tol_deg=rot_tol_deg)
        elif check == "truncated":
            F.check_truncated(fmt, sample, work)
        elif check == "garbage":
            F.check_garbage(fmt, sample, work, seed=i)
        elif check == "info":
            F.check_info(fmt, sample)
    return None


def _fresh(directory: Path, *parts: str) -> Path:
    path = directory.joinpath(*parts)
    os.makedirs(path, exist_ok=True)
    return path


class FormatConformance:
    """Subclass this in a test module (as ``TestMyFormat``) and set ``format_name``;
    pytest then runs every check of the kit on the format. ``samples``: real files of the
    format (default: files the format writes from synthetic data); ``foreign``: more files
    of other formats that its sniff must reject. A check that does not apply (a writer's
    round trip for a read-only format) is reported as skipped with the reason. ``rel_tol``
    and ``rot_tol_deg`` override the round-trip tolerances the format declares."""

    format_name: str = ""
    samples: tuple = ()
    foreign: tuple = ()
    rel_tol: float | None = None
    rot_tol_deg: float | None = None

    def _run(self, check: str, tmp_path) -> None:
        if not self.format_name:
            raise ConformanceError(f"{type(self).__name__}: set format_name")
        if check not in format_checks(self.format_name):
            import pytest
            pytest.skip(f"{self.format_name}: {check} does not apply (no reader or no writer)")
        run_format_check(check, self.format_name, self.samples, tmp_path, foreign=self.foreign,
                         rel_tol=self.rel_tol, rot_tol_deg=self.rot_tol_deg)

    def test_registered(self, tmp_path):
        self._run("registered", tmp_path)

    def test_sniff_accepts_own_files(self, tmp_path):
        self._run("sniff_accepts", tmp_path)

    def test_sniff_rejects_other_formats(self, tmp_path):
        self._run("sniff_rejects", tmp_path)

    def test_round_trip(self, tmp_path):
        self._run("round_trip", tmp_path)

    def test_round_trip_synthetic(self, tmp_path):
        self._run("round_trip_synthetic", tmp_path)

    def test_truncated_input(self, tmp_path):
        self._run("truncated", tmp_path)

    def test_garbage_input(self, tmp_path):
        self._run("garbage", tmp_path)

    def test_info_matches_full_read(self, tmp_path):
        self._run("info", tmp_path)


class CodecConformance:
    """Subclass this in a test module (as ``TestMyCodec``) and set ``codec_name``; pytest
    then runs the codec half of the kit. ``motions``: real clips (Motion objects or file
    paths) besides the kit's synthetic ones; ``params``: parameter sets to check (default:
    the codec's defaults)."""

    codec_name: str = ""
    motions: tuple = ()
    params: tuple = ({},)

    def _clips(self) -> list:
        from ..io import load
        own = [load(m) if isinstance(m, (str, os.PathLike)) else m for m in self.motions]
        return own + [synthetic_motion(frames=150, seed=3), synthetic_motion(frames=3, seed=4),
                      synthetic_motion(frames=1, seed=5)]

    def _codec(self):
        if not self.codec_name:
            raise ConformanceError(f"{type(self).__name__}: set codec_name")
        return C.resolve_codec(self.codec_name)

    def test_registered(self):
        check_loaded("codecs", self.codec_name)

    def test_round_trip_within_declared_error(self):
        codec = self._codec()
        for params in self.params:
            for motion in self._clips():
                C.check_codec_round_trip(codec, motion, params)

    def test_corrupted_payloads_raise_codec_error(self):
        codec = self._codec()
        for params in self.params:
            for i, motion in enumerate(self._clips()[:-1]):
                C.check_codec_corruption(codec, motion, params, seed=i)


class RendererConformance:
    """Subclass this in a test module (as ``TestMyRenderer``) and set ``renderer_name``;
    pytest then runs the renderer half of the kit. ``clips``: real clips (paths, Motion or
    Markers) to draw besides the kit's sample walk. A renderer that cannot run here must
    say so cleanly; its drawing checks are then reported as skipped with its reason."""

    renderer_name: str = ""
    clips: tuple = ()

    def _renderer(self):
        if not self.renderer_name:
            raise ConformanceError(f"{type(self).__name__}: set renderer_name")
        renderer = R.resolve_renderer(self.renderer_name)
        if not R.check_available(renderer):
            import pytest
            pytest.skip(f"{self.renderer_name} is not available here: {renderer.available()}")
        return renderer

    def _scenes(self):
        return [R.scene_of(c) for c in (None, *self.clips)]

    def test_registered(self):
        check_loaded("renderers", self.renderer_name)

    def test_unavailability_is_reported_cleanly(self):
        renderer = R.resolve_renderer(self.renderer_name)
        R.check_available(renderer)
        R.check_unavailable_is_refused(renderer)

    def test_renders_rgb_of_the_asked_size(self):
        renderer = self._renderer()
        for scene in self._scenes():
            R.check_renders_size(renderer, scene.frame(0, label=False),
                                 lambda size: R.camera_for(scene, size))

    def test_figure_is_in_the_picture(self):
        renderer = self._renderer()
        for scene in self._scenes():
            for size in R.SIZES:
                R.check_figure_in_picture(renderer, scene.frame(0, label=False),
                                          R.camera_for(scene, size), size)

    def test_different_frames_differ(self):
        renderer = self._renderer()
        for scene in self._scenes():
            R.check_frames_differ(renderer, scene)

    def test_orbiting_the_camera_changes_the_picture(self):
        renderer = self._renderer()
        for scene in self._scenes():
            R.check_orbit_changes_picture(renderer, scene)
