"""Writing from the TUI: a compression report in the format its file name's suffix picks,
atomically; the one line shown when the system refuses a write (a read-only archive)."""

from __future__ import annotations

from pathlib import Path

from ..errors import UsageError
from ..io import atomic_output


def export_report(rows: list, path: str | Path, writers: dict, inputs=()) -> Path:
    """Write ``rows`` with ``writers[suffix](rows) -> text`` (suffixes like '.md', '.csv');
    never over one of ``inputs`` (the clips, the catalogue)."""
    path = Path(path).expanduser()
    writer = writers.get(path.suffix.lower())
    if writer is None:
        raise UsageError(f"{path}: export to {', '.join(sorted(writers))}")
    text = writer(rows)
    with atomic_output(path, inputs) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def cannot_write(path, exc: OSError) -> str:
    """'PATH: cannot write (Read-only file system)': the OS error as the UI shows it."""
    return f"{path}: cannot write ({exc.strerror or exc})"
