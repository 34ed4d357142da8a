"""What a full read of a clip adds to its catalogue row: descriptors and capture QA.

``analyse(data)`` runs in the scan's worker (``probe.probe`` with ``validate``) and gives
JSON-ready row fields (the worker speaks JSON lines); ``descriptor_values`` and
``qa_values`` turn them into the catalogue's columns (``Catalog.record``). ``fill_missing``
computes them in this process for catalogued clips that have none yet (a catalogue scanned
without ``--validate``, or by an older mocapterm).
"""

from __future__ import annotations

import base64
import json
import zlib

from . import descriptors as _d
from . import qa as _qa


def analyse(data, maps=None) -> dict:
    """Row fields for a loaded Motion or Markers: ``descriptor`` (base64 of the int8
    windows, "" when no joint map describes the clip) and its ``descriptor_*`` companions,
    ``qa`` (the flags as JSON), ``qa_kinds`` and ``qa_gaps``."""
    from .jointmap import registered_maps
    body = _d.body_points(data, registered_maps() if maps is None else maps)
    desc = _d.describe(body) if body is not None else None
    report = _qa.check(data, body)
    row = desc.to_row() if desc is not None else {"descriptor": ""}
    row.update(qa=json.dumps(report.to_json(), separators=(",", ":")), qa_kinds=" ".join(report.kinds),
               qa_gaps=report.gaps)
    return row


def descriptor_values(r: dict) -> tuple:
    """(hash prefix, version, joint_map, frames30, data) of a probe row."""
    blob = base64.b64decode(r["descriptor"]) if r.get("descriptor") else None
    return ((r.get("hash") or "")[:16], _d.VERSION, r.get("descriptor_map"), r.get("descriptor_frames30"), blob)


def qa_values(r: dict) -> tuple | None:
    """(kinds, gaps, flags) of a probe row, the flags packed (``pack_flags``); None when
    there is nothing to keep (no flags, not a marker clip)."""
    flags = json.loads(r.get("qa", "[]"))
    if not flags and r.get("qa_gaps") is None:
        return None
    return (r.get("qa_kinds", ""), r.get("qa_gaps"), pack_flags(flags) if flags else None)


def pack_flags(flags: list[dict]) -> bytes:
    """The flags (``qa --json`` objects) as zlib-compressed JSON rows [kind, target, "j" or
    "m", start, end, detail]: the keys once, not once a flag."""
    rows = [[f["kind"], f.get("joint", f.get("marker")), "m" if "marker" in f else "j",
             f["start"], f["end"], f["detail"]] for f in flags]
    return zlib.compress(json.dumps(rows, separators=(",", ":")).encode(), 9)


def unpack_flags(blob: bytes | None) -> list[dict]:
    """``pack_flags`` undone."""
    if not blob:
        return []
    return [{"kind": k, ("marker" if on == "m" else "joint"): t, "start": a, "end": b, "detail": d}
            for k, t, on, a, b, d in json.loads(zlib.decompress(blob))]


def fill_missing(cat, progress=None) -> int:
    """Read in full every catalogued clip without fresh descriptors or QA and record them
    (``progress(done, total)`` after each). Returns how many were read."""
    from .probe import probe
    todo = cat.without_insight()
    batch = []
    for i, rel in enumerate(todo):
        row = probe(str(cat.absolute(rel)), rel, validate=True)
        if not row.get("missing") and not row.get("unchanged"):
            batch.append(row)
        if len(batch) >= 32 or i == len(todo) - 1:
            cat.record(batch)
            batch = []
        if progress:
            progress(i + 1, len(todo))
    return len(todo)
