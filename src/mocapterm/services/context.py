"""The application context: the loaded plugins, their registries, the chosen renderers and
the job runner, made once by the CLI, the TUI or a test.

Library code that is handed no context (``mocapterm.load(path)`` from a script) uses the
active one, made on first use. ``with ctx.activated():`` makes another one active for a
while (tests, a second TUI app); nothing else keeps plugin state in module globals.
"""

from __future__ import annotations

import contextlib
import os
import threading
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .jobs import Engine, Limits

SCHEDULER_ENV = "MOCAPTERM_SCHEDULER"


@dataclass(frozen=True)
class RunnerSettings:
    """How batches run: local worker processes (``jobs``), or a Dask scheduler's address."""

    jobs: int | None = None                 # None: one a core
    scheduler: str | None = None            # tcp://HOST:PORT; None: MOCAPTERM_SCHEDULER or local
    timeout_s: float | None = None          # None: Limits.default
    memory_bytes: int | None = None

    def limits(self, workers: int) -> Limits:
        from .jobs import Limits
        base = Limits.default(workers)
        return Limits(self.timeout_s if self.timeout_s is not None else base.timeout_s,
                      self.memory_bytes if self.memory_bytes is not None else base.memory_bytes)

    def scheduler_address(self) -> str | None:
        return self.scheduler or os.environ.get(SCHEDULER_ENV) or None


@dataclass
class AppContext:
    """Everything the features share in one process (see the module docstring)."""

    runner: RunnerSettings = field(default_factory=RunnerSettings)
    debug: bool = False                         # errors raise (tracebacks) instead of one line
    builtins: tuple[str, ...] | None = None     # None: the built-in plugins
    entry_points: bool = True                   # installed plugins too
    _plugins: object = field(default=None, repr=False)
    _registries: dict = field(default_factory=dict, repr=False)
    _renderers: dict = field(default_factory=dict, repr=False)
    _lock: threading.RLock = field(default_factory=threading.RLock, repr=False)

    # --- plugins and registries ------------------------------------------------------------

    @property
    def plugins(self):
        """The loaded plugin set (loaded on first use)."""
        with self._lock:
            if self._plugins is None:
                from ..plugins.manager import BUILTIN_PLUGINS, Plugins
                builtins = BUILTIN_PLUGINS if self.builtins is None else self.builtins
                self._plugins = Plugins(builtins, entry_points=self.entry_points)
            return self._plugins

    def registry(self, kind: str):
        """The registry of one kind (formats, codecs, synthesizers, renderers)."""
        from ..plugins.registry import KINDS, build
        with self._lock:
            if kind not in self._registries:
                if kind not in KINDS:
                    raise ValueError(f"unknown plugin kind {kind!r}")
                self._registries[kind] = build(kind, self.plugins)
            return self._registries[kind]

    def reload(self) -> None:
        """Load plugins again (after installing one, or changing MOCAPTERM_LOAD_PLUGINS)."""
        with self._lock:
            self._plugins = None
            self.reload_registries()

    def reload_registries(self) -> None:
        """Build the registries again from the loaded plugins (and choose renderers again)."""
        with self._lock:
            self._registries.clear()
            self._renderers.clear()

    # --- renderers -------------------------------------------------------------------------

    def chosen_renderer(self, key: str, choose):
        """The renderer chosen for ``key`` ("auto" or a name), choosing it once with ``choose()``."""
        with self._lock:
            if key not in self._renderers:
                self._renderers[key] = choose()
            return self._renderers[key]

    def forget_renderers(self) -> None:
        with self._lock:
            self._renderers.clear()

    # --- the job runner --------------------------------------------------------------------

    def engine(self, tasks: int | None = None) -> Engine:
        """A fresh engine for a batch of ``tasks``: Dask when a scheduler is named, else local
        worker processes (one a core, never more than the tasks). The caller closes it
        (``with ctx.engine(n) as engine``)."""
        from .local import LocalEngine, cores
        address = self.runner.scheduler_address()
        if address:
            from .dask_engine import DaskEngine
            return DaskEngine(address, self.runner.limits(self.runner.jobs or cores()))
        workers = min(self.runner.jobs or cores(), tasks or cores())
        return LocalEngine(workers, self.runner.limits(workers))

    def with_runner(self, **changes) -> "AppContext":
        """This context with other runner settings (the same plugins and registries)."""
        from dataclasses import replace
        other = replace(self, runner=replace(self.runner, **changes))
        return other

    # --- the active context ----------------------------------------------------------------

    @contextlib.contextmanager
    def activated(self):
        """Make this the active context inside the block (the one before comes back after)."""
        global _ACTIVE
        with _SWITCH:
            before, _ACTIVE = _ACTIVE, self
        try:
            yield self
        finally:
            with _SWITCH:
                _ACTIVE = before


_ACTIVE: AppContext | None = None
_SWITCH = threading.Lock()


def active() -> AppContext:
    """The active application context (made with the defaults on first use)."""
    global _ACTIVE
    with _SWITCH:
        if _ACTIVE is None:
            _ACTIVE = AppContext()
        return _ACTIVE


def activate(ctx: AppContext) -> AppContext:
    """Make ``ctx`` the active context for the rest of the process (the CLI and the TUI)."""
    global _ACTIVE
    with _SWITCH:
        _ACTIVE = ctx
    return ctx
