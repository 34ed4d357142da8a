"""ACL SJSON clips (the Animation Compression Library's raw clip format), read and write.

A clip file holds ``version``, ``clip`` (name, num_samples, sample_rate, v1's
error_threshold, optional is_binary_exact: values as 16 hex digits of a double), optional
``settings``, ``bones`` (name, parent by name, vertex_distance, optional bind_rotation
[x, y, z, w], bind_translation, bind_scale) and ``tracks`` (per bone optional rotations,
translations, scales: one row a sample; a missing array is the identity, not the bind pose).
Units are centimetres. Track lists (``track_list``: scalar tracks) are not clips and are
refused with a clear error.

Mapping to the core model: rotations become (w, x, y, z); the skeleton's rest offset of a bone
is its translation at the first sample (so bones whose translation never changes keep it as
an offset, as BVH does); the per-bone vertex distances and bind pose go to
``skeleton.meta["vertex_distance"]`` and ``skeleton.meta["acl_bind"]`` (the writer gives them
back, the metrics use the vertex distances). Scale tracks become ``Motion.scales``.
"""

from __future__ import annotations

import math
import os
import re
import warnings

import numpy as np

from ..core import units as _units
from ..core.motion import Motion, default_channels
from ..core.skeleton import Skeleton
from ..errors import FormatError, MocaptermWarning
from ..info import ClipInfo
from ..plugins import hookimpl
from . import sjson
from .base import FormatPlugin
from .limits import check_rate, check_samples

KNOWN_VERSIONS = range(1, 6)
DEFAULT_VERTEX_DISTANCE_CM = 3.0
# A clip's samples must be backed by its bytes; static clips (no tracks) may declare up to
# this many bone-samples without data.
_MAX_QUATERNION_NORM = 1e6      # rows further from unit length are no rotations
_TRACKS = (("rotations", 4), ("translations", 3), ("scales", 3))


def _fail(path, message, line=None) -> FormatError:
    return FormatError(path, message, line=line)


def _whole_number(obj: sjson.SObject, key: str, path, *, minimum: int = 1) -> int:
    v = obj.get(key)
    if not isinstance(v, float) or not np.isfinite(v) or v != int(v) or v < minimum:
        raise _fail(path, f"expected a whole number >= {minimum} for {key}, found {v!r}", obj.line_of(key))
    return int(v)


def _vector(v, width: int, what: str, path, line) -> list[float]:
    """A small fixed-size vector (bind pose entries): numbers or binary-exact hex strings."""
    if isinstance(v, (sjson.NumberRows, sjson.RowsText)):
        raise _fail(path, f"expected {width} numbers for {what}, found an array of arrays", line())
    if not isinstance(v, list) or len(v) != width:
        raise _fail(path, f"expected {width} numbers for {what}", line())
    out = [_hex_or_number(x, what, path, line) for x in v]
    if not all(map(math.isfinite, out)):      # plain floats: numpy costs more for 3 numbers
        raise _fail(path, f"expected finite numbers for {what}", line())
    return out


def _hex_or_number(x, what, path, line) -> float:
    if isinstance(x, float):
        return x
    if isinstance(x, str) and 0 < len(x) <= 16:
        try:
            return float(np.array([int(x, 16)], dtype=np.uint64).view(np.float64)[0])
        except ValueError:
            pass
    raise _fail(path, f"expected a number in {what}, found {x!r}", line() if callable(line) else line)


def _rows(v, width: int, n: int, what: str, path, line) -> np.ndarray:
    """A sample track: [n, width] finite numbers."""
    if isinstance(v, sjson.NumberRows):
        values, line = v.values, v.line
    elif isinstance(v, list) and all(isinstance(r, list) for r in v):   # binary exact: hex strings
        if any(len(r) != width for r in v):
            raise _fail(path, f"expected {width} values in every sample of {what}", line)
        values = np.array([[_hex_or_number(x, what, path, line) for x in r] for r in v],
                          dtype=np.float64).reshape(len(v), width)
    else:
        raise _fail(path, f"expected an array of samples for {what}", line)
    if values.shape[1] != width:
        raise _fail(path, f"expected {width} values a sample in {what}, found {values.shape[1]}", line)
    if values.shape[0] != n:
        raise _fail(path, f"{what} has {values.shape[0]} samples, the clip declares num_samples = {n}", line)
    bad = ~np.isfinite(values)
    if bad.any():
        row = int(np.argwhere(bad)[0][0])
        raise _fail(path, f"sample {row} of {what} is not a finite number", line)
    return values


def _header(doc: sjson.SObject, path):
    if "track_list" in doc and "clip" not in doc:
        raise _fail(path, "this is an ACL track list (scalar tracks), not a clip; only clips are read",
                    doc.line_of("track_list"))
    version = doc.get("version")
    if not isinstance(version, float):
        raise _fail(path, "expected 'version = N' at the start of an ACL clip", doc.line)
    if not (math.isfinite(version) and version == int(version) and 1 <= version <= 1000):
        raise _fail(path, f"expected a whole version number from 1, found {version:g}",
                    doc.line_of("version"))
    if int(version) not in KNOWN_VERSIONS:
        warnings.warn(f"{path}: ACL clip version {version:g} is newer than the versions known "
                      f"(1-{KNOWN_VERSIONS[-1]}); reading it as the latest", MocaptermWarning, stacklevel=3)
    clip = doc.get("clip")
    if not isinstance(clip, sjson.SObject):
        raise _fail(path, "expected a 'clip = { ... }' object", doc.line_of("clip"))
    n = _whole_number(clip, "num_samples", path, minimum=0)
    rate = clip.get("sample_rate")
    if not isinstance(rate, float) or not np.isfinite(rate) or rate <= 0:
        raise _fail(path, f"expected a positive sample_rate, found {rate!r}", clip.line_of("sample_rate"))
    check_rate(path, rate, "sample_rate", line=clip.line_of("sample_rate"))
    return int(version), clip, n, float(rate)


def _bones(doc: sjson.SObject, path):
    bones = doc.get("bones")
    if not isinstance(bones, list) or isinstance(bones, sjson.NumberRows) or not bones:
        raise _fail(path, "expected a non-empty 'bones = [ ... ]' array", doc.line_of("bones"))
    names, parents, vdist, bind = [], [], [], []
    index: dict[str, int] = {}
    for b in bones:
        if not isinstance(b, sjson.SObject):
            raise _fail(path, "expected a bone object { name = ... parent = ... }", getattr(b, "line", doc.line_of("bones")))
        name, parent = b.get("name"), b.get("parent", "")
        if not isinstance(name, str) or not isinstance(parent, str):
            raise _fail(path, "expected a bone name and parent as strings", b.line)
        if name in index:
            raise _fail(path, f"bone {name!r} is listed twice", b.line_of("name"))
        if parent and parent not in index:
            raise _fail(path, f"bone {name!r} names parent {parent!r}, which is not listed before it",
                        b.line_of("parent"))
        d = b.get("vertex_distance", DEFAULT_VERTEX_DISTANCE_CM)
        if not isinstance(d, float) or not np.isfinite(d) or d < 0:
            raise _fail(path, f"expected a vertex_distance >= 0 for bone {name!r}", b.line_of("vertex_distance"))
        entry = {}
        for key, width in (("bind_rotation", 4), ("bind_translation", 3), ("bind_scale", 3)):
            if key in b:
                entry[key] = _vector(b[key], width, f"{key} of bone {name!r}", path,
                                     lambda: b.line_of(key))   # counted only for an error
        index[name] = len(names)
        names.append(name)
        parents.append(index[parent] if parent else -1)
        vdist.append(d)
        bind.append(entry)
    return names, np.array(parents, np.intp), vdist, bind


def _track_objects(doc: sjson.SObject, index: dict[str, int], path):
    """(track object, bone name, bone index) of each track, checked to name a bone."""
    tracks = doc.get("tracks", [])
    if not isinstance(tracks, list) or isinstance(tracks, sjson.NumberRows):
        raise _fail(path, "expected 'tracks = [ ... ]' (an array of track objects)", doc.line_of("tracks"))
    for t in tracks:
        if not isinstance(t, sjson.SObject):
            raise _fail(path, "expected a track object { name = ... }", getattr(t, "line", doc.line_of("tracks")))
        name = t.get("name")
        if name not in index:
            raise _fail(path, f"track {name!r} names no bone", t.line_of("name"))
        yield t, name, index[name]


def _tracks(doc: sjson.SObject, index: dict[str, int], n: int, path):
    """Rotations [n, J, 4] (w, x, y, z), translations [n, J, 3], scales [n, J, 3] or None."""
    j = len(index)
    rot = np.zeros((n, j, 4))
    rot[..., 0] = 1.0
    trans = np.zeros((n, j, 3))
    scales = None
    for t, name, b in _track_objects(doc, index, path):
        for key, width in _TRACKS:
            if key not in t:
                continue
            values = _rows(t[key], width, n, f"the {key} of {name!r}", path, t.line_of(key))
            if key == "rotations":
                rot[:, b] = _quaternions(values, name, path, t.line_of(key))
            elif key == "translations":
                trans[:, b] = values
            else:
                if scales is None:
                    scales = np.ones((n, j, 3))
                scales[:, b] = values
    return rot, trans, scales


def _quaternions(values: np.ndarray, name: str, path, line: int) -> np.ndarray:
    """ACL's (x, y, z, w) rows as unit (w, x, y, z) quaternions; rows of length near 0 or
    beyond _MAX_QUATERNION_NORM are no rotations (FormatError)."""
    q = values[:, [3, 0, 1, 2]]
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    bad = ~((norm[:, 0] >= 1e-6) & (norm[:, 0] <= _MAX_QUATERNION_NORM))
    if bad.any():
        row = int(np.argmax(bad))
        raise _fail(path, f"sample {row} of the rotations of {name!r} is not a quaternion "
                          f"(length {norm[row, 0]:g}, expected 1)", line)
    # Unit to float precision as written: kept bit for bit (round trips exactly).
    return np.where(np.abs(norm - 1.0) > 1e-6, q / norm, q)


# What may make a row of a rotations block no quaternion, found by one regex pass over its
# text (read_info then parses that block as a full read does): a number of 7 or more
# integer digits or a large exponent, or a row of four numbers that are zero or tiny.
_TINY = rb"[-+]?(?:(?:0+\.?0*|\.0+)(?:[eE][-+]?\d+)?|(?:\d+\.?\d*|\.\d+)[eE]-0*(?:[7-9]|\d\d+))"
_NOT_A_ROTATION = re.compile(rb"(?<![\d.])\d{7}|[eE]\+?0*(?:[7-9]|\d\d)|"
                             rb"\[[\s,]*(?:" + _TINY + rb"[\s,]+){3}" + _TINY + rb"[\s,]*\]")


def parse_clip(raw: bytes, path, *, frames: bool = True):
    """The parsed pieces of a clip: (version, clip object, samples, rate, bones, tracks)."""
    doc = sjson.parse(raw, path)
    version, clip, n, rate = _header(doc, path)
    names, parents, vdist, bind = _bones(doc, path)
    check_samples(path, n, len(names), len(raw), line=clip.line_of("num_samples"))
    tracks = _tracks(doc, {nm: i for i, nm in enumerate(names)}, n, path) if frames else None
    return version, clip, n, rate, (names, parents, vdist, bind), tracks


def _skeleton(names, parents, vdist, bind, offsets) -> Skeleton:
    meta = {"vertex_distance": list(vdist)}
    if any(bind):
        meta["acl_bind"] = bind
    return Skeleton(names, parents, offsets, units="cm", up_axis="y", meta=meta)


def _warn_additive(clip: sjson.SObject, path) -> None:
    if clip.get("additive_format", "none") not in ("none", "None"):
        warnings.warn(f"{path}: additive ACL clip ({clip['additive_format']}): read as plain local "
                      "transforms", MocaptermWarning, stacklevel=3)


def read_acl(path) -> Motion:
    with open(path, "rb") as f:
        raw = f.read()
    version, clip, n, rate, (names, parents, vdist, bind), (rot, trans, scales) = parse_clip(raw, path)
    offsets = trans[0] if n else np.zeros((len(names), 3))
    sk = _skeleton(names, parents, vdist, bind, offsets)
    name = clip.get("name") if isinstance(clip.get("name"), str) else _stem(path)
    meta = {"acl_version": version}
    for key in ("error_threshold", "additive_format", "additive_base_name"):
        if key in clip:
            meta[f"acl_{key}"] = clip[key]
    _warn_additive(clip, path)
    return Motion(sk, rate, rot, trans, scales=scales, name=name, meta=meta)


def read_acl_info(path) -> ClipInfo:
    """What a full read reports, without reading the samples: the tracks are located by byte
    searches (their row counts checked); of each bone's translations the first two rows are
    read (the first is the rest pose, hence the height; two that differ make a position
    channel), and all of them only where the rows differ as text but those two agree."""
    with open(path, "rb") as f:
        raw = f.read()
    doc = sjson.parse(raw, path, lazy_rows=True)
    _version, clip, n, rate = _header(doc, path)
    names, parents, vdist, bind = _bones(doc, path)
    check_samples(path, n, len(names), len(raw), line=clip.line_of("num_samples"))
    _warn_additive(clip, path)
    offsets, moving = _translation_summary(doc, {nm: i for i, nm in enumerate(names)}, n, path)
    moving[parents < 0] = True
    sk = _skeleton(names, parents, vdist, bind, offsets)
    channels = sum(len(c) for c in default_channels(len(names), moving))
    return ClipInfo("acl-sjson", "skeleton", n, rate, sk.units, sk.rest_height(), sk.up_axis,
                    os.fspath(path), len(raw), sk.n_joints, list(sk.names), channels,
                    sk.signature())


def _translation_summary(doc: sjson.SObject, index: dict[str, int], n: int, path):
    """(first-sample translations [J, 3], animated-translation flags [J]) of the tracks,
    checking each track's sample count as _tracks does (not the rotations' lengths)."""
    offsets, moving = np.zeros((len(index), 3)), np.zeros(len(index), bool)
    for t, name, b in _track_objects(doc, index, path):
        for key, width in _TRACKS:
            if key not in t:
                continue
            what, v = f"the {key} of {name!r}", t[key]
            if not isinstance(v, sjson.RowsText):       # binary exact (hex), or a bad block
                values = _rows(v, width, n, what, path, t.line_of(key))
                first, varies = (values[0] if n else None), bool(n and np.ptp(values, axis=0).max() > 0)
            else:
                first, varies = _lazy_rows(v, width, n, what, path, key == "translations")
                values = None
                if key == "rotations" and _NOT_A_ROTATION.search(v.text, v.start, v.end):
                    values = _rows(sjson.NumberRows(v.values(), v.line), width, n, what, path, v.line)
            if key == "rotations" and values is not None:
                _quaternions(values, name, path, t.line_of(key))
            if key == "translations" and n:
                offsets[b] = first
                moving[b] = varies
    return offsets, moving


def _lazy_rows(v: sjson.RowsText, width: int, n: int, what: str, path, translations: bool):
    """(first row, rows differ) of a located block, its count checked; the first rows are
    read for translations, all of them only where the text differs but those do not."""
    if len(v) != n:
        raise _fail(path, f"{what} has {len(v)} samples, the clip declares num_samples = {n}", v.line)
    if not n or not translations:
        return None, False
    head = v.head(2)
    if any(len(row) != width for row in head):
        raise _fail(path, f"expected {width} values a sample in {what}", v.line)
    if not all(map(math.isfinite, head[0] + head[-1])):
        raise _fail(path, f"sample 0 or 1 of {what} is not a finite number", v.line)
    if head[-1] != head[0]:
        return head[0], True
    if v.all_same():
        return head[0], False
    values = v.values()
    if values.shape != (n, width) or not np.isfinite(values).all():
        raise _fail(path, f"expected {n} samples of {width} finite numbers in {what}", v.line)
    return head[0], bool(np.ptp(values, axis=0).max() > 0)


def _stem(path) -> str:
    base = os.path.basename(os.fspath(path))
    for ext in (".acl.sjson", ".sjson"):
        if base.lower().endswith(ext):
            return base[: -len(ext)]
    return os.path.splitext(base)[0]


# --- writing ---------------------------------------------------------------------------------

def _fmt_rows(values: np.ndarray, indent: str) -> str:
    """Rows of numbers as SJSON arrays, shortest repr that reads back exactly (float64)."""
    values = np.where(values == 0.0, 0.0, values)          # no "-0.0"
    row = indent + "[ " + ", ".join(["%r"] * values.shape[1]) + " ]"
    return ("\n".join([row] * values.shape[0])) % tuple(values.ravel().tolist())


def _string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def write_acl(motion: Motion, path, **options) -> None:
    sk = motion.skeleton
    k = _units.scale(sk.units, "cm")
    n = motion.n_frames
    vdist = sk.meta.get("vertex_distance")
    if not (isinstance(vdist, list) and len(vdist) == sk.n_joints):
        vdist = [DEFAULT_VERTEX_DISTANCE_CM] * sk.n_joints
    bind = sk.meta.get("acl_bind")
    if not (isinstance(bind, list) and len(bind) == sk.n_joints):
        bind = [{"bind_translation": (sk.offsets[j] * k).tolist()} for j in range(sk.n_joints)]
    out = ["version = 5", "", "clip =", "{",
           f"\tname = {_string(motion.name or 'clip')}",
           f"\tnum_samples = {n}",
           f"\tsample_rate = {motion.fps!r}",
           "\tis_binary_exact = false",
           '\tadditive_format = "none"', "}", "", "bones =", "["]
    for j, name in enumerate(sk.names):
        parent = sk.names[sk.parents[j]] if sk.parents[j] >= 0 else ""
        out += ["\t{", f"\t\tname = {_string(name)}", f"\t\tparent = {_string(parent)}",
                f"\t\tvertex_distance = {float(vdist[j])!r}"]
        for key in ("bind_rotation", "bind_translation", "bind_scale"):
            if key in bind[j]:
                out.append(f"\t\t{key} = [ " + ", ".join(repr(float(v)) for v in bind[j][key]) + " ]")
        out.append("\t}")
    out += ["]", "", "tracks =", "["]
    rot = motion.rotations[..., [1, 2, 3, 0]]
    trans = motion.translations * k
    for j, name in enumerate(sk.names):
        out += ["\t{", f"\t\tname = {_string(name)}"]
        parts = [("rotations", rot[:, j], np.array([0.0, 0.0, 0.0, 1.0])),
                 ("translations", trans[:, j], np.zeros(3))]
        if motion.scales is not None:
            parts.append(("scales", motion.scales[:, j], np.ones(3)))
        for key, values, identity in parts:
            if n and not np.all(values == identity):        # a missing array is the identity
                out += [f"\t\t{key} =", "\t\t[", _fmt_rows(values, "\t\t\t"), "\t\t]"]
        out.append("\t}")
    out.append("]")
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(out) + "\n")


class ACLSJSONFormat(FormatPlugin):
    name = "acl-sjson"
    description = "ACL SJSON clips (Animation Compression Library): local transforms in cm (read, write)"
    extensions = (".acl.sjson", ".sjson")
    kind = "skeleton"
    writes = ("skeleton",)

    def sniff(self, head: bytes) -> float:
        text = sjson.strip_comments(head)
        if b"track_list" in text and b"clip" not in text:
            return 0.3
        if b"version" in text and b"clip" in text and (b"num_samples" in text or b"bones" in text):
            return 0.95
        return 0.0

    def read(self, path, **options) -> Motion:
        return read_acl(path)

    def read_info(self, path) -> ClipInfo:
        return read_acl_info(path)

    def write(self, data, path, **options) -> None:
        write_acl(data, path, **options)


@hookimpl
def register_formats(register):
    register(ACLSJSONFormat())
