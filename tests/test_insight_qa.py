"""Capture QA: defects injected into clean corpus clips are flagged on the right frames and
joints; the untouched corpus raises exactly the flags docs/qa.md explains; `mocapterm qa`."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from mocapterm.cli import cli
from mocapterm.core import quat
from mocapterm.library import descriptors as D
from mocapterm.library import qa
from mocapterm.library.jointmap import BUILTIN_MAPS, best_map

from .insight_support import load

CLEAN = ("bvh/01_01.bvh", "bvh/61_01_scaled.bvh", "bvh/94_01.bvh",
         "bvh/samba_dancing.bvh", "bvh/bandai_kick_normal_001.bvh", "bvh/bandai_walk_happy_001.bvh",
         "asfamc/zombie.amc", "acl/27_06.acl.sjson", "acl/13_07.acl.sjson", "bvh/Swagger.bvh")
CLEAN_MARKERS = ("trc/MOTEK__ballet_reduced.trc", "trc/MOTEK__T.trc", "c3d/sample13__Dance.c3d",
                 "c3d/sample13__golfswing.c3d", "trc/Anto.trc")
LIMB_POINTS = ("lelbow", "relbow", "lknee", "rknee", "lshoulder", "rshoulder", "lhip", "rhip")


def _check(data):
    return qa.check(data, D.body_points(data, BUILTIN_MAPS))


def _flagged(report, kind, target, start, end, slack: int = 1) -> bool:
    """A flag of ``kind`` on ``target`` (None: any) covering [start, end) within ``slack``."""
    return any(f.kind == kind and (target is None or f.target == target)
               and f.start <= start + slack and f.end >= end - slack and f.start < end and f.end > start
               for f in report.flags)


def _limb_joints(motion) -> list[int]:
    _, found = best_map(BUILTIN_MAPS, motion.skeleton.names, "skeleton")
    return [found[p][0] for p in LIMB_POINTS if p in found]


def _frames(motion, rng, length: int) -> int:
    """A frame in the middle 60% of the clip (clear of a T-pose at either end)."""
    n = motion.n_frames
    return int(rng.integers(int(0.2 * n), int(0.8 * n) - length))


def _rotate(q, degrees, rng):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    half = np.radians(degrees) / 2
    return quat.mul(q, np.concatenate([[np.cos(half)], np.sin(half) * axis]))


def _inject_motion(motion, kind, rng):
    """A copy with one defect, and (joint name or None, start, end) where it is."""
    m = motion.copy()
    names = m.skeleton.names
    j = int(rng.choice(_limb_joints(m)))
    if kind == "pop":
        length = int(rng.integers(1, 4))
        t = _frames(m, rng, length)
        m.rotations[t:t + length, j] = _rotate(m.rotations[t:t + length, j], 35.0 if m.fps >= 60 else 60.0, rng)
        return m, (names[j], t, t + length)
    if kind == "frozen":
        length = int(round(1.0 * m.fps))
        t = _frames(m, rng, length)
        m.rotations[t:t + length, j] = m.rotations[t, j]
        return m, (names[j], t + 1, t + length)
    if kind == "nan":
        length = int(rng.integers(1, 6))
        t = _frames(m, rng, length)
        m.rotations[t:t + length] = np.nan
        return m, (None, t, t + length)
    if kind == "teleport":
        t = _frames(m, rng, 1)
        height = D.body_points(m, BUILTIN_MAPS).stature
        m.translations[t:, 0, [0, 2]] += 0.7 * height
        return m, (names[0], t, t + 1)
    raise ValueError(kind)


def _inject_markers(markers, kind, rng):
    m = markers.copy()
    k = int(rng.integers(0, m.n_markers))
    if kind == "gap":
        length = int(rng.integers(3, max(4, m.n_frames // 5)))
        t = int(rng.integers(1, m.n_frames - length - 1))
        m.positions[t:t + length, k] = np.nan
        return m, (m.names[k], t, t + length)
    if kind == "pop":
        t = int(rng.integers(2, m.n_frames - 3))
        height = m.height()
        m.positions[t, k] += 0.15 * height * np.array([1.0, 0.0, 0.0])
        return m, (m.names[k], t, t + 1)
    raise ValueError(kind)


@pytest.mark.parametrize("kind", ["pop", "frozen", "nan", "teleport"])
def test_injected_skeleton_defects_are_flagged(corpus, kind):
    rng = np.random.default_rng(15)
    hits, misses, total = 0, [], 0
    for rel in CLEAN:
        clean = load(rel)
        before = _check(clean)
        for _ in range(4):
            damaged, (target, start, end) = _inject_motion(clean, kind, rng)
            total += 1
            if _flagged(_check(damaged), kind, target if kind != "nan" else None, start, end):
                hits += 1
            else:
                misses.append((rel, target, start, end, [f.to_json() for f in _check(damaged).flags
                                                         if f.kind == kind][:3]))
        assert not [f for f in before.flags if f.kind == kind and kind != "tpose"], rel
    assert hits >= 0.95 * total, misses


@pytest.mark.parametrize("kind", ["gap", "pop"])
def test_injected_marker_defects_are_flagged(corpus, kind):
    rng = np.random.default_rng(15)
    hits, misses, total = 0, [], 0
    for rel in CLEAN_MARKERS:
        clean = load(rel)
        if kind == "gap":     # a marker without gaps of its own, so its longest gap is the one made
            clean.positions[:] = np.where(np.isnan(clean.positions), 0.0, clean.positions)
        for _ in range(6):
            damaged, (target, start, end) = _inject_markers(clean, kind, rng)
            total += 1
            report = _check(damaged)
            ok = _flagged(report, kind, target, start, end, slack=0 if kind == "gap" else 1)
            if ok and kind == "gap":
                flag = next(f for f in report.flags if f.kind == "gap" and f.target == target)
                ok = flag.detail["longest"] == end - start and \
                    abs(flag.detail["share"] - (end - start) / damaged.n_frames) < 1e-3
            hits += ok
            if not ok:
                misses.append((rel, target, start, end))
    assert hits >= 0.95 * total, misses


# What the untouched corpus raises, file by file (gaps aside: every marker with missing
# samples is listed). docs/qa.md says why each one is true.
EXPECTED = {
    "acl/09_02.acl.sjson": {"tpose"}, "acl/09_02_with_scale.acl.sjson": {"tpose"},
    "acl/102_09.acl.sjson": {"tpose"}, "acl/104_30.acl.sjson": {"tpose"},
    "acl/13_07.acl.sjson": {"tpose"}, "acl/27_06.acl.sjson": {"tpose"}, "acl/81_16.acl.sjson": {"tpose"},
    "ase/MotionCaptureROM.ase": {"pop", "frozen", "skate"},
    "asfamc/backflip.amc": {"pop"},
    "bvh/01_01.bvh": {"tpose"}, "bvh/01_03.bvh": {"pop", "tpose"},
    "bvh/05_20-daz.bvh": {"pop", "tpose"}, "bvh/05_20-mb.bvh": {"pop", "tpose"},
    "bvh/60_01_scaled.bvh": {"pop"}, "bvh/Boxing_Toes.bvh": {"pop"},
    "bvh/131_01.bvh": {"frozen"},
    "c3d/sample01__Eb015pi.c3d": {"pop"}, "c3d/sample01__Eb015pr.c3d": {"pop"},
    "c3d/sample01__Eb015sr.c3d": {"pop"}, "c3d/sample01__Eb015vr.c3d": {"pop"},
    "c3d/sample28__type1.C3D": {"pop"}, "trc/Gait.trc": {"pop"},
}


def test_the_untouched_corpus_raises_what_docs_qa_explains(corpus):
    from mocapterm import io
    found = {}
    for path in io.iter_motion_files([corpus]):
        try:
            data = load(str(path.relative_to(corpus)))
        except Exception:      # the corpus' broken files: the readers' tests cover them
            continue
        kinds = set(_check(data).kinds) - {"gap"}
        if kinds:
            found[str(path.relative_to(corpus))] = kinds
    assert found == EXPECTED


def test_qa_json_contract(corpus):
    """`qa --json`: a list of {"file", "flags": [{"kind", "joint" or "marker", "start",
    "end", "detail"}]}, one entry a file."""
    result = CliRunner().invoke(cli, ["qa", str(corpus / "bvh/05_20-mb.bvh"),
                                      str(corpus / "c3d/sample01__Eb015pr.c3d"), "--json"])
    assert result.exit_code == 0, result.output
    out = json.loads(result.output)
    assert [o["file"].rsplit("/", 1)[1] for o in out] == ["05_20-mb.bvh", "sample01__Eb015pr.c3d"]
    for entry in out:
        assert set(entry) == {"file", "flags"}
        for f in entry["flags"]:
            assert set(f) in ({"kind", "joint", "start", "end", "detail"}, {"kind", "marker", "start", "end", "detail"})
            assert f["kind"] in qa.KINDS and 0 <= f["start"] < f["end"]
    kinds = {f["kind"] for f in out[1]["flags"]}
    assert {"gap", "pop"} <= kinds
    tpose = [f for f in out[0]["flags"] if f["kind"] == "tpose"]
    assert tpose and tpose[0]["start"] == 0


def test_qa_of_an_unreadable_file_fails_in_one_line(corpus):
    result = CliRunner().invoke(cli, ["qa", str(corpus / "trc/Truncated.trc")])
    assert result.exit_code == 1 and "Truncated.trc" in result.output and "Traceback" not in result.output


def test_checks_have_no_loop_over_frames(corpus):
    from .complexity import assert_flat
    clip = load("bvh/01_01.bvh")
    # Calls grow a little with the joints that have a still moment somewhere (the checks
    # look at each such joint's runs once): a loop over 2,400 more frames would add thousands.
    assert_flat(lambda n: clip.slice(0, n), _check, small=300, large=2700, slack=300)


def test_degenerate_clips_do_not_break_the_analysis(corpus):
    """Empty, one-frame, all-missing, frozen-still and absurdly large clips: results, not
    exceptions or numpy warnings."""
    import warnings

    from mocapterm.core.markers import Markers
    from mocapterm.library.insight import analyse
    take, markers = load("bvh/05_20-mb.bvh"), load("trc/MOTEK__ballet_reduced.trc")
    cases = [take.slice(0, n) for n in (0, 1, 2, 16)] + [markers.slice(0, n) for n in (0, 1, 16)]
    nan_take = take.slice(0, 200).copy()
    nan_take.rotations[:] = np.nan
    still = take.slice(0, 200).copy()
    still.rotations[:], still.translations[:] = still.rotations[0], still.translations[0]
    huge = take.slice(0, 100).copy()
    huge.translations[:, 0] *= 1e9
    gone = markers.copy()
    gone.positions[:] = np.nan
    cases += [nan_take, still, huge, gone, Markers(["a"], 100.0, np.zeros((50, 1, 3)))]
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        rows = [analyse(c) for c in cases]
    assert all(set(json.loads(r["qa"])[0]) >= {"kind", "start", "end"} for r in rows if r["qa"] != "[]")
    assert rows[7]["qa_kinds"].split()[0] == "nan" and rows[7]["descriptor"] == ""
    assert "teleport" in rows[9]["qa_kinds"] and "gap" in rows[10]["qa_kinds"]
