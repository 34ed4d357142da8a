"""The service layer: typed operations that the CLI commands and the TUI screens share.

Each batch operation (scan, info, validate, convert, compress, decompress, report) takes
an :class:`AppContext` and its request, and gives a :class:`Batch`: one
:class:`FileResult` per file as each completes (done, failed with its one-line message,
or skipped as up to date) and a :class:`Summary` at the end. The per-file work runs on the
context's job runner: local worker processes, or a Dask cluster.

Names are imported on first use: every start loads the plugins through the active
context, and should not pay for the batch machinery then.
"""

from .._lazy import lazy_exports

_EXPORTS = {
    "Batch": ".batch", "FileResult": ".batch", "Summary": ".batch",
    "AppContext": ".context", "RunnerSettings": ".context", "active": ".context",
    "activate": ".context", "Limits": ".jobs", "Outcome": ".jobs", "Task": ".jobs",
}
__getattr__, __all__ = lazy_exports(__name__, _EXPORTS)
