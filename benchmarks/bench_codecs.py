"""Codecs: ratio and error of every codec on the corpus, encode and decode speed against the
lossless baseline, and vbr's speed beside ACL's measured figures.

    python benchmarks/bench_codecs.py            # Markdown tables (docs/benchmarks.md)

Sizes on ACL's basis (joints x samples x 10 float32) and ACL's payload accounting (no
names, no hierarchy); errors with ACL's object-space virtual-vertex metric. ACL's figures
(issue 13: acl_compressor from source, default settings, one core, 44-bone CMU clips on
this kind of machine): 21.7:1 total at 0.01 cm on the seven clips, encode 10-13 MB/s of
ACL-basis raw data, decode 0.38 us a pose (about 115 M joint-samples/s), whole clip or one
pose at random alike.
"""

from __future__ import annotations

import sys
import time
import warnings

import numpy as np

from common import CORPUS, best_of, machine, table

import mocapterm
from mocapterm.codecs import ClipHeader, get_codec, vbr_decode
from mocapterm.codecs.report import measure, total_rows

SEVEN = ["09_02", "102_09", "104_30", "13_07", "27_06", "81_16", "90_10"]
BVH = ["131_01.bvh", "05_20-mb.bvh", "walk-cycle.bvh", "Brekel_03_11_2016_15_47_42_body1.bvh"]
CODECS = ["lossless", "thesis", "vbr"]
ACL_TOTAL = 21.7
ACL_ENCODE_MBS = (10.0, 13.0)
ACL_DECODE_JS = 115e6             # joint-samples/s, whole clip
ACL_POSE_US = 0.38
POSES = 400                       # random poses timed a clip


def ratio_rows(paths):
    rows = [measure(p, c) for p in paths for c in CODECS]
    rows += total_rows(rows)
    out = []
    for r in rows:
        out.append({"file": r.path.split("/")[-1], "codec": r.codec, "frames": r.frames,
                    "ratio (ACL basis)": f"{r.ratio_acl:.2f}", "ratio (channels)": f"{r.ratio_channels:.2f}",
                    "bits/joint/sample": f"{r.bits_per_joint_sample:.2f}",
                    "max cm": f"{r.max_error_cm:.4f}", "p99 cm": f"{r.p99_error_cm:.4f}",
                    "< 0.01 cm": f"{100 * r.share_under_0_01cm:.1f}%"})
    return rows, out


def speed_rows(paths):
    """Encode MB/s (ACL-basis raw), decode joint-samples/s for the whole clip and one pose."""
    out = []
    for path in paths:
        m = mocapterm.load(path)
        header = ClipHeader.of(m)
        raw_mb = m.n_joints * m.n_frames * 40 / 1e6
        figures = {}
        for name in CODECS:
            codec = get_codec(name)
            p = codec.resolve({})
            enc_t = best_of(lambda: codec.encode(m, p), repeat=3)
            enc = codec.encode(m, p)
            whole = best_of(lambda: codec.decode(header, p, enc), repeat=5)
            pose = _random_pose_seconds(codec, header, p, enc, 50)
            figures[name] = (raw_mb / enc_t, m.n_joints * m.n_frames / whole, m.n_joints / pose)
        base = figures["lossless"]
        for name, (e, w, o) in figures.items():
            out.append({"file": path.name, "codec": name, "encode MB/s": f"{e:.2f}",
                        "x lossless": f"{e / base[0]:.3f}", "decode whole (joint-samples/s)": f"{w:.3g}",
                        "x lossless ": f"{w / base[1]:.2f}", "decode one pose (joint-samples/s)": f"{o:.3g}",
                        "x lossless  ": f"{o / base[2]:.2f}"})
    return out


def _parts(enc):
    return [(int(a), n, c) for a, n, c in zip(enc.chunk_starts(), enc.chunk_frames, enc.chunks)]


def cpu_best_of(fn, repeat: int = 5) -> float:
    """Best CPU time of `repeat` runs (seconds): this process's own time, so the other jobs
    of a shared machine count less than in wall time (``best_of``)."""
    return best_of(fn, repeat, clock=time.process_time)


def _random_pose_seconds(codec, header, params, enc, count: int = POSES, clock=time.perf_counter) -> float:
    """Mean time to decode one pose at a random frame (its chunk alone, as a player does)."""
    parts = _parts(enc)
    starts = enc.chunk_starts()
    frames = np.random.default_rng(0).integers(0, header.n_frames, count)

    def run():
        for f in frames:
            i = int(np.searchsorted(starts, f, side="right")) - 1
            row = int(f - starts[i])
            codec.decode_frames(header, params, enc.codec_data, [parts[i]], row, row + 1)
    run()
    best = float("inf")
    for _ in range(3):
        t = clock()
        run()
        best = min(best, clock() - t)
    return best / count


def vbr_rows(paths):
    """vbr's encode and decode speed (C decoder and numpy fallback) beside ACL's figures, in
    CPU time."""
    codec = get_codec("vbr")
    p = codec.resolve({})
    out, raw_total, enc_total = [], 0.0, 0.0
    for path in paths:
        m = mocapterm.load(path)
        header = ClipHeader.of(m)
        raw_mb = m.n_joints * m.n_frames * 40 / 1e6
        enc_t = cpu_best_of(lambda: codec.encode(m, p), repeat=3)
        enc = codec.encode(m, p)
        parts = _parts(enc)
        j = m.n_joints
        c_t = cpu_best_of(lambda: _repeat(20, vbr_decode.decode, enc.codec_data, j, parts), repeat=5) / 20
        np_t = cpu_best_of(lambda: vbr_decode.decode(enc.codec_data, j, parts, accelerated=False), repeat=3)
        pose_us = _random_pose_seconds(codec, header, p, enc, clock=time.process_time) * 1e6
        samples = j * m.n_frames
        raw_total, enc_total = raw_total + raw_mb, enc_total + enc_t
        out.append({"file": path.name, "joints x frames": f"{j} x {m.n_frames}",
                    "encode MB/s": f"{raw_mb / enc_t:.2f}",
                    "x ACL (10-13)": f"{raw_mb / enc_t / ACL_ENCODE_MBS[1]:.2f}-{raw_mb / enc_t / ACL_ENCODE_MBS[0]:.2f}",
                    "decode whole, C (M joint-samples/s)": f"{samples / c_t / 1e6:.1f}",
                    "x ACL (115)": f"{samples / c_t / ACL_DECODE_JS:.2f}",
                    "decode whole, numpy": f"{samples / np_t / 1e6:.2f}",
                    "one pose at random (us)": f"{pose_us:.1f}", "x ACL (0.38 us)": f"{ACL_POSE_US / pose_us:.3f}",
                    "payload bytes": enc.payload_bytes})
    return out, raw_total / enc_total


def _repeat(n: int, fn, *args) -> None:
    """fn(*args) n times, each result dropped before the next (as a player would)."""
    for _ in range(n):
        fn(*args)


def encode_speed(paths) -> float:
    """vbr's encode MB/s (ACL-basis raw, CPU time) over a set of clips together."""
    codec = get_codec("vbr")
    p = codec.resolve({})
    motions = [mocapterm.load(path) for path in paths]
    raw_mb = sum(m.n_joints * m.n_frames * 40 for m in motions) / 1e6
    return raw_mb / cpu_best_of(lambda: [codec.encode(m, p) for m in motions], repeat=3)


def main():
    warnings.simplefilter("ignore")
    acl = [CORPUS / "acl" / f"{n}.acl.sjson" for n in SEVEN]
    rows, table_rows = ratio_rows(acl)
    print(f"## Ratios and errors, the seven CMU clips of corpus/acl ({machine()})\n")
    print(table(table_rows, list(table_rows[0])))
    vbr = [r for r in rows if r.path == "TOTAL" and r.codec == "vbr"][0]
    print(f"\nvbr total {vbr.ratio_acl:.2f}:1 = {vbr.ratio_acl / ACL_TOTAL:.3f} x ACL's {ACL_TOTAL}:1 "
          f"(bar: 1.5 x = {1.5 * ACL_TOTAL:.2f}:1); worst clip error {vbr.max_error_cm:.4f} cm\n")
    _, bvh_rows = ratio_rows([CORPUS / "bvh" / n for n in BVH])
    print("## Ratios and errors, corpus BVH takes\n")
    print(table(bvh_rows, list(bvh_rows[0])))
    print(f"\n## vbr speed beside ACL ({machine()}; C accelerator built: {vbr_decode.has_accelerator()}; "
          "CPU time, one core)\n")
    long_clips = [CORPUS / "acl" / f"{n}.acl.sjson" for n in ("27_06", "13_07", "104_30")] + [CORPUS / "bvh" / "131_01.bvh"]
    fast, encode_all = vbr_rows(long_clips)
    print(table(fast, list(fast[0])))
    encode_seven = encode_speed(acl)
    print(f"\nencode over these clips: {encode_all:.2f} MB/s; over the seven clips of corpus/acl (short "
          f"ones included): {encode_seven:.2f} MB/s (ACL: {ACL_ENCODE_MBS[0]:g}-{ACL_ENCODE_MBS[1]:g} MB/s)")
    print("\n## Speed against lossless\n")
    speed = speed_rows([CORPUS / "acl" / "27_06.acl.sjson", CORPUS / "bvh" / "131_01.bvh"])
    print(table(speed, list(speed[0])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
