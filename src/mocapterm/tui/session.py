"""ArchiveSession: what the screens share (the archive, its catalogue, loaded clips)."""

from __future__ import annotations

import threading
from collections import OrderedDict
from pathlib import Path

from ..errors import MocaptermError
from ..library.catalog import Catalog, Clip, default_catalog_path
from ..library.scanner import ScanReport, scan

LOADED_CLIPS = 6     # motions kept in memory (previews, reports, transitions)


class ArchiveSession:
    def __init__(self, root: str | Path, catalog: str | Path | None = None, context=None):
        self.root = Path(root).resolve()
        self.context = context          # the app's AppContext: scans run on its job runner
        self.catalog_path = Path(catalog) if catalog else default_catalog_path(self.root)
        self.catalog = Catalog(self.catalog_path, self.root, create=True)
        self._loaded: OrderedDict[int, object] = OrderedDict()
        self._lock = threading.Lock()

    def clips(self, query: str = "", limit: int | None = None) -> list[Clip]:
        with self._lock:
            return self.catalog.search(query, limit)

    def refresh(self, clip: Clip) -> Clip:
        with self._lock:
            return self.catalog.get_by_id(clip.id) or clip

    def details(self, clip: Clip) -> dict:
        """Joint names and warnings of a clip and, under "qa", its capture QA (or None)."""
        with self._lock:
            return dict(self.catalog.details(clip.id), qa=self.catalog.qa_of(clip.id))

    def similar(self, clip: Clip, limit: int = 10, progress=None) -> list:
        """The catalogued clips most like ``clip`` (library.similar.Match, best first); call
        from a worker: clips without descriptors are read in full first."""
        from ..library.insight import fill_missing
        from ..library.insight_commands import similar_to
        from ..library.similar import Index
        with Catalog(self.catalog_path, self.root) as own:     # its own connection: the UI's stays free
            fill_missing(own, progress)
            index = Index.from_catalog(own)
            return similar_to(index, self.file(clip), None, limit, own)

    def file(self, clip: Clip) -> Path:
        return self.catalog.absolute(clip.path)

    def load(self, clip: Clip):
        """The clip's Motion or Markers (cached; call from a worker: a full read)."""
        from .. import io
        with self._lock:
            if clip.id in self._loaded:
                self._loaded.move_to_end(clip.id)
                return self._loaded[clip.id]
        data = io.load(self.file(clip))
        with self._lock:
            self._loaded[clip.id] = data
            while len(self._loaded) > LOADED_CLIPS:
                self._loaded.popitem(last=False)
        return data

    def open_for_preview(self, clip: Clip):
        """What the preview draws: for a format that opens as frames decoded on demand
        (.mcz) that source, so a long take shows without a whole-clip decode; else load."""
        from .. import io
        path = self.file(clip)
        try:
            opener = getattr(io.detect(path), "open_frames", None)
        except MocaptermError:
            opener = None
        return self.load(clip) if opener is None else opener(path)

    def same_skeleton(self, clip: Clip) -> list[Clip]:
        if not clip.skeleton:
            return []
        return self.clips(f"kind:skeleton skeleton:{clip.skeleton}")

    def set_tags(self, clip: Clip, tags: list[str]) -> None:
        with self._lock:
            self.catalog.change_tags([clip.path], add=tags, remove=set(clip.tags) - set(tags))

    def set_note(self, clip: Clip, text: str) -> None:
        with self._lock:
            self.catalog.set_note(clip.path, text)

    def set_ratio(self, clip_path: str, ratio: float, codec: str) -> None:
        with self._lock:
            self.catalog.set_ratio(clip_path, ratio, codec)

    def rescan(self, progress=None, cancel=None) -> ScanReport:
        report = scan(self.root, self.catalog_path, ctx=self.context, progress=progress, cancel=cancel)
        with self._lock:
            self._loaded.clear()
        return report
