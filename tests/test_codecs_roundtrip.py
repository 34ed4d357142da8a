"""decode(encode(x)) for every codec on every corpus clip: within the declared bound."""

from __future__ import annotations

import numpy as np
import pytest

import mocapterm
from mocapterm.codecs import ClipHeader, get_codec, metrics
from mocapterm.codecs.thesis import channel_bytes
from mocapterm.errors import MocaptermError

from .complexity import python_calls
from .conftest import corpus_files

ACL_CLIPS = [p for p in corpus_files("acl", "*.acl.sjson") if p.name != "format_reference.acl.sjson"]
SEVEN = ["09_02", "102_09", "104_30", "13_07", "27_06", "81_16", "90_10"]
ACL_TOTAL_RATIO = 21.7
QUICK_FRAMES = 96


def readable_bvh():
    out = []
    for p in corpus_files("bvh", "*.bvh"):
        try:
            out.append((p, mocapterm.load(p)))
        except MocaptermError:
            pass                      # the corpus' deliberately broken files
    return out


BVH = readable_bvh()


def roundtrip(codec_name, motion, **params):
    codec = get_codec(codec_name)
    p = codec.resolve(params)
    enc = codec.encode(motion, p)
    return enc, codec.decode(ClipHeader.of(motion), p, enc)


def test_all_three_codecs_are_registered():
    from mocapterm.codecs import codec_names
    assert {"vbr", "thesis", "lossless"} <= set(codec_names())


@pytest.mark.corpus
@pytest.mark.parametrize("path,motion", BVH, ids=[p.name for p, _ in BVH])
def test_vbr_stays_within_its_bound_on_bvh(path, motion):
    m = motion.slice(0, QUICK_FRAMES)
    enc, dec = roundtrip("vbr", m)
    assert metrics.object_space_error(m, dec).max() <= 0.01
    assert enc.payload_bytes < m.n_joints * m.n_frames * 40


@pytest.mark.corpus
@pytest.mark.parametrize("path", ACL_CLIPS, ids=lambda p: p.name)
def test_vbr_stays_within_its_bound_on_acl_clips_with_random_access(path):
    m = mocapterm.load(path)
    if m.n_frames > 120:
        m = m.slice(0, 120)
    enc, dec = roundtrip("vbr", m, chunk_frames=32)
    assert metrics.object_space_error(m, dec).max() <= 0.01
    codec = get_codec("vbr")
    start = enc.chunk_starts()
    last = len(enc.chunks) - 1
    part = codec.decode_chunks(ClipHeader.of(m), codec.resolve({"chunk_frames": 32}), enc.codec_data,
                               [(int(start[last]), enc.chunk_frames[last], enc.chunks[last])])
    assert np.array_equal(part[0], dec.rotations[start[last]:])


def test_vbr_beats_acl_by_half_on_the_seven_cmu_clips(corpus):
    """The issue's bar: total ratio >= 1.5 x ACL's 21.7:1 (ACL's accounting), every clip
    within 0.01 cm, chunks kept (random access): the full clips, at the defaults."""
    raw = payload = 0
    for name in SEVEN:
        m = mocapterm.load(corpus / "acl" / f"{name}.acl.sjson")
        enc, dec = roundtrip("vbr", m)
        assert metrics.object_space_error(m, dec).max() <= 0.01, name
        assert len(enc.chunks) == -(-m.n_frames // 64)
        raw += m.n_joints * m.n_frames * 40
        payload += enc.payload_bytes
    assert raw / payload >= 1.5 * ACL_TOTAL_RATIO, f"total {raw / payload:.2f}:1"


def test_vbr_respects_a_looser_bound_and_gets_smaller(corpus):
    m = mocapterm.load(corpus / "acl" / "13_07.acl.sjson").slice(0, 60)
    tight, dec_t = roundtrip("vbr", m)
    loose, dec_l = roundtrip("vbr", m, max_error=0.1)
    assert metrics.object_space_error(m, dec_l).max() <= 0.1
    assert loose.payload_bytes < 0.8 * tight.payload_bytes


def test_vbr_keeps_scale_tracks(corpus):
    m = mocapterm.load(corpus / "acl" / "09_02_with_scale.acl.sjson")
    _, dec = roundtrip("vbr", m)
    assert dec.scales is not None
    assert metrics.object_space_error(m, dec).max() <= 0.01


@pytest.mark.corpus
@pytest.mark.parametrize("path,motion", BVH[::3], ids=[p.name for p, _ in BVH[::3]])
def test_lossless_is_bit_exact_float32(path, motion):
    m = motion.slice(0, 300)
    for compressor in ("lzma", "zlib"):
        enc, dec = roundtrip("lossless", m, compressor=compressor, chunk_frames=128)
        assert np.array_equal(dec.rotations, m.rotations.astype(np.float32).astype(np.float64))
        assert np.array_equal(dec.translations, m.translations.astype(np.float32).astype(np.float64))


def test_thesis_gives_4_to_1_in_time_and_8_to_1_overall(corpus):
    """On the long CMU BVH takes: a quarter of the frames kept, and at most an eighth of the
    float32 channel data (plus the per-track ranges and a repeated key a chunk)."""
    for name in ("01_01.bvh", "94_01.bvh", "05_20-daz.bvh"):
        m = mocapterm.load(corpus / "bvh" / name)
        enc, dec = roundtrip("thesis", m)
        keys = sum(-(-n // 4) + 1 for n in enc.chunk_frames)
        assert m.n_frames / keys >= 3.95
        ratio = channel_bytes(m) / enc.payload_bytes
        assert 7.8 <= ratio <= 8.0, (name, ratio)
        stats = metrics.summarize(m, dec)
        assert np.isfinite(stats.max_cm) and stats.p99_cm < 5.0


def test_thesis_keys_are_exact_to_16_bits(corpus):
    from mocapterm.codecs.thesis import dequantize16, quantize16
    x = np.linspace(-1, 1 - 2 ** -15, 1001)
    assert np.abs(dequantize16(quantize16(x)) - x).max() <= 2 ** -15
    assert quantize16(np.array([0.0]))[0] == 32768 and quantize16(np.array([-1.0]))[0] == 0
    m = mocapterm.load(corpus / "bvh" / "131_01.bvh").slice(0, 200)
    _, dec = roundtrip("thesis", m)
    key_err = metrics.rotation_error_deg(m, dec)[::4]
    assert key_err.max() < 0.05


@pytest.mark.parametrize("codec_name", ["vbr", "lossless", "thesis"])
def test_decoding_does_not_loop_over_frames_in_python(codec_name, corpus):
    """Ten times the frames in one chunk must not mean more Python calls: the work per
    frame is in numpy."""
    m = mocapterm.load(corpus / "bvh" / "01_01.bvh")
    codec = get_codec(codec_name)
    key = {"vbr": "chunk_frames", "lossless": "chunk_frames", "thesis": "chunk_keys"}[codec_name]
    p = codec.resolve({key: 4096})
    counts = []
    for n in (100, 1000):
        part = m.slice(0, n)
        enc = codec.encode(part, p)
        counts.append(python_calls(codec.decode, ClipHeader.of(part), p, enc))
    assert counts[1] < 1.2 * counts[0], counts
    metric_calls = [python_calls(metrics.summarize, m.slice(0, n), m.slice(0, n)) for n in (100, 2000)]
    assert metric_calls[1] < 1.2 * metric_calls[0]


def test_bad_parameters_are_usage_errors():
    from mocapterm.errors import UsageError
    with pytest.raises(UsageError, match="max_error"):
        get_codec("vbr").resolve({"max_error": -1})
    with pytest.raises(UsageError, match="no parameter"):
        get_codec("lossless").resolve({"nope": 1})
    with pytest.raises(UsageError, match="one of"):
        get_codec("lossless").resolve({"compressor": "rar"})
