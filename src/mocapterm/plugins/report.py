"""What `mocapterm plugins` shows: every plugin, its hooks, what it registers, failures,
and the clashes with who wins them."""

from __future__ import annotations

from . import registry as _registry
from .manager import get_plugins


def plugin_report(ctx=None) -> dict:
    """JSON-ready: {"plugins": [...], "failures": [...], "clashes": {kind: {name: [...]}}},
    of ``ctx``'s plugins (default: the active application context).

    ``clashes`` lists qualified names, the winner first; formats' file extensions that
    several formats claim appear under the pseudo-kind "extensions".
    """
    from ..services.context import active
    ctx = ctx or active()
    plugins = ctx.plugins
    regs = {kind: ctx.registry(kind) for kind in _registry.KINDS}   # builds them: may add failures
    out = []
    for name, info in sorted(plugins.infos.items(), key=lambda kv: plugins.rank(kv[0])):
        registers = {kind: sorted(e.name for e in reg.entries if e.plugin == name)
                     for kind, reg in regs.items()}
        registers["commands"] = sorted(info.commands)
        out.append({"name": name, "builtin": info.builtin, "distribution": info.distribution,
                    "version": info.version, "hooks": info.hooks, "registers": registers})
    clashes = {kind: reg.clashes() for kind, reg in regs.items() if reg.clashes()}
    extensions = regs["formats"].extension_clashes()
    if extensions:
        clashes["extensions"] = extensions
    return {
        "plugins": out,
        "failures": [{"plugin": f.plugin, "stage": f.stage, "error": f.error} for f in plugins.failures],
        "clashes": clashes,
    }
