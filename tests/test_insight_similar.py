"""Similar clips and near-duplicate takes on corpus clips and derived copies (trimmed,
resampled, noisy, converted, the other skeleton), the way docs/qa.md promises."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from click.testing import CliRunner

from mocapterm.cli import cli
from mocapterm.library import descriptors as D
from mocapterm.library.jointmap import BUILTIN_MAPS
from mocapterm.library.similar import Index, duplicate_pairs, groups, query_phases

from .insight_support import OTHER_SKELETON, SOURCES, derived, load


@pytest.fixture(scope="module")
def sources(corpus):
    out = {}
    for rel in SOURCES:
        body = D.body_points(load(rel), BUILTIN_MAPS)
        assert body is not None, f"no joint map names the joints of {rel}"
        out[rel] = body
    return out


def _row(name, body):
    d = D.describe(body)
    return (name, body.source_fps, int(body.to_source_frame(body.n_frames - 1)) + 1, d.frames30, d.windows.tobytes())


@pytest.fixture(scope="module")
def copies(sources, tmp_path_factory):
    folder = tmp_path_factory.mktemp("derived")
    out = []
    for rel in SOURCES:
        for kind, clip, start30 in derived(rel, load(rel), folder):
            out.append((rel, kind, D.body_points(clip, BUILTIN_MAPS), start30))
    return out


def test_similar_finds_the_source_first_with_its_start(sources, copies):
    index = Index([_row(rel, body) for rel, body in sources.items()])
    good, misses = 0, []
    for rel, kind, body, start30 in copies:
        phases, shift, length30 = query_phases(body)
        # The other skeleton's file is catalogued too: leave it out, as `similar` leaves
        # out the query itself.
        exclude = index.paths.index(OTHER_SKELETON[rel]) if kind == "other skeleton" else None
        best = index.search(phases, shift, length30, 3, exclude)[0]
        got30 = best.start * 30.0 / sources[rel].source_fps
        if best.path == rel and abs(got30 - start30) <= 3:
            good += 1
        else:
            misses.append((rel, kind, best.path, got30, start30))
    assert good >= 0.95 * len(copies), misses
    assert len(copies) >= 80


def test_duplicates_recall_and_precision(sources, copies):
    """Every source and its copies form one group (05_20 on two skeletons one group, the
    corpus' own copy of 131_01 in metres with it); nothing else is grouped: not the two
    partners of a salsa take, nor different walks."""
    bodies = dict(sources)
    truth = {rel: rel for rel in sources}
    for k, (rel, kind, body, _) in enumerate(copies):
        bodies[f"{rel}#{kind}"] = body
        truth[f"{rel}#{kind}"] = rel
    bodies["bvh/scaled_131_01.bvh"] = D.body_points(load("bvh/scaled_131_01.bvh"), BUILTIN_MAPS)
    truth["bvh/scaled_131_01.bvh"] = "bvh/131_01.bvh"
    for k, v in truth.items():
        if v == "bvh/05_20-mb.bvh":
            truth[k] = "bvh/05_20-daz.bvh"
    index = Index([_row(name, body) for name, body in bodies.items()])
    exact = lambda c: D.frame_features(bodies[index.paths[c]]) * np.float32(D.SCALE)   # noqa: E731
    found = groups(index, duplicate_pairs(index, exact))
    together = {frozenset((a, b)) for g in found for a in g["files"] for b in g["files"] if a < b}
    names = index.paths
    should = {frozenset((a, b)) for a in names for b in names if a < b and truth[a] == truth[b]}
    hits = together & should
    assert len(hits) >= 0.95 * len(should), sorted(map(sorted, should - together))[:10]
    assert len(hits) >= 0.95 * len(together), sorted(map(sorted, together - should))[:10]
    assert not any({"bvh/60_01_scaled.bvh", "bvh/61_01_scaled.bvh"} <= set(g["files"]) for g in found)


def _archive(tmp_path, corpus, rels):
    root = tmp_path / "archive"
    for rel in rels:
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(corpus / rel, root / rel)
    return root


def _run(*args):
    result = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return result.output


def test_similar_json_contract_across_formats(tmp_path, corpus):
    """`similar --json`: a list of {"file", "start", "end", "score"}, best first; the query
    (an .mcz decoded take, outside the archive) finds its source in a scanned catalogue."""
    from mocapterm import io
    root = _archive(tmp_path, corpus, ["bvh/05_20-daz.bvh", "bvh/bandai_walk_happy_001.bvh",
                                       "bvh/Boxing_Toes.bvh", "acl/27_06.acl.sjson"])
    _run("scan", root, "--validate", "--json")
    query = tmp_path / "query.mcz"
    take = load("bvh/Boxing_Toes.bvh")
    io.save(take.slice(300, 1500), query)
    out = json.loads(_run("similar", query, "--catalog", root / ".mocapterm" / "catalog.sqlite",
                          "--json", "--limit", "3"))
    assert [set(m) for m in out] == [{"file", "start", "end", "score"}] * len(out)
    assert out[0]["file"].endswith("Boxing_Toes.bvh") and abs(out[0]["start"] - 300) <= 10
    assert [m["score"] for m in out] == sorted((m["score"] for m in out), reverse=True)


def test_similar_frames_option_and_errors(tmp_path, corpus):
    root = _archive(tmp_path, corpus, ["bvh/05_20-daz.bvh", "bvh/05_20-mb.bvh", "bvh/Boxing_Toes.bvh"])
    _run("scan", root, "--validate")
    cat = root / ".mocapterm" / "catalog.sqlite"
    out = json.loads(_run("similar", root / "bvh/05_20-daz.bvh", "--frames", "240:720", "--catalog", cat, "--json"))
    assert out[0]["file"].endswith("05_20-daz.bvh") and abs(out[0]["start"] - 240) <= 12
    # the same stretch of the take on the other skeleton: within 3 frames at 30 Hz
    assert out[1]["file"].endswith("05_20-mb.bvh") and abs(out[1]["start"] - 240) <= 12
    whole = json.loads(_run("similar", root / "bvh/05_20-daz.bvh", "--catalog", cat, "--json"))
    assert whole[0]["file"].endswith("05_20-mb.bvh")      # itself left out: the other skeleton first
    bad = CliRunner().invoke(cli, ["similar", str(root / "bvh/05_20-daz.bvh"), "--frames", "9:3",
                                   "--catalog", str(cat)])
    assert bad.exit_code != 0 and "--frames 9:3" in bad.output and "Traceback" not in bad.output
    camera = CliRunner().invoke(cli, ["similar", str(corpus / "ase/CameraRollAnim.ase"), "--catalog", str(cat)])
    assert camera.exit_code != 0 and "no joint map names its joints" in camera.output
    assert "Traceback" not in camera.output


def test_duplicates_json_contract(tmp_path, corpus):
    """`duplicates --json`: groups {"files", "score", "pairs"}; a catalogue scanned without
    --validate gets its descriptors on the way."""
    root = _archive(tmp_path, corpus, ["bvh/05_20-daz.bvh", "bvh/05_20-mb.bvh", "bvh/131_01.bvh",
                                       "bvh/scaled_131_01.bvh", "bvh/60_01_scaled.bvh",
                                       "bvh/61_01_scaled.bvh"])
    _run("scan", root)
    out = json.loads(_run("duplicates", "--catalog", root / ".mocapterm" / "catalog.sqlite", "--json"))
    files = sorted(sorted(p.rsplit("/", 1)[1] for p in g["files"]) for g in out)
    assert files == [["05_20-daz.bvh", "05_20-mb.bvh"], ["131_01.bvh", "scaled_131_01.bvh"]]
    for g in out:
        assert set(g) == {"files", "score", "pairs"} and 0 < g["score"] <= 1
        for p in g["pairs"]:
            assert set(p) == {"a", "b", "score", "a_frames", "b_frames"}


def test_descriptors_have_no_loop_over_frames(corpus):
    from .complexity import assert_flat
    clip = load("bvh/01_01.bvh")
    describe = lambda m: D.describe(D.body_points(m, BUILTIN_MAPS))   # noqa: E731
    assert_flat(lambda n: clip.slice(0, n), describe, small=300, large=2700, slack=20)
