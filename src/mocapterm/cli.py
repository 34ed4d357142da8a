"""The ``mocapterm`` command group: core commands here, the rest from plugins.

Every plugin (built-in or installed) may add commands through the ``register_commands``
hook. Errors a user can cause print one line and exit non-zero; ``--debug`` shows the
traceback instead.
"""

from __future__ import annotations

import json
import os
import sys
import warnings
from pathlib import Path

import click

from . import __version__
from .cli_batch import INPUTS, batch_options, show_batch
from .cli_read_options import read_option_flags
from .errors import MocaptermError, MocaptermWarning, UsageError
from .text import printable, strip_path

DEFAULT_COMMANDS = ("open", "info")   # `mocapterm PATH` runs the first that is installed


class UserError(click.ClickException):
    """A MocaptermError on its way to the terminal: one line on stderr, exit status 1
    (control characters of the names in it escaped, so the line stays one line)."""

    def show(self, file=None):
        click.echo(f"error: {printable(self.message)}", err=True)


class UnknownCommand(UserError):
    """A first argument that is neither a command nor an existing path (exit status 2,
    click's for usage errors)."""

    exit_code = 2


def _interactive() -> bool:
    return sys.stdin.isatty() and sys.stdout.isatty()


def _lift_debug(args: list[str]) -> list[str]:
    """``--debug`` anywhere before ``--`` moved to the front, where the group reads it."""
    end = args.index("--") if "--" in args else len(args)
    if "--debug" not in args[:end]:
        return args
    return ["--debug"] + [a for a in args[:end] if a != "--debug"] + args[end:]


class MocaptermGroup(click.Group):
    """Routes ``mocapterm PATH...`` to the default command, says so when a first word is
    neither a command nor a path, and turns project errors into one-line messages."""

    def parse_args(self, ctx, args):
        args = _lift_debug(list(args))
        first = next((a for a in args if not a.startswith("-")), None)
        if first is not None and first not in self.commands:
            self._refuse_unknown_command(first)
            default = self.default_command(args)
            if default:
                i = args.index(first)
                args = args[:i] + [default] + args[i:]
        elif first is None and "--help" not in args and "--version" not in args and self.default_command() == "open":
            args = list(args) + ["open"]
        return super().parse_args(ctx, args)

    def _refuse_unknown_command(self, word: str) -> None:
        """A word that is no path: the nearest command names when one is close (a typo),
        else a pointer to the list; a word that looks like a path goes to the default
        command, which says the file is missing."""
        import difflib
        if os.path.lexists(word):
            return
        near = difflib.get_close_matches(word, sorted(self.commands), n=3, cutoff=0.6)
        if near:
            raise UnknownCommand(f"no such command {printable(word)!r}; did you mean "
                                 f"{' or '.join(repr(n) for n in near)}?")
        if os.sep not in word and "." not in word:
            raise UnknownCommand(f"no such command or file {printable(word)!r} "
                                 "(mocapterm --help lists the commands)")

    def default_command(self, args=()) -> str | None:
        """`open` for at most one folder in a terminal; else `info` (files, several paths,
        or no terminal: the browser would wait for keys that never come)."""
        paths = [a for a in args if not a.startswith("-")]
        browse = _interactive() and len(paths) <= 1 and all(os.path.isdir(p) for p in paths)
        return next((c for c in DEFAULT_COMMANDS if c in self.commands and (browse or c != "open")), None)

    def invoke(self, ctx):
        from . import signals
        try:
            return super().invoke(ctx)
        except MocaptermError as exc:
            if ctx.meta.get("mocapterm.debug"):
                raise
            raise UserError(str(exc)) from exc
        except (click.ClickException, click.exceptions.Exit, click.exceptions.Abort, SystemExit):
            raise
        except KeyboardInterrupt as exc:   # Ctrl-C or SIGTERM: outputs are atomic, nothing partial is left
            if ctx.meta.get("mocapterm.debug"):
                raise
            click.echo(f"error: {signals.describe(exc)}", err=True)
            sys.exit(signals.exit_status(exc))
        except BrokenPipeError:   # `mocapterm ... | head`: the reader has all it wanted
            _silence_stdout()
            sys.exit(141)
        except Exception as exc:  # a bug: still one line unless --debug
            if ctx.meta.get("mocapterm.debug"):
                raise
            raise UserError(f"internal error: {type(exc).__name__}: {exc} "
                            "(run with --debug for the traceback)") from exc


def _silence_stdout() -> None:
    """Point standard output at the null device, so the interpreter's final flush of a
    closed pipe raises nothing (Python's documented recipe for SIGPIPE)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def _show_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, MocaptermWarning):
        click.echo(f"warning: {printable(str(message))}", err=True)
    else:
        click.echo(f"warning: {category.__name__}: {printable(str(message))}", err=True)


@click.group(cls=MocaptermGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--debug", is_flag=True, help="Show tracebacks instead of one-line errors.")
@click.version_option(__version__, prog_name="mocapterm")
@click.pass_context
def cli(ctx, debug):
    """Motion-capture archives in the terminal.

    `mocapterm DIR` opens the archive browser in a terminal (else, or for files, `info`).
    """
    ctx.meta["mocapterm.debug"] = debug
    warnings.showwarning = _show_warning


@cli.command()
@click.argument("paths", nargs=-1, required=True, type=INPUTS)
@click.option("--json", "as_json", is_flag=True, help="Print a JSON array, one object a file.")
@click.option("--format", "format_name", help="Read as this format instead of detecting it (NAME or PLUGIN:NAME).")
@click.option("--units", help="Override the length unit (m, cm, mm, in, ft, cmu).")
@read_option_flags
@batch_options
def info(paths, as_json, format_name, units, read_options, ctx, fail_fast):
    """Metadata of motion files (directories are walked).

    JSON keys: path, format, kind, frames, fps, duration_s, units, height, up_axis,
    size_bytes, warnings; skeleton files add joints, joint_names, channels, skeleton;
    marker files add markers, marker_names. A file that cannot be read gives
    {"path", "error"} and the exit status 1.
    """
    from .core import units as _units
    from .services import files as file_service
    try:
        units = _units.canonical(units) if units else None
    except ValueError as exc:   # before any file: the option is wrong, not the files
        raise UsageError(str(exc)) from None
    batch = file_service.info(ctx, paths, format_name=format_name, read_options=read_options,
                                units=units, fail_fast=fail_fast)
    results = [r.data if not r.failed else {"path": r.path, "error": r.message}
               for r in batch.in_order()]
    if as_json:
        click.echo(json.dumps(results, indent=2))
    else:
        _print_info(paths, results)
    if batch.summary.failed:
        sys.exit(1)


def _print_info(paths, results):
    from .info_table import display_base, print_info_table
    named = [os.fspath(p) for p in paths]
    print_info_table(results, display_base(named, [r["path"] for r in results]))
    for r in results:   # one plain line each on stderr, never wrapped to the table's width
        if "error" in r:
            click.echo(f"error: {printable(r['error'])}", err=True)


@cli.command()
@click.argument("paths", nargs=-1, required=True, type=click.Path(readable=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(path_type=Path),
              help="The output file, or for several inputs or a folder the output folder "
                   "(made if missing; the inputs' folders are kept under it).")
@click.option("--to", "to_format", help="Output format, NAME or PLUGIN:NAME (default: from the output's extension).")
@click.option("--from", "from_format", help="Input format, NAME or PLUGIN:NAME (default: detected).")
@click.option("--units", help="Override the input's length unit.")
@click.option("--precision", type=click.IntRange(1, 12), default=None,
              help="Decimals of text formats (default: the format's own).")
@click.option("--force", is_flag=True, help="Convert again even where an output is up to date.")
@click.option("--json", "as_json", is_flag=True,
              help="Print what was written as JSON (a batch: one object a file as each is done).")
@read_option_flags
@batch_options
def convert(paths, output, to_format, from_format, units, precision, force, as_json, read_options,
            ctx, fail_fast):
    """Convert SOURCE TARGET, or SOURCES... -o FOLDER --to FORMAT (skeleton -> skeleton,
    markers -> markers, skeleton -> markers as joint positions). Outputs are written
    atomically; TARGET - is standard output (with --to); an output may not be one of the
    inputs (nor a link to one). Run again, a batch skips the outputs that are up to date
    with their sources.

    JSON keys: input, output, format, kind, frames (a batch adds path and status).
    """
    from .outputs import is_stdout
    from .services.files import ConvertRequest, convert as convert_files
    if output is None:
        if len(paths) != 2:
            raise click.UsageError("convert takes SOURCE TARGET, or SOURCES... -o OUTPUT")
        paths, output = paths[:1], paths[1]
        if output.is_dir() and not paths[0].is_dir():
            raise UsageError(f"{printable(output)} is a folder: give the output file's name, "
                             "or -o FOLDER --to FORMAT")
    if as_json and is_stdout(output):
        raise UsageError("--json and TARGET - both print on standard output; choose one")
    missing = next((p for p in paths if not os.path.lexists(p)), None)
    if missing is not None:
        raise UsageError(f"{printable(missing)} does not exist")
    request = ConvertRequest(tuple(paths), output, to_format, from_format, units, precision,
                             read_options, force)
    batch = convert_files(ctx, request, fail_fast=fail_fast)
    show_batch(batch, as_json=as_json, label="converting", line=_converted)


def _converted(result) -> str:
    note = "" if result.status == "done" else " (skipped)"
    return f"{result.output}: {result.message}{note}"


@cli.command()
@click.argument("paths", nargs=-1, required=True, type=INPUTS)
@click.option("--json", "as_json", is_flag=True, help="Print a JSON array of results.")
@click.option("--format", "format_name", help="Read as this format instead of detecting it (NAME or PLUGIN:NAME).")
@read_option_flags
@batch_options
def validate(paths, as_json, format_name, read_options, ctx, fail_fast):
    """Read files in full; print one line `path:line: reason` for each bad one.

    Exits 1 if any file is bad. Warnings (tolerated problems) are printed too but do not
    make a file bad.
    """
    from .services import files as file_service
    batch = file_service.validate(ctx, paths, format_name=format_name,
                                    read_options=read_options, fail_fast=fail_fast)
    results = []
    for r in batch.in_order():
        entry = {"path": r.path, "ok": not r.failed, "error": r.message if r.failed else None,
                 "warnings": r.data.get("warnings", [])}
        results.append(entry)
        if not as_json:
            if entry["error"]:
                click.echo(printable(entry["error"]))
            for w in entry["warnings"]:
                click.echo(f"{printable(r.path)}: warning: {printable(strip_path(w, r.path))}")
    bad = batch.summary.failed
    if as_json:
        click.echo(json.dumps(results, indent=2))
    else:
        click.echo(f"{len(results)} file{'' if len(results) == 1 else 's'}, {bad} bad", err=True)
    if bad:
        sys.exit(1)


@cli.group(invoke_without_command=True)
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@click.pass_context
def plugins(ctx, as_json):
    """List plugins: what each registers, its hooks, load errors and clashes.

    `mocapterm --debug plugins` adds the traceback of each failure. Writing plugins,
    choosing them (MOCAPTERM_LOAD_PLUGINS, MOCAPTERM_PREFER, PLUGIN:NAME): docs/plugins.md.
    """
    if ctx.invoked_subcommand is not None:
        return
    from .plugins.report import plugin_report
    report = plugin_report()
    if as_json:
        click.echo(json.dumps(report, indent=2))
        return
    _print_plugins(report)
    if ctx.meta.get("mocapterm.debug"):
        from .plugins.manager import get_plugins
        for failure in get_plugins().failures:
            click.echo(f"\n{failure}\n{failure.detail}", err=True)


def _print_plugins(report):
    """The plugins table (piped, every name and list whole: no folding at 80 columns)."""
    from rich.table import Table
    from .text import output_console
    console = output_console()
    table = Table(show_edge=False, header_style="bold")
    for col in ("plugin", "source", "hooks", "registers"):
        table.add_column(col, overflow="fold")
    from rich.text import Text
    for p in report["plugins"]:   # Text, never markup: the names and errors are the plugins'
        source = "built-in" if p["builtin"] else f"{p['distribution'] or '?'} {p['version'] or ''}".strip()
        regs = "; ".join(f"{k}: {', '.join(v)}" for k, v in p["registers"].items() if v)
        table.add_row(*(Text(printable(cell)) for cell in (p["name"], source, ", ".join(p["hooks"]), regs)))
    console.print(table)
    for f in report["failures"]:
        console.print(Text.assemble(("failed", "red"), printable(f" {f['plugin']} ({f['stage']}): {f['error']}")))
    for kind, clashes in report["clashes"].items():
        for name, who in clashes.items():
            console.print(Text.assemble(("clash", "yellow"), printable(
                f" {kind[:-1]} {name!r}: {' > '.join(who)} (the first wins; pick another with its "
                "plugin:name, or rank plugins with MOCAPTERM_PREFER)")))


def _register_plugin_commands():
    from .plugins.manager import get_plugins
    get_plugins().add_commands(cli)


_register_plugin_commands()


def main(argv=None):
    """Console-script entry point."""
    from .signals import terminate_on_sigterm
    terminate_on_sigterm()   # SIGTERM unwinds like Ctrl-C: temporary outputs are removed
    if os.environ.get("MOCAPTERM_DEBUG"):
        argv = ["--debug"] + list(sys.argv[1:] if argv is None else argv)
    return cli.main(args=argv, prog_name="mocapterm")


if __name__ == "__main__":  # pragma: no cover
    main()
