"""The project's exception types: what a user can cause, said in one line.

The CLI and TUI print ``str(error)`` and exit non-zero; only ``--debug`` shows a traceback.
"""

from __future__ import annotations

import os


class MocaptermError(Exception):
    """Base of every error a user can cause (bad file, bad argument, bad plugin)."""


class UsageError(MocaptermError):
    """A bad argument or option value."""


class FormatError(MocaptermError):
    """A file that cannot be read as its format: names the file, where, and what was expected."""

    def __init__(self, path: str | os.PathLike | None, message: str, *,
                 line: int | None = None, offset: int | None = None):
        self.path = os.fspath(path) if path is not None else None
        self.message = message
        self.line = line
        self.offset = offset
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.path or "<input>"
        if self.line is not None:
            where += f":{self.line}"
        elif self.offset is not None:
            where += f": byte {self.offset}"
        return f"{where}: {self.message}"


def os_reason(exc: OSError) -> str:
    """What the operating system said went wrong, in lower case: "permission denied"."""
    text = exc.strerror or str(exc)
    return text[:1].lower() + text[1:]


def cannot_read(path: str | os.PathLike | None, exc: OSError, **where) -> FormatError:
    """The error of a file that could not be opened or read, one line for every reader and
    command: "PATH: cannot read: permission denied". ``where``: ``line`` or ``offset``, as
    FormatError takes them. A folder a walk could not list is given to the readers as it
    is, so that it is named: "PATH: cannot read this folder: permission denied; ..."."""
    if path is not None and os.path.isdir(path):
        return FormatError(path, unlisted_folder(os_reason(exc)))
    return FormatError(path, f"cannot read: {os_reason(exc)}", **where)


def unlisted_folder(reason: str) -> str:
    """Why a walk left out a folder's files: "cannot read this folder: permission denied;
    its files were left out"."""
    return f"cannot read this folder: {reason}; its files were left out"


class CodecError(MocaptermError):
    """A payload or container that cannot be decoded, or an encoding that cannot be made."""


class PluginError(MocaptermError):
    """A plugin that is missing, ambiguous or broken."""


class MocaptermWarning(UserWarning):
    """Something a reader tolerated (e.g. a header count that disagrees with the data)."""
