"""Length units: conversion factors and the inference heuristic.

Formats such as BVH do not say their unit. We infer it from the subject's height: a person
stands about 1.7 m tall, so the unit is the one of UNITS that puts the rest-pose (or first
frame) height nearest to 1.7 m on a log scale, among heights of 0.5 m to 2.5 m. A skeleton
that fits none of them (a hand, a camera rig) is marked "unknown" and treated as metres
wherever a physical length is needed. Readers that know their unit (C3D, TRC, ASF, ACL) set
it and skip the guess; users override either with ``--units``.
"""

from __future__ import annotations

import math
import re

# Metres per unit.
UNITS: dict[str, float] = {
    "m": 1.0,
    "dm": 0.1,
    "cm": 0.01,
    "mm": 0.001,
    "in": 0.0254,
    "ft": 0.3048,
    # The CMU database's ASF length unit (inches / 0.45); the cgspeed BVH conversions of
    # CMU takes keep it, so a CMU subject is about 30 of these tall.
    "cmu": 0.0254 / 0.45,
}
_ALIASES = {"meter": "m", "meters": "m", "metre": "m", "metres": "m", "millimeter": "mm",
            "millimeters": "mm", "centimeter": "cm", "centimeters": "cm", "inch": "in",
            "inches": "in", "feet": "ft", "foot": "ft"}

PERSON_HEIGHT_M = 1.7
_PLAUSIBLE_M = (0.5, 2.5)


def canonical(unit: str) -> str:
    """Normalise a unit name ('Millimeters' -> 'mm'); 'unknown' stays; others raise ValueError."""
    u = unit.strip().lower()
    u = _ALIASES.get(u, u)
    if u == "unknown" or u in UNITS:
        return u
    raise ValueError(f"unknown length unit {unit!r} (expected one of {', '.join(UNITS)})")


def scale(from_unit: str, to_unit: str) -> float:
    """Factor that converts lengths in from_unit to to_unit ('unknown' counts as metres)."""
    return UNITS.get(canonical(from_unit), 1.0) / UNITS.get(canonical(to_unit), 1.0)


def infer_from_height(height: float) -> str:
    """The unit in which `height` (file units) is most plausibly a standing person."""
    if not math.isfinite(height) or height <= 0:
        return "unknown"
    best, best_err = "unknown", float("inf")
    for unit, metres in UNITS.items():
        h = height * metres
        if not (_PLAUSIBLE_M[0] <= h <= _PLAUSIBLE_M[1]):
            continue
        err = abs(math.log(h / PERSON_HEIGHT_M))
        if err < best_err:
            best, best_err = unit, err
    return best


# The units a length typed on the command line may carry (the CMU unit is a file's, not a
# person's).
TYPED_UNITS = ("m", "dm", "cm", "mm", "in", "ft")
_NUMBER_AND_UNIT = re.compile(r"^\s*([-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?)\s*([A-Za-z]*)\s*$")


def parse_length(text: str, to_unit: str = "cm", *, option: str = "a length") -> float:
    """A typed length such as '0.01cm', '0.1 mm' or '1e-4m' in ``to_unit``.

    The unit is required: a bare number is refused (0.01 could be centimetres or metres, a
    factor of a hundred apart). Raises ValueError naming ``option`` and what is wrong: no
    number, no unit, an unknown unit (the accepted ones listed), or a length that is not a
    positive finite number.
    """
    units = ", ".join(TYPED_UNITS)
    m = _NUMBER_AND_UNIT.match(text or "")
    if not m:
        raise ValueError(f"{option} {text!r}: expected a number and a unit, e.g. 0.01cm "
                         f"(units: {units})")
    value, unit = float(m.group(1)), m.group(2)
    if not unit:
        raise ValueError(f"{option} {text!r}: give the unit, e.g. {m.group(1)}cm or "
                         f"{m.group(1)}mm (units: {units})")
    unit = _ALIASES.get(unit.lower(), unit.lower())
    if unit not in TYPED_UNITS:
        raise ValueError(f"{option} {text!r}: unknown unit {m.group(2)!r} (units: {units})")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{option} {text!r}: a length must be positive")
    return value * scale(unit, to_unit)


def parse_length_cm(text: str, *, option: str = "--max-error") -> float:
    """``parse_length`` in centimetres, raising the project's UsageError (a bad option)."""
    from ..errors import UsageError
    try:
        return parse_length(text, "cm", option=option)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
