"""The service layer: typed operations that the CLI commands and the TUI screens share.

Each batch operation (scan, info, validate, convert, compress, decompress, report) takes
an :class:`AppContext` and its request, and gives a :class:`Batch`: one
:class:`FileResult` per file as each completes (done, failed with its one-line message,
or skipped as up to date) and a :class:`Summary` at the end. The per-file work runs on the
context's job runner: local worker processes, or a Dask cluster.
"""

from .batch import Batch, FileResult, Summary
from .context import AppContext, RunnerSettings, active, activate
from .jobs import Limits, Outcome, Task

__all__ = ["AppContext", "Batch", "FileResult", "Limits", "Outcome", "RunnerSettings", "Summary",
           "Task", "activate", "active"]
