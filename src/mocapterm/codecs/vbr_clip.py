"""The vbr codec's clip data: the stream version, whether scales are stored, each track's
kind (default, constant, animated), grid code, constant value and rotation reference.

Layout (bit stream of ``bitstream``, fixed-width fields only): version (8 bits), has scales
(1), the kind of every track (2 bits: all rotations, all translations, then all scales), the
code of every stored track (8), the bit width of every constant (6), the constants'
zigzagged grid indices (three in that width each), the zigzagged 10-bit reference codes of
every animated rotation.
"""

from __future__ import annotations

import numpy as np

from ..errors import CodecError
from .bitstream import BitReader, BitWriter, bit_width, unzigzag, zigzag
from .vbr_tracks import ANIMATED, CONSTANT, DEFAULT, REF_BITS, ROTATION, SCALE, TRANSLATION

FORMAT_VERSION = 2            # 2: Rice parameters as steps (vbr_stream); 1 still read
READABLE_VERSIONS = (1, 2)


def write_clip(tracks, chosen, has_scales: bool, version: int = FORMAT_VERSION) -> bytes:
    w = BitWriter()
    w.fixed([version, int(has_scales)], [8, 1])
    w.fixed([q.kind for q in chosen], 2)
    w.fixed([q.code for q in chosen if q.kind != DEFAULT], 8)
    consts = [zigzag(q.constant) for q in chosen if q.kind == CONSTANT]
    widths = [bit_width(z) for z in consts]
    w.fixed(widths, 6)
    if consts:
        w.fixed(np.concatenate(consts), np.repeat(widths, 3))
    refs = [q.ref for t, q in zip(tracks, chosen) if q.kind == ANIMATED and t.kind == ROTATION]
    if refs:
        w.fixed(zigzag(np.concatenate(refs)), REF_BITS)
    return w.getvalue()


def read_clip(data: bytes, n_joints: int) -> dict:
    """Version, has_scales, constants [(kind, joint, code, indices [3])] and animated tracks
    [(kind, joint, code, reference codes [3] or None)], in stored order."""
    r = BitReader(data)
    version, has_scales = (int(v) for v in r.fixed(2, [8, 1]))
    if version not in READABLE_VERSIONS:
        raise CodecError(f"vbr data version {version}, this build reads versions "
                         f"{', '.join(map(str, READABLE_VERSIONS))}")
    n_tracks = n_joints * (3 if has_scales else 2)
    kinds = r.fixed(n_tracks, 2).astype(np.int64)
    if np.any(kinds > ANIMATED):
        raise CodecError("bad track kind in vbr data")
    stored = np.flatnonzero(kinds != DEFAULT)
    codes = np.zeros(n_tracks, np.int64)
    codes[stored] = r.fixed(stored.size, 8)
    const_ids = np.flatnonzero(kinds == CONSTANT)
    widths = r.fixed(const_ids.size, 6).astype(np.int64)
    const_values = unzigzag(r.fixed(3 * const_ids.size, np.repeat(widths, 3))).reshape(-1, 3)
    kind_of = lambda i: (ROTATION, TRANSLATION, SCALE)[i // n_joints]   # noqa: E731
    anim_ids = np.flatnonzero(kinds == ANIMATED)
    anim_rot = [i for i in anim_ids if kind_of(i) == ROTATION]
    refs = unzigzag(r.fixed(3 * len(anim_rot), REF_BITS)).reshape(-1, 3)
    ref_of = dict(zip(anim_rot, refs))
    return {
        "version": version,
        "has_scales": bool(has_scales),
        "constants": [(kind_of(i), i % n_joints, int(codes[i]), v) for i, v in zip(const_ids, const_values)],
        "animated": [(kind_of(i), i % n_joints, int(codes[i]), ref_of.get(i)) for i in anim_ids],
    }
