"""The ledger of a batch's output folder: which outputs are up to date with their sources.

One JSON line per output written, appended as each file is done (``.mocapterm/outputs.jsonl``
in the output folder), so a batch that was interrupted, even by SIGKILL, goes on where it
stopped: an output is up to date when it is still the file that was written (size and
mtime), made with the same settings, from a source whose size and mtime, or else content
hash, are the recorded ones. A torn last line (a kill mid-write) is ignored.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import cannot_read
from ..library.probe import file_hash        # the catalogue's content hash (sha256)

LEDGER_DIR = ".mocapterm"
LEDGER_NAME = "outputs.jsonl"


def source_stamp(path) -> dict:
    """A source's size, mtime and content hash, taken before it is read (so the entry
    describes the content the output was made from). Raises FormatError ("PATH: cannot
    read: permission denied") for a source that cannot be read."""
    try:
        st = os.stat(path)
        return {"size": st.st_size, "mtime_ns": st.st_mtime_ns, "sha256": file_hash(Path(path))}
    except OSError as exc:
        raise cannot_read(path, exc) from None


def settings_key(settings: dict) -> str:
    text = json.dumps(settings, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass
class Ledger:
    folder: Path
    entries: dict[str, dict] = field(default_factory=dict)

    @property
    def path(self) -> Path:
        return self.folder / LEDGER_DIR / LEDGER_NAME

    @classmethod
    def open(cls, folder: Path) -> "Ledger":
        """The ledger of ``folder`` (empty when it has none). A ledger path that is a FIFO,
        a device or a folder is refused in one line (reading it could block forever)."""
        from ..outputs import check_output
        ledger = cls(Path(folder))
        if os.path.lexists(ledger.path):
            check_output(ledger.path)
        try:
            with open(ledger.path, encoding="utf-8", errors="surrogateescape") as f:
                for line in f:
                    entry = _entry(line)
                    if entry:
                        ledger.entries[entry["target"]] = entry
        except FileNotFoundError:
            pass
        return ledger

    def _key(self, target: Path) -> str:
        return os.path.relpath(os.path.abspath(target), os.path.abspath(self.folder))

    def is_current(self, source: Path, target: Path, settings: dict) -> bool:
        """True when ``target`` was made from ``source`` as it is now, with ``settings``."""
        entry = self.entries.get(self._key(target))
        if entry is None or entry["settings"] != settings_key(settings):
            return False
        try:
            out = target.stat()
        except OSError:
            return False
        if (out.st_size, out.st_mtime_ns) != (entry["target_size"], entry["target_mtime_ns"]):
            return False
        src = source.stat()
        if (src.st_size, src.st_mtime_ns) == (entry["size"], entry["mtime_ns"]):
            return True
        return src.st_size == entry["size"] and file_hash(source) == entry["sha256"]

    def record(self, source: Path, target: Path, settings: dict, stamp: dict | None = None) -> None:
        """Append the entry of an output just written; ``stamp`` is the source as the task
        read it (``source_stamp``, made in the worker), else it is taken now."""
        stamp = stamp or source_stamp(source)
        out = target.stat()
        entry = {"target": self._key(target), "source": os.path.abspath(source), **stamp,
                 "settings": settings_key(settings), "target_size": out.st_size,
                 "target_mtime_ns": out.st_mtime_ns}
        self.entries[entry["target"]] = entry
        self.path.parent.mkdir(exist_ok=True)
        with open(self.path, "a", encoding="utf-8", errors="surrogateescape") as f:
            f.write(json.dumps(entry, ensure_ascii=False) + "\n")


_KEYS = {"target", "source", "size", "mtime_ns", "sha256", "settings", "target_size", "target_mtime_ns"}


def _entry(line: str) -> dict | None:
    try:
        entry = json.loads(line)
    except ValueError:
        return None
    return entry if isinstance(entry, dict) and _KEYS <= entry.keys() else None
