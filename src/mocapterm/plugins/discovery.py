"""Whether any installed distribution may declare entry points of a group, answered
without importing importlib.metadata.

importlib.metadata (with the email package it pulls in) and its scan of every installed
distribution cost about a tenth of the CLI's start-up. A look at the entry_points.txt files
on sys.path tells when no plugin is installed, the common case; whenever the answer is not
certain (a zip or egg on sys.path, a custom distribution finder) it says "maybe" and the
caller asks importlib.metadata, so the set of plugins found is the same.
"""

from __future__ import annotations

import os
import re
import sys

_METADATA_DIRS = (".dist-info", ".egg-info")


def may_declare(group: str) -> bool:
    """False only when no distribution on sys.path can declare entry points of ``group``."""
    if _custom_finders():
        return True
    header = re.compile(rf"^\s*\[\s*{re.escape(group)}\s*\]\s*$", re.M)
    return any(_dir_may_declare(entry, header) for entry in sys.path)


def _custom_finders() -> bool:
    """A meta path finder other than the standard PathFinder that can list distributions."""
    from importlib.machinery import PathFinder
    return any(hasattr(f, "find_distributions") and f is not PathFinder for f in sys.meta_path)


def _dir_may_declare(entry, header: re.Pattern) -> bool:
    if not isinstance(entry, str):
        return True
    path = entry or "."
    if os.path.isfile(path) or path.lower().endswith(".egg"):
        return True           # zips and eggs: importlib.metadata knows how to read them
    try:
        names = os.listdir(path)
    except OSError:
        return False          # missing or unreadable: importlib.metadata finds nothing there
    for name in names:
        if name.lower().endswith(_METADATA_DIRS):
            try:
                with open(os.path.join(path, name, "entry_points.txt"), encoding="utf-8",
                          errors="replace") as f:
                    if header.search(f.read()):
                        return True
            except OSError:   # no entry points (or an old-style PKG-INFO file)
                continue
    return False
