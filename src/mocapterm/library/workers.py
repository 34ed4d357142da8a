"""Scan workers: child processes (``python -c "...workers import main; main()"``) that probe
batches of files, one JSON line in and one out.

Plain subprocesses rather than multiprocessing: nothing re-imports the caller's
``__main__``, starting them from a thread (the TUI scans in one) is safe, and only JSON
crosses the pipe. A batch whose worker dies is retried file by file in a new worker; a
file that still kills it is recorded with that error, so one bad file or reader cannot stop
a scan.
"""

from __future__ import annotations

import collections
import json
import selectors
import signal
import subprocess
import sys

from .probe import probe_batch


def _spawn(validate: bool) -> subprocess.Popen:
    cmd = [sys.executable, "-c", "from mocapterm.library.workers import main; main()"]
    cmd += ["--validate"] if validate else []
    return subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                            encoding="utf-8", errors="surrogateescape", bufsize=1)


def _crashed(job, code) -> dict:
    path, rel, _ = job
    return {"path": rel, "name": rel.rsplit("/", 1)[-1].split(".")[0],
            "error": f"reading this file stopped the scan worker (exit status {code})"}


def _decode(line: str):
    try:
        return json.loads(line) if line else None
    except ValueError:
        return None


def run_parallel(batches: list[list], workers: int, validate: bool, cancel=None):
    """Yield the probe results of each batch (in completion order) from ``workers`` children."""
    queue = collections.deque(batches)
    procs = [_spawn(validate) for _ in range(min(workers, len(batches)))]
    busy: dict[subprocess.Popen, list] = {}
    sel = selectors.DefaultSelector()

    def feed(proc) -> None:
        if queue and not (cancel and cancel.is_set()):
            batch = queue.popleft()
            proc.stdin.write(json.dumps(batch) + "\n")
            proc.stdin.flush()
            busy[proc] = batch
            sel.register(proc.stdout, selectors.EVENT_READ, proc)

    try:
        for proc in procs:
            feed(proc)
        while busy:
            for key, _ in sel.select(timeout=0.5):
                proc = key.data
                line = proc.stdout.readline()
                sel.unregister(proc.stdout)
                batch = busy.pop(proc)
                results = _decode(line)
                if results is not None:
                    feed(proc)          # the next batch first: it works while these are recorded
                    yield results
                    continue
                _stop(proc)
                code = proc.returncode
                procs.remove(proc)
                if len(batch) == 1:
                    yield [_crashed(batch[0], code)]
                else:
                    queue.extendleft([job] for job in reversed(batch))
                replacement = _spawn(validate)
                procs.append(replacement)
                feed(replacement)
    finally:
        sel.close()
        for proc in procs:
            _stop(proc)


def _stop(proc: subprocess.Popen) -> None:
    try:
        proc.stdin.close()
        proc.wait(timeout=5)
    except (OSError, subprocess.TimeoutExpired):
        proc.kill()
        proc.wait()


def main(argv=None) -> int:
    """Worker loop: read a JSON list of [path, rel, known_hash] a line, answer a JSON list."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the parent decides when to stop
    validate = "--validate" in (sys.argv[1:] if argv is None else argv)
    answers, sys.stdout = sys.stdout, sys.stderr    # a plugin's print() must not garble the pipe
    for line in sys.stdin:
        jobs = [tuple(job) for job in json.loads(line)]
        answers.write(json.dumps(probe_batch(jobs, validate)) + "\n")
        answers.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
