"""What a scan learns about one file, in a worker process: stat, content hash, metadata.

Metadata comes from the format's metadata-only ``read_info``; with ``validate`` the file is
read in full so the catalogue also records what a full read rejects. A file no format can
read is recorded with its error (a validation error), never raised.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings

from ..errors import FormatError, MocaptermError, MocaptermWarning, cannot_read
from ..text import strip_path

HASH_NAME = "sha256"


def file_hash(path: str | os.PathLike) -> str:
    """Content hash of a file (sha256 hex), read in fixed-size chunks."""
    with open(path, "rb") as f:
        return hashlib.file_digest(f, HASH_NAME).hexdigest()


def describe_error(exc: MocaptermError, path) -> str:
    """An error without the (absolute) path the catalogue already knows."""
    if isinstance(exc, FormatError):
        where = f"line {exc.line}: " if exc.line is not None else (
            f"byte {exc.offset}: " if exc.offset is not None else "")
        return where + exc.message
    return strip_path(str(exc), path)


def probe(path: str, rel: str, *, validate: bool = False, known_hash: str | None = None,
          joint_maps=None) -> dict:
    """The catalogue row of one file (keys: catalog.SCANNED_COLUMNS plus ``path``; with
    ``validate``, the descriptor and QA fields of library/insight.py too).

    With ``known_hash`` given and equal to the file's hash, only stat fields come back
    (``unchanged`` True): the file was touched, not changed. ``joint_maps`` (the plugins'
    joint maps, ``jointmap.registered_maps()``) saves asking the plugins again for each file.
    """
    from .. import io
    try:
        st = os.stat(path)
    except OSError:
        return {"path": rel, "missing": True}   # gone since the walk: the next scan marks it
    row = {"path": rel, "name": os.path.basename(rel).split(".")[0] or os.path.basename(rel),
           "size": st.st_size, "mtime_ns": st.st_mtime_ns, "warnings": "[]",
           "n_warnings": 0, "joint_names": "[]", "validated": int(validate)}
    try:
        row["hash"] = file_hash(path)
    except OSError as exc:
        row["error"] = cannot_read(path, exc).message
        return row
    if known_hash is not None and row["hash"] == known_hash:
        row["unchanged"] = True
        return row
    try:
        fmt = io.detect(path)
    except MocaptermError as exc:
        row.update(error=describe_error(exc, path), unrecognised=True)   # no format claims it
        return row
    row["format"] = fmt.name
    data = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", MocaptermWarning)
            meta = io.info(path, fmt.name)
            if validate:
                data = io.load(path, fmt.name)
                meta.warnings += [w for w in data.meta.get("warnings", []) if w not in meta.warnings]
    except MocaptermError as exc:
        row["error"] = describe_error(exc, path)
        return row
    except Exception as exc:    # a reader's bug must not stop the scan: record it
        row["error"] = f"the {row.get('format', '?')} reader failed: {type(exc).__name__}: {exc}"
        return row
    problem = implausible(meta)
    if problem:
        row["error"] = problem
        return row
    row.update(_metadata(meta, path))
    if data is not None:
        row.update(_insight(data, joint_maps))
        if "insight_error" in row:
            row["warnings"] = json.dumps(json.loads(row["warnings"]) + [row.pop("insight_error")])
            row["n_warnings"] += 1
    return row


def _insight(data, joint_maps=None) -> dict:
    """Descriptors and QA of a fully read clip; a failure is recorded as a warning (with
    empty results, so the clip is not read again for them) and never stops the scan."""
    from .insight import analyse
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return analyse(data, joint_maps)
    except Exception as exc:    # a bug in the analysis must not lose the clip's row
        return {"descriptor": "", "qa": "[]", "qa_kinds": "", "qa_gaps": None,
                "insight_error": f"descriptors and QA failed: {type(exc).__name__}: {exc}"}


MAX_FRAMES = 2 ** 40       # a header claiming more frames than this is not believed


def implausible(meta) -> str | None:
    """What a header claims that a catalogue cannot hold (a metadata-only read believes it)."""
    if not 0 <= meta.frames <= MAX_FRAMES:
        return f"header claims {meta.frames} frames, expected 0 to {MAX_FRAMES}"
    if not (math.isfinite(meta.fps) and meta.fps > 0 and math.isfinite(meta.height)):
        return f"header claims a frame rate of {meta.fps} and a height of {meta.height}"
    return None


def _metadata(meta, path) -> dict:
    skeleton = meta.kind == "skeleton"
    return {
        "format": meta.format, "kind": meta.kind, "frames": int(meta.frames),
        "fps": float(meta.fps), "duration": float(meta.duration_s),
        "joints": meta.joints if skeleton else None,
        "markers": None if skeleton else meta.markers,
        "channels": meta.channels if skeleton else None,
        "units": meta.units, "height": float(meta.height), "up_axis": meta.up_axis,
        "skeleton": meta.skeleton if skeleton else None,
        "joint_names": json.dumps((meta.joint_names if skeleton else meta.marker_names) or []),
        "warnings": json.dumps([strip_path(w, path) for w in meta.warnings]),
        "n_warnings": len(meta.warnings),
    }


def probe_batch(jobs: list[tuple[str, str, str | None]], validate: bool = False) -> list[dict]:
    """Probe several files in one worker call (amortises the process round trip)."""
    maps = None
    if validate:
        from .jointmap import registered_maps
        maps = registered_maps()
    return [probe(path, rel, validate=validate, known_hash=known, joint_maps=maps) for path, rel, known in jobs]
