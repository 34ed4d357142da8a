"""The TUI's command (a built-in plugin): ``mocapterm open [ARCHIVE_DIR]``, the default."""

from __future__ import annotations

from pathlib import Path

import click

from ..plugins import hookimpl


@click.command("open")
@click.argument("archive", required=False, default=".",
                type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--catalog", type=click.Path(dir_okay=False, path_type=Path),
              help="The catalogue file (default: ARCHIVE/.mocapterm/catalog.sqlite).")
@click.option("--no-scan", is_flag=True, help="Do not bring the catalogue up to date on start.")
def open_command(archive, catalog, no_scan):
    """Browse an archive in the terminal UI (ARCHIVE defaults to the working directory).

    The catalogue is brought up to date in the background as the library opens.
    Press ? for the keys, ctrl+p for the command palette, q to quit.
    """
    import os
    from ..errors import UsageError
    from .app import MocaptermApp
    if not (os.isatty(0) and os.isatty(1)):   # else it waits for keys that never come
        raise UsageError(f"open needs a terminal (stdin and stdout); for a listing: mocapterm info {archive}")
    MocaptermApp(archive, catalog, scan_on_start=not no_scan).run()


@hookimpl
def register_commands(cli):
    cli.add_command(open_command)
