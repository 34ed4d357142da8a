"""Every format's metadata-only ``read_info`` agrees with a full read, on every corpus file
it claims (the catalogue records what read_info says, so a difference is a wrong row)."""

from __future__ import annotations

import warnings

import pytest

from .conftest import CORPUS
from mocapterm import io
from mocapterm.errors import MocaptermError, MocaptermWarning
from mocapterm.library.scanner import motion_extensions
from mocapterm.testing import check_info


def _claimed() -> list:
    """(format name, path) of every non-empty corpus file a format claims."""
    if not CORPUS.is_dir():
        return []
    exts = motion_extensions()
    out = []
    for p in sorted(CORPUS.rglob("*")):
        if p.is_file() and p.stat().st_size and any(p.name.lower().endswith(e) for e in exts):
            try:
                out.append((io.detect(p).name, p))
            except MocaptermError:
                continue
    return out


CLAIMED = _claimed()


def _loads(fmt, path) -> bool:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MocaptermWarning)
        try:
            io.load(path, fmt)
            return True
        except MocaptermError:
            return False


def test_every_format_is_in_the_corpus(corpus):
    assert {"acl-sjson", "amc", "asf", "ase", "bvh", "c3d", "trc"} <= {f for f, _ in CLAIMED}


@pytest.mark.parametrize("fmt,path", CLAIMED, ids=[f"{f}-{p.name}" for f, p in CLAIMED])
def test_read_info_agrees_with_a_full_read(fmt, path):
    if not _loads(fmt, path):
        pytest.skip("a full read rejects this file (the scan records its error)")
    check_info(io.format_named(fmt), path)
