"""Bounded vbr decoding: a chunk may not declare more frames than the codec's chunk size or
than its bits can code, so a small crafted file cannot make the decoder allocate gigabytes."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import textwrap

import pytest

import mocapterm
from mocapterm.codecs import ClipHeader, get_codec
from mocapterm.codecs.base import Encoded
from mocapterm.codecs.container import McZFile, pack
from mocapterm.core.motion import Motion
from mocapterm.core.skeleton import Skeleton
from mocapterm.errors import FormatError

# Under the container's own bound (524,288 joint-frames a chunk, tested with its files), so
# the claim reaches the vbr decoder's: a chunk no longer than the clip's chunk size.
CLAIMED = 500_000


def _root_motion(corpus, frames: int) -> Motion:
    """The hip joint alone of a CMU clip (its rotation and translation move): one joint, so
    the container's own bound on joints times frames lets the claim through to the codec."""
    m = mocapterm.load(corpus / "acl" / "13_07.acl.sjson")
    sk = Skeleton(["hip"], [-1], m.skeleton.offsets[1:2], units=m.skeleton.units)
    return Motion(sk, m.fps, m.rotations[:frames, 1:2], m.translations[:frames, 1:2], channels=[m.channels[1]])


def _crafted(corpus, tmp_path, claimed: int, params: dict | None = None):
    """A .mcz with valid checksums whose one chunk (two real frames) claims ``claimed``."""
    m = _root_motion(corpus, 2)
    codec = get_codec("vbr")
    p = codec.resolve(params or {})
    enc = codec.encode(m, p)
    lying = Encoded(enc.codec_data, enc.chunks, [claimed])
    header = dataclasses.replace(ClipHeader.of(m), n_frames=claimed)
    path = tmp_path / "crafted.mcz"
    path.write_bytes(pack(header, "vbr", p, lying))
    return path


def test_a_chunk_claiming_more_frames_than_the_chunk_size_is_refused(corpus, tmp_path):
    path = _crafted(corpus, tmp_path, CLAIMED)
    assert path.stat().st_size < 400
    with pytest.raises(FormatError, match="declares 500000 frames; this clip's chunks hold at most 64"):
        McZFile(path).read_all()


def test_the_largest_chunk_size_a_file_may_name_still_bounds_a_chunk(corpus, tmp_path):
    path = _crafted(corpus, tmp_path, CLAIMED, {"chunk_frames": 1 << 16})
    with pytest.raises(FormatError, match="at most 65536"):
        McZFile(path).read_all()


def test_a_chunk_claiming_more_frames_than_its_bits_code_is_refused(corpus, tmp_path):
    path = _crafted(corpus, tmp_path, 64)
    with pytest.raises(FormatError, match="cannot hold 64 frames of 2 animated tracks"):
        McZFile(path).read_all()


def test_decompressing_the_crafted_file_stays_small_and_says_one_line(corpus, tmp_path):
    """Peak memory of the whole `mocapterm decompress` process, measured by its parent."""
    path = _crafted(corpus, tmp_path, CLAIMED)
    script = textwrap.dedent(f"""
        import resource, subprocess, sys
        r = subprocess.run([sys.executable, "-m", "mocapterm", "decompress", {str(path)!r},
                            "-o", {str(tmp_path / "out.bvh")!r}], capture_output=True, text=True)
        print(r.returncode)
        print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
        sys.stdout.write(r.stderr)
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120).stdout
    code, peak_kb, *err = out.splitlines()
    assert int(code) != 0
    assert int(peak_kb) < 200 * 1024, f"peak {int(peak_kb) // 1024} MB"
    assert len(err) == 1 and "declares 500000 frames" in err[0] and "crafted.mcz" in err[0]
    assert not (tmp_path / "out.bvh").exists()
