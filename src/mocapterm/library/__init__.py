"""The archive catalogue: SQLite (WAL, FTS5) of every motion file, scans, search, tags, notes.

Names are imported on first use, so loading the built-in plugin (every CLI start) stays cheap.
"""

import importlib

_EXPORTS = {
    "Catalog": ".catalog", "Clip": ".catalog", "default_catalog_path": ".catalog",
    "find_catalog": ".catalog", "open_catalog": ".catalog", "parse_query": ".query",
    "ScanReport": ".scanner", "scan": ".scanner",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name], __name__), name)
    globals()[name] = value
    return value
