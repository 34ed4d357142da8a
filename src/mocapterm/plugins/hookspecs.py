"""The hooks a mocapterm plugin can implement (pluggy project "mocapterm").

Each ``register_*`` hook receives a ``register`` callable; the plugin calls it once for each
object it contributes. Built-in features use these hooks exactly as third parties do. Every
hook here is documented in docs/plugins.md and exercised by tests/test_plugins_hooks.py
(tests/test_plugins_reference.py fails when one is not).
"""

from __future__ import annotations

import pluggy

hookspec = pluggy.HookspecMarker("mocapterm")
hookimpl = pluggy.HookimplMarker("mocapterm")


@hookspec
def register_formats(register):
    """Contribute file formats: ``register(format)`` for each, where ``format`` is a
    :class:`mocapterm.formats.FormatPlugin` (name, extensions, kind, sniff, read,
    read_info, write)."""


@hookspec
def register_codecs(register):
    """Contribute compression codecs: ``register(codec)`` for each, where ``codec`` is a
    :class:`mocapterm.codecs.Codec` (name, parameters, encode, decode)."""


@hookspec
def register_synthesizers(register):
    """Contribute motion synthesizers (transition blenders and the like): ``register(synth)``
    for each :class:`mocapterm.synthesis.Synthesizer`."""


@hookspec
def register_renderers(register):
    """Contribute frame renderers: ``register(renderer)`` for each
    :class:`mocapterm.render.Renderer` (name, priority, available(), render())."""


@hookspec
def register_joint_maps(register):
    """Contribute joint naming conventions for motion descriptors: ``register(joint_map)``
    for each :class:`mocapterm.library.jointmap.JointMap` (name, kind "skeleton" or
    "markers", points: canonical point -> the joint or marker names that stand for it)."""


@hookspec
def register_commands(cli):
    """Add click commands or groups to the ``mocapterm`` command group ``cli``."""
