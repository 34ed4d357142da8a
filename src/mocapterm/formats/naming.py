"""Unique, non-empty names for joints and markers read from files that repeat or omit them."""

from __future__ import annotations

import warnings

from ..errors import MocaptermWarning


def unique_names(names: list[str], path, what: str = "marker", warn_missing: bool = True) -> list[str]:
    """Names made unique and non-empty (M3 for a missing third name, LHEE.2 for a repeat),
    with a warning that lists the renamed ones."""
    out, seen, changed = [], set(), []
    next_suffix: dict[str, int] = {}     # base -> the suffix to try next (n repeats: linear)
    for i, name in enumerate(names):
        base = name or f"M{i + 1}"
        candidate, k = base, next_suffix.get(base, 2)
        while candidate in seen:
            candidate, k = f"{base}.{k}", k + 1
        next_suffix[base] = k
        if candidate != name and (name or warn_missing):
            changed.append(candidate)
        seen.add(candidate)
        out.append(candidate)
    if changed:
        warnings.warn(f"{path}: missing or repeated {what} names renamed: "
                      f"{', '.join(changed[:8])}{' ...' if len(changed) > 8 else ''}",
                      MocaptermWarning, stacklevel=3)
    return out
