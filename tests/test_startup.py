"""Start-up stays cheap: what `mocapterm info` needs (the CLI and the format registry)
imports no UI, GPU, imaging, catalogue or synthesis internals. Guards the import graph,
not a timing (docs/benchmarks.md, "Start-up", has the figures)."""

from __future__ import annotations

import json
import subprocess
import sys

from mocapterm.plugins.manager import BUILTIN_PLUGINS

PROBE = """
import json, sys
import mocapterm.cli
from mocapterm.plugins import get_plugins, get_registry
from mocapterm.plugins.discovery import may_declare
get_registry("formats")
print(json.dumps({"modules": sorted(sys.modules), "plugins": sorted(get_plugins().infos),
                  "third_party": may_declare("mocapterm")}))
"""

# Loaded on first use only (a command that needs them, a registry of their kind).
FORBIDDEN_TOPS = ("textual", "moderngl", "PIL", "rich", "sqlite3", "threadpoolctl")
FORBIDDEN_MOCAPTERM = (
    "mocapterm.tui.app", "mocapterm.tui.screens", "mocapterm.tui.widgets",
    "mocapterm.render.gl", "mocapterm.render.soft", "mocapterm.render.scene",
    "mocapterm.library.catalog", "mocapterm.library.scanner", "mocapterm.services.local",
    "mocapterm.synthesis.search", "mocapterm.synthesis.blending", "mocapterm.synthesis.judge",
    "mocapterm.synthesis.transition", "mocapterm.synthesis.stitching", "mocapterm.core.ik",
)


def _probe(env_extra: dict | None = None) -> dict:
    import os
    env = dict(os.environ, **(env_extra or {}))
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                         env=env, timeout=60, check=True).stdout
    return json.loads(out)


def _heavy(modules: list[str]) -> list[str]:
    return [m for m in modules
            if m.split(".")[0] in FORBIDDEN_TOPS
            or any(m == f or m.startswith(f + ".") for f in FORBIDDEN_MOCAPTERM)]


def test_cli_and_format_registry_import_nothing_heavy():
    found = _probe()
    assert set(BUILTIN_PLUGINS) <= set(found["plugins"])     # every built-in still loaded
    assert _heavy(found["modules"]) == []
    if not found["third_party"]:   # no plugin installed: importlib.metadata is not needed
        assert "importlib.metadata" not in found["modules"]


def test_builtins_only_skips_the_entry_point_scan():
    found = _probe({"MOCAPTERM_LOAD_PLUGINS": ""})
    assert sorted(found["plugins"]) == sorted(BUILTIN_PLUGINS)
    assert "importlib.metadata" not in found["modules"]
