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
  component.
- ``vbr_clip``: the clip data (version, flags, each track's kind, step code, constant value
  or reference); ``vbr_decode``: the decoder (C when the accelerator is built, else numpy,
  equal bit for bit), which bounds every chunk's declared frames before it allocates.
Chunks (``chunk_frames``, default 64) decode on their own, and ``decode_frames`` rebuilds
only the rows asked for (one pose reads its chunk up to its frame). Each chunk may put a
track on a coarser grid than the clip's where its frames leave error to spare (ACL's
per-segment bit rates).

Payload (ACL's accounting: no names, no hierarchy): the clip data plus the chunks.
"""

from __future__ import annotations

from ..errors import CodecError, UsageError
from ..plugins import hookimpl
from .base import Codec, Encoded, Parameter, check_frames, split_frames
from .metrics import shell_distances
from .vbr_clip import FORMAT_VERSION, write_clip
from .vbr_search import ChunkRefiner, Search, leverage
from .vbr_stream import write_chunks
from .vbr_tracks import tracks_of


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
            out = write_chunks(indices, offsets, chunks, version)
        codec_data = write_clip(tracks, chosen, motion.scales is not None, version)
        return Encoded(codec_data, out, [b - a for a, b in chunks])

    # --- decoding ---------------------------------------------------------------------------
    def decode_chunks(self, header, params, codec_data: bytes, chunks):
        return self.decode_frames(header, params, codec_data, chunks, 0, sum(c[1] for c in chunks))

    def decode_frames(self, header, params, codec_data: bytes, chunks, start: int, stop: int):
        """Rows [start, stop) of the chunks' frames: only those rows are rebuilt (the C
        decoder; the numpy one decodes the chunks and slices)."""
        from .vbr_decode import check_chunks, decode     # (on first decode, not at every start)
        check_chunks(chunks, self._chunk_frames(params))
        n_joints = header.skeleton.n_joints
        arrays = decode(codec_data, n_joints, chunks, start, stop)
        return check_frames(arrays, len(arrays[0]), n_joints, "vbr chunk")

    def _chunk_frames(self, params: dict) -> int:
        """The clip's chunk size, as its file gives it (checked: it bounds every chunk)."""
        try:
            return self.parameters["chunk_frames"].check("chunk_frames", params.get("chunk_frames", 64))
        except UsageError as exc:
            raise CodecError(f"the clip's vbr parameters are not valid: {exc}") from None


@hookimpl
def register_codecs(register):
    register(VBRCodec())
