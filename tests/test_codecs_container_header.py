"""The version-2 .mcz header: compact, exact where it must be, and old files still read."""

from __future__ import annotations

import hashlib
import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import mocapterm
from mocapterm.codecs import container, get_codec, mcz_dictionary
from mocapterm.codecs.mcz_binary import ByteReader, ByteWriter, HeaderError
from .conftest import corpus_files

V1 = Path(__file__).parent / "data" / "mcz_v1"
ACL_CLIPS = [p for p in corpus_files("acl", "[0-9]*.acl.sjson")]
CMU_BVH = corpus_files("bvh", "01_0*.bvh", "94_01.bvh", "131_01.bvh", "60_01_scaled.bvh")


def _header_size(data: bytes) -> int:
    """Preamble plus compressed header: everything but the codec's clip data and chunks."""
    return 20 + struct.unpack_from("<I", data, 8)[0]


@pytest.mark.parametrize("name", sorted(p.name for p in V1.glob("*.mcz")))
def test_version_1_files_decode_unchanged(name):
    f = container.McZFile(V1 / name)
    assert f.version == 1
    m = f.read_all()
    with np.load(V1 / name.replace(".mcz", ".expected.npz"), allow_pickle=False) as expected:
        assert np.array_equal(m.rotations, expected["rotations"])
        assert np.array_equal(m.translations, expected["translations"])
        assert np.array_equal(m.skeleton.offsets, expected["offsets"])
        if "scales" in expected:
            assert np.array_equal(m.scales, expected["scales"])


def test_version_1_files_keep_their_skeleton_meta():
    m = container.McZFile(V1 / "vbr_13_07.mcz").read_all()
    assert len(m.skeleton.meta["acl_bind"]) == 44 and m.skeleton.meta["vertex_distance"][0] == 3.0


@pytest.mark.corpus
@pytest.mark.parametrize("path", ACL_CLIPS, ids=lambda p: p.name)
def test_the_44_bone_cmu_header_is_at_most_1_kb(path):
    motion = mocapterm.load(path)
    data, _ = container.compress(motion)
    assert _header_size(data) <= 1024


@pytest.mark.corpus
@pytest.mark.parametrize("path", ACL_CLIPS[:3] + CMU_BVH[:2], ids=lambda p: p.name)
def test_the_header_keeps_the_skeleton(path, tmp_path):
    motion = mocapterm.load(path)
    out = tmp_path / "c.mcz"
    container.write(out, motion)
    f = container.McZFile(out)
    back = f.read_all()
    sk, bk = motion.skeleton, back.skeleton
    assert bk.names == sk.names and np.array_equal(bk.parents, sk.parents)
    assert bk.units == sk.units and bk.up_axis == sk.up_axis and back.channels == motion.channels
    assert back.fps == motion.fps and back.name == motion.name
    assert sorted(bk.end_sites) == sorted(sk.end_sites)
    for j, o in sk.end_sites.items():
        assert np.array_equal(bk.end_sites[j], o)
    assert bk.meta.get("vertex_distance") == sk.meta.get("vertex_distance")
    assert f.header.source["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    positioned = np.array([any(c.endswith("position") for c in ch) for ch in motion.channels])
    # offsets of joints that are not animated are exact; the others are the decoded first frame
    assert np.array_equal(bk.offsets[~positioned], sk.offsets[~positioned])
    assert np.array_equal(bk.offsets, back.translations[0]) or not positioned.all()


def test_acl_bind_pose_is_exact_except_where_it_is_the_first_frame(corpus, tmp_path):
    motion = mocapterm.load(corpus / "acl" / "13_07.acl.sjson")
    out = tmp_path / "c.mcz"
    container.write(out, motion)
    back = container.McZFile(out).read_all()
    first = motion.rotations[0][:, [1, 2, 3, 0]]
    for j, (a, b) in enumerate(zip(motion.skeleton.meta["acl_bind"], back.skeleton.meta["acl_bind"])):
        assert sorted(a) == sorted(b)
        for key in a:
            if key == "bind_rotation" and a[key] == first[j].tolist():
                assert np.allclose(b[key], a[key], atol=1e-3)      # stored once, in the frames
            else:
                assert b[key] == a[key]


def test_bvh_offsets_are_exact_and_short(corpus):
    motion = mocapterm.load(corpus / "bvh" / "131_01.bvh")
    w = ByteWriter()
    w.floats(motion.skeleton.offsets)
    assert len(w.getvalue()) < 8 * motion.skeleton.offsets.size / 2       # decimals, not float64
    back = ByteReader(w.getvalue(), 10 ** 6).floats("offsets").reshape(-1, 3)
    assert np.array_equal(back.view(np.uint64), motion.skeleton.offsets.view(np.uint64))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(st.floats(allow_nan=True, width=64), st.floats(width=32),
                          st.integers(-10 ** 6, 10 ** 6).map(lambda m: m / 1000.0)), max_size=40))
def test_number_arrays_keep_every_bit(values):
    v = np.array(values, np.float64)
    w = ByteWriter()
    w.floats(v)
    r = ByteReader(w.getvalue(), 10 ** 6)
    back = r.floats("values")
    assert r.left() == 0 and np.array_equal(back.view(np.uint64), v.view(np.uint64))


def test_a_short_header_is_refused_with_its_offset():
    w = ByteWriter()
    w.varint(1000)
    with pytest.raises(HeaderError) as e:
        ByteReader(w.getvalue() + b"\x03", 10 ** 6).floats("offsets")
    assert "offsets" in str(e.value) and e.value.offset >= 2


def test_dictionary_1_is_what_its_builder_makes(corpus):
    clips = [mocapterm.load(corpus / "bvh" / "05_20-daz.bvh"), mocapterm.load(corpus / "bvh" / "01_01.bvh"),
             mocapterm.load(corpus / "acl" / "13_07.acl.sjson")]
    assert mcz_dictionary.build_dictionary(clips) == mcz_dictionary.dictionary(1)


def test_the_dictionary_never_changes():
    # A published dictionary is part of the format: files name it by number.
    assert hashlib.sha256(mcz_dictionary.dictionary(1)).hexdigest()[:16] == DICTIONARY_1_SHA256_PREFIX


DICTIONARY_1_SHA256_PREFIX = "5c39328e6cf4b4f9"


@pytest.fixture(scope="module")
def raw_headers(corpus):
    from mocapterm.codecs.base import ClipHeader
    out = []
    for name in ("acl/13_07.acl.sjson", "bvh/131_01.bvh"):
        motion = mocapterm.load(corpus / name).slice(0, 128)
        codec = get_codec("vbr")
        params = codec.resolve({})
        enc = codec.encode(motion, params)
        out.append(container.header_bytes(ClipHeader.of(motion), "vbr", params, enc,
                                          container.source_info(motion), motion))
    return out


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_a_damaged_header_is_a_header_error_never_another(raw_headers, data):
    from mocapterm.codecs.mcz_header import read_header
    raw = bytearray(data.draw(st.sampled_from(raw_headers)))
    for _ in range(data.draw(st.integers(1, 4))):
        at = data.draw(st.integers(0, len(raw) - 1))
        raw[at] = data.draw(st.integers(0, 255))
    cut = data.draw(st.integers(0, len(raw)))
    try:
        read_header(bytes(raw[:cut]) if data.draw(st.booleans()) else bytes(raw))
    except HeaderError:
        pass
