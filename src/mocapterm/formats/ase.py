"""ASE (3ds Max ASCII Scene Export), read: node animation as one skeleton.

Every scene node (GEOMOBJECT, HELPEROBJECT, CAMERAOBJECT, LIGHTOBJECT, SHAPEOBJECT, in
GROUPs too; a camera's or light's target as "<name>.Target") becomes a joint, parented by
*NODE_PARENT. The thesis' recipe (section 4.1): local transforms from the world NODE_TMs,
T = TM_parent^-1 TM_node; position samples are absolute local positions, rotation samples
are relative to the previous sample and accumulate (algorithm 4.1); world positions follow
by chaining parents (equations 4.1-4.6, done by mocapterm.core.kinematics).

3ds Max conventions, checked against the corpus: TM_ROW0..2 are the node's axes in world
space (row vectors), and an axis-angle (TM_ROTAXIS/ANGLE, CONTROL_ROT_SAMPLE) turns by
minus its angle in the right-handed sense. The exporter samples every N frames and skips a
sample equal to the one before, so a sampled track holds its value until one step before
its next sample; between samples values are interpolated (linear, slerp). Key controllers
(*CONTROL_POS_LINEAR/TCB/BEZIER, *CONTROL_ROT_*, *CONTROL_SCALE_*) are read as their keys
with linear interpolation (tangents and TCB parameters are ignored, with a warning); TCB
rotation keys are relative like samples, linear and Bezier ones absolute.

The skeleton's rest pose is the scene's NODE_TM pose (offsets and rotations re-expressed
so identity rotations give it), unless some node is scaled, when Max's local frames are
kept with Motion.scales. The up axis is Z (3ds Max); the unit is inferred from the height.
Mesh data is skipped without being parsed.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..core import quat
from ..core import units as _units
from ..core.kinematics import forward_arrays
from ..core.motion import Motion, default_channels
from ..core.skeleton import Skeleton
from ..errors import FormatError, MocaptermWarning
from ..info import ClipInfo
from ..plugins import hookimpl
from ..textnum import LineIndex, parse_floats
from .base import FormatPlugin
from .limits import check_rate, check_samples
from .naming import unique_names

SIGNATURE = b"*3DSMAX_ASCIIEXPORT"
NODE_BLOCKS = (b"GEOMOBJECT", b"HELPEROBJECT", b"CAMERAOBJECT", b"LIGHTOBJECT", b"SHAPEOBJECT")
_MAX_CONDITION = 1e12             # a NODE_TM further from invertible is refused
_SCALE_TOLERANCE = 1e-3           # ASE prints 4 decimals: |scale - 1| below this is 1
_KEYWORD = re.compile(rb"\*([A-Z0-9_]+)")
_CONTROL_WORD = re.compile(rb"\*CONTROL_[A-Z0-9_]+")

# Track blocks: kind (pos, rot, scale), whether it holds exporter samples, the values a
# line starts with (tick included), and whether rotation values are relative.
_TRACKS = {
    b"CONTROL_POS_TRACK": ("pos", True, 4, False),
    b"CONTROL_ROT_TRACK": ("rot", True, 5, True),
    b"CONTROL_SCALE_TRACK": ("scale", True, 8, False),
    b"CONTROL_POS_LINEAR": ("pos", False, 4, False),
    b"CONTROL_POS_TCB": ("pos", False, 4, False),
    b"CONTROL_POS_BEZIER": ("pos", False, 4, False),
    b"CONTROL_ROT_LINEAR": ("rot", False, 5, False),
    b"CONTROL_ROT_TCB": ("rot", False, 5, True),
    b"CONTROL_ROT_BEZIER": ("rot", False, 5, False),
    b"CONTROL_SCALE_LINEAR": ("scale", False, 8, False),
    b"CONTROL_SCALE_TCB": ("scale", False, 8, False),
    b"CONTROL_SCALE_BEZIER": ("scale", False, 8, False),
}
_SPLINES = (b"TCB", b"BEZIER")


# --- blocks ------------------------------------------------------------------------------

@dataclass(slots=True)       # one a brace: a file may hold millions
class _Block:
    keyword: bytes
    start: int                    # offset of '{'
    end: int                      # offset of the matching '}'
    children: list = field(default_factory=list)

    def direct_text(self, raw: bytes) -> bytes:
        """The block's own lines, without its sub-blocks (each search bounded by the
        previous sub-block: many blocks on one line cost no more than many lines)."""
        parts, pos = [], self.start + 1
        for c in self.children:
            line_end = raw.rfind(b"\n", pos, c.start)     # the end of the line before c's
            parts.append(raw[pos:line_end + 1] if line_end >= 0 else b"")
            pos = c.end + 1
        parts.append(raw[pos:self.end])
        return b"\n".join(parts)

    def child(self, keyword: bytes):
        return next((c for c in self.children if c.keyword == keyword), None)


def _line_of(raw: bytes, pos: int) -> int:
    return raw.count(b"\n", 0, pos) + 1


def _braces(raw: bytes):
    """Offsets and bytes of the braces outside "strings" (a string ends on its line), found
    with forward searches that each pass over the file once (a regex would step through
    every byte in Python's engine, 10x slower)."""
    kinds = (b"{", b"}", b'"')
    nxt = [raw.find(k) for k in kinds]
    eol = -1
    while True:
        live = [(at, i) for i, at in enumerate(nxt) if at >= 0]
        if not live:
            return
        at, i = min(live)
        pos = at + 1
        if i == 2:                          # a quote: skip the string if it closes on its line
            close = nxt[2] = raw.find(b'"', pos)
            if eol < pos:
                eol = raw.find(b"\n", pos)
                eol = len(raw) if eol < 0 else eol
            if 0 <= close < eol:
                pos = close + 1
        else:
            yield at, kinds[i]
        nxt = [raw.find(k, pos) if 0 <= n < pos else n for k, n in zip(kinds, nxt)]


def _blocks(raw: bytes, path) -> list[_Block]:
    """The tree of '{...}' blocks (braces inside quoted strings ignored), top level first.
    A block's keyword is the first on its line after the brace before it; the line start
    is found by a search back to that brace only, so the whole pass is linear."""
    top: list[_Block] = []
    stack: list[_Block] = []
    after = 0                     # just past the previous brace
    for at, tok in _braces(raw):
        if tok == b"{":
            newline = raw.rfind(b"\n", after, at)
            head = raw[newline + 1 if newline >= 0 else after:at]
            kw = _KEYWORD.search(head)
            block = _Block(kw.group(1) if kw else b"", at, -1)
            (stack[-1].children if stack else top).append(block)
            stack.append(block)
        else:
            if not stack:
                raise FormatError(path, "unbalanced '}'", line=_line_of(raw, at))
            stack.pop().end = at
        after = at + 1
    if stack:
        raise FormatError(path, f"the *{stack[-1].keyword.decode()} block opened here is not "
                                "closed, expected '}'", line=_line_of(raw, stack[-1].start))
    return top


# --- scene and nodes ---------------------------------------------------------------------

@dataclass
class _Scene:
    first: int
    last: int
    fps: float
    ticks: int
    at: int = 0                   # offset of the *SCENE block

    @property
    def n_frames(self) -> int:
        return self.last - self.first + 1


def _number(text: bytes, key: bytes):
    m = re.search(rb"\*" + key + rb"[^\S\n]+(\S+)", text)
    if not m:
        return None
    try:
        return float(m.group(1))
    except ValueError:
        return None


def _scene(raw: bytes, top: list[_Block], path) -> _Scene:
    block = next((b for b in top if b.keyword == b"SCENE"), None)
    if block is None:
        raise FormatError(path, "no *SCENE block: expected the frame range and rates "
                                "(SCENE_FRAMESPEED, SCENE_TICKSPERFRAME)", line=2)
    text = raw[block.start:block.end]
    line = _line_of(raw, block.start)
    values = {k: _number(text, k.encode()) for k in
              ("SCENE_FIRSTFRAME", "SCENE_LASTFRAME", "SCENE_FRAMESPEED", "SCENE_TICKSPERFRAME")}
    for k, v in values.items():
        whole = k != "SCENE_FRAMESPEED"
        if v is None or not math.isfinite(v) or (whole and v != int(v)) or abs(v) > 2**31:
            raise FormatError(path, f"expected a {'whole ' if whole else ''}number after *{k} "
                                    "in the *SCENE block", line=line)
    scene = _Scene(int(values["SCENE_FIRSTFRAME"]), int(values["SCENE_LASTFRAME"]),
                   values["SCENE_FRAMESPEED"], int(values["SCENE_TICKSPERFRAME"]), block.start)
    if scene.fps <= 0 or scene.ticks <= 0 or scene.n_frames < 1:
        raise FormatError(path, f"expected a positive frame rate, ticks per frame and frame "
                                f"range, found {scene.fps:g} fps, {scene.ticks} ticks, frames "
                                f"{scene.first}..{scene.last}", line=line)
    check_rate(path, scene.fps, "*SCENE_FRAMESPEED", line=line)
    return scene


@dataclass
class _Node:
    name: str
    parent: str | None
    kind: str
    world: np.ndarray             # 4x4, column vectors
    line: int
    tracks: dict = field(default_factory=dict)   # "pos"/"rot"/"scale" -> _Track


@dataclass
class _Track:
    keyword: bytes
    ticks: np.ndarray
    values: np.ndarray
    sampled: bool
    relative: bool


def _quoted(text: bytes, key: bytes) -> str | None:
    m = re.search(rb"\*" + key + rb'[^\S\n]+"([^"\n]*)"', text)
    return m.group(1).decode("utf-8", "replace") if m else None


def _matrix(raw: bytes, tm: _Block, path) -> np.ndarray:
    text = tm.direct_text(raw)
    rows = []
    for k in range(4):
        m = re.search(rb"\*TM_ROW%d[^\S\n]+(\S+)[^\S\n]+(\S+)[^\S\n]+(\S+)" % k, text)
        try:
            row = [float(x) for x in m.groups()] if m else None
        except ValueError:
            row = None
        if row is None or not all(math.isfinite(x) for x in row):
            raise FormatError(path, f"expected *TM_ROW{k} with three finite numbers in this "
                                    "*NODE_TM", line=_line_of(raw, tm.start))
        rows.append(row)
    world = np.eye(4)
    world[:3, :3] = np.array(rows[:3]).T       # rows are the node's axes: columns here
    world[:3, 3] = rows[3]
    if not np.linalg.cond(world[:3, :3]) < _MAX_CONDITION:     # local = parent^-1 world
        raise FormatError(path, "this *NODE_TM's axes (TM_ROW0..2) are singular (a zero "
                                "scale?), expected an invertible transform", line=_line_of(raw, tm.start))
    return world


def _object_blocks(blocks: list[_Block]):
    """The node blocks, in file order, inside GROUPs too (an explicit stack: groups nested
    thousands deep must not exhaust the interpreter's recursion)."""
    stack = [iter(blocks)]
    while stack:
        b = next(stack[-1], None)
        if b is None:
            stack.pop()
        elif b.keyword in NODE_BLOCKS:
            yield b
        elif b.keyword == b"GROUP":
            stack.append(iter(b.children))


def _nodes(raw: bytes, top: list[_Block], path, with_tracks: bool = True) -> list[_Node]:
    nodes: list[_Node] = []
    line_of = LineIndex(raw)
    for obj in _object_blocks(top):
        own = obj.direct_text(raw)
        name = _quoted(own, b"NODE_NAME")
        tms = [c for c in obj.children if c.keyword == b"NODE_TM"]
        if name is None or not tms:
            raise FormatError(path, f"expected *NODE_NAME and *NODE_TM in this "
                                    f"*{obj.keyword.decode()}", line=_line_of(raw, obj.start))
        anims = {}
        for a in (c for c in obj.children if c.keyword == b"TM_ANIMATION"):
            anims[_quoted(a.direct_text(raw), b"NODE_NAME") or name] = a
        parent = _quoted(own, b"NODE_PARENT")
        for i, tm in enumerate(tms):      # the second NODE_TM of a camera or light: its target
            tm_name = _quoted(tm.direct_text(raw), b"NODE_NAME") or name
            node_name = name if i == 0 else (tm_name if tm_name != name else f"{name}.Target")
            node = _Node(node_name, parent if i == 0 else None, obj.keyword.decode().lower(),
                         _matrix(raw, tm, path), line_of(obj.start))
            anim = anims.get(name if i == 0 else tm_name)
            if anim is not None:
                node.tracks = _tracks(raw, anim, path, line_of) if with_tracks else {
                    _TRACKS[c.keyword][0]: None for c in anim.children if c.keyword in _TRACKS}
            nodes.append(node)
    if not nodes:
        raise FormatError(path, "no scene nodes: expected *GEOMOBJECT, *HELPEROBJECT, "
                                "*CAMERAOBJECT or *LIGHTOBJECT blocks", line=_line_of(raw, len(raw)))
    return nodes


def _tracks(raw: bytes, anim: _Block, path, line_of: LineIndex) -> dict:
    out = {}
    for c in anim.children:
        spec = _TRACKS.get(c.keyword)
        if spec is None:
            if c.keyword.startswith(b"CONTROL_"):
                raise FormatError(path, f"unsupported *{c.keyword.decode()} in *TM_ANIMATION, "
                                        "expected position, rotation or scale samples or keys",
                                  line=_line_of(raw, c.start))
            continue
        kind, sampled, width, relative = spec
        if any(s in c.keyword for s in _SPLINES):
            warnings.warn(f"{path}: line {line_of(c.start)}: *{c.keyword.decode()} keys "
                          "read with linear interpolation (tangents and TCB ignored)",
                          MocaptermWarning, stacklevel=4)
        track = _track_values(raw, c, width, sampled, relative, path, line_of(c.start))
        if len(track.ticks):                 # an empty track leaves the NODE_TM value
            out[kind] = track
    return out


def _track_values(raw: bytes, block: _Block, width: int, sampled: bool, relative: bool,
                  path, line: int) -> _Track:
    """The block's rows of numbers (`line`: where the block starts)."""
    body = _CONTROL_WORD.sub(b"", raw[block.start + 1:block.end])
    values, rows, cols, err = parse_floats(body)
    if err >= 0:
        tok = body[err:err + 30].split()[0].decode("latin-1") if body[err:err + 30].split() else ""
        raise FormatError(path, f"expected numbers in *{block.keyword.decode()}, found {tok!r}",
                          line=line + body.count(b"\n", 0, err))
    if rows and (cols < width):
        raise FormatError(path, f"expected {width} numbers a line in *{block.keyword.decode()}"
                                f"{' (lines differ)' if cols < 0 else f', found {cols}'}", line=line)
    table = values.reshape(rows, cols)[:, :width] if rows else np.zeros((0, width))
    if not np.isfinite(table).all():
        raise FormatError(path, f"*{block.keyword.decode()} holds a value that is not finite",
                          line=line)
    if (np.abs(table[:, 0]) > 2**53).any() or (table[:, 0] != np.round(table[:, 0])).any():
        raise FormatError(path, f"expected whole tick numbers in *{block.keyword.decode()}",
                          line=line)
    order = np.argsort(table[:, 0], kind="stable")
    return _Track(block.keyword, table[order, 0], table[order, 1:], sampled, relative)


# --- transforms over time ----------------------------------------------------------------

def _max_axis_angle(values: np.ndarray) -> np.ndarray:
    """Quaternions of 3ds Max axis-angles [..., 4]: a turn by minus the angle."""
    return quat.from_axis_angle(values[..., :3], -values[..., 3])


def _sample_step(nodes: list[_Node], scene: _Scene) -> int:
    """The exporter's sampling step in ticks: the gcd of every sample's offset."""
    offsets = [tr.ticks - scene.first * scene.ticks for n in nodes for tr in n.tracks.values()
               if tr.sampled and len(tr.ticks) > 1]
    if not offsets:
        return scene.ticks
    step = int(np.gcd.reduce(np.abs(np.concatenate(offsets)).astype(np.int64)))
    return step or scene.ticks


def _breakpoints(track: _Track, values: np.ndarray, step: int):
    """Times and values of the piecewise-linear curve a track stands for: a sampled track
    holds each value until one step before the next sample."""
    t = track.ticks
    if not track.sampled or len(t) < 2:
        return t, values
    hold = np.maximum(t[1:] - step, t[:-1])
    times = np.empty(2 * len(t) - 1)
    times[0::2], times[1::2] = t, hold
    vals = np.repeat(values, 2, axis=0)[:-1]
    return times, vals


def _evaluate(times: np.ndarray, values: np.ndarray, at: np.ndarray, rotation: bool) -> np.ndarray:
    if len(times) == 1:
        return np.broadcast_to(values[0], (len(at),) + values.shape[1:]).copy()
    seg = np.clip(np.searchsorted(times, at, side="right") - 1, 0, len(times) - 2)
    span = times[seg + 1] - times[seg]
    u = np.clip((at - times[seg]) / np.where(span > 0, span, 1.0), 0.0, 1.0)
    u = np.where(span > 0, u, 1.0 * (at >= times[seg + 1]))
    if rotation:
        return quat.slerp(values[seg], values[seg + 1], u)
    return values[seg] * (1 - u[:, None]) + values[seg + 1] * u[:, None]


def _track_curve(track: _Track, kind: str, version: int, step: int, at: np.ndarray) -> np.ndarray:
    if kind == "rot":
        q = _max_axis_angle(track.values)
        if track.relative and version >= 200:      # older exports wrote absolute samples
            q = quat.accumulate(q, new_on="left")
        q = quat.make_continuous(q)
        times, vals = _breakpoints(track, q, step)
        return _evaluate(times, vals, at, rotation=True)
    vals = track.values if kind == "pos" else _axis_scale(track.values)
    times, vals = _breakpoints(track, vals, step)
    return _evaluate(times, vals, at, rotation=False)


def _axis_scale(values: np.ndarray) -> np.ndarray:
    """Per-axis scale of scale samples (sx sy sz, scale axis, angle): the diagonal of the
    scale about the rotated axes (exact where that is diagonal, e.g. a uniform scale)."""
    s = values[:, :3]
    axes = quat.to_matrix(_max_axis_angle(values[:, 3:7]))
    full = np.einsum("nij,nj,nkj->nik", axes, s, axes)
    return np.diagonal(full, axis1=1, axis2=2).copy()


def _decompose(local: np.ndarray):
    """Translations [J, 3], rotations [J, 4] and scales [J, 3] of local 4x4 transforms
    (rotation: the nearest orthonormal matrix; a mirror goes into the x scale)."""
    a = local[:, :3, :3]
    s = np.linalg.norm(a, axis=1)
    r = a / np.where(s > 1e-12, s, 1.0)[:, None, :]
    u, _, vt = np.linalg.svd(r)
    r = u @ vt
    mirror = np.linalg.det(r) < 0
    r[mirror, :, 0] *= -1
    s[mirror, 0] *= -1
    return local[:, :3, 3].copy(), quat.from_matrix(r), s


def _ordered(nodes: list[_Node], path) -> tuple[list[_Node], np.ndarray]:
    """Nodes with parents first, and their parent indices (unknown parents -> roots)."""
    by_name: dict[str, int] = {}
    for i, n in enumerate(nodes):
        by_name.setdefault(n.name, i)
    parent = np.array([by_name.get(n.parent, -1) if n.parent else -1 for n in nodes])
    missing = sorted({n.parent for n, p in zip(nodes, parent) if n.parent and p < 0})
    if missing:
        warnings.warn(f"{path}: parents not in the file ({', '.join(missing[:5])}); their "
                      "children are read as roots", MocaptermWarning, stacklevel=3)
    order, placed, state = [], np.zeros(len(nodes), bool), np.zeros(len(nodes), np.int8)
    for i in range(len(nodes)):
        chain, j = [], i
        while j >= 0 and not placed[j]:
            if state[j]:
                raise FormatError(path, f"node {nodes[j].name!r} is its own ancestor "
                                        "(*NODE_PARENT loop)", line=nodes[j].line)
            state[j] = 1
            chain.append(j)
            j = parent[j]
        for j in reversed(chain):
            placed[j] = True
            order.append(j)
    index = {old: new for new, old in enumerate(order)}
    return [nodes[i] for i in order], np.array([index[parent[i]] if parent[i] >= 0 else -1
                                               for i in order], np.intp)


def _motion(nodes: list[_Node], parents: np.ndarray, scene: _Scene, version: int,
            name: str, path) -> Motion:
    world = np.stack([n.world for n in nodes])
    local = np.where((parents >= 0)[:, None, None],
                     np.linalg.inv(world[np.maximum(parents, 0)]) @ world, world)
    t0, q0, s0 = _decompose(local)
    n_frames, n_joints = scene.n_frames, len(nodes)
    at = (scene.first + np.arange(n_frames)) * float(scene.ticks)
    step = _sample_step(nodes, scene)
    rot = np.broadcast_to(q0, (n_frames, n_joints, 4)).copy()
    trans = np.broadcast_to(t0, (n_frames, n_joints, 3)).copy()
    scale = np.broadcast_to(s0, (n_frames, n_joints, 3)).copy()
    for j, node in enumerate(nodes):
        for kind, track in node.tracks.items():
            curve = _track_curve(track, kind, version, step, at)
            {"pos": trans, "rot": rot, "scale": scale}[kind][:, j] = curve
    scale[:, ~np.isin(np.arange(n_joints), parents)] = 1.0     # a leaf's scale moves nothing
    scaled = np.abs(scale - 1.0).max() > _SCALE_TOLERANCE
    translated = np.array([("pos" in n.tracks) or p < 0 for n, p in zip(nodes, parents)])
    meta = {"ase_sample_step_ticks": step, "ase_node_kinds": [n.kind for n in nodes],
            "ase_animated": [n.name for n in nodes if n.tracks]}
    sk = Skeleton(unique_names([n.name for n in nodes], path, "node"), parents, t0, units="unknown",
                  up_axis="z", meta={"rest_pose": "ase local frames" if scaled else "NODE_TM pose"})
    if scaled:
        motion = Motion(sk, scene.fps, rot, trans, default_channels(n_joints, translated),
                        scales=scale, name=name, meta=meta)
    else:
        motion = _rest_at_node_tm(sk, world, q0, rot, trans, scene.fps, translated, name, meta)
    static_world = world[:, :3, 3]
    motion.skeleton.units = _units.infer_from_height(float(np.ptp(static_world[:, 2])))
    motion.skeleton.meta["units_inferred"] = True
    return motion


def _rest_at_node_tm(sk: Skeleton, world: np.ndarray, q_local0: np.ndarray, rot, trans, fps,
                     translated, name, meta) -> Motion:
    """Re-express the motion so identity rotations give the NODE_TM pose: with W_j the
    static world rotations, q'_j = W_parent q_j W_j^-1 and t'_j = W_parent t_j (world
    positions are unchanged)."""
    parents = sk.parents
    _, w_rot = forward_arrays(parents, q_local0, np.zeros_like(sk.offsets))
    w_parent = np.where((parents >= 0)[:, None], w_rot[np.maximum(parents, 0)], quat.identity((len(parents),)))
    rot = quat.mul(quat.mul(w_parent, rot), quat.conj(w_rot))
    trans = quat.rotate(w_parent, trans)
    sk.offsets = quat.rotate(w_parent, sk.offsets)
    return Motion(sk, fps, quat.normalize(rot), trans, default_channels(len(parents), translated),
                  name=name, meta=meta)


# --- entry points ------------------------------------------------------------------------

def _parse(path, with_tracks: bool = True):
    with open(path, "rb") as f:
        raw = f.read()
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = b"   " + raw[3:]
    head = raw.lstrip()
    if not head.startswith(SIGNATURE):
        raise FormatError(path, "expected '*3DSMAX_ASCIIEXPORT' at the start of an ASE file", line=1)
    m = re.match(rb"\*3DSMAX_ASCIIEXPORT[^\S\n]+(\d+)", head)
    version = int(m.group(1)) if m else 200
    top = _blocks(raw, path)
    scene = _scene(raw, top, path)
    nodes, parents = _ordered(_nodes(raw, top, path, with_tracks), path)
    # Checked here, for read_info too: a scene whose frames x nodes its file cannot hold.
    check_samples(path, scene.n_frames, len(nodes), len(raw), line=_line_of(raw, scene.at))
    return raw, scene, nodes, parents, version


def read_ase(path: str | os.PathLike) -> Motion:
    raw, scene, nodes, parents, version = _parse(path)
    return _motion(nodes, parents, scene, version, os.path.splitext(os.path.basename(path))[0], path)


def read_ase_info(path: str | os.PathLike) -> ClipInfo:
    """Scene, node names, parents and NODE_TMs; the animation tracks are not parsed."""
    raw, scene, nodes, parents, _ = _parse(path, with_tracks=False)
    names = unique_names([n.name for n in nodes], path, "node")
    static = np.stack([n.world[:3, 3] for n in nodes])
    height = float(np.ptp(static, axis=0).max())
    units = _units.infer_from_height(float(np.ptp(static[:, 2])))
    translated = sum(1 for n, p in zip(nodes, parents) if "pos" in n.tracks or p < 0)
    sk = Skeleton(names, parents, np.zeros((len(names), 3)))
    return ClipInfo("ase", "skeleton", scene.n_frames, scene.fps, units, height, "z",
                    os.fspath(path), len(raw), len(names), names, 3 * len(names) + 3 * translated,
                    sk.signature())


class ASEFormat(FormatPlugin):
    name = "ase"
    description = "3ds Max ASCII Scene Export: node animation as a skeleton (read)"
    extensions = (".ase",)
    kind = "skeleton"

    def sniff(self, head: bytes) -> float:
        h = head.lstrip(b"\xef\xbb\xbf \t\r\n")
        if h.startswith(SIGNATURE):
            return 1.0
        return 0.5 if b"*NODE_TM" in head and b"*NODE_NAME" in head else 0.0

    def read(self, path, **options) -> Motion:
        return read_ase(path)

    def read_info(self, path) -> ClipInfo:
        return read_ase_info(path)


@hookimpl
def register_formats(register):
    register(ASEFormat())
