"""FormatPlugin: what a file format contributes through the ``register_formats`` hook."""

from __future__ import annotations

import os

from ..core.markers import Markers
from ..core.motion import Motion
from ..info import ClipInfo

SNIFF_BYTES = 4096


class FormatPlugin:
    """Base class of format plugins. Subclasses set the class attributes and override
    ``sniff`` and ``read`` (a reader) and/or ``write`` (a writer).

    - ``sniff(head)`` scores the first SNIFF_BYTES bytes of a file: 1.0 "certainly mine",
      0.0 "not mine"; a misnamed file opens with the format that scores highest.
    - ``read(path, **options)`` returns a Motion (kind "skeleton") or Markers ("markers"),
      raising FormatError with the file, line or byte offset and what was expected. The
      options it takes are declared in ``read_options`` ({name: converter from the text
      of ``--read-option name=value``}); ``io.load`` refuses any other.
    - ``read_info(path)`` returns a ClipInfo; override it with a metadata-only path that
      does not parse the frames (archives are catalogued with it).
    - ``write(data, path, **options)`` writes to ``path`` (a temporary name: the caller
      renames it into place, so a failed write never leaves a partial file).
    """

    name: str = ""
    description: str = ""
    extensions: tuple[str, ...] = ()
    kind: str = "skeleton"          # "skeleton" or "markers": what read() returns
    writes: tuple[str, ...] = ()    # kinds write() accepts; empty: no writer
    read_options: dict = {}         # {option: converter such as float or Path}: what read() takes
    # Extensions of the files this format's files describe (an ASF skeleton beside its AMC
    # takes): such a file in a folder with one of them is not a clip of its own in batches.
    companion_of: tuple[str, ...] = ()
    # How closely write-then-read gives data back (the conformance kit checks it): world
    # positions within this share of the clip's size, world rotations within these degrees.
    # A lossy format (one that stores through a lossy codec) declares its own.
    round_trip_rel_tol: float = 1e-5
    round_trip_rot_deg: float = 1e-3

    @property
    def can_read(self) -> bool:
        return type(self).read is not FormatPlugin.read

    @property
    def can_write(self) -> bool:
        return bool(self.writes) and type(self).write is not FormatPlugin.write

    def sniff(self, head: bytes) -> float:
        return 0.0

    def read(self, path: str | os.PathLike, **options) -> Motion | Markers:
        raise NotImplementedError(f"{self.name} cannot be read")

    def read_info(self, path: str | os.PathLike) -> ClipInfo:
        return ClipInfo.of(self.read(path), self.name, path)

    def write(self, data: Motion | Markers, path: str | os.PathLike, **options) -> None:
        raise NotImplementedError(f"{self.name} cannot be written")

    def __repr__(self) -> str:
        return f"<format {self.name}>"
