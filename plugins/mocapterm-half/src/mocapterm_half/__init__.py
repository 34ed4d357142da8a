"""mocapterm-half: a compression codec that stores motion tracks as float16 where that
keeps every frame within the error the user asks for, and as float32 or float64 where not.

mocapterm loads this module through the entry point "half" (group "mocapterm") and calls
its hooks; this one registers one codec. See codec.py for the codec itself.
"""

from mocapterm.plugins import hookimpl

from .codec import HalfCodec

__all__ = ["HalfCodec"]
__version__ = "0.1.0"


@hookimpl
def register_codecs(register):
    register(HalfCodec())
