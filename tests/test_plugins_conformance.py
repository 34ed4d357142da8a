"""Every built-in format (and codec) passes the same conformance kit that plugin authors
run, on the real corpus. Parametrized over the registries: a format or codec that lands on
main is checked here without anyone adding a test."""

from __future__ import annotations

import functools
import importlib.util
import warnings
from pathlib import Path

import numpy as np
import pytest

from mocapterm import FormatError, MocaptermError, io
from mocapterm.errors import MocaptermWarning
from mocapterm.plugins import get_registry
from mocapterm.testing import format_checks, run_format_check
from mocapterm.testing import suites

from .conftest import CORPUS, SAMPLE_DATA, require_corpus

HEAVY = {"round_trip", "truncated", "garbage"}   # run on a spread of sizes, not every file
SPREAD = 5


def builtin(kind: str) -> list:
    reg = get_registry(kind)
    return [e.obj for e in reg.entries if e.builtin]


FORMAT_CASES = [(f.name, check) for f in builtin("formats") for check in format_checks(f)]


def corpus_files() -> list[Path]:
    require_corpus()
    files = [p for p in CORPUS.rglob("*") if p.is_file() and "LICENSES" not in p.parts
             and p.suffix.lower() not in (".md", ".txt")]
    return sorted(files) + sorted(SAMPLE_DATA.glob("*.bvh"))


def claims(fmt, path: Path) -> bool:
    name = path.name.lower()
    return any(name.endswith(ext) for ext in fmt.extensions)


@functools.cache
def readable(name: str, path: Path) -> bool:
    """Files the format reads in full: the samples (known-bad files are kept for errors)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", MocaptermWarning)
            io.format_named(name).read(path)
        return True
    except MocaptermError:
        return False


def samples(name: str, check: str, converted_dir: Path) -> list[Path]:
    """The corpus files of the format that read; for a format the corpus has no file of
    (the project's own container), the smallest sample clip converted into it."""
    fmt = io.format_named(name)
    own = [p for p in corpus_files() if claims(fmt, p) and readable(name, p)]
    if not own and fmt.can_write:
        return [converted(fmt, converted_dir)]
    if check in HEAVY and len(own) > SPREAD:
        by_size = sorted(own, key=lambda p: p.stat().st_size)
        picks = np.linspace(0, len(by_size) - 1, SPREAD).round().astype(int)
        own = [by_size[i] for i in sorted(set(picks))]
    return own


def converted(fmt, directory: Path) -> Path:
    out = directory / f"{fmt.name}{fmt.extensions[0]}"
    if not out.exists():            # made once a session: a lossy codec's encode is slow
        src = min(SAMPLE_DATA.glob("*.bvh"), key=lambda p: p.stat().st_size)
        io.save_as(io.load(src), out, fmt)
    return out


@pytest.fixture(scope="module")
def converted_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("converted")


@pytest.mark.corpus
@pytest.mark.parametrize("name, check", FORMAT_CASES, ids=[f"{n}-{c}" for n, c in FORMAT_CASES])
def test_builtin_format_conformance(name, check, tmp_path, converted_dir):
    fmt = io.format_named(name)
    if check in ("registered", "round_trip_synthetic"):
        return run_format_check(check, fmt, directory=tmp_path)
    if check == "sniff_rejects":
        foreign = [p for p in corpus_files() if not claims(fmt, p)]
        assert foreign, "no other formats' files in the corpus"
        return run_format_check(check, fmt, directory=tmp_path, foreign=foreign)
    own = samples(name, check, converted_dir)
    if fmt.extensions:
        assert own, f"no corpus file of {name} ({', '.join(fmt.extensions)}) reads"
    run_format_check(check, fmt, own, tmp_path)


def test_every_builtin_format_has_its_cases():
    assert {"bvh"} <= {n for n, _ in FORMAT_CASES}
    assert all(c in dict.fromkeys(c for _, c in FORMAT_CASES) for c in ("sniff_accepts", "garbage"))


@pytest.mark.corpus
def test_known_bad_corpus_files_are_format_errors():
    """The files that do not read, read with the project's error (never a crash)."""
    for fmt in builtin("formats"):
        for p in corpus_files():
            if claims(fmt, p) and fmt.can_read and not readable(fmt.name, p):
                with pytest.raises(FormatError):
                    fmt.read(p)


CODECS = builtin("codecs")
NO_CODECS = "none: mocapterm.codecs is not in this build"


@pytest.mark.parametrize("codec", CODECS or [NO_CODECS], ids=[c.name for c in CODECS] or [NO_CODECS])
def test_builtin_codec_conformance(codec, corpus):
    """decode(encode) within the declared error, random access, corrupted payloads."""
    if codec == NO_CODECS:      # no codec registered: only right if there is no codec package
        assert importlib.util.find_spec("mocapterm.codecs") is None
        return
    clip = io.load(corpus / "bvh" / "angry_13_000.bvh")

    # By class and name, not identity: a test before this one may have rebuilt the registry.
    entry = next(e for e in get_registry("codecs").entries
                 if e.name == codec.name and type(e.obj) is type(codec))

    class Suite(suites.CodecConformance):
        codec_name = entry.qualified
        motions = (clip,)

    s = Suite()
    s.test_registered()
    s.test_round_trip_within_declared_error()
    s.test_corrupted_payloads_raise_codec_error()
