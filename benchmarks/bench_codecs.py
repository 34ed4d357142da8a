"""Codecs: ratio and error of every codec on the corpus, encode and decode speed against the
lossless baseline, ACL's published figures beside them.

    python benchmarks/bench_codecs.py            # Markdown tables (docs/benchmarks.md)

Sizes on ACL's basis (joints x samples x 10 float32) and ACL's payload accounting (no
names, no hierarchy); errors with ACL's object-space virtual-vertex metric. ACL's figure on
the seven CMU clips: 21.7:1 total at 0.01 cm (the issue's reference, ACL's own accounting).
"""

from __future__ import annotations

import sys
import warnings

from common import CORPUS, best_of, machine, table

import mocapterm
from mocapterm.codecs import ClipHeader, get_codec
from mocapterm.codecs.report import measure, total_rows

SEVEN = ["09_02", "102_09", "104_30", "13_07", "27_06", "81_16", "90_10"]
BVH = ["131_01.bvh", "05_20-mb.bvh", "walk-cycle.bvh", "Brekel_03_11_2016_15_47_42_body1.bvh"]
CODECS = ["lossless", "thesis", "vbr"]
ACL_TOTAL = 21.7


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
            mid = len(enc.chunks) // 2
            start = int(enc.chunk_starts()[mid])
            chunk = [(start, enc.chunk_frames[mid], enc.chunks[mid])]
            pose = best_of(lambda: codec.decode_chunks(header, p, enc.codec_data, chunk)[0][0], repeat=7)
            figures[name] = (raw_mb / enc_t, m.n_joints * m.n_frames / whole, m.n_joints / pose)
        base = figures["lossless"]
        for name, (e, w, o) in figures.items():
            out.append({"file": path.name, "codec": name, "encode MB/s": f"{e:.2f}",
                        "x lossless": f"{e / base[0]:.3f}", "decode whole (joint-samples/s)": f"{w:.3g}",
                        "x lossless ": f"{w / base[1]:.2f}", "decode one pose (joint-samples/s)": f"{o:.3g}",
                        "x lossless  ": f"{o / base[2]:.2f}"})
    return out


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
    print("\n## Speed against lossless\n")
    speed = speed_rows([CORPUS / "acl" / "27_06.acl.sjson", CORPUS / "bvh" / "131_01.bvh"])
    print(table(speed, list(speed[0])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
