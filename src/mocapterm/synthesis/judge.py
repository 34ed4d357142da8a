"""Judging a stitched output: the sources' statistics, the contacts the output inherits,
the foot clean-up through the seams, and one SeamReport per seam (metrics.py)."""

from __future__ import annotations

from copy import copy
from dataclasses import dataclass, field, replace

import numpy as np

from ..core.motion import Motion
from .cleanup import DEFAULT_RAMP_S, pin_feet
from .contacts import clean_flags, cm_per_unit
from .features import floor_axes
from .metrics import DEFAULT_MARGIN_S, SourceStats, pooled, seam_metrics, seam_region
from .search import Candidate
from .stitching import Stitched

CONTACT_MATCH_CM = 10.0


@dataclass
class SeamReport:
    """What one seam of an output looks like."""

    method: str
    candidate: Candidate
    window: tuple[int, int]            # output frames the transition replaced
    region: tuple[int, int]            # output frames the metrics looked at
    metrics: dict
    cleanup: dict | None = None
    windows_tried: list | None = None  # [(seconds, seam jerk ratio)] when the window was auto
    picked: int | None = None          # which of the candidates offered was used (0: the first)

    def to_json(self, fps: float) -> dict:
        out = {"method": self.method, "transition": self.candidate.to_json(fps),
               "window_s": round(self.candidate.window / fps, 6),
               "output_window": list(self.window), "region": list(self.region),
               "output_time_s": round(self.window[0] / fps, 6),
               "metrics": {k: (round(v, 4) if isinstance(v, float) else v) for k, v in self.metrics.items()},
               "cleanup": self.cleanup}
        if self.picked is not None:
            out["picked"] = self.picked + 1
        if self.windows_tried is not None:
            out["windows_tried"] = [{"window_s": w, "seam_jerk_ratio": round(r, 4)} for w, r in self.windows_tried]
        return out


@dataclass
class Judge:
    """Source statistics of the clips of a stitch, computed once, and the options of the
    contacts, metrics and clean-up."""

    clips: list[Motion]
    feet: list[int]
    margin_s: float = DEFAULT_MARGIN_S
    contact_options: dict = field(default_factory=dict)
    stats: list[SourceStats] = field(init=False)
    fixed_reference: dict | None = field(default=None, init=False)

    def __post_init__(self):
        cache: dict[int, SourceStats] = {}
        self.stats = [cache.setdefault(id(c), SourceStats.of(c, self.feet, **self.contact_options))
                      for c in self.clips]

    def reference(self, k: int) -> dict:
        """Reference figures for the seam between clip k and clip k + 1."""
        if self.fixed_reference is not None:
            return self.fixed_reference
        return pooled([self.stats[k], self.stats[k + 1]])

    def pair(self, ca: int, cb: int) -> "Judge":
        """A judge of clips ca and cb (in that order) with the statistics already computed."""
        sub = copy(self)
        sub.clips, sub.stats = [self.clips[ca], self.clips[cb]], [self.stats[ca], self.stats[cb]]
        return sub

    def excerpt(self, k: int, a_span: tuple[int, int], b_span: tuple[int, int]) -> "Judge":
        """A judge of frames [a_span) of clip k and [b_span) of clip k + 1, for trial seams
        made on those excerpts: the clips' own contacts, sliced, and the whole clips'
        reference figures (so a trial's metrics are the full stitch's)."""
        sub = copy(self)
        sub.fixed_reference = self.reference(k)
        sub.clips = [self.clips[k].slice(*a_span), self.clips[k + 1].slice(*b_span)]
        sub.stats = [replace(self.stats[k], contacts=self.stats[k].contacts[slice(*a_span)]),
                     replace(self.stats[k + 1], contacts=self.stats[k + 1].contacts[slice(*b_span)])]
        return sub

    def contacts(self, stitched: Stitched) -> np.ndarray:
        """The output's contact flags, carried from the frames it shows. Inside a window a
        foot is planted only where both clips plant it, and within CONTACT_MATCH_CM of each
        other once aligned: farther apart, the blend has to move it (a step, not a contact)."""
        out = self._carried(stitched.source_clip, stitched.source_frame, stitched.motion.n_frames)
        mixed = stitched.other_clip >= 0
        out[mixed] &= self._carried(stitched.other_clip, stitched.other_frame, len(mixed))[mixed]
        for (w0, w1), (wa, wb) in zip(stitched.windows, stitched.window_pairs):
            out[w0:w1] &= self._feet_apart_cm(wa, wb) <= CONTACT_MATCH_CM
        opts = {k: v for k, v in self.contact_options.items() if k in ("min_s", "max_gap_s")}
        return clean_flags(out, stitched.motion.fps, **opts)

    def _feet_apart_cm(self, a: Motion, b: Motion) -> np.ndarray:
        """Floor-plane distance [frames, feet] between the feet of two placed windows."""
        h1, h2, _ = floor_axes(a.skeleton.up_axis)
        d = a.world_positions()[:, self.feet] - b.world_positions()[:, self.feet]
        return np.hypot(d[..., h1], d[..., h2]) * cm_per_unit(a.skeleton)

    def _carried(self, clips: np.ndarray, frames: np.ndarray, n: int) -> np.ndarray:
        out = np.zeros((n, len(self.feet)), bool)
        for k, s in enumerate(self.stats):
            here = clips == k
            out[here] = s.contacts[frames[here]]
        return out

    def regions(self, stitched: Stitched) -> list[tuple[int, int]]:
        m = stitched.motion
        return [seam_region(w0, w1, m.n_frames, m.fps, self.margin_s) for w0, w1 in stitched.windows]

    def finish(self, stitched: Stitched, transitions: list[Candidate], method: str, *,
               cleanup: bool = True, ramp_s: float = DEFAULT_RAMP_S,
               ik_method: str = "two_bone") -> tuple[Motion, list[SeamReport]]:
        """Clean the feet through every seam (optional) and measure each seam."""
        contacts = self.contacts(stitched)
        regions = self.regions(stitched)
        motion, info = stitched.motion, None
        if cleanup and self.feet:
            motion, info = pin_feet(motion, contacts, self.feet, regions, ramp_s=ramp_s, method=ik_method)
        pos = motion.world_positions()
        reports = []
        for k, (t, window, region) in enumerate(zip(transitions, stitched.windows, regions)):
            metrics = seam_metrics(motion, region, contacts, self.feet, self.reference(k), positions=pos)
            reports.append(SeamReport(method, t, window, region, metrics, info))
        return motion, reports
