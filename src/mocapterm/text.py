"""Text shown to a person: names made safe to print, and a console that never cuts piped output.

A file name may hold any byte but the slash and NUL: an ESC starts a terminal escape
sequence (a name could recolour, move the cursor or retitle the window), a newline splits a
table row or an error line, and bytes that are not UTF-8 reach Python as lone surrogates
that no terminal encoding can print. ``printable`` shows each of them as a Python-style
escape, so what is printed is one line that says exactly what the name holds.
"""

from __future__ import annotations

import os
import sys
import unicodedata

# Lines no longer than this are never folded when standard output is a file or a pipe.
PIPE_WIDTH = 10_000

_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def printable(text: str | os.PathLike | bytes) -> str:
    """``text`` with every control or unprintable character escaped: ``\\x1b``, ``\\n``,
    ``\\u2028``; bytes that were not UTF-8 (surrogate escapes) as ``\\xNN``. Ordinary text,
    accents and wide characters included, is returned unchanged."""
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    text = os.fspath(text) if isinstance(text, os.PathLike) else str(text)
    if text.isprintable():
        return text
    return "".join(_escape(ch) for ch in text)


def strip_path(message: str, path) -> str:
    """``message`` without a leading ``"PATH: "`` where the file is named already (a
    warning under its file, a catalogue row)."""
    prefix = f"{os.fspath(path)}: "
    return message[len(prefix):] if message.startswith(prefix) else message


def _escape(ch: str) -> str:
    if ch.isprintable() or ch == " ":
        return ch
    if ch in _NAMED:
        return _NAMED[ch]
    code = ord(ch)
    if 0xDC80 <= code <= 0xDCFF:            # a byte os.fsdecode could not decode
        return f"\\x{code - 0xDC00:02x}"
    if code < 0x100:
        return f"\\x{code:02x}"
    if unicodedata.category(ch) == "Zs":    # an odd-width space is harmless
        return ch
    return f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"


def output_console(stderr: bool = False):
    """A rich Console for a command's output: the terminal's width in a terminal (or the
    width $COLUMNS asks for); when the stream is a file or a pipe, wide enough that no value
    is cut or folded (a script reads whole paths and numbers)."""
    from rich.console import Console
    stream = sys.stderr if stderr else sys.stdout
    if _is_terminal(stream) or os.environ.get("COLUMNS", "").strip().isdigit():
        return Console(stderr=stderr)
    return Console(stderr=stderr, width=PIPE_WIDTH)


def _is_terminal(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False
