"""Archive insight (a built-in plugin): the `similar`, `duplicates` and `qa` commands and the
built-in joint maps (registered through ``register_joint_maps`` as any plugin would).

The module's top level stays light (it is imported at every start): the work is imported
inside the commands.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from ..cli_batch import progress_bar
from ..plugins import hookimpl

_CATALOG_OPTION = click.option(
    "--catalog", type=click.Path(dir_okay=False, path_type=Path),
    help="The catalogue file (default: found upward from the file named or the working "
         "directory; or $MOCAPTERM_CATALOG).")


@hookimpl
def register_joint_maps(register):
    from .jointmap import BUILTIN_MAPS
    for joint_map in BUILTIN_MAPS:
        register(joint_map)


def _frames(text: str | None) -> tuple[int, int | None] | None:
    """``--frames A:B`` as (start, stop or None): the grammar of ``decompress --frames``,
    with a colon and a range that is not empty."""
    from ..errors import UsageError
    from ..services.compression import parse_frames
    frames = parse_frames(text)
    if frames is not None and (":" not in text or (frames[1] is not None and frames[1] <= frames[0])):
        raise UsageError(f"--frames {text}: expected A:B with 0 <= A < B")
    return frames


def _fill(cat, quiet: bool) -> None:
    """Descriptors and QA for catalogued clips that lack them (read in full here, once)."""
    from .insight import fill_missing
    with progress_bar("reading clips for descriptors and QA", enabled=not quiet) as progress:
        n = fill_missing(cat, progress)
    if n and not quiet:
        click.echo(f"read {n} clip{'' if n == 1 else 's'} in full for descriptors and QA "
                   "(`mocapterm scan --validate` does it while scanning)", err=True)


@click.command()
@click.argument("path", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--frames", "frames", metavar="A:B", help="Match only frames A to B of PATH (B exclusive).")
@click.option("--limit", type=click.IntRange(1), default=10, show_default=True, help="Clips to list.")
@_CATALOG_OPTION
@click.option("--json", "as_json", is_flag=True, help='A JSON list of {"file", "start", "end", "score"}, best first.')
def similar(path, frames, limit, catalog, as_json):
    """List the catalogued clips whose motion is most like PATH (or its frames A:B), best
    first, each with the frames that match. Works across formats and skeletons; PATH
    itself is left out when it is catalogued. See docs/qa.md."""
    from .catalog import open_catalog
    from .similar import Index
    span = _frames(frames)
    with open_catalog(catalog, path) as cat:
        _fill(cat, as_json)
        index = Index.from_catalog(cat)
        matches = similar_to(index, path, span, limit, cat)
        out = [dict(m.to_json(), file=str(cat.absolute(m.path))) for m in matches]
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    if not out:
        click.echo("no similar clips in the catalogue", err=True)
    for m in out:
        click.echo(f"{m['score']:.3f}  {m['file']}  frames {m['start']}:{m['end']}")


def similar_to(index, path, span=None, limit: int = 10, cat=None):
    """The matches of a file's motion (frames ``span``) in ``index``, best first."""
    from .. import io
    from ..errors import UsageError
    from .descriptors import body_points
    from .jointmap import registered_maps
    from .similar import query_phases
    data = io.load(path)
    if span is not None:
        if span[0] >= data.n_frames:
            raise UsageError(f"--frames {span[0]}:{span[1] or ''}: {path} has {data.n_frames} frames")
        data = data.slice(span[0], span[1])
    body = body_points(data, registered_maps())
    if body is None:
        raise UsageError(f"{path}: no joint map names its joints or markers (root, hands, feet, ...); "
                         "see docs/qa.md for the conventions and how a plugin adds one")
    phases, shift, length30 = query_phases(body)
    if phases.shape[1] == 0:
        raise UsageError(f"{path}: too short to compare (at least half a second is needed)")
    exclude = None
    if cat is not None:
        try:
            rel = cat.relative(path)
            exclude = index.paths.index(rel) if rel in index.paths and span is None else None
        except UsageError:
            exclude = None            # a file outside the archive
    return index.search(phases, shift, length30, limit, exclude)


@click.command()
@_CATALOG_OPTION
@click.option("--archive", type=click.Path(exists=True, file_okay=False, path_type=Path),
              help="Look for the catalogue of this archive (default: the working directory).")
@click.option("--json", "as_json", is_flag=True, help='A JSON list of groups {"files", "score", "pairs"}.')
def duplicates(catalog, archive, as_json):
    """Group the catalogued takes that are the same motion: saved twice, trimmed, at another
    frame rate, on another skeleton or decoded from an .mcz. Different takes of one move
    are not duplicates. See docs/qa.md for the score and the threshold."""
    from .catalog import open_catalog
    from .similar import Index, duplicate_pairs, groups
    with open_catalog(catalog, archive) as cat:
        _fill(cat, as_json)
        index = Index.from_catalog(cat)
        with progress_bar("comparing clips", enabled=not as_json) as progress:
            found = groups(index, duplicate_pairs(index, _frame_reader(cat, index), progress=progress))
        for g in found:
            g["files"] = [str(cat.absolute(f)) for f in g["files"]]
            for p in g["pairs"]:
                p["a"], p["b"] = str(cat.absolute(p["a"])), str(cat.absolute(p["b"]))
    if as_json:
        click.echo(json.dumps(found, indent=2))
        return
    if not found:
        click.echo("no duplicates found", err=True)
    for g in found:
        click.echo(f"{g['score']:.3f}  " + "\n       ".join(g["files"]))


def _frame_reader(cat, index):
    """``exact(c)`` for duplicate_pairs: clip c's 30 Hz features read again from its file
    (int8 steps), or None when it cannot be read or named any more."""
    import warnings

    import numpy as np

    from .. import io
    from ..errors import MocaptermError
    from .descriptors import SCALE, body_points, frame_features
    from .jointmap import registered_maps
    maps = registered_maps()

    def exact(c: int):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                body = body_points(io.load(cat.absolute(index.paths[c])), maps)
        except (MocaptermError, OSError):
            return None
        return None if body is None else frame_features(body) * np.float32(SCALE)
    return exact


@click.command()
@click.argument("paths", nargs=-1, required=True, type=click.Path(exists=True, path_type=Path))
@click.option("--json", "as_json", is_flag=True,
              help='A JSON list of {"file", "flags": [{"kind", "joint" or "marker", "start", "end", "detail"}]}.')
def qa(paths, as_json):
    """Check motion files (a folder: every motion file under it) for capture defects: nan,
    frozen, pop, teleport, skate, tpose, gap. Exits 1 when a file cannot be read. See docs/qa.md."""
    from .. import io
    from ..errors import MocaptermError
    from .insight import analyse
    out, failed = [], False
    for f in io.iter_motion_files(paths):
        try:
            row = analyse(io.load(f))
        except MocaptermError as exc:
            click.echo(str(exc), err=True)
            failed = True
            continue
        out.append({"file": str(f), "flags": json.loads(row["qa"])})
    if as_json:
        click.echo(json.dumps(out, indent=2))
    else:
        _print_qa(out)
    if failed:
        sys.exit(1)


def _print_qa(results: list[dict]) -> None:
    for r in results:
        flags = r["flags"]
        click.echo(f"{r['file']}: " + (f"{len(flags)} flag{'' if len(flags) == 1 else 's'}" if flags else "no flags"))
        for fl in flags:
            who = fl.get("joint") or fl.get("marker") or "body"
            detail = ", ".join(f"{k} {v}" for k, v in fl["detail"].items())
            click.echo(f"  {fl['kind']:8s} {who:24s} frames {fl['start']}:{fl['end']}" + (f"  ({detail})" if detail else ""))


@hookimpl
def register_commands(cli):
    for command in (similar, duplicates, qa):
        cli.add_command(command)
