"""Registries of what plugins contribute (formats, codecs, synthesizers, renderers).

Precedence when two plugins register the same name (or, for formats, extension) is the
manager's (``Plugins.rank``):
1. plugins named in ``MOCAPTERM_PREFER`` (comma-separated), in that order;
2. built-in plugins;
3. other plugins, by plugin name.
Any entry is also reachable as ``plugin:name`` whatever its rank, where ``plugin`` is the
plugin's entry point name, its distribution name, or ``builtin``; every clash is listed by
``mocapterm plugins``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import PluginError
from .manager import PREFER_ENV, PluginFailure, get_plugins

__all__ = ["KINDS", "PREFER_ENV", "Entry", "Registry", "get", "reset"]

KINDS = {
    "formats": "register_formats",
    "codecs": "register_codecs",
    "synthesizers": "register_synthesizers",
    "renderers": "register_renderers",
}


@dataclass
class Entry:
    name: str
    plugin: str
    builtin: bool
    obj: object

    @property
    def qualified(self) -> str:
        return f"{self.plugin}:{self.name}"


class Registry:
    def __init__(self, kind: str, entries: list[Entry], plugins=None):
        self.kind = kind
        self.entries = entries
        self.plugins = plugins if plugins is not None else get_plugins()

    def ranked(self, entries: list[Entry]) -> list[Entry]:
        return sorted(entries, key=lambda e: self.plugins.rank(e.plugin))

    def _names_plugin(self, label: str, e: Entry) -> bool:
        info = self.plugins.infos.get(e.plugin)
        return info.answers_to(label) if info is not None else label == e.plugin

    def candidates(self, name: str) -> list[Entry]:
        """Entries a name resolves to, the winner first; ``plugin:name`` picks one plugin's."""
        if ":" in name:
            plugin, _, short = name.rpartition(":")
            return self.ranked([e for e in self.entries
                                if e.name == short and self._names_plugin(plugin, e)])
        return self.ranked([e for e in self.entries if e.name == name])

    def get(self, name: str):
        found = self.candidates(name)
        if not found:
            known = ", ".join(self.names()) or "none"
            raise PluginError(f"no {self.kind[:-1]} named {name!r} (installed: {known})")
        return found[0].obj

    def entry_of(self, obj) -> Entry:
        """The entry an object was registered with."""
        return next(e for e in self.entries if e.obj is obj)

    def names(self) -> list[str]:
        return sorted({e.name for e in self.entries})

    def winners(self) -> list:
        """One object per name, the one that name resolves to."""
        return [self.candidates(n)[0].obj for n in self.names()]

    def __iter__(self):
        return iter(self.winners())

    def __contains__(self, name: str) -> bool:
        return bool(self.candidates(name))

    def clashes(self) -> dict[str, list[str]]:
        """Names claimed by more than one plugin -> qualified names, winner first."""
        out = {}
        for n in self.names():
            c = self.candidates(n)
            if len(c) > 1:
                out[n] = [e.qualified for e in c]
        return out

    def extension_clashes(self) -> dict[str, list[str]]:
        """File extensions claimed by more than one format -> qualified names, the one
        that writes (and breaks sniffing ties) first."""
        by_ext: dict[str, list[Entry]] = {}
        for e in self.entries:
            for ext in getattr(e.obj, "extensions", ()):
                by_ext.setdefault(ext, []).append(e)
        return {ext: [e.qualified for e in self.ranked(es)]
                for ext, es in sorted(by_ext.items()) if len(es) > 1}


# --- what a registered object must have ------------------------------------------------------

def _check_format(obj) -> str | None:
    exts = getattr(obj, "extensions", None)
    if not isinstance(exts, (tuple, list)) or not all(
            isinstance(x, str) and x.startswith(".") and x == x.lower() for x in exts):
        return "extensions must be a tuple of lower-case strings starting with '.'"
    if getattr(obj, "kind", None) not in ("skeleton", "markers"):
        return "kind must be 'skeleton' or 'markers'"
    if not set(getattr(obj, "writes", ())) <= {"skeleton", "markers"}:
        return "writes must name only 'skeleton' and 'markers'"
    missing = [m for m in ("sniff", "read", "read_info", "write") if not callable(getattr(obj, m, None))]
    return f"missing methods {', '.join(missing)}" if missing else None


def _check_codec(obj) -> str | None:
    missing = [m for m in ("encode", "decode") if not callable(getattr(obj, m, None))]
    return f"missing methods {', '.join(missing)}" if missing else None


_CHECKS = {"formats": _check_format, "codecs": _check_codec}


def _problem(kind: str, obj) -> str | None:
    name = getattr(obj, "name", None)
    if not isinstance(name, str) or not name or ":" in name:
        return "needs a name: a non-empty string without ':'"
    check = _CHECKS.get(kind)
    return check(obj) if check else None


# --- building ---------------------------------------------------------------------------------

def reset():
    """Forget the active context's registries (they are built again on next use)."""
    from ..services.context import active
    active().reload_registries()


def get(kind: str) -> Registry:
    """The registry of one kind of extension in the active application context, built from
    the plugins' register_* hooks on first use."""
    from ..services.context import active
    return active().registry(kind)


def build(kind: str, plugins) -> Registry:
    """Call every plugin's hook for ``kind``. An object that lacks what its kind needs is
    refused; a plugin whose hook raises keeps none of that hook's registrations."""
    hook = KINDS[kind]
    entries: list[Entry] = []

    def make_kwargs(plugin_name):
        def register(obj):
            problem = _problem(kind, obj)
            if problem:
                plugins.failures.append(PluginFailure(
                    plugin_name, hook, f"registered {obj!r} as a {kind[:-1]}, refused: {problem}"))
                return
            entries.append(Entry(obj.name, plugin_name, plugins.is_builtin(plugin_name), obj))
        return {"register": register}

    failed = plugins.call_each(hook, make_kwargs)
    return Registry(kind, [e for e in entries if e.plugin not in failed], plugins)
