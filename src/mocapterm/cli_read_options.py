"""``--read-option KEY=VALUE`` (repeatable) and ``--asf PATH``: reader options from the
command line, for every command that reads motion files.

The options go to ``io.load`` (or ``io.info``) as keyword options; the format checks them
against what it declares (``FormatPlugin.read_options``), so an option the file's format
does not take is one clear error rather than silently ignored.
"""

from __future__ import annotations

import functools
from pathlib import Path

import click

from .errors import UsageError
from .io import check_option_file


def read_option_flags(command):
    """Add --read-option and --asf to a click command function; it receives the parsed
    options as ``read_options`` (a dict, empty when none were given). Apply it below the
    other options (nearest the function)."""

    @functools.wraps(command)
    def wrapper(*args, read_option_items=(), asf=None, **kwargs):
        return command(*args, read_options=parse_read_options(read_option_items, asf), **kwargs)

    wrapper = click.option(
        "--asf", type=click.Path(exists=True, dir_okay=False, path_type=Path),
        help="The ASF skeleton of an AMC file not found beside it (= --read-option asf=PATH).")(wrapper)
    return click.option(
        "--read-option", "read_option_items", multiple=True, metavar="KEY=VALUE",
        help="Option for the file's reader, e.g. asf=skeleton.asf or fps=60 (repeatable; "
             "docs/formats.md lists them).")(wrapper)


def parse_read_options(items, asf: Path | None = None) -> dict[str, str | Path]:
    """``["fps=60", "asf=a.asf"]`` -> {"fps": "60", "asf": "a.asf"}; the format converts.
    ``asf`` must name a regular file (a pipe or a device is refused here, once for all the
    files a command reads); a path in ``items`` is checked by ``io.load`` once the file's
    format says which of its options are paths."""
    out: dict[str, str | Path] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise UsageError(f"--read-option expects KEY=VALUE, got {item!r}")
        if key in out:
            raise UsageError(f"--read-option {key} given twice")
        out[key] = value
    if asf is not None:
        if "asf" in out:
            raise UsageError("give --asf or --read-option asf=..., not both")
        out["asf"] = check_option_file(asf, "--asf")
    return out
