"""Writes the version-1 .mcz fixtures with main's code at d025c69 (run once; kept for the record)."""
import numpy as np, mocapterm, json, os
from mocapterm.codecs import container
C = "/work/shared/corpus"
out = "tests/data/mcz_v1"  # run from the checkout root
cases = [
    ("vbr_13_07.mcz", f"{C}/acl/13_07.acl.sjson", 0, 24, "vbr", {"chunk_frames": 8}),
    ("vbr_09_02_with_scale.mcz", f"{C}/acl/09_02_with_scale.acl.sjson", 0, 26, "vbr", {}),
    ("lossless_01_01.mcz", f"{C}/bvh/01_01.bvh", 0, 20, "lossless", {"chunk_frames": 8}),
    ("lossless_zlib_walk.mcz", f"{C}/bvh/walk-cycle.bvh", 0, 12, "lossless", {"compressor": "zlib", "chunk_frames": 5}),
    ("thesis_05_20.mcz", f"{C}/bvh/05_20-daz.bvh", 0, 24, "thesis", {"chunk_keys": 2}),
]
for name, src, a, b, codec, params in cases:
    m = mocapterm.load(src).slice(a, b)
    m.meta["source_path"] = src
    container.write(f"{out}/{name}", m, codec, params)
    d = container.McZFile(f"{out}/{name}").read_all()
    arrays = {"rotations": d.rotations, "translations": d.translations, "offsets": d.skeleton.offsets}
    if d.scales is not None:
        arrays["scales"] = d.scales
    np.savez_compressed(f"{out}/{name[:-4]}.expected.npz", **arrays)
    print(name, os.path.getsize(f"{out}/{name}"), os.path.getsize(f"{out}/{name[:-4]}.expected.npz"))
