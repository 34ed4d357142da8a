"""A local worker process: ``python -m mocapterm.services.worker IN_FD OUT_FD MEMORY_BYTES``.

It reads the parent's ``sys.path`` first (so tasks import as they do in the parent), caps
its address space (the memory limit), says it is ready, then runs one Task at a time and
sends back its Outcome, until it reads None or the pipe closes. A plain child process, not
multiprocessing's spawn: nothing re-runs the parent's main script (a script without a
``__main__`` guard, a TUI, ``python -``), and starting one from a thread is safe.
"""

from __future__ import annotations

import os
import signal
import sys
from multiprocessing.connection import Connection

READY = "ready"         # the first message: imported and waiting (task deadlines start now)


def serve(inbox: Connection, outbox: Connection, memory_bytes: int) -> None:
    from .jobs import Limits, Outcome, run_inline
    if memory_bytes:
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))
    outbox.send(READY)
    while True:
        try:
            task = inbox.recv()
        except EOFError:
            return
        if task is None:
            return
        try:
            outcome = run_inline(task)
        except MemoryError:
            outbox.send(Outcome(task.key, error=Limits(None, memory_bytes or None).describe_memory()))
            return                                  # a fresh worker for what comes next
        outbox.send(outcome)


def main(argv: list[str]) -> int:
    signal.signal(signal.SIGINT, signal.SIG_IGN)    # the parent decides when to stop
    inbox = Connection(int(argv[0]), writable=False)
    outbox = Connection(int(argv[1]), readable=False)
    sys.path[:] = inbox.recv()
    sys.stdout = sys.stderr                         # a task's print() never reaches the pipe
    import warnings
    from ..errors import MocaptermWarning
    # A task reports what it needs of its reader's warnings in its result (info, validate
    # and scan collect them); printed here they would break the parent's progress display.
    warnings.simplefilter("ignore", MocaptermWarning)
    serve(inbox, outbox, int(argv[2]))
    return 0


if __name__ == "__main__":
    status = main(sys.argv[1:])
    sys.stderr.flush()
    # Without the interpreter's teardown (tens of milliseconds with numpy and the codecs
    # loaded), which the parent would wait for at the end of every batch.
    os._exit(status)
