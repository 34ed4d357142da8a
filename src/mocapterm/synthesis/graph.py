"""Motion graphs (Kovar, Gleicher and Pighin, 2002): build from clips, store as JSON, walk.

Building: every ordered pair of clips (a clip with itself included) is searched for
transitions cheaper than ``threshold_cm`` (search.py, up to ``per_pair`` each, a window
apart). A transition leaves clip A at frame_a (A's window start) and enters clip B at
frame_b + window (after B's window). Those frames cut each clip into nodes (frame ranges,
at least a window long); edges are the transitions plus each node's continuation into
the next node of its clip. The graph is pruned to its largest strongly connected
component, so a walk can go on for ever: the end of every clip, a dead end, goes.

The file (``mocapterm-motion-graph``, version 1) is JSON:

    {"format": "mocapterm-motion-graph", "version": 1, "skeleton": <signature>,
     "fps": 120.0, "units": "m", "window_s": 0.3, "threshold_cm": 20.0,
     "clips": [{"id": 0, "path": "rel/or/abs.bvh", "frames": 2242}],
     "nodes": [{"id": 0, "clip": 0, "start": 0, "end": 812}],
     "edges": [{"from": 0, "to": 1, "kind": "continue"},
               {"from": 1, "to": 5, "kind": "transition", "frame_a": 812, "frame_b": 90,
                "window": 36, "cost_cm": 7.2, "rotation": 0.41, "offset": [x, y, z]}]}

Paths are relative to the graph file's folder where possible. Walking: a random walk
(seeded) or one that visits the named clips in order (shortest paths between them), cut at
the asked duration and stitched into one motion like a choreography.
"""

from __future__ import annotations

import json
import math
import os
import random
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.motion import Motion
from ..errors import FormatError, cannot_read
from .contacts import foot_joints
from .features import window_frames
from .pairing import SynthesisError, clip_label, prepare_pair
from .search import (DEFAULT_WINDOW_S, Candidate, candidate_from, pair_features, search_features,
                     to_cm, window_costs)
from .stitching import stitch
from .judge import Judge
from .transition import AUTO_WINDOWS_S, auto_windows, choose_window, resized

FORMAT = "mocapterm-motion-graph"
VERSION = 1
DEFAULT_THRESHOLD_CM = 20.0
DEFAULT_PER_PAIR = 100
MAX_NODES = 1_000_000
MAX_EDGES = 10_000_000
MAX_GRAPH_BYTES = 256 << 20
MAX_WALK_S = 3600.0


@dataclass
class Node:
    clip: int
    start: int
    end: int


@dataclass
class Edge:
    src: int
    dst: int
    transition: Candidate | None = None      # None: continue in the same clip


@dataclass
class MotionGraph:
    paths: list[str]              # as given (absolute or relative to the current folder)
    frames: list[int]
    nodes: list[Node]
    edges: list[Edge]
    fps: float
    units: str
    skeleton: str
    window_s: float
    threshold_cm: float

    def out_edges(self) -> list[list[int]]:
        out = [[] for _ in self.nodes]
        for e, edge in enumerate(self.edges):
            out[edge.src].append(e)
        return out

    # --- JSON ------------------------------------------------------------------------------
    def to_json(self, base: Path) -> dict:
        def rel(p):
            try:
                return os.path.relpath(p, base)
            except ValueError:
                return os.path.abspath(p)
        edges = []
        for e in self.edges:
            item = {"from": e.src, "to": e.dst, "kind": "continue" if e.transition is None else "transition"}
            if e.transition is not None:
                t = e.transition
                item.update(frame_a=t.frame_a, frame_b=t.frame_b, window=t.window, cost_cm=t.cost,
                            rotation=t.rotation, offset=list(t.offset))
            edges.append(item)
        return {"format": FORMAT, "version": VERSION, "skeleton": self.skeleton, "fps": self.fps,
                "units": self.units, "window_s": self.window_s, "threshold_cm": self.threshold_cm,
                "clips": [{"id": k, "path": rel(p), "frames": n} for k, (p, n) in enumerate(zip(self.paths, self.frames))],
                "nodes": [{"id": k, "clip": n.clip, "start": n.start, "end": n.end} for k, n in enumerate(self.nodes)],
                "edges": edges}

    def save(self, path: str | os.PathLike) -> None:
        from ..io import atomic_output
        path = Path(path)
        with atomic_output(path) as tmp:
            tmp.write_text(json.dumps(self.to_json(path.parent.resolve()), indent=1) + "\n", encoding="utf-8")

    @classmethod
    def load(cls, path: str | os.PathLike) -> "MotionGraph":
        path = Path(path)
        try:
            if path.stat().st_size > MAX_GRAPH_BYTES:
                raise FormatError(path, f"graph file larger than {MAX_GRAPH_BYTES} bytes")
            data = json.loads(path.read_bytes().decode("utf-8"))
        except FileNotFoundError:
            raise FormatError(path, "no such file") from None
        except UnicodeDecodeError as exc:
            raise FormatError(path, "not UTF-8 text", offset=exc.start) from None
        except json.JSONDecodeError as exc:
            raise FormatError(path, f"not JSON: {exc.msg}", line=exc.lineno) from None
        except RecursionError:
            raise FormatError(path, "JSON nested too deeply") from None
        except OSError as exc:
            raise cannot_read(path, exc) from None
        try:
            return _parse_graph(data, path.parent)
        except KeyError as exc:
            raise FormatError(path, f"not a {FORMAT} file: the key {exc} is missing") from None
        except (TypeError, ValueError, OverflowError) as exc:
            raise FormatError(path, f"not a {FORMAT} file: {type(exc).__name__}: {exc}") from None
        except SynthesisError as exc:
            raise FormatError(path, str(exc)) from None


def _int(v, lo: int, hi: int, what: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not (lo <= v <= hi):
        raise SynthesisError(f"{what}: expected an integer in [{lo}, {hi}], got {v!r}")
    return v


def _num(v, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise SynthesisError(f"{what}: expected a finite number, got {v!r}")
    return float(v)


def _parse_graph(data, base: Path) -> MotionGraph:
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise SynthesisError(f"not a {FORMAT} file (no \"format\": \"{FORMAT}\")")
    if data.get("version") != VERSION:
        raise SynthesisError(f"unsupported version {data.get('version')!r} (this mocapterm reads {VERSION})")
    fps = _num(data["fps"], "fps")
    window_s = _num(data["window_s"], "window_s")
    if not (0 < fps <= 10000) or not (0 < window_s <= 60):
        raise SynthesisError("fps or window_s out of range")
    clips, nodes, edges = data["clips"], data["nodes"], data["edges"]
    if not isinstance(clips, list) or not isinstance(nodes, list) or not isinstance(edges, list):
        raise SynthesisError("clips, nodes and edges must be lists")
    if len(nodes) > MAX_NODES or len(edges) > MAX_EDGES or not clips:
        raise SynthesisError(f"{len(clips)} clips, {len(nodes)} nodes, {len(edges)} edges: out of bounds")
    paths, frames = [], []
    for k, c in enumerate(clips):
        if not isinstance(c, dict) or not isinstance(c.get("path"), str):
            raise SynthesisError(f"clips[{k}]: needs a path")
        p = Path(c["path"])
        paths.append(os.fspath(p if p.is_absolute() else base / p))
        frames.append(_int(c["frames"], 1, 1 << 31, f"clips[{k}].frames"))
    parsed_nodes = []
    for k, n in enumerate(nodes):
        clip = _int(n["clip"], 0, len(clips) - 1, f"nodes[{k}].clip")
        start = _int(n["start"], 0, frames[clip], f"nodes[{k}].start")
        end = _int(n["end"], start, frames[clip], f"nodes[{k}].end")
        parsed_nodes.append(Node(clip, start, end))
    parsed_edges = []
    top = len(parsed_nodes) - 1
    for k, e in enumerate(edges):
        src, dst = _int(e["from"], 0, top, f"edges[{k}].from"), _int(e["to"], 0, top, f"edges[{k}].to")
        if e.get("kind") == "continue":
            if parsed_nodes[src].clip != parsed_nodes[dst].clip or parsed_nodes[src].end != parsed_nodes[dst].start:
                raise SynthesisError(f"edges[{k}]: a continue edge must join adjacent nodes of one clip")
            parsed_edges.append(Edge(src, dst))
            continue
        if e.get("kind") != "transition":
            raise SynthesisError(f"edges[{k}].kind: expected continue or transition, got {e.get('kind')!r}")
        a, b = parsed_nodes[src], parsed_nodes[dst]
        window = _int(e["window"], 1, 1 << 20, f"edges[{k}].window")
        fa = _int(e["frame_a"], 0, frames[a.clip] - window, f"edges[{k}].frame_a")
        fb = _int(e["frame_b"], 0, frames[b.clip] - window, f"edges[{k}].frame_b")
        if fa != a.end or fb + window != b.start:
            raise SynthesisError(f"edges[{k}]: the transition does not leave node {src} at its end "
                                 f"or enter node {dst} at its start")
        offset = e["offset"]
        if not isinstance(offset, list) or len(offset) != 3:
            raise SynthesisError(f"edges[{k}].offset: expected [x, y, z]")
        t = Candidate(fa, fb, _num(e["cost_cm"], f"edges[{k}].cost_cm"), window,
                      _num(e["rotation"], f"edges[{k}].rotation"),
                      tuple(_num(v, f"edges[{k}].offset") for v in offset))
        parsed_edges.append(Edge(src, dst, t))
    return MotionGraph(paths, frames, parsed_nodes, parsed_edges, fps, str(data.get("units", "unknown")),
                       str(data.get("skeleton", "")), window_s, _num(data.get("threshold_cm", 0.0), "threshold_cm"))


# --- building --------------------------------------------------------------------------------

def _cut_points(found, n_frames: list[int], min_node: int, rescore=None):
    """Accept transitions (in rounds over clip pairs, best first) while their exit and entry frames keep every node of
    their clips at least min_node long; returns (accepted transitions, cuts per clip).

    A transition whose exit or entry falls too near a cut already made is moved onto that
    cut, if `rescore(ca, cb, frame_a, frame_b)` (the moved transition, or None if it costs
    more than the threshold) accepts it: nearby transitions then share their nodes'
    boundaries instead of being dropped, which on short clips is what lets the walk leave
    a clip after entering it (Motion Graphs' nodes, snapped together)."""
    cuts = [{0, n} for n in n_frames]
    accepted = []

    def ok(clip, frame):
        if not 0 < frame < n_frames[clip]:
            return False        # a node must play before the exit and after the entry
        return frame in cuts[clip] or all(abs(frame - c) >= min_node for c in cuts[clip])

    def fits(ca, cb, t):
        exit_at, entry_at = t.frame_a, t.frame_b + t.window
        return ok(ca, exit_at) and ok(cb, entry_at) and (ca != cb or abs(exit_at - entry_at) >= min_node
                                                          or exit_at == entry_at)

    def snapped(clip, frame):
        near = min(cuts[clip], key=lambda c: (abs(c - frame), c))
        return near if abs(near - frame) < min_node else frame

    for (ca, cb, t) in _round_robin(found):
        if not fits(ca, cb, t) and rescore is not None:
            exit_at, entry_at = snapped(ca, t.frame_a), snapped(cb, t.frame_b + t.window)
            if (exit_at, entry_at) != (t.frame_a, t.frame_b + t.window):
                t = rescore(ca, cb, exit_at, entry_at - t.window) or t
        if fits(ca, cb, t):
            cuts[ca].add(t.frame_a)
            cuts[cb].add(t.frame_b + t.window)
            accepted.append((ca, cb, t))
    return accepted, [sorted(c) for c in cuts]


def _round_robin(found):
    """Transitions in rounds: the best of every ordered pair of clips, then every pair's
    second best, and so on. Taking them by cost alone lets a clip's many cheap transitions
    into itself claim every cut point first and leave no room for the ones between clips."""
    ranked, per_pair = [], {}
    for f in sorted(found, key=lambda f: f[2].cost):
        rank = per_pair[f[:2]] = per_pair.get(f[:2], -1) + 1
        ranked.append((rank, f[2].cost, f))
    return [f for *_, f in sorted(ranked, key=lambda r: r[:2])]


def _rescorer(clips, feats, k: int, threshold_cm: float):
    """rescore(ca, cb, i, j) for _cut_points: the transition from clip ca's window at i into
    clip cb's at j with its exact cost and alignment, or None if it is outside the clips,
    too near the diagonal of a clip against itself, or costs more than the threshold."""
    def rescore(ca, cb, i, j):
        if i < 0 or j < 0 or i + k > clips[ca].n_frames or j + k > clips[cb].n_frames:
            return None
        if ca == cb and abs(i - j) < k:
            return None
        d, turn, shift = window_costs(feats[ca], feats[cb], [i], [j], np.arange(k))
        cost = float(to_cm(d)[0])
        if cost > threshold_cm:
            return None
        return candidate_from(feats[ca], feats[cb], clips[ca], i, j, cost, float(turn[0]),
                              complex(shift[0]), k)
    return rescore


def largest_scc(n: int, edges: list[tuple[int, int]]) -> set[int]:
    """Nodes of the largest strongly connected component (iterative Tarjan)."""
    adj = [[] for _ in range(n)]
    for s, d in edges:
        adj[s].append(d)
    index, low, on_stack = [-1] * n, [0] * n, [False] * n
    stack, best, counter = [], set(), 0
    for root in range(n):
        if index[root] >= 0:
            continue
        work = [(root, 0)]
        while work:
            v, i = work.pop()
            if i == 0:
                index[v] = low[v] = counter
                counter += 1
                stack.append(v)
                on_stack[v] = True
            if i < len(adj[v]):
                work.append((v, i + 1))
                w = adj[v][i]
                if index[w] < 0:
                    work.append((w, 0))
                elif on_stack[w]:
                    low[v] = min(low[v], index[w])
                continue
            if low[v] == index[v]:
                comp = set()
                while True:
                    w = stack.pop()
                    on_stack[w] = False
                    comp.add(w)
                    if w == v:
                        break
                if len(comp) > len(best):
                    best = comp
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[v])
    return best


def smooth_transitions(nodes: list[Node], edges: list[Edge], clips: list[Motion], fps: float,
                       max_ratio: float, method: str = "crossfade") -> list[Edge]:
    """The edges less the transitions that no window fitting their two nodes makes smooth:
    the seam jerk ratio of the best window (transition.choose_window, feet pinned, among
    the windows that stay inside the node left and the node entered, as a walk's rendering
    chooses them) must be at most `max_ratio`."""
    judge = Judge(clips, foot_joints(clips[0].skeleton))
    kept = []
    for e in edges:
        t = e.transition
        if t is None:
            kept.append(e)
            continue
        src, dst = nodes[e.src], nodes[e.dst]
        a, b = clips[src.clip], clips[dst.clip]
        fitting = [w for w in AUTO_WINDOWS_S
                   if _inside(resized(t, w, fps, a.n_frames, b.n_frames), src.start, dst.end)]
        if not fitting:
            continue
        pair = judge.pair(src.clip, dst.clip)
        _, tried = choose_window(a, b, t, method, pair, choices=fitting)
        if min(r for _, r in tried) <= max_ratio:
            kept.append(e)
    return kept


def _inside(t: Candidate, entry: int, leave: int) -> bool:
    return t.frame_a >= entry and t.frame_b + t.window <= leave


def build_graph(clips: list[Motion], paths: list[str], *, threshold_cm: float = DEFAULT_THRESHOLD_CM,
                window_s: float = DEFAULT_WINDOW_S, per_pair: int = DEFAULT_PER_PAIR,
                max_jerk_ratio: float | None = None, progress=None) -> MotionGraph:
    """The motion graph of clips (all on one skeleton; converted to the first's rate and
    unit). With `max_jerk_ratio`, only transitions whose seam some window makes at least
    that smooth are kept (smooth_transitions). `progress(done, total)` is called after
    each pair of clips."""
    if not clips:
        raise SynthesisError("no clips to build a graph from")
    clips = [clips[0]] + [prepare_pair(clips[0], c)[1] for c in clips[1:]]
    fps = clips[0].fps
    k = window_frames(window_s, fps)
    feats = [pair_features(clips[0], c)[1] for c in clips]
    found, total, done = [], len(clips) ** 2, 0
    for ca, a in enumerate(clips):
        for cb, b in enumerate(clips):
            for hit in search_features(feats[ca], feats[cb], k, n=per_pair, same_clip=ca == cb,
                                       max_cost_cm=threshold_cm):
                found.append((ca, cb, candidate_from(feats[ca], feats[cb], a, *hit, k)))
            done += 1
            if progress:
                progress(done, total)
    accepted, cuts = _cut_points(found, [c.n_frames for c in clips], k,
                                 _rescorer(clips, feats, k, threshold_cm))
    nodes, where = [], {}
    for clip, points in enumerate(cuts):
        for s, e in zip(points, points[1:]):
            where[(clip, s)] = len(nodes)
            nodes.append(Node(clip, s, e))
    edges = [Edge(i, i + 1) for i in range(len(nodes) - 1) if nodes[i].clip == nodes[i + 1].clip]
    ends = {(n.clip, n.end): i for i, n in enumerate(nodes)}
    for ca, cb, t in accepted:
        edges.append(Edge(ends[(ca, t.frame_a)], where[(cb, t.frame_b + t.window)], t))
    if max_jerk_ratio is not None:
        edges = smooth_transitions(nodes, edges, clips, fps, max_jerk_ratio)
    keep = largest_scc(len(nodes), [(e.src, e.dst) for e in edges])
    if not found:
        raise SynthesisError(f"no transition under {threshold_cm:g} cm found: raise --threshold")
    if len(keep) < 2:
        raise SynthesisError(f"no cycle of transitions under {threshold_cm:g} cm: raise --threshold "
                             f"(the cheapest transition found costs "
                             f"{min((t.cost for *_, t in found), default=float('nan')):.1f} cm)")
    renumber = {old: new for new, old in enumerate(sorted(keep))}
    nodes = [nodes[old] for old in sorted(keep)]
    edges = [Edge(renumber[e.src], renumber[e.dst], e.transition) for e in edges
             if e.src in keep and e.dst in keep]
    return MotionGraph([os.fspath(p) for p in paths], [c.n_frames for c in clips], nodes, edges, fps,
                       clips[0].skeleton.units, clips[0].skeleton.signature(), window_s, threshold_cm)


# --- walking ---------------------------------------------------------------------------------

def _matches(graph: MotionGraph, clip: int, name: str) -> bool:
    p = Path(graph.paths[clip])
    return name in (p.name, p.stem, os.fspath(p)) or Path(name).resolve() == p.resolve()


def _route(graph: MotionGraph, out_edges, start: int, goal_clip: int) -> list[int] | None:
    """Edges of a shortest path (fewest edges) from node `start` to a node of goal_clip."""
    prev = {start: None}
    queue = deque([start])
    while queue:
        v = queue.popleft()
        if graph.nodes[v].clip == goal_clip and v != start:
            path = []
            while prev[v] is not None:
                e = prev[v]
                path.append(e)
                v = graph.edges[e].src
            return path[::-1]
        for e in out_edges[v]:
            w = graph.edges[e].dst
            if w not in prev:
                prev[w] = e
                queue.append(w)
    return None


def plan_walk(graph: MotionGraph, seconds: float, seed: int | None = None,
              visit: list[str] | None = None) -> tuple[int, list[int]]:
    """(start node, edges) of a walk lasting at least `seconds` (visiting `visit` in order)."""
    if not (0 < seconds <= MAX_WALK_S):
        raise SynthesisError(f"--seconds must be in (0, {MAX_WALK_S:g}], got {seconds:g}")
    rng = random.Random(seed)
    out_edges = graph.out_edges()
    goals = []
    for name in visit or []:
        hits = [c for c in range(len(graph.paths)) if _matches(graph, c, name)]
        if not hits:
            raise SynthesisError(f"--visit {name}: no clip of the graph is named so "
                                 f"(clips: {', '.join(Path(p).name for p in graph.paths)})")
        if not any(n.clip == hits[0] for n in graph.nodes):
            raise SynthesisError(f"--visit {name}: the clip has no node in the graph (pruned)")
        goals.append(hits[0])
    starts = [i for i, n in enumerate(graph.nodes) if not goals or n.clip == goals[0]]
    node = first_node = rng.choice(starts)
    if goals:
        goals.pop(0)
    need = seconds * graph.fps
    have = graph.nodes[node].end - graph.nodes[node].start
    walk = []
    while have < need or goals:
        if goals:
            route = _route(graph, out_edges, node, goals[0])
            if route is None:
                raise SynthesisError(f"--visit: no path in the graph reaches {Path(graph.paths[goals[0]]).name}")
            step = route[0]
            if graph.nodes[graph.edges[step].dst].clip == goals[0] and len(route) == 1:
                goals.pop(0)
        else:
            step = rng.choice(out_edges[node])
        walk.append(step)
        edge = graph.edges[step]
        node = edge.dst
        n = graph.nodes[node]
        have += (n.end - n.start) + (edge.transition.window if edge.transition else 0)
        if len(walk) > 10 * MAX_NODES:
            raise SynthesisError("the walk does not end (graph too sparse for the visit order)")
    return first_node, walk


def walk_graph(graph: MotionGraph, seconds: float, *, seed: int | None = None,
               visit: list[str] | None = None, method: str = "crossfade", cleanup: bool = True,
               window: float | str | None = "auto", clips: list[Motion] | None = None, loader=None):
    """Walk the graph and render the walk as one motion; returns (motion, report dict).

    `window`: "auto" re-chooses each transition's window around its seam (as long as the
    nodes around it allow), None keeps the graph's."""
    start, walk = plan_walk(graph, seconds, seed, visit)
    clips = _load_graph_clips(graph, loader) if clips is None else clips
    sequence, transitions = [graph.nodes[start].clip], []
    for e in walk:
        edge = graph.edges[e]
        if edge.transition is not None:
            transitions.append(edge.transition)
            sequence.append(graph.nodes[edge.dst].clip)
    seq_clips = [clips[c] for c in sequence]
    first = graph.nodes[start].start
    last_end = (graph.nodes[graph.edges[walk[-1]].dst] if walk else graph.nodes[start]).end
    wanted = int(math.ceil(seconds * graph.fps))
    stop = _stop_frame(transitions, first, last_end, wanted)
    judge = Judge(seq_clips, foot_joints(seq_clips[0].skeleton))
    if window == "auto" and transitions:
        transitions = auto_windows(seq_clips, transitions, first, stop, method, judge, cleanup=cleanup)
    elif window not in (None, "auto"):
        transitions = [resized(t, window, graph.fps, seq_clips[n].n_frames, seq_clips[n + 1].n_frames)
                       for n, t in enumerate(transitions)]
    # New windows move the seams: if the walk now reaches its length before the last
    # transitions, drop them and play on in the clip it is in.
    while transitions and _last_segment(transitions, first)[0] >= wanted:
        transitions, seq_clips, sequence = transitions[:-1], seq_clips[:-1], sequence[:-1]
        last_end = seq_clips[-1].n_frames
    stop = _stop_frame(transitions, first, last_end, wanted)
    judge = Judge(seq_clips, foot_joints(seq_clips[0].skeleton))
    stitched = stitch(seq_clips, transitions, first, stop, method)
    motion, seams = judge.finish(stitched, transitions, method, cleanup=cleanup)
    report = {"graph_nodes": len(graph.nodes), "start_node": start, "edges": walk,
              "clips": [Path(graph.paths[c]).name for c in sequence], "frames": motion.n_frames,
              "duration_s": round(motion.n_frames / motion.fps, 6), "method": method,
              "transitions": [s.to_json(motion.fps) for s in seams]}
    return motion, report


def _last_segment(transitions: list[Candidate], first: int) -> tuple[int, int]:
    """(output frames before the last clip's segment, the frame that segment starts at)."""
    before_last, seg_start = 0, first
    for t in transitions:
        before_last += (t.frame_a - seg_start) + t.window
        seg_start = t.frame_b + t.window
    return before_last, seg_start


def _stop_frame(transitions: list[Candidate], first: int, last_end: int, wanted: int) -> int:
    """Frame of the last clip where the walk ends so that it lasts `wanted` frames (or the end
    of its last node, if that comes first)."""
    before_last, seg_start = _last_segment(transitions, first)
    return max(seg_start, min(last_end, seg_start + max(0, wanted - before_last)))


def _load_graph_clips(graph: MotionGraph, loader=None) -> list[Motion]:
    from .. import io
    load = loader or io.load
    clips = []
    for k, (p, n) in enumerate(zip(graph.paths, graph.frames)):
        if not Path(p).is_file():
            raise SynthesisError(f"graph clip {k}: no such file {p}")
        m = load(p)
        if not isinstance(m, Motion):
            raise SynthesisError(f"graph clip {k}: {p} holds markers, not a skeleton")
        if clips:
            m = prepare_pair(clips[0], m)[1]
        if m.n_frames != n:
            raise SynthesisError(f"graph clip {k}: {p} has {m.n_frames} frames, the graph was built "
                                 f"with {n}: rebuild the graph")
        clips.append(m)
    if clips and graph.skeleton and clips[0].skeleton.signature() != graph.skeleton:
        raise SynthesisError(f"{clip_label(clips[0])}: skeleton differs from the one the graph was built on")
    return clips

