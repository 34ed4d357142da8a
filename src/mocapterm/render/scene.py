"""The scene: a Motion or Markers turned into capsules a renderer can draw, frame by frame.

Everything is in render space: Y up (``to_y_up`` rotates Z-up and X-up data), file units.
Every drawable is a *capsule* (two end points and a radius; a sphere is a capsule whose
ends coincide), so both renderers draw one kind of primitive: joints and markers are
spheres, bones, marker sticks and the trail are capsules. ``Scene`` holds what stays the
same over the clip (links, radii, sides, bounds, ground); ``Scene.frame(i)`` gives the
``Frame`` a renderer draws.

A scene is made from a whole Motion, or (``Scene.from_frames``) from a source that decodes
frames on demand, such as an opened .mcz file: then only a few chunks spread over the clip
are decoded to size and place the figure, and each frame's chunk is decoded when the
player reaches it (``ChunkedPoints``), so the first frame shows without a whole-clip decode.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from ..core.kinematics import bones as _bones
from ..core.markers import Markers
from ..core.motion import Motion
from ..core.skeleton import UP_AXES
from . import sides as _sides
from .palette import Palette

MAX_CASTERS = 256           # shadow casters a frame sends to a renderer
MAX_TRAIL_SEGMENTS = 240    # the trail is subsampled to at most this many capsules
SAMPLE_CHUNKS = 4           # chunks a frame source decodes to size and place the figure
CACHED_CHUNKS = 16          # decoded chunks a frame source keeps

# Rotations that take each up axis to +Y (right-handed, determinant 1).
_TO_Y_UP = {
    "y": np.eye(3),
    "z": np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]]),
    "x": np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]]),
}


def to_y_up(points: np.ndarray, up_axis: str) -> np.ndarray:
    """Points [..., 3] rotated so that ``up_axis`` becomes +Y."""
    if up_axis not in UP_AXES:
        raise ValueError(f"up axis must be one of {UP_AXES}, got {up_axis!r}")
    return np.asarray(points) @ _TO_Y_UP[up_axis].T


@dataclass
class Ground:
    """A grid plane at ``height`` with soft shadows under the casters (capsules)."""

    height: float
    centre: tuple[float, float]         # (x, z)
    half_extent: float
    spacing: float
    figure_size: float
    caster_a: np.ndarray                # [K, 3]
    caster_b: np.ndarray                # [K, 3]
    caster_radius: np.ndarray           # [K]


@dataclass
class Frame:
    """What a renderer draws: capsules, a ground, a background and a label."""

    index: int
    time: float
    n_frames: int
    a: np.ndarray                       # [C, 3] float32 capsule ends
    b: np.ndarray                       # [C, 3]
    radius: np.ndarray                  # [C]
    color: np.ndarray                   # [C, 3] float32 in 0..1
    ground: Ground
    palette: Palette
    label: str = ""

    @property
    def n_capsules(self) -> int:
        return len(self.radius)


@dataclass
class Scene:
    """A clip ready to draw.

    ``points`` [F, N, 3] (render space; NaN where a marker has no sample), ``links``
    [L, 2] point pairs drawn as capsules, ``point_radius`` [N], ``link_radius`` [L],
    ``sides`` [N] (+1 left, -1 right, 0 centre), ``point_parent`` [N] (the tree: a
    skeleton's joints then its end sites; -1 for roots and markers), ``n_joints`` the points
    that the ``colors`` override of ``frame`` addresses (end sites follow their joint).
    """

    points: np.ndarray
    links: np.ndarray
    point_radius: np.ndarray
    link_radius: np.ndarray
    sides: np.ndarray
    fps: float
    kind: str                           # "skeleton" or "markers"
    names: list[str]
    n_joints: int
    point_parent: np.ndarray
    root_index: int = 0
    name: str = ""
    palette: Palette = field(default_factory=Palette)

    def __post_init__(self):
        self.points = np.asarray(self.points, np.float32)
        self.links = np.asarray(self.links, np.intp).reshape(-1, 2)
        f = len(self.points)
        valid = np.isfinite(self.points).all(axis=-1)
        self._valid_rows = valid.any(axis=1) if f else np.zeros(0, bool)
        self.figure_size = _figure_size(self.points, self._valid_rows)
        self.bounds = _robust_bounds(self.points, self._valid_rows, self.figure_size)
        self.root_track = self._root_track()
        rel = self.points - self.root_track[:, None, :]
        self.follow_bounds = _robust_bounds(rel, self._valid_rows, self.figure_size)
        self.ground = self._ground_plane()
        # Points no link covers cast their own shadow (markers, lone joints).
        self._lone = np.setdiff1d(np.arange(self.points.shape[1]), self.links.ravel())

    # --- construction --------------------------------------------------------------------
    @classmethod
    def from_data(cls, data, **options) -> "Scene":
        """A scene of a Motion, Markers or a source of frames on demand (see from_frames)."""
        if isinstance(data, Motion):
            return cls.from_motion(data, **options)
        if isinstance(data, Markers):
            return cls.from_markers(data, **options)
        if hasattr(data, "read_frames") and hasattr(data, "chunk_starts"):
            return cls.from_frames(data, **options)
        raise TypeError(f"cannot draw a {type(data).__name__}")

    @classmethod
    def from_motion(cls, motion: Motion, palette: Palette | None = None) -> "Scene":
        sk = motion.skeleton
        points = to_y_up(motion.world_positions(include_end_sites=True), sk.up_axis)
        links = _bones(sk)
        rest = to_y_up(sk.rest_positions(include_end_sites=True), sk.up_axis)
        lengths = np.linalg.norm(rest[links[:, 1]] - rest[links[:, 0]], axis=-1) if len(links) else np.zeros(0)
        size = _figure_size(points.astype(np.float32), np.ones(len(points), bool))
        keep = (lengths > 1e-4 * size) & _drawn_links(motion, links, points, size)
        links, lengths = links[keep], lengths[keep]
        end_joint = np.fromiter(sk.end_sites.keys(), np.intp, len(sk.end_sites))
        joint_sides = _sides.sides(sk.names)
        sides = np.concatenate([joint_sides, joint_sides[end_joint]])
        parent = np.concatenate([sk.parents, end_joint])
        link_r, point_r = _skeleton_radii(points.shape[1],
                                          links, lengths, size, sk.n_joints)
        root = _trajectory_joint(motion, points, size)
        return cls(points, links, point_r, link_r, sides, motion.fps, "skeleton",
                   list(sk.names), sk.n_joints, parent, root, motion.name,
                   palette or Palette())

    @classmethod
    def from_frames(cls, source, palette: Palette | None = None) -> "Scene":
        """A scene whose frames are decoded as they are drawn. ``source`` has ``n_frames``,
        ``fps``, ``name``, ``skeleton``, ``chunk_starts`` (each chunk's first frame) and
        ``read_frames(start, stop)`` giving a Motion (``codecs.container.McZFile`` does).
        Sizes, bounds, ground and the links drawn come from a few chunks spread over the
        clip; the follow camera's root track and trails are decoded as they are needed."""
        sample = _sample_motion(source, SAMPLE_CHUNKS)
        scene = cls.from_motion(sample, palette)
        scene.name = source.name
        points = ChunkedPoints(source, sample.skeleton.up_axis)
        points.keep(0, scene.points[:points.chunk_length(0)])     # the sample starts with chunk 0
        scene.points = points
        scene.root_track = RootTrack(scene.points, scene.root_index)
        return scene

    @classmethod
    def from_markers(cls, markers: Markers, sticks: list[tuple[str, str]] | None = None,
                     palette: Palette | None = None) -> "Scene":
        points = to_y_up(markers.positions, markers.up_axis)
        index = {n: i for i, n in enumerate(markers.names)}
        pairs = [(index[a], index[b]) for a, b in (sticks or []) if a in index and b in index]
        valid = np.isfinite(points).all(axis=-1).any(axis=1)
        size = _figure_size(points.astype(np.float32), valid)
        n = markers.n_markers
        return cls(points, np.array(pairs, np.intp).reshape(-1, 2), np.full(n, 0.016 * size),
                   np.full(len(pairs), 0.006 * size), _sides.sides(markers.names), markers.fps,
                   "markers", list(markers.names), n, np.full(n, -1, np.intp), -1, markers.name,
                   palette or Palette())

    # --- sizes ---------------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return len(self.points)

    @property
    def duration(self) -> float:
        return self.n_frames / self.fps

    def frame_at(self, seconds: float) -> int:
        """The frame shown at a time (clamped to the clip)."""
        return int(min(max(round(seconds * self.fps), 0), max(self.n_frames - 1, 0)))

    def facing_yaw(self, frame: int = 0) -> float | None:
        """Camera yaw (degrees) that looks at the figure's front, from its left and right
        points; None when the names give no sides."""
        if self.n_frames == 0:
            return None
        p = self.points[min(max(frame, 0), self.n_frames - 1)]
        left, right = self._torso_side_points(p)
        if left is None:
            return None
        across = left - right                       # the figure's left direction
        forward = np.cross(across, [0.0, 1.0, 0.0])
        if math.hypot(forward[0], forward[2]) < 1e-9 * max(self.figure_size, 1e-9):
            return None
        return math.degrees(math.atan2(forward[0], forward[2]))

    def _torso_side_points(self, p):
        sided = np.flatnonzero(self.sides != 0)
        sided = sided[np.isfinite(p[sided]).all(axis=-1)]
        if self.kind == "skeleton" and len(sided):
            depth = _point_depths(self)
            sided = sided[depth[sided] <= depth[sided].min() + 1]
        lefts, rights = sided[self.sides[sided] > 0], sided[self.sides[sided] < 0]
        if not len(lefts) or not len(rights):
            return None, None
        return p[lefts].mean(axis=0), p[rights].mean(axis=0)

    # --- per-frame geometry --------------------------------------------------------------
    def frame(self, index: int, colors=None, trail: int | None = None,
              label: bool = True) -> Frame:
        """The capsules of frame ``index``.

        ``colors`` tints joints (or markers): an array [n_joints, 3] or [F, n_joints, 3] of
        RGB in 0..1 (or 0..255 integers), or a callable ``colors(index)`` giving one; end
        sites and the bone into a joint take the joint's colour. ``trail`` is the index of a
        point whose path up to this frame is drawn.
        """
        index = int(min(max(index, 0), max(self.n_frames - 1, 0)))
        p = self.points[index] if self.n_frames else np.zeros((0, 3), np.float32)
        point_color = self._point_colors(index, colors)
        la, lb = self.links[:, 0], self.links[:, 1]
        parts = [
            (p, p, self.point_radius, point_color),
            (p[la], p[lb], self.link_radius, point_color[lb]),
        ]
        if trail is not None:
            parts.append(self._trail(index, trail))
        a, b, r, c = (np.concatenate(x) for x in zip(*parts))
        ok = np.isfinite(a).all(axis=-1) & np.isfinite(b).all(axis=-1)
        a, b, r, c = a[ok], b[ok], r[ok], c[ok]
        ground = self._ground_with_casters(p)
        text = f"frame {index}/{max(self.n_frames - 1, 0)}  {index / self.fps:7.2f} s" if label else ""
        return Frame(index, index / self.fps, self.n_frames, a.astype(np.float32),
                     b.astype(np.float32), r.astype(np.float32), c.astype(np.float32), ground,
                     self.palette, text)

    def _point_colors(self, index: int, colors) -> np.ndarray:
        pal = self.palette
        side_color = np.array([pal.right, pal.centre, pal.left], np.float32)
        if self.kind == "markers":
            side_color[1] = pal.marker
        out = side_color[self.sides + 1]
        if colors is None:
            return out
        tint = colors(index) if callable(colors) else colors
        tint = np.asarray(tint, dtype=np.float32)
        if tint.ndim == 3:
            tint = tint[min(index, len(tint) - 1)]
        if tint.shape != (self.n_joints, 3):
            raise ValueError(f"colors must be [{self.n_joints}, 3] (one RGB a joint), got {tint.shape}")
        if tint.max(initial=0.0) > 1.0:
            tint = tint / 255.0
        out = out.copy()
        out[: self.n_joints] = tint
        out[self.n_joints:] = tint[self.point_parent[self.n_joints:]]
        return out

    def _trail(self, index: int, point: int):
        stride = max(1, math.ceil(self.n_frames / MAX_TRAIL_SEGMENTS))
        idx = np.append(np.arange(0, index, stride), index)
        track = self.points[idx, point]
        r = np.full(len(track) - 1, 0.35 * float(np.median(self.link_radius))
                    if len(self.link_radius) else 0.006 * self.figure_size)
        color = np.tile(np.asarray(self.palette.trail, np.float32), (len(r), 1))
        return track[:-1], track[1:], r, color

    def _root_track(self) -> np.ndarray:
        """Horizontal position per frame of the root (markers: their centroid)."""
        if self.root_index >= 0:
            track = self.points[:, self.root_index].astype(np.float64)
        else:
            track = _nanmean_rows(self.points)
        track = np.nan_to_num(track, nan=0.0)
        track[:, 1] = 0.0
        return track

    def _ground_plane(self) -> Ground:
        lo, hi = self.bounds
        up = self.points[..., 1]
        height = float(lo[1])
        if self._valid_rows.any():
            lows = np.nanmin(np.where(np.isfinite(up), up, np.inf)[self._valid_rows], axis=1)
            height = float(np.percentile(lows, 1))
        size = self.figure_size
        centre = ((lo[0] + hi[0]) / 2.0, (lo[2] + hi[2]) / 2.0)
        half = max(hi[0] - lo[0], hi[2] - lo[2]) / 2.0 + 0.75 * size
        empty = np.zeros((0, 3), np.float32)
        return Ground(height, centre, float(half), nice_spacing(size / 4.0), size, empty, empty,
                      np.zeros(0, np.float32))

    def _ground_with_casters(self, p: np.ndarray) -> Ground:
        """The ground plane with this frame's shadow casters: bones, and the points that
        no bone covers (markers, lone joints)."""
        lone = self._lone
        a = np.concatenate([p[self.links[:, 0]], p[lone]])
        b = np.concatenate([p[self.links[:, 1]], p[lone]])
        r = np.concatenate([self.link_radius, self.point_radius[lone]]).astype(np.float32)
        ok = np.isfinite(a).all(axis=-1) & np.isfinite(b).all(axis=-1)
        a, b, r = a[ok], b[ok], r[ok]
        if len(r) > MAX_CASTERS:
            keep = np.linspace(0, len(r) - 1, MAX_CASTERS).astype(np.intp)
            a, b, r = a[keep], b[keep], r[keep]
        g = self.ground
        return Ground(g.height, g.centre, g.half_extent, g.spacing, g.figure_size, a, b, r)


# --- frames decoded on demand ---------------------------------------------------------------
class ChunkedPoints:
    """The render-space points [F, N, 3] of a frame source, decoded a chunk at a time when a
    frame is asked for; the last CACHED_CHUNKS chunks are kept. Indexing as a Scene does:
    ``points[i]`` (one frame, [N, 3]) and ``points[frames, point]`` (one point's path, for
    trails; the frames of a point asked for once are kept, so a trail decodes each chunk
    once)."""

    def __init__(self, source, up_axis: str):
        self.source, self.up_axis = source, up_axis
        self.starts = np.asarray(source.chunk_starts, np.int64)
        self.n_frames = int(source.n_frames)
        sk = source.skeleton
        self.shape = (self.n_frames, sk.n_joints + len(sk.end_sites), 3)
        self._chunks: OrderedDict[int, np.ndarray] = OrderedDict()
        self._tracks: dict[int, tuple[np.ndarray, np.ndarray]] = {}    # point -> (known, path)
        self._lock = threading.RLock()     # the TUI draws in worker threads
        self.decoded = 0                   # chunks decoded so far (for tests and benchmarks)

    def __len__(self) -> int:
        return self.n_frames

    def chunk_length(self, c: int) -> int:
        return (int(self.starts[c + 1]) if c + 1 < len(self.starts) else self.n_frames) - int(self.starts[c])

    def chunk(self, c: int) -> np.ndarray:
        """Chunk ``c``'s points [frames, N, 3] float32."""
        with self._lock:
            return self._chunk(c)

    def _chunk(self, c: int) -> np.ndarray:
        if c in self._chunks:
            self._chunks.move_to_end(c)
            return self._chunks[c]
        a = int(self.starts[c])
        motion = self.source.read_frames(a, a + self.chunk_length(c))
        points = to_y_up(motion.world_positions(include_end_sites=True), self.up_axis).astype(np.float32)
        self.decoded += 1
        return self.keep(c, points)

    def keep(self, c: int, points: np.ndarray) -> np.ndarray:
        """Cache chunk ``c``'s points (decoded here or by whoever had them)."""
        a = int(self.starts[c])
        self._chunks[c] = points
        while len(self._chunks) > CACHED_CHUNKS:
            self._chunks.popitem(last=False)
        for point, (known, path) in self._tracks.items():
            known[a:a + len(points)], path[a:a + len(points)] = True, points[:, point]
        return points

    def _chunk_of(self, frames) -> np.ndarray:
        return np.searchsorted(self.starts, frames, side="right") - 1

    def __getitem__(self, key):
        if isinstance(key, tuple):
            frames, point = key
            return self._path(np.asarray(frames, np.int64), int(point))
        i = int(key)
        c = int(self._chunk_of(i))
        return self.chunk(c)[i - int(self.starts[c])]

    def _path(self, frames: np.ndarray, point: int) -> np.ndarray:
        with self._lock:
            return self._tracked(frames, point)

    def _tracked(self, frames: np.ndarray, point: int) -> np.ndarray:
        if point not in self._tracks:
            self._tracks[point] = (np.zeros(self.n_frames, bool), np.zeros((self.n_frames, 3), np.float32))
            for c, pts in self._chunks.items():
                a = int(self.starts[c])
                self._tracks[point][0][a:a + len(pts)] = True
                self._tracks[point][1][a:a + len(pts)] = pts[:, point]
        known, path = self._tracks[point]
        for c in np.unique(self._chunk_of(frames[~known[frames]])):
            self.chunk(int(c))
        return path[frames]


class RootTrack:
    """The follow camera's horizontal root position per frame, from ChunkedPoints."""

    def __init__(self, points: ChunkedPoints, root_index: int):
        self.points, self.root_index = points, root_index

    def __len__(self) -> int:
        return len(self.points)

    def __getitem__(self, i) -> np.ndarray:
        p = self.points[int(i)]
        track = (p[self.root_index] if self.root_index >= 0 else _nanmean_rows(p[None])[0]).astype(np.float64)
        track = np.nan_to_num(track, nan=0.0)
        track[1] = 0.0
        return track


def _sample_motion(source, n_chunks: int) -> Motion:
    """The frames of up to n_chunks chunks spread evenly over the clip (the first included)."""
    starts = np.asarray(source.chunk_starts, np.int64)
    picks = np.unique(np.linspace(0, len(starts) - 1, min(n_chunks, len(starts))).round().astype(np.int64))
    bounds = np.append(starts, source.n_frames)
    parts = [source.read_frames(int(bounds[c]), int(bounds[c + 1])) for c in picks]
    return Motion.concatenate(parts) if len(parts) > 1 else parts[0]


# --- helpers ------------------------------------------------------------------------------
def nice_spacing(x: float) -> float:
    """The 1-2-5 series number nearest above x (grid spacing)."""
    if not (x > 0 and math.isfinite(x)):
        return 1.0
    exp = math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10 ** exp >= x * 0.999:
            return m * 10 ** exp
    return 10.0 ** (exp + 1)


def _nanmean_rows(points: np.ndarray) -> np.ndarray:
    valid = np.isfinite(points).all(axis=-1)
    count = valid.sum(axis=1, keepdims=True)
    total = np.where(valid[..., None], points, 0.0).sum(axis=1)
    return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def _figure_size(points: np.ndarray, valid_rows: np.ndarray) -> float:
    """Median over frames of the figure's largest extent along an axis (1.0 if empty)."""
    if not valid_rows.any():
        return 1.0
    rows = points[valid_rows]
    finite = np.isfinite(rows)
    hi = np.where(finite, rows, -np.inf).max(axis=1)
    lo = np.where(finite, rows, np.inf).min(axis=1)
    ext = np.max(hi - lo, axis=-1)
    size = float(np.median(ext[np.isfinite(ext)])) if np.isfinite(ext).any() else 0.0
    return size if size > 0 else 1.0


def _robust_bounds(points: np.ndarray, valid_rows: np.ndarray, size: float) -> np.ndarray:
    """[lo, hi] of the points over all frames, ignoring the 0.5 % most extreme frames at
    either end (a capture glitch must not shrink the figure to a dot)."""
    if not valid_rows.any():
        return np.array([[-size / 2] * 3, [size / 2] * 3])
    rows = points[valid_rows]
    finite = np.isfinite(rows)
    lo = np.where(finite, rows, np.inf).min(axis=1)
    hi = np.where(finite, rows, -np.inf).max(axis=1)
    lo = np.percentile(np.where(np.isfinite(lo), lo, np.nan), 0.5, axis=0, method="lower")
    hi = np.percentile(np.where(np.isfinite(hi), hi, np.nan), 99.5, axis=0, method="higher")
    return np.stack([np.minimum(lo, hi), np.maximum(lo, hi)]).astype(np.float64)


def _drawn_links(motion: Motion, links: np.ndarray, points: np.ndarray, size: float) -> np.ndarray:
    """Links that are bones. Left out: a root resting on the floor tied to an animated
    child far above it (a reference root under the hips it carries), or a root tied to an
    animated child on the floor (3ds Max Biped's footsteps under its centre of mass):
    drawing those would plant a pole in the figure. Every other link is drawn, even where
    its length varies (Kinect-style captures stretch their bones)."""
    n = motion.n_joints
    parent, child = links[:, 0], links[:, 1]
    keep = np.ones(len(links), bool)
    joints = child < n
    if not motion.n_frames or not joints.any():
        return keep
    animated = np.zeros(len(links), bool)
    animated[joints] = np.ptp(motion.translations[:, child[joints]], axis=0).max(axis=-1) > 1e-3 * size
    suspect = animated & (motion.skeleton.parents[np.minimum(parent, n - 1)] < 0) & (parent < n)
    if not suspect.any():
        return keep
    height = points[..., 1]
    floor = float(np.percentile(np.nanmin(height, axis=1), 1))
    level = np.nanmedian(height, axis=0) - floor          # each point's typical height
    low_a, low_b = level[parent] < 0.05 * size, level[child] < 0.05 * size
    rises = np.abs(level[parent] - level[child]) > 0.25 * size
    keep[suspect & (low_a ^ low_b) & rises] = False
    return keep


def _trajectory_joint(motion: Motion, points: np.ndarray, size: float) -> int:
    """The joint that carries the figure through the scene: the root, unless it stays put
    while a translated joint below it travels (a reference root on the floor under the
    hips it carries)."""
    roots = motion.skeleton.roots
    if not roots or motion.n_frames == 0:
        return 0
    moving = np.flatnonzero(np.ptp(motion.translations, axis=0).max(axis=-1) > 1e-6 * size)
    for j in [roots[0]] + [int(j) for j in moving if j != roots[0]]:
        travel = np.ptp(points[:, j, [0, 2]], axis=0).max()
        if np.isfinite(travel) and travel > 0.1 * size:
            return int(j)
    return int(roots[0])


def _skeleton_radii(n_points: int, links: np.ndarray, lengths: np.ndarray, size: float,
                    n_joints: int) -> tuple[np.ndarray, np.ndarray]:
    """Bone radii (thin for short bones such as fingers) and joint radii (a little fatter
    than the thickest bone they join; end sites as thick as their bone)."""
    base = 0.022 * size
    link_r = np.clip(0.22 * lengths, 0.08 * base, base).astype(np.float32)
    point_r = np.zeros(n_points, np.float32)
    for col in (0, 1):
        np.maximum.at(point_r, links[:, col], link_r)
    point_r[:n_joints] *= 1.3
    point_r[point_r == 0] = 1.2 * base
    return link_r, point_r


def _point_depths(scene: Scene) -> np.ndarray:
    """Tree depth of every point (joints, then end sites one below their joint)."""
    depth = np.zeros(len(scene.point_parent), np.intp)
    for i, p in enumerate(scene.point_parent):      # parents come first
        if p >= 0:
            depth[i] = depth[p] + 1
    return depth
