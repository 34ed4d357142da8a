"""Compression reports: what each codec costs and loses on each file, and in total.

API (the TUI calls it from a worker thread)::

    from mocapterm.codecs.report import run_report, total_rows, to_json, to_csv, to_markdown
    rows = run_report(paths, ["vbr", "lossless"], {"vbr": {"max_error": 0.01}},
                      progress=lambda done, total, row: ..., cancel=threading.Event(), jobs=2)
    rows += total_rows(rows)

``run_report`` walks directories (the files a format plugin claims, .mcz excluded), runs
one (file, codec) task a time on the job runner (``mocapterm.services``) in ``jobs`` workers,
calls ``progress(done, total, row)`` after each task, and stops early when ``cancel`` is
set (rows done so far are returned). A file that cannot be read or encoded gives a row
with ``error`` set; it never stops the run. ``ReportRow.to_json()`` is the JSON object of a
row (the CSV columns and Markdown table use the same keys).

Sizes: ``raw_acl_bytes`` is ACL's basis (joints x samples x 10 float32: rotation,
translation, scale); ``channel_bytes`` the file's own float32 channel data (frames x
channels x 4); ``payload_bytes`` the compressed size as ACL counts it (no names, no
hierarchy); ``file_bytes`` the whole .mcz file. Errors are ACL's object-space virtual-vertex
error in cm (max, 99th percentile, share of joint-samples under 0.01 cm), joint positions in
mm and object-space rotations in degrees. For the per-joint error a viewer colours joints by,
see ``mocapterm.codecs.metrics.per_joint_error``.
"""

from __future__ import annotations

import csv
import io as _io
import json
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from ..errors import FormatError, MocaptermError

FIELDS_SHOWN = ("path", "codec", "frames", "joints", "raw_acl_bytes", "channel_bytes", "payload_bytes",
                "file_bytes", "ratio_acl", "ratio_channels", "ratio_file", "bits_per_joint_sample",
                "max_error_cm", "p99_error_cm", "share_under_0_01cm", "max_position_mm",
                "max_rotation_deg", "encode_s", "decode_s", "error_bound", "error")


@dataclass
class ReportRow:
    path: str
    codec: str
    frames: int = 0
    joints: int = 0
    fps: float = 0.0
    raw_acl_bytes: int = 0
    channel_bytes: int = 0
    payload_bytes: int = 0
    file_bytes: int = 0
    max_error_cm: float = 0.0
    p99_error_cm: float = 0.0
    share_under_0_01cm: float = 0.0
    max_position_mm: float = 0.0
    max_rotation_deg: float = 0.0
    encode_s: float = 0.0
    decode_s: float = 0.0
    error_bound: str = ""
    error: str | None = None

    @property
    def ratio_acl(self) -> float:
        return self.raw_acl_bytes / self.payload_bytes if self.payload_bytes else 0.0

    @property
    def ratio_channels(self) -> float:
        return self.channel_bytes / self.payload_bytes if self.payload_bytes else 0.0

    @property
    def ratio_file(self) -> float:
        """ACL's raw basis against the whole .mcz file (header, names, chunk table included)."""
        return self.raw_acl_bytes / self.file_bytes if self.file_bytes else 0.0

    @property
    def bits_per_joint_sample(self) -> float:
        n = self.frames * self.joints
        return 8.0 * self.payload_bytes / n if n else 0.0

    def to_json(self) -> dict:
        d = asdict(self)
        for k in ("ratio_acl", "ratio_channels", "ratio_file", "bits_per_joint_sample"):
            d[k] = getattr(self, k)
        return {k: d[k] for k in FIELDS_SHOWN}


def load_skeleton(path, **read_options):
    """The skeleton motion in ``path``; a marker file is refused in one line."""
    from .. import io
    motion = io.load(path, **read_options)
    if not hasattr(motion, "skeleton"):
        raise FormatError(path, "holds markers, not a skeleton; codecs compress skeleton motion")
    return motion


def measure(path, codec_name: str, params: dict | None = None,
            read_options: dict | None = None) -> ReportRow:
    """One file through one codec: sizes, errors and times (errors become the row's error);
    ``read_options`` go to the file's reader (e.g. {"asf": path})."""
    from .. import io
    from . import get_codec
    from .base import ClipHeader
    from .container import pack, source_info
    from .metrics import summarize
    from .thesis import channel_bytes
    row = ReportRow(os.fspath(path), codec_name)
    try:
        motion = load_skeleton(path, **(read_options or {}))
        codec = get_codec(codec_name)
        p = codec.resolve(params)
        t = time.perf_counter()
        enc = codec.encode(motion, p)
        row.encode_s = time.perf_counter() - t
        header = ClipHeader.of(motion)
        t = time.perf_counter()
        decoded = codec.decode(header, p, enc)
        row.decode_s = time.perf_counter() - t
        stats = summarize(motion, decoded)
        row.frames, row.joints, row.fps = motion.n_frames, motion.n_joints, motion.fps
        row.raw_acl_bytes = motion.n_joints * motion.n_frames * 40
        row.channel_bytes = channel_bytes(motion)
        row.payload_bytes = enc.payload_bytes
        row.file_bytes = len(pack(header, codec.name, p, enc, source_info(motion), motion))
        row.max_error_cm, row.p99_error_cm = stats.max_cm, stats.p99_cm
        row.share_under_0_01cm = stats.share_under_0_01cm
        row.max_position_mm, row.max_rotation_deg = stats.max_position_mm, stats.max_rotation_deg
        row.error_bound = codec.error_bound(p)
    except MocaptermError as exc:
        row.error = str(exc)
    return row


def report_files(paths) -> list[Path]:
    """The files named, and the skeleton files found under directories (.mcz containers
    and marker formats left out: codecs compress skeletons)."""
    from ..io import _suffixes, formats, iter_motion_files
    skeleton_exts = {e for f in formats() if f.can_read and f.kind == "skeleton" for e in f.extensions}
    out = []
    for p in map(Path, paths):
        walked = iter_motion_files([p])
        out += walked if not p.is_dir() else [     # with the folders it could not list
            f for f in walked if any(s in skeleton_exts for s in _suffixes(f)) or f.is_dir()]
    return [p for p in out if not p.name.lower().endswith(".mcz")]


def run_report(paths, codecs, params: dict | None = None, *, progress=None, cancel=None,
               jobs: int = 1, read_options: dict | None = None) -> list[ReportRow]:
    """Rows for every (file, codec), in file then codec order, on ``jobs`` local worker
    processes (one runs in this process); the service behind it is
    ``mocapterm.services.compression.report``, which takes an application context."""
    from ..services.compression import report
    from ..services.context import active
    return report(active().with_runner(jobs=max(1, jobs)), paths, codecs, params,
                  read_options=read_options, progress=progress, cancel=cancel)


def total_rows(rows: list[ReportRow]) -> list[ReportRow]:
    """One "TOTAL" row per codec: sizes and times summed (ratios follow from the sums),
    errors the worst, the share under 0.01 cm weighted by joint-samples."""
    out = []
    for codec in dict.fromkeys(r.codec for r in rows):
        ok = [r for r in rows if r.codec == codec and r.error is None]
        t = ReportRow("TOTAL", codec)
        for r in ok:
            for k in ("frames", "raw_acl_bytes", "channel_bytes", "payload_bytes", "file_bytes"):
                setattr(t, k, getattr(t, k) + getattr(r, k))
            t.encode_s += r.encode_s
            t.decode_s += r.decode_s
            for k in ("max_error_cm", "p99_error_cm", "max_position_mm", "max_rotation_deg"):
                setattr(t, k, max(getattr(t, k), getattr(r, k)))
        samples = sum(r.frames * r.joints for r in ok)
        t.share_under_0_01cm = sum(r.share_under_0_01cm * r.frames * r.joints for r in ok) / samples if samples else 0.0
        t.joints = round(samples / t.frames) if t.frames else 0      # so bits/joint/sample holds
        t.error_bound = ok[0].error_bound if ok else ""
        out.append(t)
    return out


def to_json(rows: list[ReportRow]) -> str:
    return json.dumps([r.to_json() for r in rows], indent=2)


def to_csv(rows: list[ReportRow]) -> str:
    buf = _io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(FIELDS_SHOWN), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r.to_json())
    return buf.getvalue()


def _cell(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v).replace("|", "\\|")


def roundtrip(motion, codec_name: str, params: dict):
    """Encode and decode ``motion`` with a codec: (decoded Motion, per-joint max error [J] cm)."""
    from . import get_codec
    from .base import ClipHeader
    from .metrics import per_joint_error
    codec = get_codec(codec_name)
    p = codec.resolve(params)
    decoded = codec.decode(ClipHeader.of(motion), p, codec.encode(motion, p))
    return decoded, per_joint_error(motion, decoded)


def to_markdown(rows: list[ReportRow]) -> str:
    head = "| " + " | ".join(FIELDS_SHOWN) + " |"
    rule = "|" + "|".join("---" for _ in FIELDS_SHOWN) + "|"
    body = ["| " + " | ".join(_cell(r.to_json()[k]) for k in FIELDS_SHOWN) + " |" for r in rows]
    return "\n".join([head, rule] + body) + "\n"


EXPORTERS = {".md": to_markdown, ".markdown": to_markdown, ".csv": to_csv, ".json": to_json}

__all__ = ["EXPORTERS", "ReportRow", "measure", "report_files", "roundtrip", "run_report", "to_csv",
           "to_json", "to_markdown", "total_rows"]
