"""ACL SJSON clips: every corpus clip reads, round-trips exactly, and bad input fails clearly."""

from __future__ import annotations

import random
import time

import numpy as np
import pytest

import mocapterm
from mocapterm.errors import FormatError, MocaptermError
from mocapterm.formats import sjson

from .conftest import corpus_files

CLIPS = [p for p in corpus_files("acl", "*.acl.sjson") if p.name != "format_reference.acl.sjson"]
EXPECTED = {"09_02": 26, "102_09": 10, "104_30": 273, "13_07": 291, "27_06": 574, "81_16": 2, "90_10": 1}


def test_corpus_has_the_seven_cmu_clips(corpus):
    names = {p.name.split(".")[0] for p in CLIPS}
    assert set(EXPECTED) <= names


@pytest.mark.corpus
@pytest.mark.parametrize("path", CLIPS, ids=lambda p: p.name)
def test_reads_every_clip_with_its_header(path):
    m = mocapterm.load(path)
    info = mocapterm.info(path)
    assert m.n_joints == 44 and info.joints == 44
    assert m.fps == 24.0 and m.skeleton.units == "cm"
    stem = path.name.split(".")[0]
    if stem in EXPECTED:
        assert m.n_frames == EXPECTED[stem] == info.frames
    assert np.allclose(np.linalg.norm(m.rotations, axis=-1), 1.0)
    assert m.skeleton.meta["vertex_distance"] == [3.0] * 44
    assert (m.scales is not None) == ("scale" in path.name)


def test_values_are_the_file_values(corpus):
    m = mocapterm.load(corpus / "acl" / "09_02.acl.sjson")
    hip = m.skeleton.index("hip")
    # [ 0.5142907771585324, -0.514290723189591, 0.48528858778944317, 0.48528861014053076 ] (x y z w)
    q = np.array([0.48528861014053076, 0.5142907771585324, -0.514290723189591, 0.48528858778944317])
    assert np.allclose(m.rotations[0, hip], q / np.linalg.norm(q), atol=1e-15)
    assert np.array_equal(m.translations[0, hip], [0.29229792952537537, 145.65396118164062, 84.53063201904297])
    assert np.array_equal(m.translations[:, 0], np.zeros((26, 3)))     # no translations: identity


def test_scale_tracks_are_kept(corpus):
    m = mocapterm.load(corpus / "acl" / "09_02_with_scale.acl.sjson")
    scaled = np.flatnonzero(np.any(m.scales != 1.0, axis=(0, 2)))
    assert scaled.size == 1
    s = m.scales[:, scaled[0]]
    assert (s > 0).any() and (s < 0).any()         # the file's positive and negative scale


@pytest.mark.corpus
@pytest.mark.parametrize("path", CLIPS, ids=lambda p: p.name)
def test_round_trip_is_exact(path, tmp_path):
    m = mocapterm.load(path)
    out = tmp_path / "clip.acl.sjson"
    mocapterm.save(m, out)
    back = mocapterm.load(out)
    assert back.skeleton.names == m.skeleton.names
    assert np.array_equal(back.skeleton.parents, m.skeleton.parents)
    assert np.array_equal(back.rotations, m.rotations)
    assert np.array_equal(back.translations, m.translations)
    assert (back.scales is None) == (m.scales is None)
    if m.scales is not None:
        assert np.array_equal(back.scales, m.scales)
    assert back.skeleton.meta == m.skeleton.meta


def test_bvh_converts_to_acl_in_cm(corpus, tmp_path):
    m = mocapterm.load(corpus / "bvh" / "05_20-mb.bvh").slice(0, 30)
    out = tmp_path / "dance.acl.sjson"
    mocapterm.save(m, out)
    back = mocapterm.load(out)
    k = mocapterm.core.units.scale(m.skeleton.units, "cm")
    assert np.allclose(back.world_positions(), m.world_positions() * k, atol=1e-9 * k)


def test_comments_commas_and_binary_exact(tmp_path):
    one = np.float64(1.0).view(np.uint64)
    text = f'''version = 5 // a comment
    /* a block
       comment */ clip = {{ name = "c", num_samples = 2, sample_rate = 30, is_binary_exact = true }}
    bones = [ {{ name = "root", parent = "", vertex_distance = 2.5 }},
              {{ name = "arm" parent = "root" vertex_distance = 1.0 bind_translation = [ "{one:x}", "0", "0" ] }} ]
    tracks = [ {{ name = "arm", translations = [ [ "{one:x}", "0", "0" ], [ "0", "{one:x}", "0" ] ] }} ]
    '''
    p = tmp_path / "c.acl.sjson"
    p.write_text(text)
    m = mocapterm.load(p)
    assert m.n_frames == 2 and m.skeleton.names == ["root", "arm"]
    assert np.array_equal(m.translations[:, 1], [[1, 0, 0], [0, 1, 0]])
    assert m.skeleton.meta["vertex_distance"] == [2.5, 1.0]


BAD = {
    "no_version": ("clip = { num_samples = 1 sample_rate = 30 } bones = [ { name = \"a\" parent = \"\" } ]", "version"),
    "unknown_parent": ('version = 1 clip = { num_samples = 1 sample_rate = 30 } bones = [ { name = "a" parent = "zz" } ]', "parent"),
    "short_track": ('version = 1 clip = { num_samples = 3 sample_rate = 30 } bones = [ { name = "a" parent = "" } ]'
                    ' tracks = [ { name = "a" rotations = [ [0,0,0,1] [0,0,0,1] ] } ]', "num_samples = 3"),
    "wide_row": ('version = 1 clip = { num_samples = 2 sample_rate = 30 } bones = [ { name = "a" parent = "" } ]'
                 '\n tracks = [ { name = "a" rotations = [ [0,0,0,1]\n [0,0,1] ] } ]', "expected 4 numbers"),
    "unclosed": ('version = 1 clip = { num_samples = 2 sample_rate = 30 ', "to close"),
    "huge_samples": ('version = 1 clip = { num_samples = 1e12 sample_rate = 30 } bones = [ { name = "a" parent = "" } ]', "hold"),
    "zero_quat": ('version = 1 clip = { num_samples = 1 sample_rate = 30 } bones = [ { name = "a" parent = "" } ]'
                  ' tracks = [ { name = "a" rotations = [ [0,0,0,0] ] } ]', "not a quaternion"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_files_fail_with_file_and_line(name, tmp_path):
    text, needle = BAD[name]
    p = tmp_path / f"{name}.acl.sjson"
    p.write_text(text)
    with pytest.raises(FormatError) as e:
        mocapterm.load(p, "acl-sjson")
    assert needle in str(e.value) and str(p) in str(e.value)
    assert e.value.line is not None


def test_format_reference_is_refused_clearly(corpus):
    with pytest.raises(FormatError, match="names no bone"):
        mocapterm.load(corpus / "acl" / "format_reference.acl.sjson")


def test_deep_nesting_is_bounded():
    with pytest.raises(FormatError, match="nested deeper"):
        sjson.parse(b"a = " + b"[" * 500 + b"]" * 500)


def _mutations(data: bytes, rng: random.Random):
    n = len(data)
    yield data[: rng.randrange(n)]                                           # truncation
    i = rng.randrange(n)
    yield data[:i] + bytes(rng.randrange(256) for _ in range(8)) + data[i + 8:]  # garbage
    i = data.find(b"num_samples")
    yield data[:i] + b"num_samples = 99999999999999999999" + data[data.find(b"\n", i):]
    i = rng.randrange(n)
    yield data[:i] + b" nan " + data[i:]
    yield data[:i] + b" 1e999 " + data[i:]
    for ch in (b"]", b"}", b"=", b'"', b"["):                              # deleted delimiter
        j = data.find(ch, rng.randrange(n))
        if j >= 0:
            yield data[:j] + data[j + 1:]


def test_fuzz_mutated_clips_give_only_project_errors(corpus, tmp_path):
    rng = random.Random(5)
    sources = [corpus / "acl" / n for n in ("09_02.acl.sjson", "81_16.acl.sjson", "09_02_with_scale.acl.sjson")]
    count = 0
    for src in sources:
        data = src.read_bytes()
        for round_ in range(6):
            for k, bad in enumerate(_mutations(data, rng)):
                p = tmp_path / f"m{count}.acl.sjson"
                p.write_bytes(bad)
                count += 1
                t = time.perf_counter()
                try:
                    mocapterm.load(p, "acl-sjson")
                except MocaptermError:
                    pass
                assert time.perf_counter() - t < 10, "a mutated file took too long"
    assert count > 100
