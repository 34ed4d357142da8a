"""Fuzz every reader with mutated real files, each case under a time and a memory limit.

    python benchmarks/fuzz_readers.py --cases 10000 --seed 1

Each case takes a real corpus file of one reader (../shared/corpus, or MOCAPTERM_CORPUS),
damages it in one way (flipped bytes, a truncation, a huge or non-finite number, deep
nesting, a header that claims a huge size, a stretch repeated, stray carriage returns),
then reads it with the format plugin itself (``read``, then ``read_info``, not through
``io.load``'s safety net), each read in a forked child limited to 1 GB of address space
(RLIMIT_AS) and 5 seconds of CPU time (the machine is shared, so CPU time rather than the
clock; a child still running after 20 s on the clock is killed). The report counts, per
reader:

- ok: both reads succeeded and agree (frames, joints, markers, channels, names);
- clean: the project's error (a MocaptermError), one line;
- internal: any other exception, or a child killed by a signal;
- time: a read over the time limit;
- memory: a MemoryError (even one a reader turned into its own error), or a peak resident
  size over the memory limit;
- disagree: both reads succeeded but read_info says something the full read does not.

The exit status is 1 when any case was internal, over time, over memory or disagreed;
``--show N`` prints the first N such cases with the mutation that made them.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import select
import shutil
import signal
import sys
import tempfile
import time
import traceback
import warnings
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # before numpy: forked children stay small

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CORPUS = Path(os.environ.get("MOCAPTERM_CORPUS", ROOT.parent / "shared" / "corpus"))
TIME_LIMIT_S = 5.0
MEMORY_LIMIT = 1 << 30
OUTCOMES = ("ok", "clean", "internal", "time", "memory", "disagree")
BAD = ("internal", "time", "memory", "disagree")

# Seed files a reader: small and mid-sized real files (a case's read must be quick), one
# large one each so truncations and flips land in long data blocks too.
SEEDS = {
    "bvh": ["bvh/rest.bvh", "bvh/walk-cycle.bvh", "bvh/t-pose.bvh", "bvh/Swagger2.bvh",
            "bvh/angry_13_000.bvh", "bvh/samba_dancing.bvh", "bvh/Brekel_03_11_2016_15_47_42_body1.bvh"],
    "trc": ["trc/Anto.trc", "trc/pyomeca_markers.trc", "trc/MOTEK__T.trc", "trc/Knee.trc"],
    "c3d": ["c3d/sample01__Eb015pi.c3d", "c3d/sample01__Eb015pr.c3d", "c3d/sample01__Eb015sr.c3d",
            "c3d/sample01__Eb015vr.c3d", "c3d/sample20__phasespace_sample.c3d",
            "c3d/others__MyCube.c3d", "c3d/others__mocap36.c3d", "c3d/sample28__type1.C3D"],
    "ase": ["ase/anim.ASE", "ase/anim2.ASE", "ase/CameraRollAnimWithChildObject.ase",
            "ase/TargetCameraAnim.ase", "ase/RotatingCube.ASE"],
    "asf": ["asfamc/12.asf", "asfamc/backflip.asf"],
    "amc": ["asfamc/backflip.amc"],
    "acl-sjson": ["acl/format_reference.acl.sjson", "acl/90_10.acl.sjson", "acl/81_16.acl.sjson",
                  "acl/102_09.acl.sjson"],
    "mcz": [],          # made at start from a corpus BVH (the corpus holds no .mcz)
}
SUFFIX = {"acl-sjson": ".acl.sjson"}

NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
BAD_NUMBERS = [b"1e300", b"-1e300", b"1e400", b"-1e400", b"nan", b"inf", b"-inf", b"1e-320",
               b"0", b"-5", b"-1", b"99999999999999999999", b"4294967296", b"2147483648",
               b"1000000000", b"65535", b"0.0", b"-0", b"1e", b"0x10", b""]
# A header's claims of sizes and rates: the number after these words.
CLAIMS = re.compile(rb"(?i)(Frames:|Frame Time:|NumFrames|NumMarkers|DataRate|CameraRate|"
                    rb"OrigNumFrames|num_samples\s*=|sample_rate\s*=|version\s*=|CHANNELS|"
                    rb"SCENE_FIRSTFRAME|SCENE_LASTFRAME|SCENE_FRAMESPEED|SCENE_TICKSPERFRAME|"
                    rb"length|dof|:FULLY-SPECIFIED\n:DEGREES\n|^)[ \t]*(-?[\d.eE+-]+)", re.M)


# --- mutations ---------------------------------------------------------------------------

def _flip(raw, rng):
    b = bytearray(raw)
    for _ in range(int(rng.integers(1, 17))):
        at = int(rng.integers(0, len(b)))
        b[at] ^= 1 << int(rng.integers(0, 8)) if rng.random() < 0.5 else int(rng.integers(1, 256))
    return bytes(b)


def _truncate(raw, rng):
    return raw[:int(rng.integers(0, len(raw)))]


def _number(raw, rng):
    spans = [m.span() for m in NUMBER.finditer(raw, 0, min(len(raw), 1 << 20))]
    if not spans:
        return _flip(raw, rng)
    out = raw
    for _ in range(int(rng.integers(1, 4))):
        a, b = spans[int(rng.integers(len(spans)))]
        if b > len(out):
            continue
        out = out[:a] + BAD_NUMBERS[int(rng.integers(len(BAD_NUMBERS)))] + out[b:]
    return out


def _claim(raw, rng):
    spans = [m.span(2) for m in CLAIMS.finditer(raw, 0, min(len(raw), 1 << 16)) if m.group(1)]
    if not spans:
        return _number(raw, rng)
    a, b = spans[int(rng.integers(len(spans)))]
    return raw[:a] + BAD_NUMBERS[int(rng.integers(len(BAD_NUMBERS)))] + raw[b:]


def _nest(raw, rng, reader):
    depth = int(rng.choice([100, 1000, 5000, 40000]))
    at = _line_start(raw, int(rng.integers(0, len(raw))))
    if reader == "bvh" and rng.random() < 0.7:
        j = raw.find(b"JOINT", at)
        at = _line_start(raw, j if j >= 0 else at)
        channels = b"CHANNELS 0" if rng.random() < 0.5 else b"CHANNELS 3 Zrotation Xrotation Yrotation"
        chain = b"".join(b"JOINT n%d\n{\nOFFSET 0 1 0\n%s\n" % (i, channels) for i in range(depth))
        return raw[:at] + chain + b"}\n" * depth + raw[at:]
    if reader == "asf" and rng.random() < 0.7:
        return _asf_chain(raw, depth)
    opener, closer = [(b"{", b"}"), (b"[", b"]"), (b"{ a = ", b"}"), (b"*NODE_TM {", b"}")][int(rng.integers(4))]
    sep = b"\n" if rng.random() < 0.5 else b" "
    return raw[:at] + (opener + sep) * depth + (closer + sep) * (depth if rng.random() < 0.7 else 0) + raw[at:]


def _asf_chain(raw, depth):
    """An ASF whose hierarchy is one chain `depth` bones long."""
    bones = b"".join(b"begin\nid %d\nname c%d\ndirection 0 1 0\nlength 1\naxis 0 0 0 XYZ\n"
                     b"dof rx ry rz\nend\n" % (i, i) for i in range(depth))
    links = b"root c0\n" + b"".join(b"c%d c%d\n" % (i, i + 1) for i in range(depth - 1))
    at = raw.find(b":hierarchy")
    bonedata = raw.find(b":bonedata")
    if at < 0 or bonedata < 0:
        return raw + bones
    head = raw[:bonedata] + b":bonedata\n" + bones
    return head + b":hierarchy\nbegin\n" + links + b"end\n"


def _repeat(raw, rng):
    a = int(rng.integers(0, len(raw)))
    piece = raw[a:a + int(rng.integers(1, 200))]
    times = int(rng.choice([10, 1000, 100000]))
    times = min(times, (8 << 20) // max(1, len(piece)))
    return raw[:a] + piece * times + raw[a:]


def _lines(raw, rng):
    lines = raw.split(b"\n")
    i = int(rng.integers(len(lines)))
    kind = int(rng.integers(5))
    if kind == 0:
        lines.insert(i, lines[i])
    elif kind == 1:
        del lines[i]
    elif kind == 2:                       # a carriage return or form feed at line starts
        c = [b"\r", b"\x0c", b"\x0b", b"\x1c", b"\x85"][int(rng.integers(5))]
        for k in range(i, min(len(lines), i + int(rng.integers(1, 50)))):
            lines[k] = c + lines[k]
    elif kind == 3:
        lines[i] = b""
    else:
        return raw.replace(b"\n", b"\r") if rng.random() < 0.3 else raw.replace(b"\n", b"\r\n")
    return b"\n".join(lines)


def _binary_words(raw, rng):
    """A C3D's header or parameter words set to extremes (sizes, dimensions, counts)."""
    b = bytearray(raw)
    extremes = [0, 1, 2, 255, 0x7FFF, 0x8000, 0xFFFF]
    for _ in range(int(rng.integers(1, 4))):
        if rng.random() < 0.4:
            at = 2 * int(rng.integers(1, 12))
        else:
            start = 512 * max(1, b[0] - 1) if b else 0
            at = start + int(rng.integers(0, 2048))
        if at + 2 <= len(b):
            v = extremes[int(rng.integers(len(extremes)))]
            b[at:at + 2] = (v & 0xFFFF).to_bytes(2, "little")
    return bytes(b)


def _binary_float(raw, rng):
    b = bytearray(raw)
    at = [12, 20][int(rng.integers(2))] if rng.random() < 0.5 else int(rng.integers(0, max(1, len(b) - 4)))
    value = [np.nan, np.inf, -np.inf, 1e38, -1e38, 0.0, 1e-40][int(rng.integers(7))]
    b[at:at + 4] = np.float32(value).tobytes()
    return bytes(b)


def _mcz_split(raw):
    """(preamble fields, header dict, chunk entries, codec data, chunk bytes) of a .mcz,
    or None where it does not parse (see docs/container.md)."""
    import json
    import zlib
    from mocapterm.codecs import container as mcz
    try:
        magic, version, flags, head_len, _ = mcz._PREAMBLE.unpack_from(raw)
        at = mcz._PREAMBLE.size
        header = json.loads(zlib.decompress(raw[at:at + head_len]))
        at += head_len
        n = int(header["n_chunks"])
        entries = [list(mcz._ENTRY.unpack_from(raw, at + i * mcz._ENTRY.size)) for i in range(n)]
        at += n * mcz._ENTRY.size + 4
        codec_data = raw[at:at + int(header["codec_data"]["size"])]
        chunks = [raw[e[0]:e[0] + e[1]] for e in entries]
    except Exception:  # noqa: BLE001 - not a well-formed seed: mutate it as bytes
        return None
    return (magic, version, flags), header, entries, codec_data, chunks


def _mcz_join(pre, header, entries, codec_data, chunks) -> bytes:
    """A .mcz from its parts with every checksum and offset made right again."""
    import json
    import struct
    import zlib
    from mocapterm.codecs import container as mcz
    if isinstance(header, dict) and isinstance(header.get("codec_data"), dict):
        header["codec_data"]["crc32"] = mcz._crc(codec_data)
    text = header if isinstance(header, bytes) else json.dumps(header).encode()
    head = zlib.compress(text)
    at = mcz._PREAMBLE.size + len(head) + len(entries) * mcz._ENTRY.size + 4 + len(codec_data)
    table = b""
    for e, chunk in zip(entries, chunks):
        table += mcz._ENTRY.pack(at, len(chunk), e[2], e[3], mcz._crc(chunk))
        at += len(chunk)
    return (mcz._PREAMBLE.pack(*pre, len(head), mcz._crc(head)) + head + table +
            struct.pack("<I", mcz._crc(table)) + codec_data + b"".join(chunks))


def _mcz_structured(raw, rng):
    """A .mcz damaged inside its checksums: a header value, the codec data or a chunk
    changed, then every checksum and offset fixed (so the decoders see the damage)."""
    parts = _mcz_split(raw)
    if parts is None:
        return _flip(raw, rng)
    pre, header, entries, codec_data, chunks = parts
    kind = int(rng.integers(4))
    if kind == 0:                                    # a header value replaced
        keys = [k for k in header if k != "codec_data"]
        key = keys[int(rng.integers(len(keys)))]
        value = [None, -1, 0, 10 ** 12, 1e300, "x", [], {}, [[0] * 3] * 2, True][int(rng.integers(10))]
        if isinstance(header[key], dict) and header[key] and rng.random() < 0.7:
            sub = list(header[key])[int(rng.integers(len(header[key])))]
            header[key][sub] = value
        else:
            header[key] = value
    elif kind == 1:                                  # the header nested deeply
        header = b'{"a":' * 50000 + b"1" + b"}" * 50000
    elif kind == 2 and codec_data:
        codec_data = _flip(codec_data, rng)
    elif chunks:
        i = int(rng.integers(len(chunks)))
        chunks[i] = (_flip if rng.random() < 0.7 else _truncate)(chunks[i], rng)
    return _mcz_join(pre, header, entries, codec_data, chunks)


TEXT_MUTATIONS = ["flip", "truncate", "number", "claim", "nest", "repeat", "lines"]
BINARY_MUTATIONS = ["flip", "truncate", "words", "float", "repeat", "words"]


def mutate(raw: bytes, reader: str, rng: np.random.Generator) -> tuple[str, bytes]:
    """(the mutation's name, the damaged bytes)."""
    binary = reader in ("c3d", "mcz")
    kinds = BINARY_MUTATIONS if binary else TEXT_MUTATIONS
    if reader == "mcz":
        kinds = kinds + ["structured"] * 4          # most damage inside the checksums
    kind = kinds[int(rng.integers(len(kinds)))]
    if not raw:
        return kind, raw
    fn = {"flip": _flip, "truncate": _truncate, "number": _number, "claim": _claim,
          "repeat": _repeat, "lines": _lines, "words": _binary_words, "float": _binary_float,
          "structured": _mcz_structured}.get(kind)
    return kind, (fn(raw, rng) if fn else _nest(raw, rng, reader))


def _line_start(raw: bytes, at: int) -> int:
    return raw.rfind(b"\n", 0, at) + 1


# --- running a case ----------------------------------------------------------------------

@dataclass
class Result:
    reader: str
    seed_file: str
    mutation: str
    outcome: str
    detail: str = ""
    seconds: float = 0.0
    peak_mb: float = 0.0


def _caused_by_memory(exc: BaseException) -> bool:
    while exc is not None:
        if isinstance(exc, MemoryError):
            return True
        exc = exc.__cause__ or exc.__context__
    return False


def _where(exc: BaseException) -> str:
    frames = [f for f in traceback.extract_tb(exc.__traceback__) if "mocapterm" in f.filename]
    f = frames[-1] if frames else None
    return f" at {Path(f.filename).name}:{f.lineno}" if f else ""


def _attempt(fn):
    """(outcome, detail, value) of one call."""
    from mocapterm.errors import MocaptermError
    try:
        return "ok", "", fn()
    except BaseException as exc:     # noqa: BLE001 - classifying is the point
        if _caused_by_memory(exc):
            return "memory", f"{type(exc).__name__}: {str(exc)[:200]}{_where(exc)}", None
        if isinstance(exc, MocaptermError):
            text = str(exc)
            return ("clean" if "\n" not in text else "internal"), text[:300], None
        return "internal", f"{type(exc).__name__}: {str(exc)[:200]}{_where(exc)}", None


_SUMMARY = ("kind", "frames", "fps", "joints", "joint_names", "channels", "markers", "marker_names")


def _disagreement(full: dict, info: dict, warned: bool) -> str:
    for key in _SUMMARY:
        a, b = full.get(key), info.get(key)
        if key == "frames" and (warned or a == b):
            continue                 # a full read that warned may count frames otherwise
        if key == "fps" and a and b and np.isclose(a, b, rtol=1e-9):
            continue
        if a != b:
            return f"read_info {key} {str(b)[:60]}, a full read {str(a)[:60]}"
    return ""


def _call(reader: str, path: Path, which: str) -> dict:
    """One read in this process: outcome, detail, and what it found (ClipInfo fields)."""
    from mocapterm.errors import MocaptermWarning
    from mocapterm.info import ClipInfo
    from mocapterm.io import format_named
    fmt = format_named(reader)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if which == "read":
            outcome, detail, found = _attempt(lambda: ClipInfo.of(fmt.read(path), reader, path))
        else:
            outcome, detail, found = _attempt(lambda: fmt.read_info(path))
    summary = {k: getattr(found, k) for k in _SUMMARY} if found is not None else {}
    return {"outcome": outcome, "detail": detail, "summary": summary,
            "warned": any(issubclass(w.category, MocaptermWarning) for w in caught)}


def _address_space() -> int:
    """This process's address space in bytes (what RLIMIT_AS counts)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[0]) * resource.getpagesize()


def _resident() -> int:
    """This process's resident memory in bytes."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize()


def _child(reader: str, path: Path, which: str, wfd: int) -> None:
    # A case may take MEMORY_LIMIT beyond what the forked process already holds: forked
    # from a large process (a test runner with the whole suite imported) it holds a lot.
    limit = _address_space() + MEMORY_LIMIT
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    cpu = int(TIME_LIMIT_S) + 2          # the kernel stops a reader that spins past it
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu))
    try:
        result = _call(reader, path, which)
    except BaseException as exc:  # noqa: BLE001
        result = {"outcome": "memory" if _caused_by_memory(exc) else "internal",
                  "detail": repr(exc)[:300], "summary": {}, "warned": False}
    os.write(wfd, json.dumps(result, default=str).encode())
    os._exit(0)


def run_call(reader: str, path: Path, which: str, time_limit: float = TIME_LIMIT_S) -> dict:
    """One read ("read" or "read_info") of `path` in a forked child, with its outcome,
    CPU seconds and peak resident MB beyond what the child inherited. The limit is on CPU time (the machine is shared: a
    busy neighbour must not make a case "slow"); a child still running after four times
    the limit on the clock (blocked, not computing) is killed and over time too."""
    rfd, wfd = os.pipe()
    inherited_mb = _resident() / 2**20       # the child starts with these pages
    pid = os.fork()
    if pid == 0:
        os.close(rfd)
        try:
            _child(reader, path, which, wfd)
        finally:
            os._exit(3)
    os.close(wfd)
    payload, deadline = [], time.monotonic() + 4 * time_limit
    while True:
        ready, _, _ = select.select([rfd], [], [], max(0.0, deadline - time.monotonic()))
        chunk = os.read(rfd, 65536) if ready else None
        if not chunk:
            break
        payload.append(chunk)
    if chunk is None:
        os.kill(pid, signal.SIGKILL)
    _, status, usage = os.wait4(pid, 0)
    os.close(rfd)
    seconds = usage.ru_utime + usage.ru_stime
    peak_mb = max(0.0, usage.ru_maxrss / 1024 - inherited_mb)     # what the case itself took
    if chunk is None or seconds > time_limit or (os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGXCPU):
        result = {"outcome": "time", "detail": f"{seconds:.1f} s of CPU", "summary": {}, "warned": False}
    elif not payload:
        sig = os.WTERMSIG(status) if os.WIFSIGNALED(status) else None
        result = {"outcome": "internal", "detail": f"the child died (signal {sig}, status {status})",
                  "summary": {}, "warned": False}
    else:
        result = json.loads(b"".join(payload))
    if peak_mb * (1 << 20) > MEMORY_LIMIT and result["outcome"] != "memory":
        result["outcome"], result["detail"] = "memory", f"peak resident {peak_mb:.0f} MB; {result['detail']}"
    result["seconds"], result["peak_mb"] = seconds, peak_mb
    return result


_RANK = {o: k for k, o in enumerate(("ok", "clean", "disagree", "time", "memory", "internal"))}


def run_case(reader: str, path: Path, time_limit: float = TIME_LIMIT_S) -> tuple[str, str, float, float]:
    """(outcome, detail, CPU seconds of the slower read, peak MB) of both reads of `path`."""
    full, info = (run_call(reader, path, which, time_limit) for which in ("read", "read_info"))
    seconds, peak = max(full["seconds"], info["seconds"]), max(full["peak_mb"], info["peak_mb"])
    if full["outcome"] == info["outcome"] == "ok":
        differ = _disagreement(full["summary"], info["summary"], full["warned"])
        return ("disagree", differ, seconds, peak) if differ else ("ok", "", seconds, peak)
    worst = max((full, "read"), (info, "read_info"), key=lambda r: _RANK[r[0]["outcome"]])
    return worst[0]["outcome"], f"{worst[1]}: {worst[0]['detail']}", seconds, peak


# --- the run -----------------------------------------------------------------------------

@dataclass
class Report:
    counts: dict = field(default_factory=dict)         # reader -> {outcome: n}
    bad: list = field(default_factory=list)            # Results of the BAD outcomes
    slowest: list = field(default_factory=list)        # (seconds, Result)
    peak_mb: float = 0.0

    def add(self, r: Result) -> None:
        row = self.counts.setdefault(r.reader, dict.fromkeys(OUTCOMES, 0))
        row[r.outcome] += 1
        if r.outcome in BAD:
            self.bad.append(r)
        self.slowest = sorted(self.slowest + [(r.seconds, r)], key=lambda sr: -sr[0])[:5]
        self.peak_mb = max(self.peak_mb, r.peak_mb)

    def total(self, outcome: str) -> int:
        return sum(row[outcome] for row in self.counts.values())

    def table(self) -> str:
        lines = [f"{'reader':<10}" + "".join(f"{o:>10}" for o in OUTCOMES)]
        for reader in sorted(self.counts):
            lines.append(f"{reader:<10}" + "".join(f"{self.counts[reader][o]:>10}" for o in OUTCOMES))
        lines.append(f"{'all':<10}" + "".join(f"{self.total(o):>10}" for o in OUTCOMES))
        return "\n".join(lines)


def seed_files(corpus: Path, work: Path, readers=None) -> dict:
    """reader -> [(name, bytes, extra files to put beside a case {suffix: bytes})]."""
    out = {}
    for reader, rels in SEEDS.items():
        if readers and reader not in readers:
            continue
        entries = []
        for rel in rels:
            path = corpus / rel
            if not path.is_file():
                continue
            extra = {}
            if reader == "amc":
                extra[".asf"] = path.with_suffix(".asf").read_bytes()
            entries.append((path.name, path.read_bytes(), extra))
        if reader == "mcz":
            entries += _mcz_seeds(corpus, work)
        if reader == "c3d":
            entries += _rotation_seeds(corpus, work)
        if entries:
            out[reader] = entries
    return out


def _mcz_seeds(corpus: Path, work: Path) -> list:
    from mocapterm import io
    src = corpus / "bvh" / "walk-cycle.bvh"
    if not src.is_file():
        return []
    out = []
    for codec in ("lossless", "vbr"):
        target = work / f"seed-{codec}.mcz"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                io.save(io.load(src), target, "mcz", codec=codec)
            except Exception:  # noqa: BLE001 - a codec plugin missing: no such seed
                continue
        out.append((f"walk-cycle.{codec}.mcz", target.read_bytes(), {}))
    return out


def _rotation_seeds(corpus: Path, work: Path) -> list:
    """A C3D of segment rotations and no points (as markerless systems write), made with
    ezc3d from the world poses of a corpus BVH (the corpus holds none)."""
    try:
        import ezc3d
    except ImportError:
        return []
    from mocapterm import io
    from mocapterm.core import quat
    src = corpus / "bvh" / "walk-cycle.bvh"
    if not src.is_file():
        return []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        motion = io.load(src)
    pos, rot = motion.world()
    m = np.zeros((4, 4) + pos.shape[1::-1])
    m[:3, :3] = quat.to_matrix(rot).transpose(2, 3, 1, 0)
    m[:3, 3], m[3, 3] = pos.transpose(2, 1, 0), 1.0
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [float(motion.fps)]
    c["data"]["points"] = np.zeros((4, 0, pos.shape[0]))
    c["data"]["rotations"] = m
    c.add_parameter("ROTATION", "LABELS", [f"{n}_4X4" for n in motion.skeleton.names])
    c.add_parameter("ROTATION", "RATE", [float(motion.fps)])
    target = work / "seed-rotations.c3d"
    c.write(str(target))
    return [("walk-cycle.rotations.c3d", target.read_bytes(), {})]


def run(cases: int, seed: int, corpus: Path = DEFAULT_CORPUS, readers=None, progress=None,
        time_limit: float = TIME_LIMIT_S) -> Report:
    """Run `cases` mutations spread evenly over the readers (deterministic for a seed)."""
    import mocapterm.formats.c3d as c3d_format
    from mocapterm.io import formats
    list(formats())                 # load the plugins before forking: each child reuses them
    c3d_format._c3d()
    rng = np.random.default_rng(seed)
    report = Report()
    work = Path(tempfile.mkdtemp(prefix="mocapterm-fuzz-"))
    try:
        seeds = seed_files(corpus, work, readers)
        names = sorted(seeds)
        for k in range(cases):
            reader = names[k % len(names)]
            name, raw, extra = seeds[reader][int(rng.integers(len(seeds[reader])))]
            kind, blob = mutate(raw, reader, rng)
            case = work / f"case{SUFFIX.get(reader, Path(name).suffix.lower())}"
            case.write_bytes(blob)
            for suffix, data in extra.items():
                case.with_suffix(suffix).write_bytes(data)
            outcome, detail, seconds, peak = run_case(reader, case, time_limit)
            report.add(Result(reader, name, f"{kind} #{k}", outcome, detail, seconds, peak))
            if outcome in BAD and progress:
                keep = work.parent / f"mocapterm-fuzz-{reader}-{k}{case.suffix}"
                shutil.copyfile(case, keep)
                progress(f"case {k} {reader} {name} {kind}: {outcome}: {detail} (kept as {keep})")
            if progress and (k + 1) % 500 == 0:
                progress(f"{k + 1} cases\n{report.table()}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--corpus", type=Path, default=DEFAULT_CORPUS)
    ap.add_argument("--reader", action="append", help="only this reader (repeatable)")
    ap.add_argument("--show", type=int, default=20, help="bad cases to print")
    args = ap.parse_args(argv)
    if not args.corpus.is_dir():
        print(f"the corpus is missing: expected it at {args.corpus}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    report = run(args.cases, args.seed, args.corpus, args.reader,
                 progress=lambda msg: print(msg, flush=True))
    print(f"\n{args.cases} cases, seed {args.seed}, {time.perf_counter() - t0:.0f} s; limits "
          f"{TIME_LIMIT_S:g} s and {MEMORY_LIMIT >> 20} MB a case; largest peak resident "
          f"{report.peak_mb:.0f} MB")
    print(report.table())
    print("slowest: " + ", ".join(f"{r.reader} {r.mutation} {s:.2f} s" for s, r in report.slowest))
    for r in report.bad[:args.show]:
        print(f"{r.outcome}: {r.reader} {r.seed_file} {r.mutation}: {r.detail}")
    return 1 if any(report.total(o) for o in BAD) else 0


if __name__ == "__main__":
    sys.exit(main())
