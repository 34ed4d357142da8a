"""Codec parameters: one grammar for the command line and the TUI.

Items are ``[codec.]name=value``: with a codec's name in front the value goes to that
codec, without it to every chosen codec that declares the parameter (a name none of them
declares is refused). Values stay text here; each codec's ``resolve`` converts and checks
them. ``max_error`` takes a length with its unit (0.01cm, 0.1mm) and goes to every codec
with an error bound.
"""

from __future__ import annotations

from ..errors import UsageError


def split_items(text: str) -> list[str]:
    """'max_error=0.01cm, vbr.chunk_frames=32' -> ['max_error=0.01cm', 'vbr.chunk_frames=32']."""
    return text.replace(",", " ").split()


def parse_params(items, codec_names, max_error: str | None = None, *, where: str = "--param",
                 lookup=None) -> dict:
    """``[codec.]key=value`` items (and a ``max_error`` length) as {codec: {key: value}};
    ``where`` names the field the items came from, in error messages; ``lookup(name)``
    gives a codec (default: the active context's registry)."""
    from . import get_codec
    get_codec = lookup or get_codec
    out = {c: {} for c in codec_names}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise UsageError(f"{where} expects key=value, got {item!r}")
        codec, dot, name = key.rpartition(".")
        targets = [codec] if dot else list(codec_names)
        for c in targets:
            if c not in out:
                raise UsageError(f"{where} {item}: codec {c!r} is not one of {', '.join(codec_names)}")
        if not dot and not any(name in get_codec(c).parameters for c in targets):
            raise UsageError(f"{where} {item}: no codec of {', '.join(targets)} takes {name}")
        for c in targets:
            if name in get_codec(c).parameters or dot:
                out[c][name] = value
    if max_error is not None:
        _give_error_bound(out, codec_names, max_error, get_codec)
    return out


def _give_error_bound(out: dict, codec_names, max_error: str, get_codec) -> None:
    from ..core.units import parse_length_cm
    cm = parse_length_cm(max_error)
    takers = [c for c in codec_names if "max_error" in get_codec(c).parameters]
    if not takers:
        raise UsageError(f"--max-error: none of {', '.join(codec_names)} takes an error bound")
    for c in takers:
        out[c]["max_error"] = cm
