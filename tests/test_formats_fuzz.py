"""Fuzzing every reader of this area with mutated real files: truncation, garbage bytes,
huge numbers, NaN text, deleted delimiters, extreme binary header words. Only the project's
errors may come out (read by the plugin itself, not through io.load's safety net), and no
read may take long."""

import zlib
import re
import struct
import warnings

import numpy as np
import pytest

from mocapterm import MocaptermError
from mocapterm.errors import MocaptermWarning
from mocapterm.io import format_named
from mocapterm.testing import time_limit

SECONDS_PER_READ = 10
TEXT_FILES = {
    "trc": ["trc/Anto.trc", "trc/pyomeca_markers.trc"],
    "ase": ["ase/anim.ASE", "ase/CameraRollAnimWithChildObject.ase", "ase/TargetCameraAnim.ase"],
    "asf": ["asfamc/12.asf"],
    "amc": ["asfamc/backflip.amc"],
}
BINARY_FILES = {"c3d": ["c3d/sample01__Eb015pi.c3d", "c3d/sample01__Eb015sr.c3d",
                        "c3d/sample01__Eb015vr.c3d", "c3d/sample20__phasespace_sample.c3d",
                        "c3d/sample13__golfswing.c3d"]}
NUMBER = re.compile(rb"-?\d+\.\d+|\b\d+\b")
REPLACEMENTS = [b"1e999", b"-1e999", b"99999999999999999999999", b"nan", b"NaN", b"inf",
                b"-", b"", b"1.2.3", b"0x10", b"\xff\xfe", b"1e-400", b"4294967296"]


def text_mutations(raw: bytes, rng: np.random.Generator, n: int):
    numbers = [m.span() for m in NUMBER.finditer(raw)]
    for k in range(n):
        kind = k % 7
        if kind == 0:                                    # truncation
            yield raw[:int(rng.integers(0, len(raw)))]
        elif kind == 1:                                  # a number replaced
            a, b = numbers[int(rng.integers(len(numbers)))]
            yield raw[:a] + REPLACEMENTS[int(rng.integers(len(REPLACEMENTS)))] + raw[b:]
        elif kind == 2:                                  # garbage bytes overwritten
            at = int(rng.integers(0, len(raw)))
            junk = rng.integers(0, 256, int(rng.integers(1, 16)), dtype=np.uint8).tobytes()
            yield raw[:at] + junk + raw[at + len(junk):]
        elif kind == 3:                                  # a delimiter deleted everywhere on a line
            delim = [b"\t", b",", b"{", b"}", b" ", b"\"", b":"][int(rng.integers(7))]
            lines = raw.split(b"\n")
            i = int(rng.integers(len(lines)))
            lines[i] = lines[i].replace(delim, b"")
            yield b"\n".join(lines)
        elif kind == 4:                                  # a line duplicated or dropped
            lines = raw.split(b"\n")
            i = int(rng.integers(len(lines)))
            yield b"\n".join(lines[:i] + ([lines[i]] * 2 if rng.random() < 0.5 else []) + lines[i + 1:])
        elif kind == 5:                                  # newlines deleted in a stretch
            a = int(rng.integers(0, len(raw)))
            yield raw[:a] + raw[a:a + 2000].replace(b"\n", b" ") + raw[a + 2000:]
        else:                                            # a block emptied: '{' up to the next '}'
            a = raw.find(b"{", int(rng.integers(0, len(raw))))
            b = raw.find(b"}", a)
            yield raw if a < 0 or b < 0 else raw[:a + 1] + b"\n" + raw[b:]


def binary_mutations(raw: bytes, rng: np.random.Generator, n: int):
    extremes = [0, 1, 2, 0x7FFF, 0x8000, 0xFFFF]
    for k in range(n):
        kind = k % 5
        b = bytearray(raw)
        if kind == 0:
            yield raw[:int(rng.integers(0, len(raw)))]
            continue
        if kind == 1:                                    # a header word set to an extreme
            word = int(rng.integers(0, 12))
            struct.pack_into("<H", b, 2 * word, extremes[int(rng.integers(len(extremes)))])
        elif kind == 2:                                  # parameter bytes scrambled
            start = 512 * max(1, raw[0] - 1)
            for _ in range(int(rng.integers(1, 12))):
                at = start + int(rng.integers(0, 1024))
                if at < len(b):
                    b[at] = int(rng.integers(0, 256))
        elif kind == 3:                                  # data bytes scrambled (NaN floats too)
            for _ in range(64):
                at = int(rng.integers(1024, len(b)))
                b[at] = int(rng.integers(0, 256))
        else:                                            # the header's float words extreme
            at = [12, 14, 20][int(rng.integers(3))]      # scale, ..., frame rate
            struct.pack_into("<f", b, at, [np.nan, np.inf, -1e38, 0.0, 1e38][int(rng.integers(5))])
        yield bytes(b)


def _read_all(fmt_name: str, blobs, tmp_path, suffix: str, extra=None, noticed=False) -> int:
    """Reads that failed with the project's error (with `noticed`, also those that warned)."""
    fmt = format_named(fmt_name)
    target = tmp_path / f"fuzz{suffix}"
    failures = 0
    for blob in blobs:
        target.write_bytes(blob)
        with warnings.catch_warnings(record=True) as caught, time_limit(SECONDS_PER_READ, "a fuzzed read"):
            warnings.simplefilter("always")
            try:
                fmt.read(target, **(extra or {}))
                fmt.read_info(target) if fmt_name != "amc" else None
            except MocaptermError as exc:
                failures += 1
                assert "\n" not in str(exc) and str(target) in str(exc)
            else:
                failures += noticed and any(issubclass(w.category, MocaptermWarning) for w in caught)
    return failures


@pytest.mark.parametrize("fmt_name,rel", [(f, r) for f, rs in TEXT_FILES.items() for r in rs])
def test_text_readers(corpus, tmp_path, fmt_name, rel):
    src = corpus / rel
    raw = src.read_bytes()
    rng = np.random.default_rng(zlib.crc32(rel.encode()))
    extra = {}
    if fmt_name == "amc":
        extra = {"asf": src.with_suffix(".asf")}
    n = 24 if len(raw) > 100_000 else 60
    failures = _read_all(fmt_name, text_mutations(raw, rng, n), tmp_path, src.suffix, extra)
    assert failures > n // 6          # the mutations do break files: the errors are exercised


@pytest.mark.parametrize("rel", BINARY_FILES["c3d"])
def test_c3d_reader(corpus, tmp_path, rel):
    raw = (corpus / rel).read_bytes()
    rng = np.random.default_rng(zlib.crc32(rel.encode()))
    # the reader tolerates much (a bad record keeps the header's points): a warning counts
    noticed = _read_all("c3d", binary_mutations(raw, rng, 60), tmp_path, ".c3d", noticed=True)
    assert noticed > 5


def test_asf_mutations_through_the_amc(corpus, tmp_path):
    """A mutated skeleton under a good motion file."""
    amc = corpus / "asfamc" / "backflip.amc"
    raw = (corpus / "asfamc" / "backflip.asf").read_bytes()
    rng = np.random.default_rng(7)
    fmt = format_named("amc")
    asf = tmp_path / "m.asf"
    for blob in text_mutations(raw, rng, 30):
        asf.write_bytes(blob)
        with warnings.catch_warnings(), time_limit(SECONDS_PER_READ, "a fuzzed read"):
            warnings.simplefilter("ignore")
            try:
                fmt.read(amc, asf=asf)
            except MocaptermError as exc:
                assert "\n" not in str(exc)


@pytest.mark.parametrize("rel", ["c3d/sample01__Eb015pr.c3d", "c3d/sample01__Eb015vr.c3d"])
def test_c3d_every_parameter_at_extremes(corpus, tmp_path, rel):
    """Each parameter's first value set to NaN or a huge float, 0xFFFF or -32768 in turn
    (the reader must bound what a parameter declares): only our errors."""
    from mocapterm.formats.c3d_params import read_parameters
    path = corpus / rel
    raw = path.read_bytes()
    with open(path, "rb") as f:
        params = read_parameters(f, path, len(raw)).params.values()
    floats = [b"\xff\xff\xff\x7f", b"\xff\xff\x7f\x7f"]
    words = [b"\xff\xff", b"\x00\x80"]
    blobs = []
    for param in params:
        if not param.data or param.type == -1:
            continue
        for value in (floats if param.type == 4 else words if param.type == 2 else [b"\xff", b"\x80"]):
            b = bytearray(raw)
            b[param.data_offset:param.data_offset + len(value)] = value
            blobs.append(bytes(b))
    assert len(blobs) > 20
    _read_all("c3d", blobs, tmp_path, ".c3d")
