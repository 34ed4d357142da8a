"""Package names imported on first use (PEP 562), so that loading a built-in plugin, which
every CLI start does, does not import the package's heavy parts."""

from __future__ import annotations

import importlib
import sys


def lazy_exports(package: str, exports: dict[str, str]):
    """(__getattr__, __all__) for `package`, whose names live in the submodules `exports`
    maps them to (relative names such as ".catalog")."""
    def __getattr__(name):
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(exports[name], package), name)
        setattr(sys.modules[package], name, value)      # later lookups skip this function
        return value
    return __getattr__, sorted(exports)
