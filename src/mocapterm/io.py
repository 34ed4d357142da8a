"""Reading and writing files through the format plugins: load, save, info, detection."""

from __future__ import annotations

import os
import stat
import warnings
from collections.abc import Iterable
from pathlib import Path

from .core import units as _units
from .core.markers import Markers
from .core.motion import Motion
from .errors import (FormatError, MocaptermError, MocaptermWarning, PluginError, UsageError,
                     cannot_read)
from .formats.base import SNIFF_BYTES, FormatPlugin
from .info import ClipInfo
from .plugins import get_registry
from .text import printable

# A sniff score this high wins over the file's extension.
_EXTENSION_BONUS = 0.25


def formats():
    return get_registry("formats")


def _suffixes(path: Path) -> list[str]:
    """Candidate extensions, longest first: 'a.acl.sjson' -> ['.acl.sjson', '.sjson']."""
    name = path.name.lower()
    parts = name.split(".")[1:]
    return ["." + ".".join(parts[i:]) for i in range(len(parts))]


def format_named(name: str | FormatPlugin) -> FormatPlugin:
    """The format a name resolves to (``plugin:name`` picks one plugin's); a FormatPlugin
    object is returned as it is."""
    return formats().get(name) if isinstance(name, str) else name


def formats_for_extension(path: str | os.PathLike) -> list[FormatPlugin]:
    reg = formats()
    for suffix in _suffixes(Path(path)):
        hits = reg.ranked([e for e in reg.entries if suffix in e.obj.extensions])
        if hits:
            return [e.obj for e in hits]
    return []


def detect(path: str | os.PathLike, head: bytes | None = None, *, readable: bool = True) -> FormatPlugin:
    """The format of a file: the best content sniff, the extension breaking ties."""
    path = Path(path)
    if head is None:
        head = read_head(path)
    by_ext = formats_for_extension(path)
    best, best_score = None, 0.0
    for fmt in formats():
        if readable and not fmt.can_read:
            continue
        try:
            score = max(0.0, min(1.0, float(fmt.sniff(head))))
        except Exception:  # a plugin's sniff must not break detection of other formats
            score = 0.0
        if fmt in by_ext:
            score += _EXTENSION_BONUS
        if score > best_score:
            best, best_score = fmt, score
    if best is None:
        known = ", ".join(sorted({e for f in formats() for e in f.extensions}))
        raise FormatError(path, f"unknown format: no format plugin recognises this file "
                                f"(known extensions: {known})", offset=0)
    return best


def read_head(path: Path) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read(SNIFF_BYTES)
    except IsADirectoryError:
        raise FormatError(path, "is a directory, expected a motion file") from None
    except FileNotFoundError:
        raise FormatError(path, "no such file") from None
    except OSError as exc:
        raise cannot_read(path, exc) from None


def _resolve(path, format: str | FormatPlugin | None) -> FormatPlugin:
    _refuse_special_file(path)
    return format_named(format) if format else detect(path)


def _refuse_special_file(path) -> None:
    """A pipe or a device would block a reader for ever (or never end)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return   # missing or unreadable: the reader says so
    if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        raise FormatError(path, "not a regular file (a pipe or a device), expected a motion file")


def check_option_file(path: str | os.PathLike, label: str) -> Path:
    """``path`` if it names a regular file. A file that a reader option names (an AMC's
    ``asf``) is read whole, so a pipe would block for ever and a device such as the zero
    device would be read until memory runs out; a directory cannot be read at all. Raises
    UsageError, starting with ``label`` (e.g. "--asf"), for those and for a missing file."""
    path = Path(path)
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise UsageError(f"{label}: no such file {path}") from None
    except OSError:
        return path   # unreadable: the reader says why
    kind = _file_kind(mode)
    if kind != "a regular file":
        raise UsageError(f"{label}: {path} is {kind}, expected a regular file")
    return path


def _file_kind(mode: int) -> str:
    for test, kind in ((stat.S_ISREG, "a regular file"), (stat.S_ISDIR, "a directory"),
                       (stat.S_ISFIFO, "a pipe"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "a device"


def load(path: str | os.PathLike, format: str | FormatPlugin | None = None, *, units: str | None = None,
         **options) -> Motion | Markers:
    """Read a motion or marker file; the format is detected unless named."""
    fmt = _resolve(path, format)
    if not fmt.can_read:
        raise UsageError(f"format {fmt.name} cannot be read")
    options = reader_options(fmt, options, path)
    data = _guarded(path, lambda: _read(fmt, path, options), fmt)
    if units:
        set_units(data, units)
    data.meta.setdefault("source_format", fmt.name)
    data.meta.setdefault("source_path", os.fspath(path))
    return data


def info(path: str | os.PathLike, format: str | FormatPlugin | None = None, **options) -> ClipInfo:
    """Metadata of a file without reading its frames where the format allows (with reader
    options, from a full read: the metadata paths take none)."""
    fmt = _resolve(path, format)
    if options:
        options = reader_options(fmt, options, path)
        meta = _guarded(path, lambda: ClipInfo.of(_read(fmt, path, options), fmt.name, path), fmt)
    else:
        meta = _guarded(path, lambda: _returned(fmt.read_info(path), ClipInfo, fmt, "read_info", path),
                        fmt, "read_info")
    meta.path = os.fspath(path)
    meta.size_bytes = os.path.getsize(path)
    return meta


def _read(fmt: FormatPlugin, path, options: dict) -> Motion | Markers:
    return _returned(fmt.read(path, **options), (Motion, Markers), fmt, "read", path)


_KINDS = {float: "a number", int: "an integer", Path: "a file path", str: "text"}


def reader_options(fmt: FormatPlugin, options: dict, path=None) -> dict:
    """Options checked against what the format declares it reads, text values converted
    (``--read-option fps=60`` arrives as "60")."""
    declared = fmt.read_options or {}
    where = f"{path}: " if path is not None else ""
    out = {}
    for key, value in options.items():
        convert = declared.get(key)
        if convert is None:
            takes = ", ".join(sorted(declared)) or "none"
            raise UsageError(f"{where}format {fmt.name} takes no read option {key!r} "
                             f"(it takes: {takes})")
        if isinstance(value, str) and convert is not str:
            try:
                value = convert(value)
            except (TypeError, ValueError):
                raise UsageError(f"{where}read option {key}={value!r}: expected "
                                 f"{_KINDS.get(convert, convert.__name__)}") from None
        if convert is Path:
            value = check_option_file(value, f"{where}read option {key}")
        out[key] = value
    return out


# What a built-in reader may meet in a file it did not foresee: reported as the file's error.
_FILE_ERRORS = (MemoryError, RecursionError, ValueError, IndexError, KeyError, TypeError,
                UnicodeError, OverflowError, EOFError, OSError)


def _guarded(path, fn, fmt: FormatPlugin | None = None, method: str = "read"):
    """Run a reader, turning stray exceptions into one line so a user never sees a
    traceback for a bad file: a FormatError for a built-in's (a reader bug or a file it did
    not foresee), a PluginError naming the plugin for an installed plugin's (any exception,
    its AttributeError too). MocaptermErrors pass as they are."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", MocaptermWarning)
            result = fn()
    except MocaptermError:
        raise
    except Exception as exc:
        plugin = _installed_plugin(fmt)
        if plugin is not None:
            raise _plugin_failed(plugin, fmt, method, path, exc) from exc
        if not isinstance(exc, _FILE_ERRORS):
            raise
        if isinstance(exc, OSError) and exc.errno is not None:   # the file, or one it names
            raise cannot_read(exc.filename or path, exc) from exc
        raise FormatError(path, f"cannot be read ({type(exc).__name__}: {exc})") from exc
    msgs = [str(w.message) for w in caught if issubclass(w.category, MocaptermWarning)]
    for w in caught:   # let the caller see them too, once, pointing at its own call
        if issubclass(w.category, MocaptermWarning):
            warnings.warn(w.message, w.category, stacklevel=3)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if msgs:
        target = result.meta if hasattr(result, "meta") else None
        if target is not None:
            target.setdefault("warnings", [])
            target["warnings"] += [m for m in msgs if m not in target["warnings"]]
        elif isinstance(result, ClipInfo):
            result.warnings += [m for m in msgs if m not in result.warnings]
    return result


def _installed_plugin(fmt: FormatPlugin | None) -> str | None:
    """The name of the installed (not built-in) plugin that registered ``fmt``; None for a
    built-in or an object registered by no plugin (a caller's own, passed to load)."""
    entry = next((e for e in formats().entries if e.obj is fmt), None) if fmt is not None else None
    return entry.plugin if entry is not None and not entry.builtin else None


def _plugin_failed(plugin: str, fmt: FormatPlugin, method: str, path, exc: Exception) -> PluginError:
    text = " ".join(str(exc).split())
    what = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
    return PluginError(f"{path}: plugin {plugin} failed in the {method} of its format {fmt.name} ({what})")


def _returned(result, expected: type | tuple, fmt: FormatPlugin, method: str, path):
    """``result`` if a format's method returned what its contract says, else one line
    naming the plugin (a read_info returning None would fail later, far from its cause)."""
    if isinstance(result, expected):
        return result
    names = " or ".join(t.__name__ for t in (expected if isinstance(expected, tuple) else (expected,)))
    plugin = _installed_plugin(fmt) or "builtin"
    raise PluginError(f"{path}: plugin {plugin}: the {method} of its format {fmt.name} returned "
                      f"{type(result).__name__}, expected {names}")


def _written(fmt: FormatPlugin, path, write) -> None:
    """Run a format's write; an installed plugin's stray exception is one line naming it."""
    try:
        write()
    except MocaptermError:
        raise
    except Exception as exc:
        plugin = _installed_plugin(fmt)
        if plugin is None:
            raise
        raise _plugin_failed(plugin, fmt, "write", path, exc) from exc


def set_units(data: Motion | Markers, unit: str) -> None:
    try:
        u = _units.canonical(unit)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if isinstance(data, Motion):
        data.skeleton.units = u
    else:
        data.units = u


def save(data: Motion | Markers, path: str | os.PathLike, format: str | FormatPlugin | None = None,
         *, inputs: Iterable[str | os.PathLike] = (), **options) -> FormatPlugin:
    """Write data to path atomically; the format comes from the name unless given.

    ``path`` may be ``-`` (standard output, with a format named) or a symbolic link (its
    target is replaced). Raises UsageError when path is one of ``inputs`` or cannot be an
    output (see ``mocapterm.outputs``), FormatError when the writer refuses the data.
    """
    fmt = _writer_for(path, format)
    kind = "skeleton" if isinstance(data, Motion) else "markers"
    if not fmt.can_write or kind not in fmt.writes:
        hint = ("; save_as writes a skeleton's joints as markers"
                if kind == "skeleton" and "markers" in fmt.writes else "")
        raise UsageError(f"{printable(path)}: format {fmt.name} does not write {kind} data{hint}")
    stdout_name = "stdout" + (fmt.extensions[0] if fmt.extensions else "")
    with atomic_output(path, inputs, stdout_name=stdout_name) as tmp:
        try:
            _written(fmt, path, lambda: fmt.write(data, tmp, **options))
        except FormatError as exc:   # the writer saw the temporary name; the user knows the target
            if exc.path != os.fspath(tmp):
                raise
            raise FormatError(path, exc.message, line=exc.line, offset=exc.offset) from None
    return fmt


def _is_stdout(path) -> bool:
    from .outputs import is_stdout as named_stdout
    return named_stdout(path)


def _writer_for(path, format: str | FormatPlugin | None) -> FormatPlugin:
    if format:
        return format_named(format)
    if _is_stdout(path):
        raise UsageError("-: standard output has no extension to pick a format from; name "
                         "one (--to bvh, --to trc, ...)")
    writers = [f for f in formats_for_extension(path) if f.can_write]
    if not writers:
        raise UsageError(f"{printable(path)}: no format writes files named like this; pass a format "
                         f"(writers: {', '.join(f.name for f in formats() if f.can_write)})")
    return writers[0]


def atomic_output(path: str | os.PathLike, inputs: Iterable[str | os.PathLike] = (), *,
                  stdout_name: str = "stdout"):
    """A context manager yielding a temporary path beside ``path``; on success it is renamed
    into place, else removed (``mocapterm.outputs.atomic_write``: inputs are never
    overwritten, links are written through, devices and FIFOs refused, ``-`` is standard
    output, stale temporaries of the target cleaned).

    The temporary file has the target's own name, in a hidden folder beside it, so a
    writer that records its file's name (TRC's header) records the right one."""
    from .outputs import atomic_write        # (when something is written, not at every start)
    return atomic_write(path, inputs, stdout_name=stdout_name)


def save_as(data: Motion | Markers, path: str | os.PathLike, format: str | FormatPlugin | None = None,
            *, inputs: Iterable[str | os.PathLike] = (), **options) -> FormatPlugin:
    """Like save, but a skeleton motion becomes joint-position markers when the target
    format takes only markers (BVH -> TRC)."""
    fmt = format_named(format) if format else (None if _is_stdout(path) else next(
        (f for f in formats_for_extension(path) if f.can_write), None))
    if fmt is not None and isinstance(data, Motion) and "skeleton" not in fmt.writes and "markers" in fmt.writes:
        data = Markers.from_motion(data)
    return save(data, path, fmt, inputs=inputs, **options)


def iter_motion_files(paths) -> "list[Path]":
    """Files named, and under directories the files a format that reads claims by
    extension (hidden files and folders skipped; exports such as .glb are not walked),
    in sorted order."""
    exts = {e for f in formats() if f.can_read for e in f.extensions}
    out: list[Path] = []
    for p in map(Path, paths):
        if not p.is_dir():
            out.append(p)
            continue
        # A folder that cannot be listed is given as it is: reading it fails, naming it,
        # where skipping it would leave its files out unsaid.
        for root, dirs, files in os.walk(p, onerror=lambda exc: out.append(Path(exc.filename))):
            dirs[:] = sorted(d for d in dirs if not d.startswith("."))
            for name in sorted(files):
                if (not name.startswith(".") and any(s in exts for s in _suffixes(Path(name)))
                        and os.path.isfile(os.path.join(root, name))):   # no pipes, devices
                    out.append(Path(root) / name)
    return out
