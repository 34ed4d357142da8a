"""ASF/AMC (Acclaim skeleton and motion, the CMU database), read.

ASF: :units (mass, length, angle deg|rad), :root (order, axis, position, orientation),
:bonedata (id, name, direction, length, axis a b c ORDER, dof, limits), :hierarchy. AMC:
an optional ":DEGREES"/":RADIANS", then a frame number line and one "bone values..." line
a bone, each frame. The AMC names no frame rate: 120 fps (the CMU rate) unless fps= is
given. An .asf alone reads as one frame of its rest pose.

Joints sit where a bone starts (BVH-like): the root, then one joint a bone, whose offset is
its parent bone's direction * length (global axes) and whose leaf ends are end sites. With
C the bone's axis frame (Euler angles applied in the ASF order, first letter first) and M
the AMC rotation (its dof values applied in the same order), the joint's local rotation is
C M C^-1: rest frames are world-aligned, so identity rotations give the ASF rest pose.

Length unit: "length 0.45" is the CMU unit (inches / 0.45, mocapterm's "cmu"); another
value L is converted to inches (values / L). An AMC whose bones or values do not match its
ASF fails with the first line that differs; an AMC made for another ASF (its "#!OML:ASF"
line) reads if the bones match, with a warning. The ASF is found beside the AMC: the same
name, the subject number ("02_01.amc" -> "02.asf"), or the file its "#!OML:ASF" names;
``load(amc, asf=path)`` picks one explicitly.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core import quat
from ..core.motion import POSITION_CHANNELS, Motion
from ..core.skeleton import Skeleton
from ..errors import FormatError, MocaptermWarning, UsageError
from ..info import ClipInfo
from ..plugins import hookimpl
from ..textnum import parse_floats
from .base import FormatPlugin

DEFAULT_FPS = 120.0
CMU_LENGTH = 0.45
MAX_FRAMES = 10_000_000
MAX_VALUE = 1e12      # an ASF or AMC number beyond this is no length or angle: refused
_ROT_DOFS = ("rx", "ry", "rz")
_ROOT_CHANNELS = {"tx": "Xposition", "ty": "Yposition", "tz": "Zposition",
                  "rx": "Xrotation", "ry": "Yrotation", "rz": "Zrotation"}
_BONE_ROTATION = ("Zrotation", "Yrotation", "Xrotation")


@dataclass
class _Bone:
    name: str
    line: int
    direction: np.ndarray = field(default_factory=lambda: np.zeros(3))
    length: float = 0.0
    axis: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axis_order: str = "XYZ"
    dof: tuple[str, ...] = ()


@dataclass
class _ASF:
    path: str
    name: str = ""
    length_unit: float = 1.0
    degrees: bool = True
    root_order: tuple[str, ...] = ("tx", "ty", "tz", "rx", "ry", "rz")
    root_axis: str = "XYZ"
    root_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    root_orientation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    bones: dict = field(default_factory=dict)           # name -> _Bone
    children: dict = field(default_factory=dict)        # name -> [names]
    hierarchy_lines: dict = field(default_factory=dict)  # child name -> its :hierarchy line

    def dofs(self, name: str) -> tuple[str, ...]:
        return self.root_order if name == "root" else self.bones[name].dof


# --- ASF ---------------------------------------------------------------------------------

def _lines(raw: bytes) -> list[tuple[int, list[str]]]:
    """(line number, tokens) of the lines that hold something, comments removed."""
    out = []
    for i, ln in enumerate(raw.decode("utf-8", "replace").splitlines(), 1):
        toks = ln.split("#", 1)[0].split()
        if toks:
            out.append((i, toks))
    return out


def _floats(toks: list[str], n: int, what: str, path, line: int) -> np.ndarray:
    try:                        # plain floats: numpy's set-up would cost more a line
        v = [float(t) for t in toks[:n]]
    except ValueError:
        v = []
    if len(v) != n or not all(map(math.isfinite, v)):
        raise FormatError(path, f"expected {n} numbers after {what}", line=line)
    if max(map(abs, v)) > MAX_VALUE:
        raise FormatError(path, f"expected numbers of at most {MAX_VALUE:g} after {what}, "
                                f"found {max(map(abs, v)):g}", line=line)
    return np.array(v)


def _axis_order(text: str, path, line: int) -> str:
    order = text.upper()
    if sorted(order) != ["X", "Y", "Z"]:
        raise FormatError(path, f"expected an axis order such as XYZ, found {text!r}", line=line)
    return order


def parse_asf(path: str | os.PathLike) -> _ASF:
    with open(path, "rb") as f:
        raw = f.read()
    asf = _ASF(os.fspath(path))
    section, bone, in_block, seen = None, None, False, set()
    for line, toks in _lines(raw):
        key = toks[0].lower()
        if key.startswith(":"):
            section = key
            seen.add(section)
            if section == ":name" and len(toks) > 1:
                asf.name = " ".join(toks[1:])
            continue
        if section == ":units":
            _units_line(asf, key, toks, path, line)
        elif section == ":root":
            _root_line(asf, key, toks, path, line)
        elif section == ":bonedata":
            if key == "begin":
                bone, in_block = _Bone("", line), True
            elif key == "end":
                if not in_block or not bone.name:
                    raise FormatError(path, "expected 'begin' and a bone name before 'end'", line=line)
                if bone.name in asf.bones or bone.name == "root":
                    raise FormatError(path, f"bone name {bone.name!r} is used twice", line=line)
                asf.bones[bone.name] = bone
                in_block = False
            elif in_block:
                _bone_line(bone, key, toks, path, line)
        elif section == ":hierarchy" and key not in ("begin", "end"):
            asf.children.setdefault(toks[0], []).extend(toks[1:])
            for child in toks[1:]:
                asf.hierarchy_lines.setdefault(child, line)
    for needed in (":root", ":bonedata", ":hierarchy"):
        if needed not in seen:
            raise FormatError(path, f"no {needed} section: expected an ASF skeleton", line=1)
    if in_block:
        raise FormatError(path, "the last bone's 'begin' has no 'end'", line=bone.line)
    return asf


def _units_line(asf: _ASF, key: str, toks, path, line):
    if key == "length":
        asf.length_unit = float(_floats(toks[1:], 1, "length", path, line)[0])
        if not 1 / MAX_VALUE <= asf.length_unit:
            raise FormatError(path, f"expected a positive length unit of at least "
                                    f"{1 / MAX_VALUE:g}", line=line)
    elif key == "angle":
        unit = toks[1].lower() if len(toks) > 1 else ""
        if unit not in ("deg", "rad"):
            raise FormatError(path, f"expected 'angle deg' or 'angle rad', found {unit!r}", line=line)
        asf.degrees = unit == "deg"


def _root_line(asf: _ASF, key: str, toks, path, line):
    if key == "order":
        order = tuple(t.lower() for t in toks[1:])
        if any(t not in _ROOT_CHANNELS for t in order) or len(set(order)) != len(order):
            raise FormatError(path, "expected the root order as TX TY TZ RX RY RZ in some order",
                              line=line)
        asf.root_order = order
    elif key == "axis":
        asf.root_axis = _axis_order(toks[1] if len(toks) > 1 else "", path, line)
    elif key == "position":
        asf.root_position = _floats(toks[1:], 3, "position", path, line)
    elif key == "orientation":
        asf.root_orientation = _floats(toks[1:], 3, "orientation", path, line)


def _bone_line(bone: _Bone, key: str, toks, path, line):
    if key == "name":
        if len(toks) < 2:
            raise FormatError(path, "expected a bone name after 'name'", line=line)
        bone.name = toks[1]
    elif key == "direction":
        bone.direction = _floats(toks[1:], 3, "direction", path, line)
    elif key == "length":
        bone.length = float(_floats(toks[1:], 1, "length", path, line)[0])
    elif key == "axis":
        bone.axis = _floats(toks[1:], 3, "axis", path, line)
        bone.axis_order = _axis_order(toks[4] if len(toks) > 4 else "XYZ", path, line)
    elif key == "dof":
        dof = tuple(t.lower() for t in toks[1:])
        unsupported = [d for d in dof if d not in _ROT_DOFS]
        if unsupported or len(set(dof)) != len(dof):
            raise FormatError(path, f"bone {bone.name!r}: dof {' '.join(unsupported) or 'repeated'} "
                                    "not supported, expected rotations rx ry rz", line=line)
        bone.dof = dof


def _euler_quat(angles_xyz: np.ndarray, order: str) -> np.ndarray:
    """Rotation of Euler angles given as (x, y, z) [..., 3] applied in `order`, first letter
    first (so "XYZ" is Rz Ry Rx)."""
    backwards = order[::-1]
    idx = ["XYZ".index(a) for a in backwards]
    return quat.from_euler(np.asarray(angles_xyz)[..., idx], backwards)


@dataclass
class _Joints:
    names: list
    parents: list
    offsets: list
    end_sites: dict


def _joints(asf: _ASF, path) -> _Joints:
    """Root then bones, depth first through the :hierarchy."""
    j = _Joints(["root"], [-1], [np.zeros(3)], {})
    stack = [(c, 0) for c in reversed(asf.children.get("root", []))]
    placed = {"root"}
    while stack:
        name, parent = stack.pop()
        at = asf.hierarchy_lines.get(name)
        if name not in asf.bones:
            raise FormatError(path, f":hierarchy names {name!r}, which is not a bone in :bonedata", line=at)
        if name in placed:
            raise FormatError(path, f":hierarchy places bone {name!r} twice", line=at)
        placed.add(name)
        pname = j.names[parent]
        off = np.zeros(3) if pname == "root" else asf.bones[pname].direction * asf.bones[pname].length
        j.names.append(name)
        j.parents.append(parent)
        j.offsets.append(off)
        me = len(j.names) - 1
        kids = asf.children.get(name, [])
        if not kids:
            b = asf.bones[name]
            j.end_sites[me] = b.direction * b.length
        stack.extend((c, me) for c in reversed(kids))
    loose = sorted(set(asf.bones) - placed)
    if loose:
        raise FormatError(path, f"bones not reached from the root in :hierarchy: {', '.join(loose[:6])}",
                          line=asf.bones[loose[0]].line)
    return j


def _units_and_scale(asf: _ASF) -> tuple[str, float]:
    if abs(asf.length_unit - CMU_LENGTH) < 1e-9:
        return "cmu", 1.0
    return "in", 1.0 / asf.length_unit


def skeleton_of(asf: _ASF, path) -> Skeleton:
    j = _joints(asf, path)
    unit, scale = _units_and_scale(asf)
    return Skeleton(j.names, j.parents, np.array(j.offsets) * scale,
                    {k: v * scale for k, v in j.end_sites.items()}, units=unit, up_axis="y",
                    meta={"asf": asf.path, "asf_name": asf.name})


def _channels(asf: _ASF, names: list[str]) -> list[tuple[str, ...]]:
    out = []
    for name in names:
        dofs = asf.dofs(name)
        moves = any(d.startswith("t") for d in dofs)
        turns = any(d.startswith("r") for d in dofs)
        out.append((POSITION_CHANNELS if moves else ()) + (_BONE_ROTATION if turns else ()))
    return out


# --- AMC ---------------------------------------------------------------------------------

# Blanks other than newline ([^\S\n]: space, tab, CR, VT, FF) are spaces anywhere on a line,
# as the token counts see them; frame numbers may be negative.
_HEADER_LINE = re.compile(rb"(?m)\A(?:[^\S\n]*(?:[#:][^\n]*)?\n)*")
_BONE_NAME = re.compile(rb"(?m)^[^\S\n]*([^\s\d.+\-][^\s]*)")
_FRAME_LINE = re.compile(rb"(?m)^[^\S\n]*-?\d+[^\S\n]*$")
_FRAME_NUMBER_TOKEN = re.compile(rb"-?\d+")


def _amc_body(raw: bytes) -> int:
    return _HEADER_LINE.match(raw).end()


def _tokens_per_line(body: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Line numbers (from 0) of the lines that hold tokens, and their token counts."""
    b = np.frombuffer(body, np.uint8)
    if b.size == 0:
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    newline = b == 10
    space = newline | (b == 32) | (b == 9) | (b == 13) | (b == 11) | (b == 12)
    starts = ~space & np.concatenate([[True], space[:-1]])
    line = np.cumsum(newline) - newline
    counts = np.bincount(line[starts], minlength=int(line[-1]) + 1)
    lines = np.flatnonzero(counts)
    return lines, counts[lines]


def read_amc_frames(raw: bytes, asf: _ASF, path) -> tuple[list[str], np.ndarray]:
    """The AMC's bone order (one frame's) and values [frames, 1 + channels] (the first
    column is the frame number), checked line by line against the ASF's dofs."""
    start = _amc_body(raw)
    body = raw[start:]
    first_line = raw.count(b"\n", 0, start) + 1
    found = _BONE_NAME.findall(body)          # bytes: compared whole, decoded for one frame
    n_frames = len(_FRAME_LINE.findall(body))
    if n_frames == 0:
        raise FormatError(path, "no frames: expected a frame number line, then one line a bone",
                          line=first_line)
    if n_frames > MAX_FRAMES:
        raise FormatError(path, f"{n_frames} frames, more than the {MAX_FRAMES} read at most",
                          line=first_line)
    per_frame = len(found) // n_frames
    layout = [n.decode("utf-8", "replace") for n in found[:per_frame]]
    for name in layout:
        if name != "root" and name not in asf.bones:
            raise FormatError(path, f"bone {name!r} is not in {os.path.basename(asf.path)}",
                              line=_first_line_of(body, name.encode(), first_line))
    expected = np.tile([1] + [1 + len(asf.dofs(n)) for n in layout], n_frames)
    lines, counts = _tokens_per_line(body)
    if found != found[:per_frame] * n_frames or counts.shape != expected.shape or (counts != expected).any():
        raise _first_mismatch(body, lines, counts, layout, asf, first_line, path)
    flat, _, _, err = parse_floats(_BONE_NAME.sub(b"", body))
    if err >= 0 or flat.size != n_frames * (1 + sum(len(asf.dofs(n)) for n in layout)):
        raise FormatError(path, "expected numbers after each bone name (a value is not a number)",
                          line=first_line)
    values = flat.reshape(n_frames, -1)
    bad = ~(np.abs(values) <= MAX_VALUE)
    if bad.any():
        row, col = (int(v) for v in np.argwhere(bad)[0])
        ends = np.cumsum([1] + [len(asf.dofs(n)) for n in layout])   # a bone's columns end
        slot = int(np.searchsorted(ends, col, side="right"))          # 0: the frame number
        raise FormatError(path, f"frame {row + 1} holds a value that is not finite or beyond "
                                f"{MAX_VALUE:g}", line=first_line + int(lines[row * (1 + len(layout)) + slot]))
    return layout, values


def _first_line_of(body: bytes, token: bytes, first_line: int) -> int:
    m = re.search(rb"(?m)^[^\S\n]*" + re.escape(token) + rb"(?=\s|\Z)", body)
    return first_line + (body.count(b"\n", 0, m.start()) if m else 0)


def _first_mismatch(body, lines, counts, layout, asf, first_line, path) -> FormatError:
    """The first line that breaks the frame layout (only on a bad file: line by line).
    Lines are split at newlines only and tokens at ASCII blanks, as _tokens_per_line
    counts them (str.splitlines would also break at CR, FF and others)."""
    text = body.split(b"\n")
    k = 0
    for idx, count in zip(lines, counts):
        slot = k % (1 + len(layout))
        toks = [t.decode("utf-8", "replace") for t in text[idx].split()]
        line = first_line + int(idx)
        if slot == 0:
            if count != 1 or not _FRAME_NUMBER_TOKEN.fullmatch(text[idx].split()[0]):
                return FormatError(path, f"expected a frame number line, found {' '.join(toks)[:40]!r}",
                                   line=line)
        else:
            name = layout[slot - 1]
            if toks[0] != name:
                if toks[0] != "root" and toks[0] not in asf.bones:
                    return FormatError(path, f"bone {toks[0]!r} is not in "
                                             f"{os.path.basename(asf.path)}", line=line)
                return FormatError(path, f"expected bone {name!r} (the first frame's order), "
                                         f"found {toks[0]!r}", line=line)
            want = len(asf.dofs(name))
            if count != 1 + want:
                return FormatError(path, f"expected {want} values for {name!r} (its dof in "
                                         f"{os.path.basename(asf.path)}), found {count - 1}", line=line)
        k += 1
    return FormatError(path, "the frames do not all hold the same bones", line=first_line)


def _angle_unit(raw: bytes, asf: _ASF) -> bool:
    head = raw[:_amc_body(raw)].upper()
    if b":RADIANS" in head:
        return False
    if b":DEGREES" in head:
        return True
    return asf.degrees


def _radians(values, degrees: bool) -> np.ndarray:
    values = np.asarray(values, dtype=np.float64)
    return np.deg2rad(values) if degrees else values


def _motion(asf: _ASF, layout: list[str], values: np.ndarray, degrees: bool, fps: float,
            name: str, path) -> Motion:
    sk = skeleton_of(asf, path)
    _, scale = _units_and_scale(asf)
    n_frames, n_joints = values.shape[0], sk.n_joints
    angles, trans = _dof_arrays(asf, sk, layout, values, scale)
    if degrees:
        np.deg2rad(angles, out=angles)
    if not np.isfinite(trans).all():
        raise FormatError(path, "a root translation times the ASF's length unit is not finite", line=1)
    rot = quat.identity((n_frames, n_joints))
    rot[:, 0] = _euler_quat(angles[:, 0], asf.root_axis)      # the root turns in world axes
    by_order: dict[str, list[int]] = {}
    for j in range(1, n_joints):
        by_order.setdefault(asf.bones[sk.names[j]].axis_order, []).append(j)
    for order, js in by_order.items():       # a handful of orders: one pass each
        axes = np.array([asf.bones[sk.names[j]].axis for j in js]).reshape(-1, 3)
        c = _euler_quat(_radians(axes, asf.degrees), order)
        rot[:, js] = quat.mul(quat.mul(c, _euler_quat(angles[:, js], order)), quat.conj(c))
    return Motion(sk, fps, quat.normalize(rot), trans, _channels(asf, sk.names), name=name)


def _dof_arrays(asf: _ASF, sk: Skeleton, layout: list[str], values: np.ndarray, scale: float):
    """Euler angles [F, J, 3] (x, y, z, as written) and translations [F, J, 3] of the AMC
    values, gathered in one step from where each bone's dofs sit in a row."""
    index = {n: j for j, n in enumerate(sk.names)}
    rot_at: list = [[], [], []]        # columns, joints, axes
    pos_at: list = [[], [], []]
    col = 1
    for bone in layout:
        for d in asf.dofs(bone):
            at = rot_at if d.startswith("r") else pos_at
            for lst, v in zip(at, (col, index[bone], "xyz".index(d[1]))):
                lst.append(v)
            col += 1
    n_frames = values.shape[0]
    angles = np.zeros((n_frames, sk.n_joints, 3))
    trans = np.broadcast_to(sk.offsets, (n_frames, sk.n_joints, 3)).copy()
    angles[:, rot_at[1], rot_at[2]] = values[:, rot_at[0]]
    trans[:, pos_at[1], pos_at[2]] = values[:, pos_at[0]] * scale
    return angles, trans


def find_asf(amc: Path, raw: bytes | None = None) -> tuple[Path | None, list[str]]:
    """The ASF beside an AMC, and what was tried: its own name, its subject ("02_01.amc"
    -> "02.asf"), the file its "#!OML:ASF" line names (each as written, then in lower and
    upper case), then from a listing of the folder the .asf whose name is the longest
    prefix of the AMC's ("charleston.asf" for "charleston1.amc"), or the folder's only one."""
    tried = [amc.stem + ".asf"]
    if "_" in amc.stem:
        tried.append(amc.stem.split("_")[0] + ".asf")
    named = _named_asf(raw)
    if named:
        tried.append(named)
    for name in tried:
        stem, _, ext = name.rpartition(".")
        for variant in (name, stem + ".asf", stem + ".ASF", name.lower(), stem.upper() + ".ASF"):
            if (amc.parent / variant).is_file():
                return amc.parent / variant, tried
    tried.append("an .asf whose name starts the AMC's, or the folder's only .asf")
    return _asf_by_listing(amc), tried


def _named_asf(raw: bytes | None) -> str:
    """The file name an AMC's "#!OML:ASF" header line names ("" without one)."""
    m = re.search(rb"#!OML:ASF[ \t]+([^\r\n]+)", raw or b"")
    return re.split(r"[\\/]", m.group(1).decode("utf-8", "replace").strip())[-1] if m else ""


def _asf_by_listing(amc: Path) -> Path | None:
    try:
        with os.scandir(amc.parent if str(amc.parent) else ".") as entries:
            asfs = [Path(e.path) for e in entries if e.name.lower().endswith(".asf") and e.is_file()]
    except OSError:
        return None
    stem = amc.stem.lower()
    prefixes = [p for p in asfs if stem.startswith(p.stem.lower())]
    if prefixes:
        return max(prefixes, key=lambda p: (len(p.stem), p.name))
    return asfs[0] if len(asfs) == 1 else None


def read_amc(path: str | os.PathLike, asf: str | os.PathLike | None = None,
             fps: float | None = None) -> Motion:
    with open(path, "rb") as f:
        raw = f.read()
    asf_path = _resolve_asf(Path(path), raw, asf)
    skel = parse_asf(asf_path)
    layout, values = read_amc_frames(raw, skel, path)
    _warn_other_skeleton(raw, asf_path, path)
    motion = _motion(skel, layout, values, _angle_unit(raw, skel), _rate(fps), Path(path).stem, path)
    motion.meta.update(first_frame=int(values[0, 0]), fps_assumed=fps is None)
    return motion


def _rate(fps) -> float:
    if fps is None:
        return DEFAULT_FPS
    if not (isinstance(fps, (int, float)) and np.isfinite(fps) and fps > 0):
        raise UsageError(f"fps must be a positive number, got {fps!r}")
    return float(fps)


def _resolve_asf(amc: Path, raw: bytes, asf) -> Path:
    if asf is not None:
        return Path(asf)
    found, tried = find_asf(amc, raw)
    if found is None:
        raise FormatError(amc, f"no skeleton file beside it: expected one of {', '.join(tried)} "
                               "(or pass --asf PATH, asf=PATH in Python)", line=1)
    return found


def _warn_other_skeleton(raw: bytes, asf_path: Path, path) -> None:
    """An AMC read with an ASF that is not its own (not its name, a prefix of its name, its
    subject, the one its header names, or without a header the folder's only ASF) gets a
    warning once its bones are known to match."""
    amc = Path(path)
    named = _named_asf(raw)
    stem, asf_stem = amc.stem.lower(), asf_path.stem.lower()
    own = {stem.split("_")[0], Path(named).stem.lower()}
    alone = not named and _asf_by_listing(amc) == asf_path
    if not (asf_stem in own or stem.startswith(asf_stem) or alone):
        warnings.warn(f"{path}: made for the skeleton {named or amc.stem.split('_')[0]}; read with "
                      f"{asf_path.name}, whose bones match", MocaptermWarning, stacklevel=3)


def read_asf(path: str | os.PathLike, fps: float | None = None) -> Motion:
    """An ASF alone: one frame of its rest pose (root at its position and orientation)."""
    skel = parse_asf(path)
    values = np.zeros((1, 1 + len(skel.root_order)))
    for k, d in enumerate(skel.root_order):
        values[0, 1 + k] = (skel.root_position if d.startswith("t") else skel.root_orientation)["xyz".index(d[1])]
    motion = _motion(skel, ["root"], values, skel.degrees, _rate(fps), Path(path).stem, path)
    motion.meta["fps_assumed"] = fps is None
    return motion


def read_amc_info(path: str | os.PathLike) -> ClipInfo:
    """The skeleton from the ASF, the frames counted by byte scans (_count_amc_frames)."""
    with open(path, "rb") as f:
        raw = f.read()
    asf_path = _resolve_asf(Path(path), raw, None)
    skel = parse_asf(asf_path)
    sk = skeleton_of(skel, asf_path)
    frames = _count_amc_frames(raw, _amc_body(raw))
    channels = sum(len(c) for c in _channels(skel, sk.names))
    return ClipInfo("amc", "skeleton", frames, DEFAULT_FPS, sk.units, sk.rest_height(), sk.up_axis,
                    os.fspath(path), len(raw), sk.n_joints, list(sk.names), channels, sk.signature())


_FRAME_NUMBER = re.compile(rb"[^\S\n]*(-?\d+)[^\S\n]*(?:\n|\Z)")


def _count_amc_frames(raw: bytes, start: int) -> int:
    """Frames of an AMC body: its lines over one frame's lines, believed when the last
    frame's number agrees (frames numbered in steps of one); otherwise every frame-number
    line is found (a regex pass over the body)."""
    first = _FRAME_NUMBER.match(raw, start)
    second = first and _FRAME_LINE.search(raw, first.end())
    if not second:
        return len(_FRAME_LINE.findall(raw, start))
    per_frame = raw.count(b"\n", first.start(), second.start())
    end = len(raw) - 1 if raw.endswith(b"\n") else len(raw)
    lines = raw.count(b"\n", first.start(), end) + 1
    if lines % per_frame == 0:
        last = end
        for _ in range(per_frame):
            last = raw.rfind(b"\n", first.start(), last)
        m = _FRAME_NUMBER.match(raw, last + 1)
        frames = lines // per_frame
        if m and int(m.group(1)) - int(first.group(1)) + 1 == frames:
            return frames
    return len(_FRAME_LINE.findall(raw, start))


def read_asf_info(path: str | os.PathLike) -> ClipInfo:
    """What read_asf reports (its rest pose as one frame), without building the motion."""
    skel = parse_asf(path)
    sk = skeleton_of(skel, path)
    channels = sum(len(c) for c in _channels(skel, sk.names))
    return ClipInfo("asf", "skeleton", 1, DEFAULT_FPS, sk.units, sk.rest_height(), sk.up_axis,
                    os.fspath(path), os.path.getsize(path), sk.n_joints, list(sk.names), channels,
                    sk.signature())


class ASFFormat(FormatPlugin):
    name = "asf"
    description = "Acclaim skeleton (CMU .asf): its rest pose as one frame (read)"
    extensions = (".asf",)
    companion_of = (".amc",)
    kind = "skeleton"

    def sniff(self, head: bytes) -> float:
        h = head.lower()
        return 0.9 if b":bonedata" in h or (b":root" in h and b":units" in h) else 0.0

    read_options = {"fps": float}

    def read(self, path, fps: float | None = None, **options) -> Motion:
        return read_asf(path, fps)

    def read_info(self, path) -> ClipInfo:
        return read_asf_info(path)


class AMCFormat(FormatPlugin):
    name = "amc"
    description = "Acclaim motion (CMU .amc) with its .asf skeleton (read)"
    extensions = (".amc",)
    kind = "skeleton"

    def sniff(self, head: bytes) -> float:
        h = head.upper()
        if b":FULLY-SPECIFIED" in h or b"#!OML:ASF" in h:
            return 0.9
        return 0.6 if re.search(rb"(?m)^(?::DEGREES|:RADIANS)\s*$", h) and b"\nROOT " in h else 0.0

    read_options = {"asf": Path, "fps": float}

    def read(self, path, asf=None, fps: float | None = None, **options) -> Motion:
        return read_amc(path, asf, fps)

    def read_info(self, path) -> ClipInfo:
        return read_amc_info(path)


@hookimpl
def register_formats(register):
    register(ASFFormat())
    register(AMCFormat())
