"""Motion graphs: build, prune to the largest SCC, store as JSON, walk; bad files."""

from __future__ import annotations

import json
import random
import time

import pytest

import mocapterm
from mocapterm.errors import FormatError, MocaptermError
from mocapterm.synthesis import SynthesisError
from mocapterm.synthesis import graph as G

from .conftest import corpus_files

BANDAI = corpus_files("bvh", "bandai_*.bvh")


@pytest.fixture(scope="module")
def built(corpus, tmp_path_factory):
    clips = [mocapterm.load(p) for p in BANDAI]
    g = G.build_graph(clips, [str(p) for p in BANDAI], threshold_cm=30.0)
    path = tmp_path_factory.mktemp("graph") / "bandai.graph.json"
    g.save(path)
    return g, path, clips


def brute_scc(n, edges):
    reach = [{i} for i in range(n)]
    changed = True
    while changed:
        changed = False
        for s, d in edges:
            new = reach[d] - reach[s]
            if new:
                reach[s] |= new
                changed = True
    best = set()
    for i in range(n):
        comp = {j for j in range(n) if j in reach[i] and i in reach[j]}
        best = max(best, comp, key=len)
    return best


def test_largest_scc_matches_brute_force():
    rng = random.Random(4)
    for _ in range(200):
        n = rng.randint(1, 25)
        edges = [(rng.randrange(n), rng.randrange(n)) for _ in range(rng.randint(0, 50))]
        assert len(G.largest_scc(n, edges)) == len(brute_scc(n, edges))


@pytest.mark.corpus
def test_the_graph_is_strongly_connected_and_consistent(built):
    g, _, clips = built
    assert len(g.nodes) >= 4 and any(e.transition for e in g.edges)
    assert G.largest_scc(len(g.nodes), [(e.src, e.dst) for e in g.edges]) == set(range(len(g.nodes)))
    for e in g.edges:
        a, b = g.nodes[e.src], g.nodes[e.dst]
        if e.transition is None:
            assert a.clip == b.clip and a.end == b.start
        else:
            t = e.transition
            assert t.frame_a == a.end and t.frame_b + t.window == b.start and t.cost <= 30.0
    window = next(e.transition.window for e in g.edges if e.transition)
    assert all(n.end - n.start >= window for n in g.nodes)


def test_graph_files_round_trip(built):
    g, path, _ = built
    data = json.loads(path.read_text())
    assert data["format"] == "mocapterm-motion-graph" and data["version"] == 1
    assert all(not c["path"].startswith("/") for c in data["clips"])      # relative to the file
    again = G.MotionGraph.load(path)
    assert [(n.clip, n.start, n.end) for n in again.nodes] == [(n.clip, n.start, n.end) for n in g.nodes]
    assert len(again.edges) == len(g.edges)
    assert [e.transition for e in again.edges] == [e.transition for e in g.edges]


@pytest.mark.corpus
def test_walks_are_seeded_long_enough_and_smooth(built):
    g, path, clips = built
    graph = G.MotionGraph.load(path)
    m1, r1 = G.walk_graph(graph, 12.0, seed=3)
    m2, r2 = G.walk_graph(graph, 12.0, seed=3)
    assert r1["edges"] == r2["edges"] and m1.n_frames == m2.n_frames
    assert abs(m1.n_frames - 12.0 * g.fps) <= 1
    assert all(t["metrics"]["pose_jump_cm"] < 3 * t["metrics"]["source_pose_jump_p99_cm"] for t in r1["transitions"])


@pytest.mark.corpus
def test_visit_passes_through_the_named_clips_in_order(built):
    g, path, _ = built
    names = sorted({g.paths[n.clip].rsplit("/", 1)[-1] for n in g.nodes})
    order = [names[-1], names[0]]
    _, report = G.walk_graph(g, 5.0, seed=1, visit=[n.rsplit(".", 1)[0] for n in order])
    seen = report["clips"]
    first = seen.index(order[0])
    assert order[1] in seen[first:]


def test_transitions_near_a_cut_are_moved_onto_it():
    """Two transitions out of clip 0 three frames apart: with nodes at least 9 frames long
    the second would be dropped; rescored on the first's cut, it is kept there."""
    t1 = G.Candidate(50, 20, 5.0, 9)
    t2 = G.Candidate(53, 70, 6.0, 9)
    found = [(0, 1, t1), (0, 1, t2)]
    accepted, _ = G._cut_points(found, [200, 200], 9)
    assert [t for *_, t in accepted] == [t1]
    moved = []

    def rescore(ca, cb, i, j):
        moved.append((ca, cb, i, j))
        return G.Candidate(i, j, 6.5, 9)
    accepted, cuts = G._cut_points(found, [200, 200], 9, rescore)
    assert moved == [(0, 1, 50, 70)] and [(t.frame_a, t.frame_b) for *_, t in accepted] == [(50, 20), (50, 70)]
    assert cuts[0] == [0, 50, 200] and cuts[1] == [0, 29, 79, 200]
    # A rescore that refuses (too costly) leaves the transition out.
    accepted, _ = G._cut_points(found, [200, 200], 9, lambda *args: None)
    assert [t for *_, t in accepted] == [t1]


@pytest.mark.corpus
def test_a_bandai_graph_walk_visits_in_order_and_reports_every_seam():
    """At 40 cm the four short Bandai clips join one graph (transitions that enter a clip
    late and leave it early are snapped onto shared cuts), and a walk told to visit three
    of them does so in order, with a seam report (jerk ratio, skating) for each transition."""
    clips = [mocapterm.load(p) for p in BANDAI]
    g = G.build_graph(clips, [str(p) for p in BANDAI], threshold_cm=40.0)
    assert {n.clip for n in g.nodes} == set(range(len(BANDAI)))
    order = ["bandai_walk_happy_001", "bandai_bow_musical_001", "bandai_walk-turn-left_masculine_001"]
    _, report = G.walk_graph(g, 10.0, seed=2, visit=order, clips=clips)
    seen = [c.rsplit(".", 1)[0] for c in report["clips"]]
    at = 0
    for name in order:
        at = seen.index(name, at)
    assert len(report["transitions"]) == len(seen) - 1
    for seam in report["transitions"]:
        assert seam["metrics"]["seam_jerk_ratio"] > 0 and "foot_skating_cm_s" in seam["metrics"]


@pytest.mark.corpus
def test_max_jerk_keeps_only_transitions_a_window_makes_smooth():
    from mocapterm.synthesis.judge import Judge
    from mocapterm.synthesis.transition import trial_metrics
    names = [p for p in BANDAI if "kick" in p.name or "bow" in p.name]
    clips = [mocapterm.load(p) for p in names]
    every = G.build_graph(clips, [str(p) for p in names], threshold_cm=20.0)
    smooth = G.smooth_transitions(every.nodes, every.edges, clips, every.fps, 0.5)
    kept = [e for e in smooth if e.transition]
    assert 0 < len(kept) < sum(e.transition is not None for e in every.edges)
    judge = Judge(clips, G.foot_joints(clips[0].skeleton))
    for e in kept[:5]:     # a window inside the two nodes meets the bound
        src, dst = every.nodes[e.src], every.nodes[e.dst]
        ratios = []
        for w in G.AUTO_WINDOWS_S:
            t = G.resized(e.transition, w, every.fps, clips[src.clip].n_frames, clips[dst.clip].n_frames)
            if G._inside(t, src.start, dst.end):
                pair = judge.pair(src.clip, dst.clip)
                ratios.append(trial_metrics(clips[src.clip], clips[dst.clip], t, "crossfade", pair)["seam_jerk_ratio"])
        assert min(ratios) <= 0.5


def test_walk_options_are_checked(built):
    g, _, _ = built
    with pytest.raises(SynthesisError, match="seconds"):
        G.walk_graph(g, 0.0)
    with pytest.raises(SynthesisError, match="no clip of the graph is named"):
        G.walk_graph(g, 5.0, visit=["nothing_here"])


@pytest.mark.corpus
def test_an_impossible_threshold_is_explained():
    clips = [mocapterm.load(p) for p in BANDAI[:2]]
    with pytest.raises(SynthesisError, match="raise --threshold"):
        G.build_graph(clips, [str(p) for p in BANDAI[:2]], threshold_cm=0.5)


def test_mixed_skeletons_are_refused(corpus):
    clips = [mocapterm.load(BANDAI[0]), mocapterm.load(corpus / "bvh" / "60_01_scaled.bvh")]
    with pytest.raises(SynthesisError, match="joints differ"):
        G.build_graph(clips, ["a", "b"])


@pytest.mark.corpus
def test_a_changed_clip_is_noticed(built, tmp_path):
    g, path, _ = built
    data = json.loads(path.read_text())
    data["clips"][0]["frames"] += 1
    data["clips"][0]["path"] = str(BANDAI[0])
    for k, c in enumerate(data["clips"]):
        c["path"] = str(next(p for p in BANDAI if p.name == c["path"].rsplit("/", 1)[-1]))
    bad = tmp_path / "changed.json"
    bad.write_text(json.dumps(data))
    try:
        graph = G.MotionGraph.load(bad)
    except FormatError:
        return                                   # a node now ends past the declared frames
    with pytest.raises(SynthesisError, match="rebuild the graph"):
        G.walk_graph(graph, 3.0, seed=0)


def json_mutations(raw: str, rng: random.Random):
    n = len(raw)
    yield raw[: rng.randrange(n)]
    yield raw.replace('"start": 0', '"start": -5', 1)
    yield raw.replace('"end": ', '"end": 99999999999', 1)
    yield raw.replace('"window": ', '"window": 1e999, "x": ', 1)
    yield raw.replace('"fps": ', '"fps": NaN, "y": ', 1)
    yield raw.replace('"to": ', '"to": 123456789, "z": ', 1)
    yield raw.replace('"continue"', '"teleport"', 1)
    yield raw.replace("]", "", 1)
    yield raw.replace("{", "[", 1)
    yield raw.replace('"version": 1', '"version": 2')
    yield "[" * 100000
    b = bytearray(raw.encode())
    for _ in range(30):
        b[rng.randrange(len(b))] = rng.randrange(32, 127)
    yield b.decode("ascii", "replace")


def test_fuzzed_graph_files_raise_only_format_errors(built, tmp_path):
    _, path, _ = built
    raw = path.read_text()
    rng = random.Random(9)
    for k in range(3):
        for m, text in enumerate(json_mutations(raw, rng)):
            p = tmp_path / f"g{k}_{m}.json"
            p.write_text(text)
            start = time.monotonic()
            try:
                G.MotionGraph.load(p)
            except FormatError as exc:
                assert str(p) in str(exc) and "\n" not in str(exc)
            except MocaptermError as exc:            # pragma: no cover - must be a FormatError
                pytest.fail(f"{type(exc).__name__}: {exc}")
            assert time.monotonic() - start < 10


@pytest.mark.corpus
def test_transitions_between_clips_are_not_crowded_out_by_loops_within_one():
    # A clip's many cheap self-transitions must not claim every cut point first: the four
    # Bandai clips have transitions both ways under 40 cm, so all four must stay connected.
    clips = [mocapterm.load(p) for p in BANDAI]
    g = G.build_graph(clips, [str(p) for p in BANDAI], threshold_cm=40.0)
    assert {n.clip for n in g.nodes} == set(range(len(BANDAI)))
    crossing = {(g.nodes[e.src].clip, g.nodes[e.dst].clip) for e in g.edges
                if e.transition and g.nodes[e.src].clip != g.nodes[e.dst].clip}
    assert len(crossing) >= len(BANDAI)


def test_walks_last_what_was_asked_whatever_windows_the_seams_get(built):
    # Re-chosen (auto) windows move the seams; the walk must still end at the asked length.
    g, _, clips = built
    for seed in range(4):
        motion, report = G.walk_graph(g, 8.0, seed=seed, clips=clips)
        assert motion.n_frames == report["frames"] == round(8.0 * g.fps), seed
