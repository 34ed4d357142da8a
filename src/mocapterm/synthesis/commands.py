"""The synthesis commands: ``mocapterm transition``, ``mocapterm choreo``, ``mocapterm graph``.

They parse options, call the API (search, transition, choreo, graph) and print: a rich
table on stderr for people, or the report as JSON on stdout with ``--json``. Outputs are
written atomically (mocapterm.io.save), so a failed run leaves no partial file, and checked
before any work (``mocapterm.outputs``): never over an input, never two outputs in one file.
``-o -`` writes the motion as BVH on standard output.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..cli_batch import progress_bar
from ..cli_read_options import read_option_flags
from ..errors import UsageError
from .options import parse_seconds, parse_window

_IN_FILE = click.Path(exists=True, dir_okay=False, path_type=Path)
_OUT_FILE = click.Path(dir_okay=False, path_type=Path)


def _load_motion(path: Path, read_options: dict | None = None):
    from .. import io
    from ..core.motion import Motion
    data = io.load(path, **(read_options or {}))
    if not isinstance(data, Motion):
        raise UsageError(f"{path}: holds markers; synthesis needs a skeleton motion")
    data.name = data.name or path.name
    return data


def _reader(read_options: dict):
    """io.load with the command line's reader options, for the API's ``loader=``."""
    from .. import io
    return lambda path: io.load(path, **read_options)


def _window_option(value: str):
    try:
        return parse_window(value)
    except UsageError as exc:
        raise click.BadParameter(str(exc)) from None


def _decay_options(method: str, decay: str | None) -> dict:
    from .base import get_synthesizer
    synth = get_synthesizer(method)
    if decay is None:
        return {}
    if "decay" not in synth.parameters:
        raise UsageError(f"--decay applies to inertialize, not to {method}")
    return {"decay": decay}


def _seam_table(title: str, rows: list[dict]):
    from rich.table import Table
    from rich.text import Text
    from ..text import printable
    # Text, not markup, and escaped: the title holds file names
    table = Table(title=Text(printable(title)), show_edge=False, header_style="bold")
    for col in ("seam", "method", "window", "jerk ratio", "skating cm/s (source)", "pose jump cm (source p99)"):
        table.add_column(col, justify="left" if col in ("seam", "method") else "right")
    for r in rows:
        m = r["metrics"]
        ok = m["seam_jerk_ratio"] <= 1.0
        table.add_row(str(r.get("seam", "")), r["method"], f"{r['window_s']:.2f}s",
                      f"[{'green' if ok else 'red'}]{m['seam_jerk_ratio']:.2f}[/]",
                      f"{m['foot_skating_cm_s']:.1f} ({m['source_foot_skating_cm_s']:.1f})",
                      f"{m['pose_jump_cm']:.1f} ({m['source_pose_jump_p99_cm']:.1f})")
    return table


def _print(renderable):
    from rich.console import Console
    Console(stderr=True).print(renderable)


def _check_outputs(inputs: list, output: Path, *others: Path | None, as_json: bool = False) -> None:
    """Refuse, before any work, outputs that would overwrite an input or each other, that
    cannot be written where they are named, or that share standard output with --json."""
    from ..outputs import check_outputs, is_stdout
    check_outputs([output, *others], inputs)
    if as_json and is_stdout(output):
        raise UsageError("--json and -o - both print on standard output; choose one")


def _deliver(motion, output: Path, report: dict, seams: list[dict], title: str,
             report_path: Path | None, as_json: bool, inputs: list) -> None:
    """Write the motion and the report; print the JSON, or the seam table and a summary."""
    from .. import io
    from ..outputs import is_stdout
    from ..text import printable
    io.save(motion, output, "bvh" if is_stdout(output) else None, inputs=inputs)
    report["output"] = str(output)
    text = json.dumps(report, indent=2)
    if report_path is not None:
        with io.atomic_output(report_path, inputs) as tmp:
            tmp.write_text(text + "\n", encoding="utf-8")
    if as_json:
        click.echo(text)
        return
    _print(_seam_table(title, seams))
    click.echo(f"{printable(output)}: {motion.n_frames} frames", err=True)


# --- transition ------------------------------------------------------------------------------

@click.command()
@click.argument("clip_a", type=_IN_FILE)
@click.argument("clip_b", type=_IN_FILE)
@click.option("-o", "--output", type=_OUT_FILE, required=True, help="Where to write A + transition + B.")
@click.option("--method", default="crossfade", show_default=True,
              help="Synthesizer: crossfade, inertialize, linear, cut, or a plugin's.")
@click.option("--window", "window", default="auto", show_default=True, callback=lambda c, p, v: _window_option(v),
              help="Transition length (0.3s, 300ms) or auto (shortest smooth one).")
@click.option("--decay", type=click.Choice(["quintic", "bollo", "spring"]), help="Inertialization's offset decay.")
@click.option("--candidates", "n_candidates", default=5, show_default=True, type=click.IntRange(1, 100),
              help="How many candidate transitions to search for and report.")
@click.option("--pick", type=click.IntRange(1, 100),
              help="Which candidate to use (1 = the cheapest); default: with --window auto, the "
                   "cheapest that some window makes smooth, else the cheapest.")
@click.option("--min-play", default="0.5s", show_default=True,
              help="A plays at least this long before the transition, B after it.")
@click.option("--no-cleanup", is_flag=True, help="Do not pin planted feet with IK.")
@click.option("--feet", help="Comma-separated foot joints (default: found by name).")
@click.option("--preview", "preview_path", type=_OUT_FILE,
              help="Also write a PNG strip of frames across the seam (a foot's path traced).")
@click.option("--report", "report_path", type=_OUT_FILE, help="Also write the JSON report here.")
@click.option("--json", "as_json", is_flag=True, help="Print the JSON report on stdout.")
@read_option_flags
def transition(clip_a, clip_b, output, method, window, decay, n_candidates, pick, min_play,
               no_cleanup, feet, preview_path, report_path, as_json, read_options):
    """Find the best transition from CLIP_A into CLIP_B and write the joined motion.

    The report compares the chosen method (feet cleaned up) with a naive cut and a plain
    linear crossfade on the same transition: seam jerk ratio (<= 1: as smooth as the
    captures), foot skating and pose jump beside the sources' own figures.
    """
    from ..outputs import inputs_of
    from .search import DEFAULT_WINDOW_S, find_transitions
    from .transition import compare_methods
    inputs = inputs_of(clip_a, clip_b, read_options=read_options)
    _check_outputs(inputs, output, preview_path, report_path, as_json=as_json)
    options = _decay_options(method, decay)
    a, b = _load_motion(clip_a, read_options), _load_motion(clip_b, read_options)
    search_window = DEFAULT_WINDOW_S if window == "auto" else window
    cands = find_transitions(a, b, n=max(n_candidates, pick or 1), window_s=search_window,
                             min_play_s=parse_seconds(min_play, "--min-play"))
    if not cands:
        raise UsageError(f"no transition found from {clip_a.name} into {clip_b.name}: the clips are "
                         f"too short for the window and --min-play {min_play}")
    if pick is not None and len(cands) < pick:
        raise UsageError(f"found {len(cands)} candidate transitions, cannot pick number {pick}")
    foot_names = [f.strip() for f in feet.split(",")] if feet else None
    offered = cands[:n_candidates] if pick is None else cands[pick - 1]
    motion, reports = compare_methods(a, b, offered, method, window_s=window,
                                      cleanup=not no_cleanup, feet=foot_names, options=options)
    fps = motion.fps
    if pick is None:
        pick = 1 + reports[0].picked
    for r in reports:
        r.picked = pick - 1     # numbered among all the candidates listed
    chosen = cands[pick - 1]
    seams = [r.to_json(fps) for r in reports]
    report = {"a": str(clip_a), "b": str(clip_b), "fps": fps,
              "frames": motion.n_frames, "duration_s": round(motion.n_frames / fps, 6),
              "candidates": [c.to_json(fps) for c in cands[:n_candidates]], "picked": pick,
              "seams": seams}
    if preview_path is not None:
        from .contacts import foot_joints
        from .preview import write_seam_strip
        feet_found = foot_joints(motion.skeleton, foot_names)
        write_seam_strip(preview_path, motion, reports[0].window,
                         trail=motion.skeleton.names[feet_found[-1]] if feet_found else None)
        report["preview"] = str(preview_path)
    _deliver(motion, output, report, seams, f"{clip_a.name} -> {clip_b.name}: A {chosen.frame_a / fps:.2f}s, "
             f"B {chosen.frame_b / fps:.2f}s, cost {chosen.cost:.1f} cm", report_path, as_json, inputs)


# --- choreo ----------------------------------------------------------------------------------

@click.command()
@click.argument("plan_path", metavar="PLAN.toml", type=_IN_FILE)
@click.option("-o", "--output", type=_OUT_FILE, required=True, help="Where to write the motion.")
@click.option("--report", "report_path", type=_OUT_FILE, help="Also write the JSON report here.")
@click.option("--json", "as_json", is_flag=True, help="Print the JSON report on stdout.")
@read_option_flags
def choreo(plan_path, output, report_path, as_json, read_options):
    """Stitch the clips of a TOML plan into one continuous motion (see docs/synthesis.md).

    The report says where each segment starts, the frames and cost of each transition and
    the seam metrics. Reader options (--asf, --read-option) apply to every clip.
    """
    from .choreo import Plan, choreograph, load_clips
    from .pairing import SynthesisError
    plan = Plan.load(plan_path)
    inputs = _plan_inputs(plan_path, plan, read_options)
    _check_outputs(inputs, output, report_path, as_json=as_json)
    try:   # what the plan asks that its clips cannot do: the error names the plan
        clips = load_clips(plan, read_options=read_options)
        with progress_bar("transitions", not as_json) as update:
            motion, report = choreograph(plan, clips, progress=update)
    except SynthesisError as exc:
        if str(exc).startswith(f"{plan_path}:"):
            raise
        raise SynthesisError(f"{plan_path}: {exc}") from None
    data = report.to_json()
    rows = [dict(s, seam=k + 1) for k, s in enumerate(data["transitions"])]
    _deliver(motion, output, data, rows, f"{plan_path.name}: {len(plan.clips)} clips, "
             f"{data['duration_s']:.1f}s", report_path, as_json, inputs)


def _plan_inputs(plan_path: Path, plan, read_options: dict) -> list:
    """The plan, its clips and every file their reader options may name (a plan is data:
    each path it names is an input no output may overwrite; a relative one is relative to
    the plan's folder)."""
    from ..outputs import inputs_of
    own = [plan_path.parent / v for pc in plan.clips for v in (pc.read or {}).values()
           if isinstance(v, str)]
    return inputs_of(plan_path, *(pc.path for pc in plan.clips), *own, read_options=read_options)


# --- graph -----------------------------------------------------------------------------------

@click.group()
def graph():
    """Motion graphs: build one from clips, walk it into a new motion."""


@graph.command("build")
@click.argument("paths", nargs=-1, required=True, type=click.Path(exists=True, path_type=Path))
@click.option("-o", "--output", type=_OUT_FILE, required=True, help="The graph file (JSON).")
@click.option("--threshold", default=20.0, show_default=True, type=click.FloatRange(0, 1e6, min_open=True),
              help="Largest transition cost kept, in cm (RMS distance of the aligned windows).")
@click.option("--window", default="0.3s", show_default=True, help="Transition window length.")
@click.option("--per-pair", default=100, show_default=True, type=click.IntRange(1, 10000),
              help="Most transitions kept between two clips.")
@click.option("--max-jerk", type=click.FloatRange(0, 1e6, min_open=True),
              help="Keep only transitions whose seam some window makes this smooth (seam jerk "
                   "ratio, e.g. 1.0; slower to build).")
@click.option("--json", "as_json", is_flag=True, help="Print a summary as JSON.")
@read_option_flags
def graph_build(paths, output, threshold, window, per_pair, max_jerk, as_json, read_options):
    """Build a motion graph from clips (directories are walked)."""
    from ..io import iter_motion_files
    from ..outputs import inputs_of
    from ..text import printable
    from .graph import build_graph
    files = iter_motion_files(paths)
    if not files:
        raise UsageError("no motion files found")
    _check_outputs(inputs_of(*files, read_options=read_options), output)
    clips = [_load_motion(p, read_options) for p in files]
    with progress_bar("clip pairs", not as_json) as update:
        g = build_graph(clips, [str(p) for p in files], threshold_cm=threshold,
                        window_s=parse_seconds(window, "--window", allow_zero=False),
                        per_pair=per_pair, max_jerk_ratio=max_jerk, progress=update)
    g.save(output)
    summary = {"output": str(output), "clips": len(files), "nodes": len(g.nodes),
               "edges": len(g.edges), "transitions": sum(e.transition is not None for e in g.edges),
               "clips_kept": sorted({Path(g.paths[n.clip]).name for n in g.nodes})}
    if as_json:
        click.echo(json.dumps(summary, indent=2))
    else:
        click.echo(f"{printable(output)}: {summary['nodes']} nodes, {summary['transitions']} transitions over "
                   f"{len(summary['clips_kept'])} of {len(files)} clips", err=True)
        left_out = sorted({p.name for p in files} - set(summary["clips_kept"]))
        if left_out:
            click.echo(f"  left out (no way in and back out under {threshold:g} cm; a higher "
                       f"--threshold joins them): {printable(', '.join(left_out))}", err=True)


@graph.command("walk")
@click.argument("graph_path", metavar="GRAPH", type=_IN_FILE)
@click.option("-o", "--output", type=_OUT_FILE, required=True, help="Where to write the motion.")
@click.option("--seconds", default=60.0, show_default=True, type=float, help="Length of the walk.")
@click.option("--seed", type=int, help="Random seed (the same seed gives the same walk).")
@click.option("--visit", multiple=True, help="Clip (file name or stem) to pass through, in order; repeatable.")
@click.option("--method", default="crossfade", show_default=True, help="Synthesizer for the transitions.")
@click.option("--window", default="auto", show_default=True,
              help="auto (re-choose each window), graph (keep the graph's), or a duration.")
@click.option("--no-cleanup", is_flag=True, help="Do not pin planted feet with IK.")
@click.option("--report", "report_path", type=_OUT_FILE, help="Also write the JSON report here.")
@click.option("--json", "as_json", is_flag=True, help="Print the JSON report on stdout.")
@read_option_flags
def graph_walk(graph_path, output, seconds, seed, visit, method, window, no_cleanup, report_path,
               as_json, read_options):
    """Walk a motion graph (randomly, or through --visit clips) into one motion.

    The clips are read again: give the reader options (--asf, --read-option) the graph was
    built with."""
    from ..outputs import inputs_of
    from .base import get_synthesizer
    from .graph import MotionGraph, walk_graph
    get_synthesizer(method)
    win = None if window == "graph" else parse_window(window)
    g = MotionGraph.load(graph_path)
    inputs = inputs_of(graph_path, *g.paths, read_options=read_options)
    _check_outputs(inputs, output, report_path, as_json=as_json)
    motion, report = walk_graph(g, seconds, seed=seed, visit=list(visit), method=method,
                                cleanup=not no_cleanup, window=win, loader=_reader(read_options))
    rows = [dict(s, seam=k + 1) for k, s in enumerate(report["transitions"])]
    _deliver(motion, output, report, rows, f"walk: {' > '.join(report['clips'])}", report_path, as_json,
             inputs)


COMMANDS = (transition, choreo, graph)

