"""Where an output may go, and writing it so that nothing is lost.

Every command that writes goes through this module, directly or through
``io.save``/``io.atomic_output`` (so plugins' writers get the same care). The rules:

- An output that is the same file as an input (same device and inode: a hard link or a
  symbolic link to it counts) is refused before anything is read or written.
- A symbolic link given as the output is written through: the new file is made beside the
  link's target and renamed over the target, so the link keeps pointing at it.
- A device, a FIFO or a socket is never replaced, and a folder is never written over.
- One output file needs its folder to exist (a missing or misspelt folder is a mistake, not
  a request); a batch's output folder is created with its parents (``prepare_batch_folder``).
- ``-`` is standard output: the whole file is written to a temporary file first, then copied
  out, so a failed write prints nothing.
- The temporary output is ``.NAME.mocapterm-tmp/PID-RANDOM/NAME`` beside the target: a
  hidden folder of the target's temporaries, one folder a write, and a file of the target's
  own name (writers such as TRC's record it). It is removed when the write fails or is
  interrupted (SIGINT, or SIGTERM with ``mocapterm.signals``); one left by a killed process
  is removed by the next write of the same target once its process is gone or it is older
  than ``STALE_AFTER_S``. Finding them costs one look into that hidden folder, whatever
  else the target's folder holds.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import shutil
import stat
import sys
import tempfile
import time
from collections.abc import Iterable, Iterator
from pathlib import Path

from .errors import UsageError
from .text import printable

STDOUT = "-"
TEMP_MARK = ".mocapterm-tmp"
STALE_AFTER_S = 6 * 3600.0
# A hidden temporary's name must fit the 255 bytes most file systems allow.
_MAX_NAME_IN_TEMP = 180

_SPECIAL_KINDS = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                  (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"))


def is_stdout(target: str | os.PathLike) -> bool:
    """True when ``target`` is ``-``, the name of standard output."""
    return os.fspath(target) == STDOUT


def check_output(target: str | os.PathLike, inputs: Iterable[str | os.PathLike] = ()) -> Path:
    """Check that one output file may be written at ``target``; return the path to write
    (a symbolic link's final target; ``Path("-")`` for standard output).

    Raises UsageError, in one line naming the path, when the target is the same file as one
    of ``inputs``, is a folder, a device, a FIFO or a socket, is a symbolic link that loops,
    or when its folder is missing or is a file.
    """
    if is_stdout(target):
        return Path(STDOUT)
    path = Path(target)
    real = _follow_links(path)
    existing = _stat(real)
    if existing is not None:
        _refuse_non_regular(path, existing)
        _refuse_an_input(path, existing, inputs)
    _require_folder(path, real.parent if str(real.parent) else Path("."))
    return real


def check_outputs(targets: Iterable[str | os.PathLike | None],
                  inputs: Iterable[str | os.PathLike] = ()) -> list[Path]:
    """``check_output`` for each of a command's outputs (None: an output not asked for),
    and no two of them the same file (a motion and its report, say). Returns the paths
    to write, in order, None kept."""
    inputs = list(inputs)
    out, seen = [], {}
    for target in targets:
        if target is None:
            out.append(None)
            continue
        real = check_output(target, inputs)
        key = os.path.abspath(real) if not is_stdout(real) else STDOUT
        if key in seen:
            also = "" if os.fspath(seen[key]) == os.fspath(target) else f" (also as {printable(seen[key])})"
            raise UsageError(f"{printable(target)} is named for two outputs{also}; "
                             "give each its own file")
        seen[key] = target
        out.append(real)
    return out


def prepare_batch_folder(path: str | os.PathLike) -> Path:
    """Make sure the output folder of a batch exists, creating it and its parents; return it.

    Raises UsageError when the path, or a folder on the way to it, is a file, or when the
    folder cannot be created (permissions, a read-only file system).
    """
    path = Path(path)
    blocker = _file_in_the_way(path)
    if blocker is not None:
        raise UsageError(f"{printable(blocker)} is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{printable(path)}: cannot create the folder "
                         f"({exc.strerror or exc})") from None
    return path


@contextlib.contextmanager
def atomic_write(target: str | os.PathLike, inputs: Iterable[str | os.PathLike] = (), *,
                 stdout_name: str = "stdout") -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces the target, else it is removed.

    ``target`` is checked with ``check_output(target, inputs)`` first. For ``-`` the file
    (named ``stdout_name``, which may carry the format's extension) is copied to standard
    output once written.
    """
    real = check_output(target, inputs)
    if is_stdout(real):
        with _stdout_temporary(stdout_name) as tmp:
            yield tmp
            _copy_to_stdout(tmp)
        return
    remove_stale_temporaries(real)
    folder = _make_temp_folder(real)
    tmp = folder / real.name
    try:
        yield tmp
        _refuse_non_regular(Path(target), _stat(real))   # made a FIFO while we wrote?
        os.chmod(tmp, _new_file_mode(real))   # a saved file is an ordinary file
        os.replace(tmp, real)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
        _remove_if_empty(folder.parent)


def temp_folder(target: Path) -> Path:
    """The hidden folder beside ``target`` that holds its temporaries, one folder a write
    named PID-RANDOM."""
    return target.parent / f".{target.name[:_MAX_NAME_IN_TEMP]}{TEMP_MARK}"


def remove_stale_temporaries(target: Path, *, now: float | None = None) -> list[Path]:
    """Remove the hidden temporaries of ``target`` that a killed process left; return them.

    One is stale when the process its name records is no longer running, or when it is
    older than STALE_AFTER_S (a process id may have been reused). Temporaries of a running
    write are kept.
    """
    root = temp_folder(target)
    now = time.time() if now is None else now
    removed = []
    try:
        entries = list(os.scandir(root))
    except OSError:   # none (the usual case), or not a folder
        return removed
    for entry in entries:
        if _is_stale(entry, now):
            shutil.rmtree(entry.path, ignore_errors=True)
            removed.append(Path(entry.path))
    _remove_if_empty(root)
    return removed


# --- checks ------------------------------------------------------------------------------------

def _follow_links(path: Path) -> Path:
    """The file a symbolic link finally names (the path itself when it is no link)."""
    if not path.is_symlink():
        return path
    try:
        return Path(os.path.realpath(path, strict=False))
    except OSError as exc:   # a loop on an older Python
        raise UsageError(f"{printable(path)}: cannot follow the link ({exc.strerror or exc})") from None


def _stat(path: Path) -> os.stat_result | None:
    try:
        return os.stat(path)
    except FileNotFoundError:
        return None
    except OSError as exc:
        if exc.errno == errno.ELOOP:   # a link that points at itself
            raise UsageError(f"{printable(path)}: a symbolic link that loops") from None
        return None   # not a folder on the way, and the like: _require_folder says what


def _refuse_non_regular(shown: Path, st: os.stat_result | None) -> None:
    if st is None or stat.S_ISREG(st.st_mode):
        return
    if stat.S_ISDIR(st.st_mode):
        raise UsageError(f"{printable(shown)} is a folder, not a file")
    kind = next((name for test, name in _SPECIAL_KINDS if test(st.st_mode)), "not a regular file")
    raise UsageError(f"{printable(shown)} is {kind}; an output is never written over one "
                     f"(use - for standard output)")


def _refuse_an_input(shown: Path, st: os.stat_result, inputs) -> None:
    for source in inputs:
        if not isinstance(source, (str, os.PathLike)) or is_stdout(source):
            continue   # an integer would be taken for a file descriptor
        try:
            other = os.stat(source)
        except OSError:
            continue
        if (other.st_dev, other.st_ino) == (st.st_dev, st.st_ino):
            same = "" if os.fspath(source) == os.fspath(shown) else f" ({printable(source)})"
            raise UsageError(f"{printable(shown)} is the same file as the input{same}; "
                             "write the output to another name")


def _require_folder(shown: Path, folder: Path) -> None:
    if folder.is_dir():
        return
    blocker = _file_in_the_way(folder)
    if blocker is not None:
        raise UsageError(f"{printable(shown)}: {printable(blocker)} is a file, not a folder")
    raise UsageError(f"{printable(shown)}: the folder {printable(folder)} does not exist "
                     "(create it first)")


def _file_in_the_way(path: Path) -> Path | None:
    """The nearest existing path on the way to ``path`` (itself included) that is not a folder."""
    for p in [path, *path.parents]:
        if p.exists() or p.is_symlink():
            return None if p.is_dir() else p
    return None


# --- temporaries ---------------------------------------------------------------------------------

def _make_temp_folder(target: Path) -> Path:
    root = temp_folder(target)
    for _ in range(100):
        folder = root / f"{os.getpid()}-{secrets.token_hex(4)}"
        try:
            os.makedirs(root, 0o700, exist_ok=True)
            os.mkdir(folder, 0o700)
            return folder
        except (FileExistsError, FileNotFoundError):
            continue   # a name taken, or another write removed the empty root just then
        except OSError as exc:   # a read-only or special folder
            raise UsageError(f"{printable(target)}: cannot write here "
                             f"({exc.strerror or exc})") from None
    raise UsageError(f"{printable(target)}: cannot write here (no temporary file can be made "
                     "beside it)")


def _remove_if_empty(folder: Path) -> None:
    try:
        os.rmdir(folder)
    except OSError:
        pass   # another write's folder is in it, or it is gone already


def _is_stale(entry: os.DirEntry, now: float) -> bool:
    pid_text = entry.name.partition("-")[0]
    if not pid_text.isdigit():
        return False   # not one of ours
    try:
        age = now - entry.stat(follow_symlinks=False).st_mtime
    except OSError:
        return False
    return age > STALE_AFTER_S or not _process_alive(int(pid_text))


def _process_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return pid > 0   # someone else's process: alive
    return not _zombie(pid)


def _zombie(pid: int) -> bool:
    """A process killed but not yet reaped (its parent died too, and nothing reaps it in
    some containers): it writes nothing more."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            return f.read().rsplit(b")", 1)[1].split()[0] == b"Z"
    except (OSError, IndexError):
        return False


def _new_file_mode(path: Path) -> int:
    """The mode a file written in place would get: the target's own if it exists, else
    0666 less the umask."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


@contextlib.contextmanager
def _stdout_temporary(name: str) -> Iterator[Path]:
    folder = Path(tempfile.mkdtemp(prefix=f"mocapterm-stdout-{os.getpid()}-"))
    try:
        yield folder / name
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _copy_to_stdout(tmp: Path) -> None:
    out = sys.stdout.buffer
    with open(tmp, "rb") as f:
        shutil.copyfileobj(f, out)
    out.flush()


def inputs_of(*paths: str | os.PathLike, read_options: dict | None = None) -> list:
    """What a command reads, for ``check_output``: the paths named and every reader-option
    value (``--asf PATH`` names a file read too; other values are compared harmlessly)."""
    values = (read_options or {}).values()
    return [p for p in (*paths, *values) if isinstance(p, (str, os.PathLike))]
