"""CLI commands of the codecs plugin: ``compress``, ``decompress`` and ``report``.

Added to the ``mocapterm`` group through the ``register_commands`` hook like any plugin's.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

import click

from ..cli_read_options import read_option_flags
from ..errors import UsageError
from ..plugins import hookimpl

_LENGTH = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(cm|mm|m|in)?\s*$")


def parse_length_cm(text: str) -> float:
    """'0.01cm', '0.1mm', '0.0001m' or a bare number (cm) -> centimetres."""
    from ..core import units
    m = _LENGTH.match(text or "")
    if not m:
        raise UsageError(f"expected a length such as 0.01cm or 0.1mm, got {text!r}")
    return float(m.group(1)) * units.scale(m.group(2) or "cm", "cm")


def parse_params(items, codec_names, max_error: str | None) -> dict:
    """``--param [codec.]key=value`` options (and --max-error) as {codec: {key: value}}."""
    from . import get_codec
    out = {c: {} for c in codec_names}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise UsageError(f"--param expects key=value, got {item!r}")
        codec, dot, name = key.rpartition(".")
        targets = [codec] if dot else codec_names
        if not dot and not any(name in get_codec(c).parameters for c in targets):
            raise UsageError(f"--param {item}: no codec of {', '.join(targets)} takes {name}")
        for c in targets:
            if c not in out:
                raise UsageError(f"--param {item}: codec {c!r} is not one of {', '.join(codec_names)}")
            if name in get_codec(c).parameters or dot:
                out[c][name] = value
    if max_error is not None:
        cm = parse_length_cm(max_error)
        takers = [c for c in codec_names if "max_error" in get_codec(c).parameters]
        if not takers:
            raise UsageError(f"--max-error: none of {', '.join(codec_names)} takes an error bound")
        for c in takers:
            out[c]["max_error"] = cm
    return out


def _progress():
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeElapsedColumn(), transient=True, disable=not sys.stderr.isatty())


@click.command()
@click.argument("inputs", nargs=-1, required=True, type=click.Path(exists=True, path_type=Path))
@click.option("-o", "--output", required=True, type=click.Path(path_type=Path),
              help="Output .mcz file (one input) or directory.")
@click.option("--codec", "codec_name", default="vbr", show_default=True, help="Codec to use.")
@click.option("--max-error", help="Error bound for error-bounded codecs, e.g. 0.01cm (default: the codec's).")
@click.option("--param", "param_items", multiple=True, help="Codec parameter key=value (repeatable).")
@click.option("--json", "as_json", is_flag=True, help="Print a JSON array of results.")
@read_option_flags
def compress(inputs, output, codec_name, max_error, param_items, as_json, read_options):
    """Compress motion files into .mcz containers (directories are walked)."""
    import json
    from . import container, get_codec
    from .report import load_skeleton, report_files
    codec = get_codec(codec_name)
    params = parse_params(param_items, [codec.name], max_error)[codec.name]
    files = report_files(inputs)
    if not files:
        raise UsageError("no motion files found in the inputs")
    to_dir = output.is_dir() or len(files) > 1 or any(p.is_dir() for p in inputs)
    if to_dir and not output.is_dir():
        raise UsageError(f"{output}: several inputs need an existing output directory")
    targets = _targets(inputs, files, output) if to_dir else {files[0]: output}
    results = []
    with _progress() as bar:
        task = bar.add_task(f"compressing ({codec.name})", total=len(files))
        for f in files:
            target = targets[f]
            target.parent.mkdir(parents=True, exist_ok=True)
            motion = load_skeleton(f, **read_options)
            enc = container.write(target, motion, codec.name, params)
            raw = motion.n_joints * motion.n_frames * 40
            results.append({"input": str(f), "output": str(target), "codec": codec.name,
                            "payload_bytes": enc.payload_bytes, "file_bytes": target.stat().st_size,
                            "ratio_acl": raw / enc.payload_bytes if enc.payload_bytes else 0.0})
            bar.advance(task)
            if not as_json:
                click.echo(f"{f} -> {target}: {results[-1]['file_bytes']} bytes "
                           f"({results[-1]['ratio_acl']:.1f}:1 on ACL's basis)", err=True)
    if as_json:
        click.echo(json.dumps(results, indent=2))


def _targets(inputs, files, output: Path) -> dict:
    """Each file's .mcz in ``output``, in the folders it had under a directory named; two
    files that would share one are refused before anything is written."""
    dirs = [p for p in inputs if p.is_dir()]
    out, seen = {}, {}
    for f in files:
        base = next((d for d in dirs if f.is_relative_to(d)), None)
        folder = f.parent.relative_to(base) if base is not None else Path()
        target = output / folder / (f.name.split(".")[0] + ".mcz")
        if target in seen:
            raise UsageError(f"{seen[target]} and {f} would both be written to {target}; "
                             "compress them apart")
        out[f], seen[target] = target, f
    return out


@click.command()
@click.argument("source", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Output file; its extension picks the format (.bvh, .acl.sjson, ...).")
@click.option("--to", "to_format", help="Output format (default: from the extension).")
@click.option("--frames", help="Only frames START:STOP (decodes only the chunks that hold them).")
def decompress(source, output, to_format, frames):
    """Decode a .mcz container into a motion file (written atomically; BVH is written chunk
    by chunk as it is decoded, so memory stays flat however long the clip)."""
    from .container import McZFile
    from .mcz_stream import decompress as write_frames
    f = McZFile(source)
    start, stop = 0, f.n_frames
    if frames:
        a, sep, b = frames.partition(":")
        try:
            start, stop = int(a or 0), int(b) if b else f.n_frames
        except ValueError:
            raise UsageError(f"--frames expects START:STOP, got {frames!r}") from None
        if start < 0 or stop < 0:   # not Python's from-the-end: a clamp to 0 hid the mistake
            raise UsageError(f"--frames expects START:STOP of frames from 0, got {frames!r}")
        if min(stop, f.n_frames) <= start:
            raise UsageError(f"{source}: no frames in [{start}, {stop}) (the clip has {f.n_frames})")
    fmt, n = write_frames(f, output, to_format, start, stop)
    click.echo(f"{output}: {fmt}, {n} frames", err=True)


@click.command()
@click.argument("paths", nargs=-1, required=True, type=click.Path(exists=True, path_type=Path))
@click.option("--codec", "codec_names", multiple=True, help="Codec (repeatable; default: every installed).")
@click.option("--json", "fmt", flag_value="json", help="JSON array of rows.")
@click.option("--csv", "fmt", flag_value="csv", help="CSV rows.")
@click.option("--markdown", "fmt", flag_value="markdown", help="A Markdown table.")
@click.option("--max-error", help="Error bound for error-bounded codecs, e.g. 0.01cm.")
@click.option("--param", "param_items", multiple=True, help="[codec.]key=value (repeatable).")
@click.option("--jobs", type=click.IntRange(0, 64), default=0,
              help="Worker processes (default 0: one per CPU core).")
@read_option_flags
def report(paths, codec_names, fmt, max_error, param_items, jobs, read_options):
    """Ratios, sizes, errors and times of codecs on motion files, each and in total."""
    from . import codec_names as installed, get_codec
    from .report import run_report, to_csv, to_json, to_markdown, total_rows
    names = [get_codec(c).name for c in codec_names] or installed()
    params = parse_params(param_items, names, max_error)
    for c in names:
        get_codec(c).resolve(params[c])               # bad values fail before any work
    with _progress() as bar:
        task = bar.add_task("measuring", total=None)
        rows = run_report(paths, names, params, jobs=jobs or os.cpu_count() or 1,
                          read_options=read_options,
                          progress=lambda done, total, row: bar.update(task, completed=done, total=total))
    if not rows:
        raise UsageError("no motion files found")
    rows += total_rows(rows)
    if fmt == "json":
        click.echo(to_json(rows))
    elif fmt == "csv":
        click.echo(to_csv(rows), nl=False)
    elif fmt == "markdown":
        click.echo(to_markdown(rows), nl=False)
    else:
        _print_rows(rows)
    if any(r.error for r in rows):
        sys.exit(1)


_REPORT_COLUMNS = (("codec", 8), ("frames", 6), ("ratio\nACL", 6), ("bits/\njnt·smp", 7),
                   ("max\ncm", 7), ("p99\ncm", 7), ("<0.01\ncm", 5), ("encode\ns", 6),
                   ("decode\ns", 6))


def _print_rows(rows):
    """The rows legible at 80 columns: each file's name on a line of its own over its codecs'
    rows, in columns of fixed widths (the channel ratio is in --json, --csv, --markdown)."""
    import itertools
    import os
    from rich.console import Console, Group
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
    Console().print(Group(*parts))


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
