"""CLI commands of the codecs plugin: ``compress``, ``decompress`` and ``report``.

Added to the ``mocapterm`` group through the ``register_commands`` hook like any plugin's.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import click

from ..cli_batch import INPUTS, batch_options, show_batch
from ..cli_read_options import read_option_flags
from ..errors import UsageError
from ..plugins import hookimpl
from .params import parse_params

from ..core.units import parse_length_cm  # noqa: F401  (moved to core/units.py; compress and report use it)


@click.command()
@click.argument("inputs", nargs=-1, required=True, type=INPUTS)
@click.option("-o", "--output", required=True, type=click.Path(path_type=Path),
              help="Output .mcz file (one input), or folder (several inputs or a folder; made "
                   "if missing, the inputs' folders kept under it).")
@click.option("--codec", "codec_name", default="vbr", show_default=True, help="Codec to use.")
@click.option("--max-error", help="Error bound for error-bounded codecs, e.g. 0.01cm (default: the codec's).")
@click.option("--param", "param_items", multiple=True, help="Codec parameter key=value (repeatable).")
@click.option("--force", is_flag=True, help="Compress again even where a container is up to date.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object a file as each is done.")
@read_option_flags
@batch_options
def compress(inputs, output, codec_name, max_error, param_items, force, as_json, read_options,
             ctx, fail_fast):
    """Compress motion files into .mcz containers (directories are walked).

    A batch keeps going past files that fail, names each at the end and exits 1; run
    again, it skips the containers that are up to date with their sources."""
    from . import get_codec
    from ..services.compression import CompressRequest, compress as compress_files
    codec = get_codec(codec_name)
    params = parse_params(param_items, [codec.name], max_error)[codec.name]
    request = CompressRequest(tuple(inputs), output, codec.name, params, read_options, force)
    batch = compress_files(ctx, request, fail_fast=fail_fast)
    show_batch(batch, as_json=as_json, label=f"compressing ({codec.name})", line=_compressed)


def _compressed(result) -> str:
    note = "" if result.status == "done" else " (skipped)"
    return f"{result.path} -> {result.output}: {result.message}{note}"


@click.command()
@click.argument("inputs", nargs=-1, required=True, type=INPUTS)
@click.option("-o", "--output", required=True, type=click.Path(path_type=Path),
              help="Output file, its extension picking the format (.bvh, .acl.sjson, ...), or - "
                   "for standard output (with --to); for several inputs or a folder, the "
                   "output folder (made if missing).")
@click.option("--to", "to_format", help="Output format (default: from the extension; needed for a folder).")
@click.option("--frames", help="Only frames START:STOP (decodes only the chunks that hold them).")
@click.option("--force", is_flag=True, help="Decode again even where an output is up to date.")
@click.option("--json", "as_json", is_flag=True,
              help="Print what was written as JSON (a batch: one object a file as each is done).")
@batch_options
def decompress(inputs, output, to_format, frames, force, as_json, ctx, fail_fast):
    """Decode .mcz containers into motion files (written atomically; never over an input;
    BVH is written chunk by chunk as it is decoded, so memory stays flat however long the
    clip). Folders are walked for .mcz files; run again, a batch skips the outputs that are
    up to date.

    JSON keys: input, output, format, frames (a batch adds path and status).
    """
    from ..outputs import is_stdout
    from ..services.compression import DecompressRequest, decompress as decompress_files, parse_frames
    if as_json and is_stdout(output):
        raise UsageError("--json and -o - both print on standard output; choose one")
    request = DecompressRequest(tuple(inputs), output, to_format, parse_frames(frames), force)
    batch = decompress_files(ctx, request, fail_fast=fail_fast)
    show_batch(batch, as_json=as_json, label="decompressing", line=_decompressed)


def _decompressed(result) -> str:
    note = "" if result.status == "done" else " (skipped)"
    return f"{result.output}: {result.message}{note}"


@click.command()
@click.argument("paths", nargs=-1, required=True, type=INPUTS)
@click.option("--codec", "codec_names", multiple=True, help="Codec (repeatable; default: every installed).")
@click.option("--json", "fmt", flag_value="json", help="JSON array of rows.")
@click.option("--csv", "fmt", flag_value="csv", help="CSV rows.")
@click.option("--markdown", "fmt", flag_value="markdown", help="A Markdown table.")
@click.option("--max-error", help="Error bound for error-bounded codecs, e.g. 0.01cm.")
@click.option("--param", "param_items", multiple=True, help="[codec.]key=value (repeatable).")
@read_option_flags
@batch_options
def report(paths, codec_names, fmt, max_error, param_items, read_options, ctx, fail_fast):
    """Ratios, sizes, errors and times of codecs on motion files, each and in total.

    A file that fails gives a row with its error (and the exit status 1); the others go on."""
    import threading
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
    from . import codec_names as installed, get_codec
    from .report import to_csv, to_json, to_markdown, total_rows
    from ..services.compression import report as run_report
    names = [get_codec(c).name for c in codec_names] or installed()
    params = parse_params(param_items, names, max_error)
    for c in names:
        get_codec(c).resolve(params[c])               # bad values fail before any work
    cancel = threading.Event()
    bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                   TimeRemainingColumn(), console=Console(stderr=True), transient=True,
                   disable=not sys.stderr.isatty())
    task = bar.add_task("measuring", total=None)

    def progress(done, total, row):
        bar.update(task, completed=done, total=total)
        if fail_fast and row.error:
            cancel.set()

    with bar:
        rows = run_report(ctx, paths, names, params, read_options=read_options,
                          progress=progress, cancel=cancel)
    if not rows:
        raise UsageError("no motion files found")
    failed = sum(1 for r in rows if r.error)
    rows += total_rows(rows)
    if fmt == "json":
        click.echo(to_json(rows))
    elif fmt == "csv":
        click.echo(to_csv(rows), nl=False)
    elif fmt == "markdown":
        click.echo(to_markdown(rows), nl=False)
    else:
        _print_rows(rows)
    if failed:
        sys.exit(1)


_REPORT_COLUMNS = (("codec", 8), ("frames", 6), ("ratio\nACL", 6), ("bits/\njnt·smp", 7),
                   ("max\ncm", 7), ("p99\ncm", 7), ("<0.01\ncm", 5), ("encode\ns", 6),
                   ("decode\ns", 6))


def _print_rows(rows):
    """The rows legible at 80 columns: each file's name on a line of its own over its codecs'
    rows, in columns of fixed widths (the channel ratio is in --json, --csv, --markdown)."""
    import itertools
    import os
    from rich.console import Group
    from ..text import output_console
    from rich.text import Text
    paths = [r.path for r in rows if os.path.sep in r.path]
    base = os.path.dirname(os.path.commonprefix(paths)) if paths else ""
    base = "" if base == os.path.dirname(base) else base        # nothing shared but the root
    parts = [_report_table(header=True)]
    for path, group in itertools.groupby(rows, key=lambda r: r.path):
        parts.append(Text(os.path.relpath(path, base) if base and os.path.sep in path else path,
                          style="bold"))
        table, errors = _report_table(header=False), []
        for r in group:
            if r.error:
                errors.append(Text(f"{r.codec}: {r.error}", style="red"))
                continue
            table.add_row(r.codec, str(r.frames), f"{r.ratio_acl:.1f}", f"{r.bits_per_joint_sample:.1f}",
                          f"{r.max_error_cm:.4f}", f"{r.p99_error_cm:.4f}",
                          f"{100 * r.share_under_0_01cm:.0f}%", f"{r.encode_s:.2f}", f"{r.decode_s:.3f}")
        parts += [table, *errors]
    output_console().print(Group(*parts))


def _report_table(header: bool):
    """One file's rows (or, with ``header``, only the header); fixed widths keep the tables
    of successive files aligned."""
    from rich.table import Table
    table = Table(box=None, show_header=header, header_style="bold", pad_edge=False)
    for title, width in _REPORT_COLUMNS:
        table.add_column(title, justify="left" if title == "codec" else "right", width=width,
                         no_wrap=title != "codec" or not header)
    return table


@hookimpl
def register_commands(cli):
    for command in (compress, decompress, report):
        cli.add_command(command)
