"""Bounded decoding: crafted containers with valid checksums are refused in one line or
decoded within the memory bound, and ``decompress`` streams long clips in flat memory.

Peak memory is measured in a subprocess (its own ru_maxrss), never by timing."""

from __future__ import annotations

import os
import struct
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import mocapterm
from mocapterm.codecs import container, get_codec
from mocapterm.codecs.base import ClipHeader, Encoded
from mocapterm.errors import FormatError

MEMORY_BOUND_MB = 200


_LAUNCHER = """
import resource, subprocess, sys
r = subprocess.run([sys.executable, "-c", sys.argv[1]], capture_output=True, text=True)
sys.stdout.write(r.stdout)
sys.stderr.write(r.stderr)
print("PEAK", resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
sys.exit(r.returncode)
"""


def _peak_mb(code: str) -> tuple[float, str]:
    """Run ``code`` in a fresh Python; (its peak resident memory in MB, its stdout). A small
    launcher starts it and reads its ru_maxrss: a child forked from this (large) test
    process would carry this process's size in its own ru_maxrss."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    r = subprocess.run([sys.executable, "-c", _LAUNCHER, textwrap.dedent(code)], capture_output=True,
                       text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    peak = [line for line in r.stdout.splitlines() if line.startswith("PEAK")][-1]
    return int(peak.split()[1]) / 1024.0, r.stdout


def _repeated(motion, codec: str, params: dict, repeats: int, path) -> int:
    """A long clip made of ``motion``'s chunks played ``repeats`` times (chunks decode alone,
    so the file is valid with every checksum right); returns its frame count."""
    c = get_codec(codec)
    params = c.resolve(params)
    enc = c.encode(motion, params)
    long = Encoded(enc.codec_data, enc.chunks * repeats, enc.chunk_frames * repeats)
    header = ClipHeader.of(motion)
    header.n_frames = motion.n_frames * repeats
    path.write_bytes(container.pack(header, codec, params, long))
    return header.n_frames


def _zlib_zeros_container(path, joints: int, chunks: int, chunk_frames: int = 512) -> int:
    """A lossless zlib container whose chunks inflate ~1000:1 (a held pose: every delta
    zero after the first frame), with valid checksums: today's zlib bomb."""
    sk = mocapterm.Skeleton([f"j{i}" for i in range(joints)], np.arange(joints) - 1, np.zeros((joints, 3)))
    m = mocapterm.Motion(sk, 120.0, np.tile([1.0, 0, 0, 0], (chunk_frames, joints, 1)), np.zeros((chunk_frames, joints, 3)))
    return _repeated(m, "lossless", {"compressor": "zlib", "chunk_frames": chunk_frames}, chunks, path)


def test_a_zlib_bomb_decodes_chunk_by_chunk_within_the_bound(tmp_path):
    bomb = tmp_path / "bomb.mcz"
    frames = _zlib_zeros_container(bomb, joints=44, chunks=440)
    assert bomb.stat().st_size < 400_000 and frames * 44 * 7 * 8 > 500e6      # >500 MB if decoded whole
    peak, _ = _peak_mb(f"""
        from mocapterm.codecs.container import McZFile
        f = McZFile({str(bomb)!r})
        part = f.read_frames(100_000, 100_010)
        assert part.n_frames == 10
        from mocapterm.cli import main
        try:
            main(["decompress", {str(bomb)!r}, "-o", {str(tmp_path / "bomb.bvh")!r}])
        except SystemExit as exc:
            assert not exc.code
    """)
    assert peak < MEMORY_BOUND_MB
    assert (tmp_path / "bomb.bvh").stat().st_size > 0


def test_a_lossless_chunk_claiming_more_than_zlib_can_give_is_refused(tmp_path):
    path = tmp_path / "lie.mcz"
    _zlib_zeros_container(path, joints=4, chunks=1, chunk_frames=64)
    f = container.McZFile(path)
    codec = get_codec("lossless")
    params = dict(f.header.params, chunk_frames=1 << 20)
    with pytest.raises(mocapterm.errors.CodecError, match="compressed bytes can hold"):
        codec.decode_chunks(f.clip, params, b"", [(0, 1 << 20, f.chunk_bytes(0))])
    with pytest.raises(mocapterm.errors.CodecError, match="written with"):
        codec.decode_chunks(f.clip, f.header.params, b"", [(0, 65, f.chunk_bytes(0))])


def test_a_thesis_chunk_claiming_more_frames_than_its_bits_is_refused(corpus):
    motion = mocapterm.load(corpus / "bvh" / "walk-cycle.bvh")
    codec = get_codec("thesis")
    params = codec.resolve({"chunk_keys": 4})
    enc = codec.encode(motion, params)
    header = ClipHeader.of(motion)
    with pytest.raises(mocapterm.errors.CodecError, match="holds 1 to 16 frames"):
        codec.decode_chunks(header, params, enc.codec_data, [(0, 10 ** 8, enc.chunks[0])])
    header.n_frames = 10 ** 6
    with pytest.raises(mocapterm.errors.CodecError, match="bytes can hold"):
        codec.decode_chunks(header, codec.resolve({"chunk_keys": 1 << 16}), enc.codec_data,
                            [(0, 4 << 16, enc.chunks[0])])


def test_a_header_that_inflates_past_its_declared_size_is_refused(corpus, tmp_path):
    path = tmp_path / "c.mcz"
    container.write(path, mocapterm.load(corpus / "acl" / "81_16.acl.sjson"))
    data = bytearray(path.read_bytes())
    stored, raw = struct.unpack_from("<II", data, 8)
    data[12:16] = struct.pack("<I", raw - 1)                  # the stream gives one byte more
    path.write_bytes(bytes(data))
    with pytest.raises(FormatError, match="inflates to more or fewer") as e:
        container.McZFile(path)
    assert e.value.offset == 20 and "\n" not in str(e.value)


def test_decompress_memory_stays_flat_on_a_long_clip(corpus, tmp_path):
    take = mocapterm.load(corpus / "bvh" / "01_01.bvh").slice(0, 512)
    long = tmp_path / "long.mcz"
    frames = _repeated(take, "vbr", {}, 250, long)              # 128 000 frames, 17.8 minutes
    assert frames * take.n_joints * 7 * 8 > 200e6                 # decoded whole: over the bound
    out = tmp_path / "long.bvh"
    peak, _ = _peak_mb(f"""
        from mocapterm.cli import main
        try:
            main(["decompress", {str(long)!r}, "-o", {str(out)!r}])
        except SystemExit as exc:
            assert not exc.code
    """)
    assert peak < MEMORY_BOUND_MB
    with open(out, "rb") as f:
        f.seek(-2000, os.SEEK_END)
        last = f.read().splitlines()[-1]
    head = out.open("rb").read(20000)
    assert b"Frames: %d\n" % frames in head
    assert len(last.split()) == sum(len(c) for c in take.channels)


def test_streamed_bvh_is_the_whole_clip_write_byte_for_byte(corpus, tmp_path):
    motion = mocapterm.load(corpus / "bvh" / "94_01.bvh")       # mixed ZYX and ZXY joints
    mcz = tmp_path / "c.mcz"
    container.write(mcz, motion, "vbr", {"chunk_frames": 64})
    from mocapterm.codecs.mcz_stream import write_bvh_stream
    f = container.McZFile(mcz)
    write_bvh_stream(f, tmp_path / "streamed.bvh", 0, f.n_frames)
    mocapterm.save(f.read_all(), tmp_path / "whole.bvh")
    assert (tmp_path / "streamed.bvh").read_bytes() == (tmp_path / "whole.bvh").read_bytes()
    write_bvh_stream(f, tmp_path / "part.bvh", 1000, 3333)
    mocapterm.save(f.read_frames(1000, 3333), tmp_path / "whole_part.bvh")
    assert (tmp_path / "part.bvh").read_bytes() == (tmp_path / "whole_part.bvh").read_bytes()


def test_crafted_headers_never_allocate_what_they_declare(corpus, tmp_path):
    """Counts the header declares (joints, names, chunks, numbers) bigger than its bytes."""
    from mocapterm.codecs.mcz_binary import ByteReader, ByteWriter, HeaderError
    w = ByteWriter()
    w.varint(10 ** 15)
    for what in ("count", "varints", "floats", "string"):
        r = ByteReader(w.getvalue() + b"\x00" * 8, max_items=1 << 20)
        with pytest.raises(HeaderError):
            if what == "count":
                r.count("joints")
            elif what == "varints":
                r.varints(10 ** 15, "parents")
            elif what == "floats":
                r.floats("offsets")
            else:
                r.string("name")


def test_a_damaged_chunk_mid_stream_leaves_no_partial_file(corpus, tmp_path, monkeypatch):
    from click.testing import CliRunner
    from mocapterm.cli import cli
    from mocapterm.codecs import mcz_stream
    monkeypatch.setattr(mcz_stream, "RUN_FRAMES", 128)          # several runs written before it
    mcz = tmp_path / "c.mcz"
    container.write(mcz, mocapterm.load(corpus / "bvh" / "131_01.bvh"), "vbr", {"chunk_frames": 64})
    f = container.McZFile(mcz)
    data = bytearray(mcz.read_bytes())
    data[f.entries[12].offset + 3] ^= 0x20                      # frames 768-831: the seventh run
    mcz.write_bytes(bytes(data))
    r = CliRunner().invoke(cli, ["decompress", str(mcz), "-o", str(tmp_path / "out.bvh")])
    assert r.exit_code == 1 and "chunk 12 (frames 768-831) is damaged" in r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.mcz"]
