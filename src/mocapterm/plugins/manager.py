"""Loading plugins: the built-ins, then installed entry points of group "mocapterm".

A plugin that fails to import, or raises inside a hook, is recorded with its error and
skipped; it never stops the program. ``MOCAPTERM_LOAD_PLUGINS`` (comma-separated
entry point or distribution names) limits which installed plugins load; set but empty,
only built-ins do.

Precedence (the order hooks are called in, and who wins a clash of names) is one rule for
every kind of contribution: plugins named in ``MOCAPTERM_PREFER`` first, in that order;
then the built-ins; then the other plugins by name. See docs/plugins.md.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import re
import sys
import traceback
from dataclasses import dataclass, field

import pluggy

from . import discovery, hookspecs

ENTRY_POINT_GROUP = "mocapterm"
LOAD_ENV = "MOCAPTERM_LOAD_PLUGINS"
PREFER_ENV = "MOCAPTERM_PREFER"
BUILTIN = "builtin"     # the qualifier that names every built-in plugin at once

# Built-in plugins are ordinary plugin modules, registered through the same hooks.
BUILTIN_PLUGINS: tuple[str, ...] = (
    "mocapterm.formats.bvh",
    "mocapterm.formats.trc",
    "mocapterm.formats.c3d",
    "mocapterm.formats.ase",
    "mocapterm.formats.asfamc",
    "mocapterm.formats.acl_sjson",
    "mocapterm.formats.gltf",
    "mocapterm.codecs.vbr",
    "mocapterm.codecs.thesis",
    "mocapterm.codecs.lossless",
    "mocapterm.codecs.container",
    "mocapterm.codecs.commands",
    "mocapterm.render.plugin",
    "mocapterm.plugins.scaffold",
    "mocapterm.synthesis.plugin",
    "mocapterm.library.commands",
    "mocapterm.library.insight_commands",
    "mocapterm.tui.commands",
)


@dataclass
class PluginFailure:
    plugin: str
    stage: str          # "import", "load", or the name of the hook that raised
    error: str
    detail: str = ""    # the traceback, for --debug

    def __str__(self) -> str:
        return f"{self.plugin} ({self.stage}): {self.error}"


@dataclass
class PluginInfo:
    name: str
    builtin: bool
    distribution: str | None = None
    version: str | None = None
    hooks: list[str] = field(default_factory=list)
    commands: list[str] = field(default_factory=list)

    def answers_to(self, label: str) -> bool:
        """True if ``label`` names this plugin: its own name, its distribution's name
        (case and -/_ ignored) or, for a built-in, "builtin"."""
        if label == self.name or (self.builtin and label == BUILTIN):
            return True
        return self.distribution is not None and _norm(label) == _norm(self.distribution)


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def env_list(var: str) -> list[str] | None:
    """A comma-separated environment variable as a list; None when it is not set."""
    value = os.environ.get(var)
    if value is None:
        return None
    return [s.strip() for s in value.split(",") if s.strip()]


class Plugins:
    """The loaded plugin set: a pluggy manager plus what failed and where each came from."""

    def __init__(self, builtins=BUILTIN_PLUGINS, entry_points: bool = True):
        self.pm = pluggy.PluginManager("mocapterm")
        self.pm.add_hookspecs(hookspecs)
        self.failures: list[PluginFailure] = []
        self.infos: dict[str, PluginInfo] = {}
        for modname in builtins:
            self._register(PluginInfo(modname, builtin=True),
                           lambda m=modname: importlib.import_module(m))
        if entry_points:
            self._load_entry_points()

    # --- loading ---------------------------------------------------------------------------
    def _register(self, info: PluginInfo, load) -> None:
        try:
            with _prints_to_stderr():
                obj = load()
            self.pm.register(obj, name=info.name)
        except Exception as exc:  # a broken plugin must not stop the program
            self.fail(info.name, "import", exc)
            return
        callers = self.pm.get_hookcallers(obj) or []
        info.hooks = sorted(h.name for h in callers if h.spec is not None)
        unknown = sorted(h.name for h in callers if h.spec is None)
        if unknown:   # a typo in a hook name would otherwise do nothing, silently
            self.failures.append(PluginFailure(
                info.name, "load", f"implements unknown hooks {', '.join(unknown)} (ignored; "
                                   "see docs/plugins.md for the hooks)"))
        self.infos[info.name] = info

    def _load_entry_points(self) -> None:
        allow = env_list(LOAD_ENV)
        if allow == [] or not discovery.may_declare(ENTRY_POINT_GROUP):
            return    # nothing could load: spare the start-up importlib.metadata's scan
        from importlib import metadata
        seen: dict[str, str] = {}
        for ep in sorted(metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
            dist = getattr(ep, "dist", None)
            info = PluginInfo(ep.name, builtin=False,
                              distribution=dist.metadata["Name"] if dist else None,
                              version=dist.version if dist else None)
            if allow is not None and not any(info.answers_to(a) for a in allow):
                continue
            if ep.name in self.infos or ep.name in seen:
                first = self.infos[ep.name].distribution if ep.name in self.infos else seen[ep.name]
                self.failures.append(PluginFailure(
                    ep.name, "load", f"entry point name already taken by {first or 'a built-in'}; "
                                     f"{info.distribution or ep.value} not loaded"))
                continue
            seen[ep.name] = info.distribution or ep.value
            self._register(info, ep.load)

    def fail(self, plugin: str, stage: str, exc: BaseException) -> None:
        self.failures.append(PluginFailure(plugin, stage, _one_line(exc), traceback.format_exc()))

    # --- precedence ------------------------------------------------------------------------
    def rank(self, plugin_name: str) -> tuple:
        """Sort key of a plugin: MOCAPTERM_PREFER order, then built-ins, then by name."""
        info = self.infos.get(plugin_name) or PluginInfo(plugin_name, builtin=False)
        prefer = env_list(PREFER_ENV) or []
        pref = next((i for i, label in enumerate(prefer) if info.answers_to(label)), len(prefer))
        return (pref, not info.builtin, plugin_name)

    def is_builtin(self, plugin_name: str) -> bool:
        info = self.infos.get(plugin_name)
        return bool(info and info.builtin)

    # --- calling hooks ---------------------------------------------------------------------
    def call_each(self, hook_name: str, make_kwargs) -> set[str]:
        """Call a hook on each plugin separately, in precedence order, so one that raises is
        skipped alone. Returns the names of the plugins that raised.

        ``make_kwargs(plugin_name)`` gives the keyword arguments for that plugin's call
        (e.g. a ``register`` callable that records who registered what).
        """
        caller = getattr(self.pm.hook, hook_name)
        failed = set()
        for impl in sorted(caller.get_hookimpls(), key=lambda i: self.rank(i.plugin_name)):
            try:
                with _prints_to_stderr():
                    impl.function(**make_kwargs(impl.plugin_name))
            except Exception as exc:
                self.fail(impl.plugin_name, hook_name, exc)
                failed.add(impl.plugin_name)
        return failed

    def add_commands(self, cli) -> None:
        """Run every plugin's ``register_commands(cli)``. A plugin may add commands (or
        subcommands to a group) but not replace or remove one already there (the core's,
        or a plugin's that ranks higher): that is undone and recorded as a failure. A
        plugin that raises midway keeps none of its commands."""
        for impl in sorted(self.pm.hook.register_commands.get_hookimpls(),
                           key=lambda i: self.rank(i.plugin_name)):
            before = _command_tree(cli)
            groups = {id(g): (g, dict(g.commands))
                      for g in [cli] + [c for _, _, c in before.values() if hasattr(c, "commands")]}
            try:
                with _prints_to_stderr():
                    impl.function(cli=cli)
            except Exception as exc:
                self.fail(impl.plugin_name, "register_commands", exc)
                _restore(groups)
                continue
            after = _command_tree(cli)
            replaced = sorted(p for p in before if after.get(p, (None, None, None))[2] is not before[p][2])
            if replaced:
                self.failures.append(PluginFailure(
                    impl.plugin_name, "register_commands",
                    f"tried to replace the command(s) {', '.join(replaced)}; kept the existing ones"))
            added = sorted(p for p in after if p not in before)
            _restore(groups)
            for path in added:
                group, name, command = after[path]
                if id(group) in groups:            # (commands of a new group come with it)
                    group.commands[name] = command
            if impl.plugin_name in self.infos:
                self.infos[impl.plugin_name].commands += added


def _prints_to_stderr():
    """Around plugin code (its import, its hooks): what it prints goes to standard error,
    since standard output carries the commands' --json output and must stay clean."""
    return contextlib.redirect_stdout(sys.stderr)


def _command_tree(group, prefix: str = "") -> dict[str, tuple]:
    """'name' or 'group sub' -> (its group, its name, the command), through nested groups."""
    out = {}
    for name, command in group.commands.items():
        out[prefix + name] = (group, name, command)
        if hasattr(command, "commands"):
            out.update(_command_tree(command, f"{prefix}{name} "))
    return out


def _restore(groups: dict) -> None:
    for group, commands in groups.values():
        group.commands.clear()
        group.commands.update(commands)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def get_plugins() -> Plugins:
    """The plugin set of the active application context, loaded on first use."""
    from ..services.context import active
    return active().plugins


def reload_plugins(builtins=None, entry_points: bool = True) -> Plugins:
    """Load the active context's plugins again (after installing one, or changing
    MOCAPTERM_LOAD_PLUGINS); ``builtins`` and ``entry_points`` as for :class:`Plugins`."""
    from ..services.context import active
    ctx = active()
    ctx.builtins, ctx.entry_points = builtins, entry_points
    ctx.reload()
    return ctx.plugins
