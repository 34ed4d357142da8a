"""The conformance kit: what plugin authors run in their own tests.

Format plugins::

    from mocapterm.testing import FormatConformance

    class TestMyFormat(FormatConformance):
        format_name = "myformat"          # as registered (or "plugin:name")
        samples = ("tests/data/a.myf",)   # optional: real files; default: files it writes

checks that the format is installed and loaded cleanly; its sniff accepts its own files
(and content detection picks it) and rejects the other installed formats' files and empty
input; read -> write -> read gives the same data (samples and synthetic clips); truncated
and garbage input raise FormatError naming the file and a line or byte offset (or, where a
damaged file is still a valid file, read as valid data), never another exception or a
hang; read_info agrees with a full read. Each check is also a function
(``check_round_trip`` ...) and ``run_format_check(name, ...)`` runs one by name.

Codec plugins (``mocapterm.codecs.Codec``)::

    class TestMyCodec(CodecConformance):
        codec_name = "mycodec"
        motions = ("tests/data/clip.bvh",)  # optional: real clips besides synthetic ones

checks decode(encode(x)) within the codec's declared error (bit-exact for a lossless one),
random access (one chunk alone decodes to the same frames), and that truncated payloads
raise CodecError and flipped bits or noise raise it or decode to a valid motion.

Renderer plugins::

    class TestMyRenderer(RendererConformance):
        renderer_name = "myrenderer"

checks that ``available()`` is True or a reason (and a named unavailable renderer is
refused with it), and, where it runs, that frames of a real clip the kit ships come out as
uint8 RGB of the asked size with the figure where the camera sees it, and that another
frame or an orbited camera changes the picture. Other plugins: ``check_loaded(kind, name)``.

``python_lines(fn, under=dir)`` counts the Python lines a call runs in your code, for a test
that fails if reading grows by a Python loop a frame.

Failures raise ConformanceError, an AssertionError. See docs/plugins.md.
"""

from .codecs import (check_codec_corruption, check_codec_round_trip, corruptions,
                     declared_error_cm)
from .complexity import python_lines
from .errors import ConformanceError, time_limit
from .formats import (ACCEPT, check_garbage, check_info, check_round_trip, check_sniff_accepts,
                      check_sniff_rejects, check_truncated, foreign_samples)
from .loaded import check_loaded
from .renderers import (check_available, check_figure_in_picture, check_frames_differ,
                        check_orbit_changes_picture, check_renders_size,
                        check_unavailable_is_refused, run_renderer_checks, sample_clip)
from .suites import (FORMAT_CHECKS, CodecConformance, FormatConformance, RendererConformance,
                     check_registered, format_checks, run_format_check, written_samples)
from .synthetic import synthetic_data, synthetic_markers, synthetic_motion, synthetic_skeleton

__all__ = [
    "ACCEPT", "FORMAT_CHECKS", "CodecConformance", "ConformanceError", "FormatConformance",
    "check_codec_corruption", "check_codec_round_trip", "check_garbage", "check_info",
    "check_loaded", "check_registered", "check_round_trip", "check_sniff_accepts",
    "check_sniff_rejects", "check_truncated", "foreign_samples", "format_checks", "python_lines",
    "corruptions", "declared_error_cm", "run_format_check", "synthetic_data", "synthetic_markers", "synthetic_motion",
    "synthetic_skeleton", "time_limit", "written_samples",
    "RendererConformance", "check_available", "check_figure_in_picture", "check_frames_differ",
    "check_orbit_changes_picture", "check_renders_size", "check_unavailable_is_refused",
    "run_renderer_checks", "sample_clip",
]
