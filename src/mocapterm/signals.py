"""SIGTERM handled like Ctrl-C, so an interrupted command still removes its temporary output.

Python turns SIGINT into KeyboardInterrupt, which unwinds the stack and runs every
``finally`` (``outputs.atomic_write`` removes its temporary there). SIGTERM, what ``kill``,
``timeout`` and service managers send, would end the process at once and leave the
temporary behind; ``terminate_on_sigterm`` makes it raise ``Terminated`` instead.
"""

from __future__ import annotations

import signal
import threading

# The conventional exit statuses: 128 plus the signal's number.
EXIT_INTERRUPTED = 128 + signal.SIGINT
EXIT_TERMINATED = 128 + signal.SIGTERM


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived. A KeyboardInterrupt, so whatever cleans up after Ctrl-C does here too."""


def _raise_terminated(signum, frame):
    raise Terminated()


def terminate_on_sigterm() -> None:
    """Make SIGTERM raise Terminated in the main thread (elsewhere signals cannot be set)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _raise_terminated)


def exit_status(exc: KeyboardInterrupt) -> int:
    """143 for SIGTERM, 130 for Ctrl-C."""
    return EXIT_TERMINATED if isinstance(exc, Terminated) else EXIT_INTERRUPTED


def describe(exc: KeyboardInterrupt) -> str:
    """The one line an interrupted command prints."""
    return "terminated" if isinstance(exc, Terminated) else "interrupted"
