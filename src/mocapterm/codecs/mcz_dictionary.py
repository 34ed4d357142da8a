"""The preset dictionaries the .mcz header is compressed with (zlib's ``zdict``).

A header repeats what many files share: the joint names, hierarchy, channel layouts and
bind pose of the common skeletons, and the codecs' default parameters. zlib starts from a
dictionary of those bytes, so a header whose skeleton is in it costs a few bytes a matching
run instead of the values (the 44-bone CMU skeleton of ACL's clips, whose bind pose alone
is 2.4 KB of float64, compresses to about a hundred bytes); any other header compresses as
it would without one. A file names its dictionary by number in its preamble; a published
dictionary never changes (a new one takes the next number), so every file keeps reading.

Dictionary 1 is the headers, without chunks or source, of ACL's 13_07 (44 bones, bind
pose, per-bone vertex distances) and the CMU BVH takes 01_01 (31 joints) and 05_20 (the
43-joint Daz conversion), as ``build_dictionary`` writes them, with the default parameters
of the built-in codecs.
"""

from __future__ import annotations

import json
from pathlib import Path

DICTIONARY_ID = 1
_FILES = {1: "mcz_dictionary_1.bin"}


def dictionary(ident: int) -> bytes:
    """Dictionary ``ident``'s bytes (0: none); KeyError for a number this build lacks."""
    if ident == 0:
        return b""
    return Path(__file__).with_name(_FILES[ident]).read_bytes()


def build_dictionary(motions) -> bytes:
    """A dictionary from example clips (the most common last: zlib's nearer matches cost
    fewer bits): the codecs' default parameters, then each clip's header as vbr writes it."""
    from . import get_codec
    from .base import ClipHeader
    from .container import derived_offsets, _first_frame
    from .mcz_header import ChunkTable, write_header
    parts = [json.dumps(get_codec(c).resolve({}), separators=(",", ":")).encode()
             for c in ("thesis", "lossless")]
    vbr = get_codec("vbr")
    params = vbr.resolve({})
    for m in motions:
        head = m.slice(0, min(m.n_frames, params["chunk_frames"]))
        enc = vbr.encode(head, params)
        header = ClipHeader.of(m)
        derived = derived_offsets(header, "vbr", params, enc, head)
        parts.append(write_header(header, "vbr", params, {}, (0, 0), ChunkTable([], [], []), derived, _first_frame(head)))
    return b"".join(parts)
