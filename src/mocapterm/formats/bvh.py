"""BVH (Biovision Hierarchy), read and write.

Reads any channel count and order per joint (0, 3, 6, positions on non-root joints), all
six rotation orders mixed in one file, names with ':', '.', '-' or spaces, CRLF and tabs.
Tolerated, with a warning: a first joint introduced by JOINT instead of ROOT, a leaf
"JOINT Site" with no channels (read as an End Site), a header frame count that disagrees
with the data rows (the rows are read). The motion block goes from text to quaternions in
one pass of the C accelerator (numpy calls without it): no Python loop over frames.

A joint's position channels, where it has them, replace its OFFSET as its local
translation (what Blender, pybvh and bvhio do).
"""

from __future__ import annotations

import os
import re
import warnings
from array import array
from dataclasses import dataclass, field

import numpy as np

from ..core import quat
from ..core import units as _units
from ..core.motion import ALL_CHANNELS, POSITION_CHANNELS, Motion, rotation_order
from ..core.skeleton import Skeleton
from ..errors import FormatError, MocaptermWarning
from ..info import ClipInfo
from ..plugins import hookimpl
from ..textnum import parse_floats
from .base import FormatPlugin
from .limits import check_rate, check_samples

try:
    from .._speedups import bvh_frames as _c_frames
    from .._speedups import euler_channels as _c_euler
except ImportError:  # not built: the numpy path
    _c_frames = _c_euler = None

_TOKEN = re.compile(rb"[{}]|[^\s{}]+")
_MOTION = re.compile(rb"(?mi)^[ \t]*MOTION[ \t]*\r?$")
_CHANNEL_NAMES = {c.lower(): c for c in ALL_CHANNELS}
MAX_CHANNELS_PER_JOINT = 64
_INFO_CHUNK = 1 << 16


@dataclass
class _Hierarchy:
    """The joints read so far; offsets and parents in flat arrays (a large hierarchy costs
    a few times its text, not a Python object a number)."""
    names: list = field(default_factory=list)
    parents: array = field(default_factory=lambda: array("q"))
    offsets: array = field(default_factory=lambda: array("d"))      # x, y, z a joint
    channels: list = field(default_factory=list)
    end_sites: dict = field(default_factory=dict)

    def add(self, name: str, parent: int) -> int:
        self.names.append(name)
        self.parents.append(parent)
        self.offsets.extend((0.0, 0.0, 0.0))
        self.channels.append(())
        return len(self.names) - 1

    def offset(self, j: int) -> tuple:
        return tuple(self.offsets[3 * j:3 * j + 3])

    def drop_last(self) -> None:
        for lst in (self.names, self.parents, self.channels):
            lst.pop()
        del self.offsets[-3:]


class _Tokens:
    """Tokens of the hierarchy, found one at a time (a list of every token of a large
    hierarchy would take 25 times the file), with the offset of the last one taken; line
    numbers are counted only for an error."""

    def __init__(self, text: bytes, path, end: int):
        self.text, self.path, self.end = text, path, end
        self._matches = _TOKEN.finditer(text, 0, end)
        self._ahead = next(self._matches, None)
        self.last = end            # offset of the last token taken (none yet: the end)

    def line_of(self, offset: int) -> int:
        return self.text.count(b"\n", 0, offset) + 1

    def error(self, message: str, at: int | None = None):
        return FormatError(self.path, message, line=self.line_of(self.last if at is None else at))

    def next(self, expected: str) -> bytes:
        m = self._ahead
        if m is None:
            raise self.error(f"unexpected end of hierarchy, expected {expected}", self.end)
        self.last = m.start()
        self._ahead = next(self._matches, None)
        return m.group()

    def peek(self) -> bytes | None:
        return self._ahead.group() if self._ahead is not None else None

    def rest_of_line(self) -> list[bytes]:
        """The tokens left on the current line (for joint names with spaces)."""
        end = self.text.find(b"\n", self.last, self.end)
        end = self.end if end < 0 else end
        out = []
        while self._ahead is not None and self._ahead.start() < end and self._ahead.group() != b"{":
            out.append(self.next("a joint name"))
        return out

    def number(self, what: str) -> float:
        tok = self.next(what)
        try:
            v = float(tok)
        except ValueError:
            raise self.error(f"expected {what}, found {_show(tok)}") from None
        if not np.isfinite(v):
            raise self.error(f"expected a finite {what}, found {_show(tok)}")
        return v


def _show(tok: bytes) -> str:
    """A token for an error line: ASCII only, other bytes as \\xNN (binary junk stays legible)."""
    s = tok[:40].decode("ascii", "backslashreplace")
    s = "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in s)
    return "'" + s + ("..." if len(tok) > 40 else "") + "'"


def _parse_hierarchy(text: bytes, path, end: int | None = None) -> _Hierarchy:
    """The hierarchy in text[:end] (no copy of a large one is made)."""
    end = len(text) if end is None else end
    tk = _Tokens(text, path, end)
    first = tk.next("HIERARCHY")
    if first.upper() != b"HIERARCHY":
        raise tk.error(f"expected HIERARCHY at the start of the file, found {_show(first)}")
    h = _Hierarchy()
    stack: list[int] = []          # open blocks: joint index, or -1 - parent for an End Site
    site_joints: set[int] = set()  # "JOINT Site" blocks, read as End Sites if they are leaves
    has_offset = bytearray()        # a flag a joint
    layouts: dict = {}              # one tuple a channel layout, shared by its joints
    taken: set = set()             # the names so far (a list scan would be quadratic)
    sites_read = 0
    joint_roots = 0
    while tk.peek() is not None:
        tok = tk.next("a keyword")
        if tok != b"}":
            tok = tok.upper()   # exporters differ in case ("End site", "Offset")
        if tok in (b"ROOT", b"JOINT"):
            if stack and stack[-1] < 0:
                raise tk.error("an End Site cannot contain joints")
            if tok == b"ROOT" and stack:
                raise tk.error("ROOT inside another joint, expected JOINT")
            if tok == b"JOINT" and not stack:
                joint_roots += 1
                if joint_roots == 1:      # once: each line number is a count from the start
                    warnings.warn(f"{path}: line {tk.line_of(tk.last)}: JOINT used for a root, "
                                  "read as ROOT", MocaptermWarning, stacklevel=2)
            name_toks = tk.rest_of_line()
            if not name_toks:
                raise tk.error(f"expected a joint name after {tok.decode()}")
            name = b" ".join(name_toks).decode("utf-8", "replace")
            if tk.next("'{'") != b"{":
                raise tk.error(f"expected '{{' after joint {name!r}")
            if name in taken:
                if name == "Site":
                    name = f"Site.{len(h.names)}"
                if name in taken:
                    raise tk.error(f"joint name {name!r} is used twice")
            taken.add(name)
            j = h.add(name, stack[-1] if stack else -1)
            has_offset.append(0)
            if tok == b"JOINT" and name.split(".")[0] == "Site" and stack:
                site_joints.add(j)
            stack.append(j)
        elif tok == b"END":
            if tk.next("Site").upper() != b"SITE":
                raise tk.error("expected 'Site' after 'End'")
            if tk.next("'{'") != b"{":
                raise tk.error("expected '{' after End Site")
            if not stack or stack[-1] < 0:
                raise tk.error("End Site outside a joint")
            stack.append(-1 - stack[-1])
        elif tok == b"OFFSET":
            if not stack:
                raise tk.error("OFFSET outside a joint")
            off = (tk.number("an OFFSET x"), tk.number("an OFFSET y"), tk.number("an OFFSET z"))
            top = stack[-1]
            if top >= 0:
                h.offsets[3 * top:3 * top + 3] = array("d", off)
                has_offset[top] = 1
            else:
                h.end_sites[-1 - top] = off
        elif tok == b"CHANNELS":
            if not stack:
                raise tk.error("CHANNELS outside a joint")
            nf = tk.number("a channel count")
            if nf != int(nf) or not 0 <= nf <= MAX_CHANNELS_PER_JOINT:
                raise tk.error(f"expected a channel count from 0 to {MAX_CHANNELS_PER_JOINT}, found {nf:g}")
            names = []
            for _ in range(int(nf)):
                c = tk.next("a channel name")
                canon = _CHANNEL_NAMES.get(c.decode("latin-1").lower())
                if canon is None:
                    raise tk.error(f"expected a channel name (Xposition ... Zrotation), found {_show(c)}")
                names.append(canon)
            if len(set(names)) != len(names):
                raise tk.error("a channel is listed twice")
            if stack[-1] < 0:
                if names:
                    raise tk.error("an End Site cannot have channels")
            else:
                h.channels[stack[-1]] = layouts.setdefault(tuple(names), tuple(names))
        elif tok == b"}":
            if not stack:
                raise tk.error("unbalanced '}'")
            top = stack.pop()
            if top >= 0 and not has_offset[top]:
                raise tk.error(f"joint {h.names[top]!r} has no OFFSET")
            if top in site_joints and not h.channels[top] and top == len(h.names) - 1:
                sites_read += 1
                h.end_sites[h.parents[top]] = h.offset(top)
                taken.discard(h.names[top])
                h.drop_last()
                has_offset.pop()
        else:
            raise tk.error(f"unexpected {_show(tok)}, expected ROOT, JOINT, End Site, OFFSET, "
                           "CHANNELS or '}'")
    if stack:
        raise tk.error("missing '}' at the end of the hierarchy", end)
    if sites_read:
        warnings.warn(f"{path}: {sites_read} leaf 'JOINT Site' blocks with no channels read as "
                      "End Sites", MocaptermWarning, stacklevel=2)
    if not h.names:
        raise tk.error("the hierarchy has no joints", end)
    return h


def _split_motion(raw: bytes, path) -> tuple[int, int]:
    """Where the hierarchy ends and the MOTION line ends; a file without MOTION has its
    hierarchy checked first (its errors say more than "no MOTION")."""
    m = _MOTION.search(raw)
    if not m:
        _parse_hierarchy(raw, path)
        raise FormatError(path, "no MOTION section: expected a line 'MOTION' after the hierarchy",
                          line=raw.count(b"\n") + 1)
    return m.start(), m.end()


_FRAMES = re.compile(rb"(?i)\s*Frames\s*:[ \t]*(\S*)[^\n]*\n\s*Frame\s+Time\s*:[ \t]*(\S*)[^\n]*(?:\n|\Z)")


def _parse_motion_header(raw: bytes, start: int, path) -> tuple[int, float, int]:
    """Frames and frame time after MOTION; returns (frames, frame_time, data offset)."""
    m = _FRAMES.match(raw, start)
    line = raw.count(b"\n", 0, start) + 2
    if not m:
        raise FormatError(path, "expected 'Frames: N' and 'Frame Time: T' after MOTION", line=line)
    try:
        frames = int(m.group(1))
        if frames < 0:
            raise ValueError
    except ValueError:
        raise FormatError(path, f"expected a frame count after 'Frames:', found {_show(m.group(1))}",
                          line=line) from None
    try:
        dt = float(m.group(2))
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError
    except ValueError:
        raise FormatError(path, f"expected a positive frame time, found {_show(m.group(2))}",
                          line=line + 1) from None
    check_rate(path, 1.0 / dt, f"the frame time {_show(m.group(2))}", line=line + 1)
    return frames, dt, m.end()


def _check_samples(path, frames: int, h: _Hierarchy, size: int, data_start: int, line: int) -> None:
    """Refuse a motion too large for its file before allocating it: the rows the data can
    hold (a number takes two bytes), or the header's count if fewer, times the joints."""
    n_channels = sum(len(c) for c in h.channels)
    rows = min(frames, (size - data_start) // (2 * n_channels) + 1) if n_channels else 0
    check_samples(path, rows, len(h.names), size, line=line)


def _line_of(raw: bytes, offset: int) -> int:
    return raw.count(b"\n", 0, offset) + 1


def fps_of(frame_time: float) -> float:
    """Frame rate of a frame time, snapped to a whole number when the file truncated it
    (0.033333 -> 30, 0.0083333 -> 120); other rates (23.976) are kept as they are."""
    fps = 1.0 / frame_time
    r = round(fps)
    return float(r) if r and abs(fps - r) < 1e-4 * fps else fps


def _skeleton(h: _Hierarchy, meta=None) -> Skeleton:
    sk = Skeleton(h.names, np.array(h.parents, np.intp), np.array(h.offsets, np.float64).reshape(-1, 3), h.end_sites,
                  units="unknown", up_axis="y", meta=meta or {})
    sk.units = _units.infer_from_height(sk.rest_height())
    sk.meta["units_inferred"] = True
    return sk


def _parse_values(raw: bytes, start: int, n_channels: int, path, use_c: bool | None = None) -> np.ndarray:
    """The motion block as a [frames, channels] array, in one vectorized parse."""
    values, rows, cols, err = parse_floats(raw, start, use_c=use_c)
    line_of = lambda off: raw.count(b"\n", 0, off) + 1  # noqa: E731
    if err >= 0:
        tok = raw[err:err + 40].split()[0] if raw[err:err + 40].split() else b""
        raise FormatError(path, f"expected a number, found {_show(tok)}", line=line_of(err))
    if rows and cols != n_channels:
        raise _ragged(raw, start, n_channels, path)
    values = values.reshape(rows, n_channels)
    bad = ~np.isfinite(values)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise FormatError(path, f"value {col + 1} of frame {row + 1} is {values[row, col]}, "
                                "expected a finite number", line=line_of(start) + _data_line(raw, start, row))
    return values


def _data_line(raw: bytes, start: int, row: int) -> int:
    """Lines from `start` to the row-th line that holds numbers (blank lines skipped)."""
    seen = -1
    for i, ln in enumerate(raw[start:].splitlines()):
        if ln.strip():
            seen += 1
            if seen == row:
                return i
    return 0


def _ragged(raw: bytes, start: int, n_channels: int, path) -> FormatError:
    """The first data line whose count of numbers is not the hierarchy's channel count."""
    first_line = raw.count(b"\n", 0, start) + 1
    for i, ln in enumerate(raw[start:].splitlines()):
        n = len(ln.split())
        if n and n != n_channels:
            return FormatError(path, f"expected {n_channels} values a frame (the hierarchy's "
                                     f"channels), found {n}", line=first_line + i)
    return FormatError(path, f"expected {n_channels} values a frame", line=first_line)


@dataclass
class _Layout:
    """Where each joint's channels sit in a frame's row of numbers."""
    orders: list          # the joint's rotation order ("ZXY"), completed with unlisted axes
    rot_cols: np.ndarray  # [J, 3] column of the k-th angle in that order, -1: not animated
    pos_cols: np.ndarray  # [J, 3] column of Xposition, Yposition, Zposition, -1: the OFFSET
    n_channels: int
    axes: np.ndarray      # [J, 3] each order as axis numbers (X 0, Y 1, Z 2), for the C accelerator

    @classmethod
    def of(cls, channels: list) -> "_Layout":
        """Worked out once a distinct channel list (a file has a handful), then gathered
        for every joint with numpy: a large hierarchy costs no Python lists a joint."""
        kinds: dict = {}
        kind = np.fromiter((kinds.setdefault(c, len(kinds)) for c in channels), np.intp, len(channels))
        distinct = list(kinds)
        orders = [rotation_order(c) for c in distinct]
        rel_rot = np.array([[c.index(f"{a}rotation") if f"{a}rotation" in c else -1 for a in o]
                            for c, o in zip(distinct, orders)], np.int64).reshape(-1, 3)
        rel_pos = np.array([[c.index(p) if p in c else -1 for p in POSITION_CHANNELS]
                            for c in distinct], np.int64).reshape(-1, 3)
        axes = np.array([["XYZ".index(a) for a in o] for o in orders], np.int64).reshape(-1, 3)
        widths = np.array([len(c) for c in distinct], np.int64)[kind]
        start = (np.cumsum(widths) - widths)[:, None]
        at = lambda rel: np.where(rel[kind] >= 0, start + rel[kind], -1)  # noqa: E731
        return cls([orders[k] for k in kind], at(rel_rot), at(rel_pos), int(widths.sum()),
                   np.ascontiguousarray(axes[kind]))


def _motion_arrays(raw: bytes, data_start: int, frames: int, layout: _Layout, offsets: np.ndarray,
                   path, use_c: bool | None):
    """(hint, rotations, translations) of the motion block: the single C pass where it
    applies, else the parse into [F, C] values and a conversion (C or numpy)."""
    if use_c is not False:
        arrays = _frames_c(raw, data_start, frames, layout, offsets)
        if arrays is not None:
            return arrays
    values = _parse_values(raw, data_start, layout.n_channels, path, use_c)
    check_samples(path, values.shape[0], len(layout.orders), len(raw), line=_line_of(raw, data_start))
    convert = _channels_c if (_c_euler is not None and use_c is not False) else _channels_numpy
    return convert(values, layout, offsets)


def _output_block(n_frames: int, n_joints: int):
    """hint [F, J, 3], rotations [F, J, 4], translations [F, J, 3] in one allocation: numpy
    puts big arrays on huge pages, and on the project's VM the page faults of three fresh
    arrays cost more than filling them."""
    n = n_frames * n_joints
    block = np.empty(10 * n)
    return (block[:3 * n].reshape(n_frames, n_joints, 3), block[3 * n:7 * n].reshape(n_frames, n_joints, 4),
            block[7 * n:].reshape(n_frames, n_joints, 3))


def _frames_c(raw: bytes, data_start: int, frames: int, layout: _Layout, offsets: np.ndarray):
    """The single pass (text to quaternions a line at a time), or None where it does not
    apply: no accelerator, no channels, or a block that is not clean (ragged lines, bad
    numbers, more rows than the header says), which the two-pass path reads and reports."""
    n_channels, n_joints = layout.n_channels, len(layout.orders)
    # The outputs are sized by the header's count, so a header that claims more frames than
    # the file can hold (a number takes two bytes) goes the two-pass way too.
    if _c_frames is None or n_channels == 0 or frames > (len(raw) - data_start) // (2 * n_channels) + 1:
        return None
    cap = frames
    hint, rot, trans = _output_block(cap, n_joints)
    rows = _c_frames(raw, data_start, cap, n_channels, n_joints, layout.rot_cols, layout.axes,
                     layout.pos_cols, np.ascontiguousarray(offsets, dtype=np.float64), hint, rot, trans)
    if rows < 0:
        return None
    return hint[:rows], rot[:rows], trans[:rows]


def _channels_c(values: np.ndarray, layout: _Layout, offsets: np.ndarray):
    """(hint, rotations, translations) of parsed values in one pass of the C accelerator."""
    n_frames, n_joints = values.shape[0], len(layout.orders)
    hint, rot, trans = _output_block(n_frames, n_joints)
    _c_euler(n_frames, values.shape[1], n_joints, np.ascontiguousarray(values), layout.rot_cols,
             layout.axes, layout.pos_cols, np.ascontiguousarray(offsets, dtype=np.float64), hint, rot, trans)
    return hint, rot, trans


def _channels_numpy(values: np.ndarray, layout: _Layout, offsets: np.ndarray):
    """The same with numpy (no C accelerator): gathers and one from_euler call."""
    n_frames = values.shape[0]
    trans = np.broadcast_to(offsets, (n_frames,) + offsets.shape).copy()
    animated = layout.pos_cols >= 0
    trans[:, animated] = values[:, layout.pos_cols[animated]]
    hint = _angles(values, layout.rot_cols)
    orders = layout.orders
    rot = quat.from_euler(hint, orders[0] if len(set(orders)) == 1 else orders)
    return hint, rot, trans


def _angles(values: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Rotation channels as radians [F, len(idx), 3]; a -1 column (axis not animated) is 0."""
    missing = idx < 0
    angles = values[:, np.where(missing, 0, idx)]
    np.deg2rad(angles, out=angles)
    if missing.any():
        angles[:, missing] = 0.0
    return angles


def read_bvh(path: str | os.PathLike, *, use_c: bool | None = None) -> Motion:
    """The file as a Motion; use_c=False keeps to numpy (what runs without the accelerator)."""
    raw = _read_bytes(path)
    hstart, hend = _split_motion(raw, path)
    h = _parse_hierarchy(raw, path, hstart)
    frames, dt, data_start = _parse_motion_header(raw, hend, path)
    _check_samples(path, frames, h, len(raw), data_start, _line_of(raw, hend) + 1)
    sk = _skeleton(h)
    try:
        hint, rot, trans = _motion_arrays(raw, data_start, frames, _Layout.of(h.channels), sk.offsets, path, use_c)
    except MemoryError:
        raise FormatError(path, f"the motion ({frames} frames in the header, {sk.n_joints} joints) "
                                "does not fit in memory") from None
    if rot.shape[0] != frames:
        warnings.warn(f"{path}: the header says {frames} frames, the data has {rot.shape[0]}; "
                      f"reading {rot.shape[0]}", MocaptermWarning, stacklevel=2)
    return Motion(sk, fps_of(dt), rot, trans, channels=list(h.channels),
                  name=os.path.splitext(os.path.basename(path))[0], meta={"frame_time": dt}, euler_hint=hint)


def _read_bytes(path) -> bytes:
    with open(path, "rb") as f:
        raw = f.read()
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    return raw


def read_bvh_info(path: str | os.PathLike) -> ClipInfo:
    """Metadata from the hierarchy and the MOTION header alone (frames as the header says)."""
    size = os.path.getsize(path)
    with open(path, "rb") as f:
        raw = f.read(_INFO_CHUNK)
        while True:
            m = _MOTION.search(raw)
            if m and _FRAMES.match(raw, m.end()) or len(raw) >= size:
                break
            more = f.read(len(raw))
            if not more:
                break
            raw += more
    bom = 3 if raw.startswith(b"\xef\xbb\xbf") else 0
    raw = raw[bom:]
    hstart, hend = _split_motion(raw, path)
    h = _parse_hierarchy(raw, path, hstart)
    frames, dt, data_start = _parse_motion_header(raw, hend, path)
    _check_samples(path, frames, h, size - bom, data_start, _line_of(raw, hend) + 1)
    n_channels = sum(len(c) for c in h.channels)
    # A frame takes at least two bytes a channel ("0 "): a header that claims more frames
    # than the file can hold is wrong, so count the rows instead (only such files pay).
    if n_channels and frames > (size - data_start) // (2 * n_channels) + 1:
        rows = _parse_values(_read_bytes(path), data_start, n_channels, path).shape[0]
        warnings.warn(f"{path}: the header says {frames} frames, the data has {rows}; "
                      f"reading {rows}", MocaptermWarning, stacklevel=2)
        frames = rows
    sk = _skeleton(h)
    return ClipInfo("bvh", "skeleton", frames, fps_of(dt), sk.units, sk.rest_height(), sk.up_axis,
                    os.fspath(path), size, sk.n_joints, list(sk.names), n_channels, sk.signature())


# --- writing ---------------------------------------------------------------------------------

def dfs_order(parents: np.ndarray) -> list[int]:
    """Joints in depth-first order (BVH nests children inside their parent's block)."""
    children: dict[int, list[int]] = {}
    for j, p in enumerate(parents):
        children.setdefault(int(p), []).append(j)
    out, stack = [], list(reversed(children.get(-1, [])))
    while stack:
        j = stack.pop()
        out.append(j)
        stack.extend(reversed(children.get(j, [])))
    return out


def written_channels(motion: Motion, exact_channels: bool = False) -> list[tuple[str, ...]]:
    """The channels a joint gets in a written BVH: its own, except that a joint with none
    (CHANNELS 0, e.g. CMU's lhipjoint converted from ASF/AMC) gets three rotation channels
    in the file's most common order, so loaders that take 3 channels a joint (pybvh, many
    others) read the file; with exact_channels, the motion's own layout."""
    channels = [tuple(c) for c in motion.channels]
    if exact_channels or all(channels):
        return channels
    orders = [rotation_order(c) for c in channels if any(x.endswith("rotation") for x in c)]
    common = max(set(orders), key=orders.count) if orders else "ZXY"
    padding = tuple(f"{a}rotation" for a in common)
    return [c or padding for c in channels]


def channel_values(motion: Motion, order: list[int] | None = None,
                   channels: list[tuple[str, ...]] | None = None) -> np.ndarray:
    """The [F, C] channel matrix of a motion in its own layout, or in `channels` (degrees
    for rotations)."""
    order = dfs_order(motion.skeleton.parents) if order is None else order
    channels = motion.channels if channels is None else channels
    hint = motion.euler_hint
    columns = []
    eulers: dict[int, np.ndarray] = {}
    by_order: dict[str, list[int]] = {}
    for j in order:
        if any(c.endswith("rotation") for c in channels[j]):
            by_order.setdefault(rotation_order(channels[j]), []).append(j)
    for o, js in by_order.items():
        e = np.rad2deg(quat.to_euler(motion.rotations[:, js], o, None if hint is None else hint[:, js]))
        if hint is None:
            e = np.rad2deg(np.unwrap(np.deg2rad(e), axis=0)) if len(e) > 1 else e
        for k, j in enumerate(js):
            eulers[j] = e[:, k]
    for j in order:
        chans = channels[j]
        o = rotation_order(chans)
        for c in chans:
            if c in POSITION_CHANNELS:
                columns.append(motion.translations[:, j, POSITION_CHANNELS.index(c)])
            else:
                columns.append(eulers[j][:, o.index(c[0])])
    if not columns:
        return np.zeros((motion.n_frames, 0))
    return np.stack(columns, axis=1)


def write_bvh(motion: Motion, path: str | os.PathLike, precision: int = 6,
              exact_channels: bool = False) -> None:
    """Write a BVH; a joint without channels gets three rotation channels unless
    exact_channels (see written_channels)."""
    sk = motion.skeleton
    channels = written_channels(motion, exact_channels)
    order = dfs_order(sk.parents)
    fnum = f"%.{int(precision)}f"
    out: list[str] = ["HIERARCHY"]
    depth = sk.depths()
    open_stack: list[int] = []

    def close_to(d):
        while len(open_stack) > d:
            open_stack.pop()
            out.append("\t" * len(open_stack) + "}")

    for j in order:
        close_to(depth[j])
        ind = "\t" * depth[j]
        out.append(f"{ind}{'ROOT' if sk.parents[j] < 0 else 'JOINT'} {sk.names[j]}")
        out.append(ind + "{")
        out.append(ind + "\tOFFSET " + " ".join(fnum % v for v in sk.offsets[j]))
        chans = channels[j]
        out.append(ind + f"\tCHANNELS {len(chans)}" + "".join(" " + c for c in chans))
        open_stack.append(j)
        if j in sk.end_sites:
            out += [ind + "\tEnd Site", ind + "\t{",
                    ind + "\t\tOFFSET " + " ".join(fnum % v for v in sk.end_sites[j]), ind + "\t}"]
    close_to(0)
    dt = 1.0 / motion.fps
    out += ["MOTION", f"Frames: {motion.n_frames}", f"Frame Time: {dt:.8g}"]
    values = channel_values(motion, order, channels)
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(out) + "\n")
        if values.shape[1] and values.shape[0]:
            values = np.where(np.abs(values) < 0.5 * 10.0 ** -precision, 0.0, values)  # no "-0.000000"
            row = " ".join([fnum] * values.shape[1])
            step = 2048
            for a in range(0, values.shape[0], step):
                block = values[a:a + step]
                f.write(("\n".join([row] * block.shape[0]) + "\n") % tuple(block.ravel()))


class BVHFormat(FormatPlugin):
    name = "bvh"
    description = "Biovision Hierarchy: skeleton and Euler channels (read, write)"
    extensions = (".bvh",)
    kind = "skeleton"
    writes = ("skeleton",)

    def sniff(self, head: bytes) -> float:
        h = head.lstrip(b"\xef\xbb\xbf \t\r\n")
        if h[:9].upper() == b"HIERARCHY":
            return 1.0
        if b"OFFSET" in h and b"CHANNELS" in h and (b"ROOT" in h or b"JOINT" in h):
            return 0.6
        return 0.0

    def read(self, path, **options) -> Motion:
        return read_bvh(path)

    def read_info(self, path) -> ClipInfo:
        return read_bvh_info(path)

    def write(self, data, path, precision: int = 6, exact_channels: bool = False, **options) -> None:
        write_bvh(data, path, precision=precision, exact_channels=exact_channels)


@hookimpl
def register_formats(register):
    register(BVHFormat())
