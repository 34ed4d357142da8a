"""The archive catalogue: SQLite (WAL, FTS5) of every motion file, scans, search, tags, notes.

Names are imported on first use, so loading the built-in plugin (every CLI start) stays cheap.
"""

from .._lazy import lazy_exports

_EXPORTS = {
    "Catalog": ".catalog", "Clip": ".catalog", "default_catalog_path": ".catalog",
    "find_catalog": ".catalog", "open_catalog": ".catalog", "parse_query": ".query",
    "ScanReport": ".scanner", "scan": ".scanner",
}
__getattr__, __all__ = lazy_exports(__name__, _EXPORTS)
