"""The catalogue's commands (a built-in plugin): scan, search, tag, note."""

from __future__ import annotations

import json
import shlex
from pathlib import Path

import click

from ..cli_batch import batch_options, show_batch
from ..plugins import hookimpl
from ..text import printable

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
@click.option("--json", "as_json", is_flag=True,
              help="One JSON object a file as each is recorded, then the scan's report.")
@batch_options
def scan(directory, catalog, legacy_workers, validate, full, all_files, as_json, ctx, fail_fast):
    """Catalogue the motion files under DIRECTORY (incremental: only new or changed files
    are read; an interrupted scan resumes where it stopped). A file that cannot be read is
    catalogued with its error (`search has:error` lists them), the scan goes on, and the
    exit status is 1.

    Piped, each file read gets a line (unchanged files are only counted); at the end the
    summary line and the report (new, changed, touched, unchanged, deleted, errors)."""
    from .scanner import scan_batch
    if legacy_workers:
        ctx = ctx.with_runner(jobs=legacy_workers)
    batch = scan_batch(directory, catalog, ctx=ctx, validate=validate, full=full,
                       all_files=all_files, fail_fast=fail_fast)
    show_batch(batch, as_json=as_json, label="scanning", line=_scanned,
               end=lambda: _print_report(batch.report, as_json))


def _scanned(result) -> str | None:
    """A file's line on a pipe: the files read or failed; the skipped (unchanged, touched)
    ones only counted, else a rescan of a large archive prints a line for every file."""
    return None if result.status == "skipped" else f"{result.path}: {result.message}"


def _print_report(report, as_json: bool) -> None:
    """The scan's report after the summary line: with --json, the last JSON object."""
    if as_json:
        click.echo(json.dumps({"summary": True, **report.to_json()}, ensure_ascii=True))
        return
    click.echo(f"{report.found} file{'' if report.found == 1 else 's'}: {report.new} new, {report.changed} changed, "
               f"{report.touched} touched, {report.unchanged} unchanged, {report.deleted} "
               f"deleted; {report.errors} with errors -> {printable(report.catalog)}", err=True)
    if report.errors:
        click.echo(f"  list them with: mocapterm search --catalog {shlex.quote(str(report.catalog))} has:error", err=True)


class _QueryCommand(click.Command):
    """A command whose arguments may start with a dash (``-tag:draft``): unknown options are
    query words, and ``-h`` alone is help, while ``-has:error`` stays a negated filter
    (click would read it as -h -a -s...)."""

    def parse_args(self, ctx, args):
        end = args.index("--") if "--" in args else len(args)
        args = ["--help" if a == "-h" else a for a in args[:end]] + list(args[end:])
        return super().parse_args(ctx, args)


@click.command(cls=_QueryCommand,
               context_settings={"ignore_unknown_options": True, "help_option_names": ["--help"]})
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
    """The clips as a table: on a terminal fitted to its width (long paths keep their
    end), bold header and errors in red; piped, plain aligned lines with whole values.
    Linear in the rows (a few milliseconds for thousands)."""
    import shutil
    from .columns import fit_columns, format_duration, format_size
    stream = click.get_text_stream("stdout")
    tty = stream.isatty()
    header = ["path", "format", "frames", "fps", "duration", "joints", "size", "tags"]
    rows = [[c.path, "error" if c.error else (c.format or ""), _text(c.frames),
             "" if c.fps is None else f"{c.fps:g}", format_duration(c.duration),
             _text(c.joints if c.kind == "skeleton" else c.markers), format_size(c.size),
             " ".join(c.tags)] for c in clips]
    width = shutil.get_terminal_size().columns if tty else None
    table = fit_columns(header, rows, right=frozenset({2, 3, 4, 5, 6}), width=width,
                        shrink=((7, 16), (0, 24), (7, 4), (0, 4)), keep_end=frozenset({0}))
    lines = []
    for k, cells in enumerate(table):
        if tty and k and clips[k - 1].error:
            cells[1] = click.style(cells[1], fg="red")
        line = "  ".join(cells).rstrip()
        lines.append(click.style(line, bold=True) if tty and k == 0 else line)
    footer = f"{len(clips)} clips"
    lines.append(click.style(footer, dim=True) if tty else footer)
    click.echo("\n".join(lines))


def _text(value) -> str:
    return "" if value is None else str(value)


def _refuse_unusable(paths) -> None:
    """One line for a path the system cannot even look up (a name too long, a file used as
    a folder); a missing file is fine: its clip may be catalogued still."""
    import os
    from ..errors import UsageError
    from .columns import shortened
    for p in paths:
        try:
            os.stat(p)
        except FileNotFoundError:
            continue
        except OSError as exc:
            raise UsageError(f"{shortened(str(p))}: {exc.strerror or exc}") from None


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
    _refuse_unusable(paths)
    with open_catalog(catalog, paths[0]) as cat:
        result = cat.change_tags(_targets(cat, paths), add, remove)
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    for rel, tags in result.items():
        click.echo(printable(f"{rel}: {' '.join(tags)}"))


@click.command()
@click.argument("path", type=click.Path(path_type=Path))
@click.argument("text", required=False)
@click.option("--clear", is_flag=True, help="Remove the note.")
@_CATALOG_OPTION
@click.option("--json", "as_json", is_flag=True, help="Print the clip's note as a JSON object.")
def note(path, text, clear, catalog, as_json):
    """Set the note of a catalogued clip to TEXT; without TEXT, print it.

    JSON keys: path (the catalogue's key), note (after the change).
    """
    from ..errors import UsageError
    from .catalog import open_catalog
    if clear and text is not None:   # which one was meant cannot be guessed
        raise UsageError("note: give TEXT or --clear, not both")
    _refuse_unusable([path])
    with open_catalog(catalog, path) as cat:
        rel = cat.relative(path)
        if clear or text is not None:
            cat.set_note(rel, "" if clear else text)
        note_text = cat.require(rel).note or ""
    if as_json:
        click.echo(json.dumps({"path": rel, "note": note_text}, indent=2))
    elif not (clear or text is not None) and note_text:
        click.echo(note_text)


@hookimpl
def register_commands(cli):
    for command in (scan, search, tag, note):
        cli.add_command(command)
