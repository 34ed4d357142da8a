"""The wireframe renderer: bones as lines, joints as dots, the ground as a grid.

A mocapterm Frame is a list of capsules (ends a, b and a radius); a capsule whose ends
coincide is a joint (a dot), any other is a bone (a line). Everything is projected with
the camera's own matrices, cut at the near plane and at the picture's edges, sampled at
one point a pixel and stamped into the picture with a depth buffer, all in numpy: no loop
over bones or pixels.
"""

from __future__ import annotations

import numpy as np

MAX_GRID_LINES = 100        # a direction; a wider ground gets a coarser grid
DEPTH_NONE = np.inf


class WireRenderer:
    """Renderer plugin ``wire``: always available; used when asked for by name."""

    name = "wire"
    priority = 0                # below the built-in soft (10) and gl (100)
    description = "wireframe: bones as lines, joints as dots (numpy only)"

    def available(self):
        return True

    def render(self, frame, camera, size) -> np.ndarray:
        width, height = (int(v) for v in size)
        if width < 1 or height < 1:
            raise ValueError(f"picture size must be positive, got {width}x{height}")
        canvas = Canvas(width, height, frame.palette.background)
        project = Projector(camera, width, height)
        line_px = max(1.0, min(width, height) / 240.0)
        grid_a, grid_b = grid_lines(frame.ground)
        canvas.lines(*project.segments(grid_a, grid_b, frame.palette.grid), line_px * 0.5)
        dot = (frame.a == frame.b).all(axis=1)
        bone = ~dot
        canvas.lines(*project.segments(frame.a[bone], frame.b[bone], frame.color[bone]), line_px)
        centre, depth, keep = project.points(frame.a[dot])     # NaN compares False: dropped
        radius = np.clip(frame.radius[dot][keep] * camera.focal(height) / depth,
                         1.5 * line_px, 0.02 * min(width, height) + line_px)
        canvas.stamp(centre, depth, radius, frame.color[dot][keep])
        return canvas.rgb()


class Projector:
    """World points to pixel positions and depths (distance along the view) for a camera."""

    def __init__(self, camera, width: int, height: int):
        self.to_clip = camera.view_projection(width, height)
        self.near = camera.near
        self.size = np.array([width, height], float)

    def _clip(self, points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, float).reshape(-1, 3)
        return np.c_[points, np.ones(len(points))] @ self.to_clip.T

    def _screen(self, clip: np.ndarray) -> np.ndarray:
        ndc = clip[:, :2] / clip[:, 3:]
        return np.c_[(ndc[:, 0] + 1) / 2, (1 - ndc[:, 1]) / 2] * self.size

    def points(self, points):
        """Pixel positions [N, 2], depths [N] and which of the points are in front."""
        clip = self._clip(points)
        keep = clip[:, 3] > self.near
        return self._screen(clip[keep]), clip[keep, 3], keep

    def segments(self, a, b, color):
        """Pixel ends p, q [S, 2], depths dp, dq [S] and colours [S, 3] of the segments a-b
        (one colour or one a segment) in front of the near plane (cut where they cross it)."""
        ca, cb = self._clip(a), self._clip(b)
        wa, wb = ca[:, 3:], cb[:, 3:]
        keep = ((wa > self.near) | (wb > self.near))[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.clip((self.near - wa) / (wb - wa), 0.0, 1.0)
        ca, cb = (np.where(wa < self.near, ca + t * (cb - ca), ca),
                  np.where(wb < self.near, ca + t * (cb - ca), cb))
        ca, cb = ca[keep], cb[keep]
        color = np.broadcast_to(np.asarray(color, np.float32), (len(keep), 3))[keep]
        return self._screen(ca), self._screen(cb), ca[:, 3], cb[:, 3], color


class Canvas:
    """An RGB picture with a depth buffer; ``stamp`` draws discs, ``lines`` segments."""

    def __init__(self, width: int, height: int, background):
        self.width, self.height = width, height
        self.color = np.empty((height * width, 3), np.uint8)
        self.color[:] = to_bytes(background)
        self.depth = np.full(height * width, DEPTH_NONE, np.float32)

    def lines(self, p, q, dp, dq, color, radius: float) -> None:
        """Segments p-q (pixels) with end depths dp, dq and colours [S, 3], ``radius``
        pixels thick."""
        margin = radius + 1.0
        p, q, t0, t1, ok = clip_to_box(p, q, (-margin, -margin),
                                       (self.width + margin, self.height + margin))
        ok &= np.isfinite(p).all(axis=1) & np.isfinite(q).all(axis=1)    # no NaN ends
        p, q, t0, t1 = p[ok], q[ok], t0[ok], t1[ok]
        inv_p, inv_q = 1.0 / dp[ok], 1.0 / dq[ok]      # 1/depth is linear on the screen
        steps = np.ceil(np.abs(q - p).max(axis=1)).astype(np.intp) + 1
        seg = np.repeat(np.arange(len(p)), steps)
        k = np.arange(len(seg)) - np.repeat(np.cumsum(steps) - steps, steps)
        s = k / np.maximum(steps[seg] - 1, 1)
        centre = p[seg] + s[:, None] * (q[seg] - p[seg])
        t = t0[seg] + s * (t1[seg] - t0[seg])          # where on the uncut segment
        depth = 1.0 / (inv_p[seg] + t * (inv_q[seg] - inv_p[seg]))
        self.stamp(centre, depth, np.full(len(seg), radius), color[ok][seg])

    def stamp(self, centre, depth, radius, color) -> None:
        """Discs of ``radius`` pixels at ``centre`` [N, 2], the nearest depth winning."""
        if not len(centre):
            return
        reach = int(np.ceil(radius.max()))
        dy, dx = np.mgrid[-reach:reach + 1, -reach:reach + 1]
        offsets = np.c_[dx.ravel(), dy.ravel()]
        inside = np.hypot(offsets[:, 0], offsets[:, 1])[None, :] <= radius[:, None] + 0.25
        which, off = np.nonzero(inside)
        pixel = np.floor(centre[which]).astype(np.intp) + offsets[off]
        on = ((pixel >= 0) & (pixel < (self.width, self.height))).all(axis=1)
        which, index = which[on], pixel[on, 1] * self.width + pixel[on, 0]
        order = np.lexsort((depth[which], index))       # per pixel, the nearest first
        index, which = index[order], which[order]
        first = np.r_[True, index[1:] != index[:-1]]
        index, which = index[first], which[first]
        nearer = depth[which] < self.depth[index]
        index, which = index[nearer], which[nearer]
        self.depth[index] = depth[which]
        self.color[index] = to_bytes(color[which])

    def rgb(self) -> np.ndarray:
        return self.color.reshape(self.height, self.width, 3)


def to_bytes(color) -> np.ndarray:
    """RGB in 0..1 as uint8."""
    return np.clip(np.asarray(color, np.float32) * 255.0 + 0.5, 0, 255).astype(np.uint8)


def clip_to_box(p, q, lo, hi):
    """Segments p-q [S, 2] cut to the box lo..hi (Liang-Barsky): new ends, the parameters
    t0, t1 of the new ends on the old segment, and which segments touch the box at all."""
    d = q - p
    t0, t1 = np.zeros(len(p)), np.ones(len(p))
    ok = np.ones(len(p), bool)
    for pk, qk in ((-d[:, 0], p[:, 0] - lo[0]), (d[:, 0], hi[0] - p[:, 0]),
                   (-d[:, 1], p[:, 1] - lo[1]), (d[:, 1], hi[1] - p[:, 1])):
        r = qk / np.where(pk == 0, 1.0, pk)
        t0 = np.where(pk < 0, np.maximum(t0, r), t0)
        t1 = np.where(pk > 0, np.minimum(t1, r), t1)
        ok &= ~((pk == 0) & (qk < 0))
    ok &= t0 <= t1
    return p + t0[:, None] * d, p + t1[:, None] * d, t0, t1, ok


def grid_lines(ground):
    """The ground grid as segments: lines at multiples of ``spacing`` across its square."""
    spacing, half = ground.spacing, ground.half_extent
    while 2 * half / spacing > MAX_GRID_LINES:
        spacing *= 2
    (cx, cz), y = ground.centre, ground.height
    xs = _multiples(cx - half, cx + half, spacing)
    zs = _multiples(cz - half, cz + half, spacing)
    a = np.concatenate([np.c_[xs, np.full(len(xs), y), np.full(len(xs), cz - half)],
                        np.c_[np.full(len(zs), cx - half), np.full(len(zs), y), zs]])
    b = np.concatenate([np.c_[xs, np.full(len(xs), y), np.full(len(xs), cz + half)],
                        np.c_[np.full(len(zs), cx + half), np.full(len(zs), y), zs]])
    return a, b


def _multiples(lo: float, hi: float, step: float) -> np.ndarray:
    return np.arange(np.ceil(lo / step), np.floor(hi / step) + 1) * step
