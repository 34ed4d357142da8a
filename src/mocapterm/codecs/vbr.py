"""vbr: the error-bounded codec. Every decoded frame is within ``max_error`` (default
0.01 cm, as ACL) of the original in ACL's object-space virtual-vertex metric.

How (modules beside this one):
- ``vbr_tracks``: each joint's rotation (as rotation vectors from a coarse reference),
  translation and scale is put on a uniform grid of its own step; tracks that fit one grid
  cell are stored once (constant) or not at all (default: identity).
- ``vbr_search``: the step of every track is chosen by measuring the decoded motion's
  object-space error down the hierarchy: coarse where a joint moves little, fine where it
  carries a long chain (each trial measured on the changed joint's subtree alone:
  ``vbr_probe``).
- ``vbr_stream``: within each chunk of frames the grid indices are predicted (order 0, 1 or 2,
  the cheapest per track) and the residuals Rice-coded with the best parameter per
  component: an entropy coder that packs and unpacks with numpy alone.
Chunks (``chunk_frames``, default 64) decode on their own: one frame costs one chunk. Each
chunk may put a track on a coarser grid than the clip's where its frames leave error to
spare (ACL's per-segment bit rates).

Payload (ACL's accounting: no names, no hierarchy): clip data (version, flags, each
track's kind, step code, constant value or reference) plus the chunks.
"""

from __future__ import annotations

import numpy as np

from ..errors import CodecError
from ..plugins import hookimpl
from .base import Codec, Encoded, Parameter, check_frames, split_frames
from .bitstream import BitReader, BitWriter, bit_width, unzigzag, zigzag
from .metrics import shell_distances
from .vbr_search import ChunkRefiner, Search, leverage
from .vbr_stream import chunk_plans, read_chunk, write_chunk
from .vbr_tracks import (ANIMATED, CONSTANT, DEFAULT, REF_BITS, ROTATION, SCALE, TRANSLATION,
                         rebuild_animated, rebuild_constant, step_of, tracks_of)

FORMAT_VERSION = 2            # 2: Rice parameters as steps (vbr_stream); 1 still read
READABLE_VERSIONS = (1, 2)


class VBRCodec(Codec):
    name = "vbr"
    description = "error-bounded: per-track grids chosen by measured object-space error, predicted and Rice-coded"
    parameters = {
        "max_error": Parameter(0.01, float, "largest object-space (virtual vertex) error, cm",
                               minimum=1e-6, maximum=100.0),
        "chunk_frames": Parameter(64, int, "frames a chunk (the unit of random access)",
                                  minimum=4, maximum=1 << 16),
        "shell_distance": Parameter(0.0, float, "virtual vertex distance in cm (0: the file's "
                                    "per-bone vertex_distance, else 3 cm)", minimum=0.0),
    }

    def error_bound(self, params: dict) -> str:
        return f"object-space error <= {params['max_error']:g} cm"

    # --- encoding ---------------------------------------------------------------------------
    def encode(self, motion, params: dict, version: int = FORMAT_VERSION) -> Encoded:
        """``version``: the stream version to write (an older one only to test readers)."""
        params = self.resolve(params)
        shell = shell_distances(motion.skeleton, params["shell_distance"] or None)
        chunks = split_frames(motion.n_frames, params["chunk_frames"])
        tracks = tracks_of(motion)
        chosen, out = [], []
        if motion.n_frames:
            search = Search(motion, tracks, params["max_error"], shell, chunks)
            chosen = search.run(leverage(motion, shell))
            indices, offsets = ChunkRefiner(search, chosen).run()
            plans = [chunk_plans(n, chunks) for n in indices]            # [track][chunk]
            for c in range(len(chunks)):
                out.append(write_chunk([p[c] for p in plans], offsets[c], version))
        codec_data = _write_clip(tracks, chosen, motion.scales is not None, version)
        return Encoded(codec_data, out, [b - a for a, b in chunks])

    # --- decoding ---------------------------------------------------------------------------
    def decode_chunks(self, header, params, codec_data: bytes, chunks):
        j = header.skeleton.n_joints
        clip = _read_clip(codec_data, j)
        n = sum(c[1] for c in chunks)
        rot = np.zeros((n, j, 4))
        rot[..., 0] = 1.0
        trans = np.zeros((n, j, 3))
        scales = np.ones((n, j, 3)) if clip["has_scales"] else None
        arrays = {ROTATION: rot, TRANSLATION: trans, SCALE: scales}
        for kind, joint, code, value in clip["constants"]:
            arrays[kind][:, joint] = rebuild_constant(kind, value, float(step_of(code)))
        anim = clip["animated"]
        at = 0
        for first, count, data in chunks:
            offsets, idx = read_chunk(data, len(anim), count, clip["version"])
            _fill_animated(arrays, anim, offsets, idx, slice(at, at + count))
            at += count
        return check_frames((rot, trans, scales), n, j, "vbr chunk")


def _fill_animated(arrays, anim, offsets, idx, rows):
    """Decoded samples of every animated track of one chunk, a track kind at a time."""
    for kind in (ROTATION, TRANSLATION, SCALE):
        sel = [i for i, a in enumerate(anim) if a[0] == kind]
        if not sel:
            continue
        joints = np.array([anim[i][1] for i in sel])
        steps = step_of(np.array([anim[i][2] for i in sel]) + offsets[sel])
        refs = np.array([anim[i][3] for i in sel]) if kind == ROTATION else None
        values = rebuild_animated(kind, idx[sel], steps, refs)          # [T, L, C]
        arrays[kind][rows, joints] = np.moveaxis(values, 0, 1)


# --- clip data: kinds, steps, constants, references -----------------------------------------

def _write_clip(tracks, chosen, has_scales: bool, version: int = FORMAT_VERSION) -> bytes:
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


def _read_clip(data: bytes, n_joints: int) -> dict:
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


@hookimpl
def register_codecs(register):
    register(VBRCodec())
