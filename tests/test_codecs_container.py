"""The .mcz container: round trip, random access, and damage that is named, never decoded."""

from __future__ import annotations

import random
import struct
import zlib

import numpy as np
import pytest

import mocapterm
from mocapterm.codecs import container, mcz_dictionary, metrics
from mocapterm.codecs.mcz_header import ChunkTable
from mocapterm.errors import FormatError, MocaptermError


@pytest.fixture(scope="module")
def clip(corpus):
    return mocapterm.load(corpus / "acl" / "13_07.acl.sjson").slice(0, 160)


@pytest.fixture(scope="module")
def mcz(clip, tmp_path_factory):
    path = tmp_path_factory.mktemp("mcz") / "clip.mcz"
    container.write(path, clip, "vbr", {"chunk_frames": 32})
    return path


def test_round_trip_and_header(mcz, clip):
    f = container.McZFile(mcz)
    assert f.version == 2 and f.header.codec == "vbr" and f.header.params["chunk_frames"] == 32
    assert f.header.source["name"] == "13_07.acl.sjson" and len(f.header.source["sha256"]) == 64
    assert len(f.entries) == 5
    m = mocapterm.load(mcz)
    assert m.skeleton.names == clip.skeleton.names and m.fps == clip.fps
    assert metrics.object_space_error(clip, m).max() <= 0.01


def test_random_access_reads_only_its_chunks(mcz, monkeypatch):
    f = container.McZFile(mcz)
    full = f.read_all()
    read = []
    original = f.chunk_bytes
    monkeypatch.setattr(f, "chunk_bytes", lambda i: read.append(i) or original(i))
    part = f.read_frames(70, 75)
    assert read == [2]
    assert np.array_equal(part.rotations, full.rotations[70:75])
    assert np.array_equal(part.translations, full.translations[70:75])


@pytest.mark.parametrize("codec", ["lossless", "thesis"])
def test_other_codecs_in_the_container(codec, clip, tmp_path):
    path = tmp_path / "c.mcz"
    container.write(path, clip, codec)
    m = container.McZFile(path).read_all()
    assert m.n_frames == clip.n_frames


def test_failed_write_leaves_no_file(clip, tmp_path):
    with pytest.raises(MocaptermError):
        container.write(tmp_path / "x.mcz", clip, "vbr", {"max_error": -5})
    assert list(tmp_path.iterdir()) == []


def _expect_clear_error(path, data, *needles):
    path.write_bytes(data)
    with pytest.raises(FormatError) as e:
        container.McZFile(path).read_all()
    msg = str(e.value)
    assert str(path) in msg and e.value.offset is not None
    assert any(n in msg for n in needles), msg


def test_wrong_magic_and_empty(mcz, tmp_path):
    data = mcz.read_bytes()
    _expect_clear_error(tmp_path / "a.mcz", b"BVH!" + data[4:], "not a .mcz")
    _expect_clear_error(tmp_path / "b.mcz", b"", "truncated")


def test_every_truncation_is_named(mcz, tmp_path):
    data = mcz.read_bytes()
    for cut in sorted(set(np.linspace(1, len(data) - 1, 60).astype(int))):
        _expect_clear_error(tmp_path / "t.mcz", data[:cut], "truncated", "damaged", "header")


def test_bit_flips_name_the_damaged_part(mcz, tmp_path):
    data = mcz.read_bytes()
    f = container.McZFile(mcz)
    rng = random.Random(1)
    spots = [rng.randrange(16, len(data)) for _ in range(60)]
    spots += [e.offset + e.size // 2 for e in f.entries]
    for at in spots:
        bad = bytearray(data)
        bad[at] ^= 1 << rng.randrange(8)
        _expect_clear_error(tmp_path / "f.mcz", bytes(bad), "damaged", "not valid", "truncated")
    last = f.entries[-1]
    bad = bytearray(data)
    bad[last.offset] ^= 0xFF
    _expect_clear_error(tmp_path / "g.mcz", bytes(bad), f"chunk {len(f.entries) - 1} (frames {last.first_frame}-")


def _with_header(data: bytes, edit) -> bytes:
    """The file with its parsed header edited (``edit(header)``) and written back with
    valid checksums (the chunk and codec bytes unchanged)."""
    from mocapterm.codecs.mcz_header import read_header, write_header
    _magic, _version, dict_id, _flags, stored, raw, _crc = struct.unpack_from("<4sHBBIII", data)
    inflate = zlib.decompressobj(zdict=mcz_dictionary.dictionary(dict_id))
    h = read_header(inflate.decompress(data[20:20 + stored]))
    edit(h)
    new = write_header(h.clip, h.codec, h.params, h.source, (h.codec_data_size, h.codec_data_crc),
                       h.chunks, h.derived_offsets)
    return container.preamble_and_header(new) + data[20 + stored:]


def test_huge_declared_sizes_are_refused_before_allocating(mcz, tmp_path):
    data = mcz.read_bytes()
    huge_header = data[:8] + struct.pack("<I", 2 ** 31) + data[12:]
    _expect_clear_error(tmp_path / "h.mcz", huge_header, "header declares")
    inflated = data[:12] + struct.pack("<I", 2 ** 31) + data[16:]
    _expect_clear_error(tmp_path / "h2.mcz", inflated, "more than zlib can give")
    _expect_clear_error(tmp_path / "i.mcz", _with_header(data, lambda h: setattr(h.clip, "n_frames", 10 ** 12)),
                        "more than a clip may hold", "header says")
    _expect_clear_error(tmp_path / "k.mcz",
                        _with_header(data, lambda h: setattr(h, "codec_data_size", 10 ** 10)), "truncated")


def _one_chunk_claiming(data: bytes, frames: int) -> bytes:
    def edit(h):
        h.clip.n_frames = frames
        h.chunks = ChunkTable([frames], [h.chunks.sizes.sum()], [0])
    return _with_header(data, edit)


def test_a_chunk_claiming_1e8_frames_is_refused_in_one_line(mcz, tmp_path):
    _expect_clear_error(tmp_path / "c.mcz", _one_chunk_claiming(mcz.read_bytes(), 10 ** 8 // 44),
                        "joint-frames a chunk may hold")


def test_a_lying_chunk_table_is_caught(mcz, tmp_path):
    data = mcz.read_bytes()
    _expect_clear_error(tmp_path / "l.mcz", _with_header(data, lambda h: setattr(h.clip, "n_frames", h.clip.n_frames + 1)),
                        "header says")
    more = lambda h: setattr(h, "chunks", ChunkTable(h.chunks.frames, h.chunks.sizes + 1, h.chunks.crcs))
    _expect_clear_error(tmp_path / "m.mcz", _with_header(data, more), "truncated")
    _expect_clear_error(tmp_path / "n.mcz", data + b"\0", "trailing bytes")
