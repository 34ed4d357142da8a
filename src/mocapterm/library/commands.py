"""The catalogue's commands (a built-in plugin): scan, search, tag, note."""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

import click

from ..cli_batch import batch_options
from ..plugins import hookimpl

_CATALOG_OPTION = click.option(
    "--catalog", type=click.Path(dir_okay=False, path_type=Path),
    help="The catalogue file (default: DIR/.mocapterm/catalog.sqlite, found upward from "
         "the working directory or the files named; or $MOCAPTERM_CATALOG).")


@click.command()
@click.argument("directory", type=click.Path(exists=True, file_okay=False, path_type=Path))
@_CATALOG_OPTION
@click.option("--workers", "legacy_workers", type=click.IntRange(1, 256), hidden=True,
              help="The old name of --jobs.")
@click.option("--validate", is_flag=True, help="Read every new or changed file in full and record what a full read rejects.")
@click.option("--full", is_flag=True, help="Read every file again, changed or not.")
@click.option("--all-files", is_flag=True, help="Sniff files whatever their extension.")
@click.option("--json", "as_json", is_flag=True, help="Print the scan report as JSON.")
@batch_options
def scan(directory, catalog, legacy_workers, validate, full, all_files, as_json, ctx, fail_fast):
    """Catalogue the motion files under DIRECTORY (incremental: only new or changed files
    are read; an interrupted scan resumes where it stopped). A file that cannot be read is
    catalogued with its error (`search has:error` lists them) and the scan goes on."""
    from .scanner import scan as run_scan
    if legacy_workers:
        ctx = ctx.with_runner(jobs=legacy_workers)
    with _progress("scanning", enabled=not as_json) as progress:
        report = run_scan(directory, catalog, ctx=ctx, validate=validate, full=full,
                          all_files=all_files, progress=progress)
    if as_json:
        click.echo(json.dumps(report.to_json(), indent=2))
    else:
        click.echo(f"{report.found} file{'' if report.found == 1 else 's'}: {report.new} new, {report.changed} changed, "
                   f"{report.touched} touched, {report.unchanged} unchanged, {report.deleted} "
                   f"deleted; {report.errors} with errors ({report.elapsed_s:.2f} s) -> {report.catalog}",
                   err=True)
        if report.errors:
            click.echo(f"  list them with: mocapterm search --catalog {shlex.quote(str(report.catalog))} has:error", err=True)
    if report.interrupted:
        click.echo("interrupted: what was read is kept; run the scan again to resume", err=True)
        sys.exit(130)


class _progress:
    """A rich progress bar on stderr fed by scan's progress(done, total) callback."""

    def __init__(self, label: str, enabled: bool = True):
        self.label, self.enabled = label, enabled
        self.bar = self.task = None

    def __enter__(self):
        if not self.enabled or not sys.stderr.isatty():
            return None
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn
        self.bar = Progress("[progress.description]{task.description}", BarColumn(),
                            MofNCompleteColumn(), TimeRemainingColumn(),
                            console=Console(stderr=True), transient=True)
        self.bar.start()
        self.task = self.bar.add_task(self.label, total=None)
        return self.update

    def update(self, done: int, total: int):
        self.bar.update(self.task, completed=done, total=total)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.stop()


@click.command(context_settings={"ignore_unknown_options": True, "help_option_names": ["--help"]})
@click.argument("query", nargs=-1)
@_CATALOG_OPTION
@click.option("--archive", type=click.Path(exists=True, file_okay=False, path_type=Path),
              help="Look for the catalogue of this archive (default: the working directory).")
@click.option("--limit", type=click.IntRange(1), help="Show at most this many clips.")
@click.option("--json", "as_json", is_flag=True, help="Print a JSON array, one object a clip.")
def search(query, catalog, archive, limit, as_json):
    """Find catalogued clips. QUERY is words and filters, all ANDed, e.g.

        mocapterm search walk format:bvh fps:>=60 duration:>10 tag:folk -tag:draft

    Filters: format: kind: units: codec: tag: (exact; a,b for either), fps: duration:
    frames: joints: markers: channels: size: height: ratio: (=, !=, >, >=, <, <=, a..b),
    skeleton: hash: (prefix), name: path: note: error: (substring or glob), joint:,
    has:error|warnings|note|tags|ratio, deleted:no|yes|any, sort:FIELD / sort:-FIELD.
    A negated filter (-tag:x) is read as a query word, not an option; `--` before the
    query makes sure. See docs/library.md.
    """
    from .catalog import open_catalog
    with open_catalog(catalog, archive) as cat:
        clips = cat.search(" ".join(query), limit)
        if as_json:
            out = [dict(c.to_json(), file=str(cat.absolute(c.path)), **cat.details(c.id))
                   for c in clips]
            click.echo(json.dumps(out, indent=2))
            return
    _print_clips(clips)


def _print_clips(clips):
    from rich.console import Console
    from rich.table import Table
    from .columns import format_duration, format_size
    table = Table(show_edge=False, header_style="bold")
    for col, just in (("path", "left"), ("format", "left"), ("frames", "right"), ("fps", "right"),
                      ("duration", "right"), ("joints", "right"), ("size", "right"), ("tags", "left")):
        table.add_column(col, justify=just)
    for c in clips:
        count = c.joints if c.kind == "skeleton" else c.markers
        table.add_row(c.path, "[red]error[/red]" if c.error else (c.format or ""), _text(c.frames),
                      "" if c.fps is None else f"{c.fps:g}", format_duration(c.duration),
                      _text(count), format_size(c.size), " ".join(c.tags))
    console = Console()
    console.print(table)
    console.print(f"{len(clips)} clips", style="dim", highlight=False)


def _text(value) -> str:
    return "" if value is None else str(value)


def _targets(cat, paths) -> list[str]:
    """Catalogue keys of the paths named; a folder stands for every clip under it."""
    out = []
    for p in paths:
        rel = cat.relative(p)
        if Path(p).is_dir():
            under = cat.clips_under(rel)
            if not under:   # else a tag given to nothing passes silently
                from ..errors import UsageError
                raise UsageError(f"{p}: no catalogued clips under this folder")
            out += under
        else:
            out.append(rel)
    return out


@click.command()
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--add", "add", multiple=True, metavar="TAG", help="Add a tag (repeatable).")
@click.option("--remove", "remove", multiple=True, metavar="TAG", help="Remove a tag (repeatable).")
@_CATALOG_OPTION
@click.option("--json", "as_json", is_flag=True, help="Print each clip's tags as JSON.")
def tag(paths, add, remove, catalog, as_json):
    """Add or remove tags on catalogued clips (a folder means every clip under it);
    without --add or --remove, print their tags."""
    from .catalog import open_catalog
    with open_catalog(catalog, paths[0]) as cat:
        result = cat.change_tags(_targets(cat, paths), add, remove)
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    for rel, tags in result.items():
        click.echo(f"{rel}: {' '.join(tags)}")


@click.command()
@click.argument("path", type=click.Path(path_type=Path))
@click.argument("text", required=False)
@click.option("--clear", is_flag=True, help="Remove the note.")
@_CATALOG_OPTION
def note(path, text, clear, catalog):
    """Set the note of a catalogued clip to TEXT; without TEXT, print it."""
    from ..errors import UsageError
    from .catalog import open_catalog
    if clear and text is not None:   # which one was meant cannot be guessed
        raise UsageError("note: give TEXT or --clear, not both")
    with open_catalog(catalog, path) as cat:
        rel = cat.relative(path)
        if clear or text is not None:
            cat.set_note(rel, "" if clear else text)
        else:
            clip = cat.require(rel)
            if clip.note:
                click.echo(clip.note)


@hookimpl
def register_commands(cli):
    for command in (scan, search, tag, note):
        cli.add_command(command)
