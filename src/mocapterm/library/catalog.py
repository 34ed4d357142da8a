"""The catalogue: one SQLite file (WAL, FTS5) describing every motion file of an archive.

Paths are stored relative to the archive root (posix separators) so an archive can move
with its catalogue. A path that is not valid UTF-8 is stored as its bytes (a BLOB) and
comes back as the same ``str`` Python gave for it (``os.fsdecode``), so such files are
catalogued like any other; their names are shown with the odd bytes escaped. Writes take
the write lock when they begin (BEGIN IMMEDIATE), so two scans of one catalogue queue up. A deleted file keeps its row (``deleted_at`` set) with its tags and
notes; a new file with the same content hash inherits them (a move or a rename).
"""

from __future__ import annotations

import contextlib
import json
import os
import sqlite3
import time
from dataclasses import dataclass, field, fields
from pathlib import Path

from ..errors import UsageError

CATALOG_DIR = ".mocapterm"
CATALOG_NAME = "catalog.sqlite"
CATALOG_ENV = "MOCAPTERM_CATALOG"
SCHEMA_VERSION = 2      # 2: descriptors and qa_flags (added to a version 1 catalogue on open)
MAX_TAG_LENGTH = 100     # a tag is a word to search by, not a place to store text

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS clips (
    id INTEGER PRIMARY KEY,
    path TEXT NOT NULL UNIQUE,
    name TEXT NOT NULL,
    format TEXT, kind TEXT,
    frames INTEGER, fps REAL, duration REAL,
    joints INTEGER, markers INTEGER, channels INTEGER,
    units TEXT, height REAL, up_axis TEXT,
    size INTEGER, mtime_ns INTEGER, hash TEXT, skeleton TEXT,
    error TEXT, n_warnings INTEGER NOT NULL DEFAULT 0,
    validated INTEGER NOT NULL DEFAULT 0,
    tags TEXT NOT NULL DEFAULT '', note TEXT NOT NULL DEFAULT '',
    ratio REAL, ratio_codec TEXT,
    scanned_at REAL, deleted_at REAL
);
CREATE INDEX IF NOT EXISTS clips_skeleton ON clips(skeleton);
DROP INDEX IF EXISTS clips_hash;  -- before: on hash alone (a rename's inheritance scanned every row of a hash)
CREATE INDEX IF NOT EXISTS clips_by_hash ON clips(hash, deleted_at);
-- The long per-file text, apart so that the rows a table lists stay small.
CREATE TABLE IF NOT EXISTS clip_text (
    id INTEGER PRIMARY KEY REFERENCES clips(id) ON DELETE CASCADE,
    joint_names TEXT NOT NULL DEFAULT '[]',
    warnings TEXT NOT NULL DEFAULT '[]'
);
CREATE VIRTUAL TABLE IF NOT EXISTS clips_fts USING fts5(
    name, path, tags, note, joint_names, tokenize='unicode61 remove_diacritics 2');
-- What a full read adds (library/insight.py). A descriptors row says a clip was analysed:
-- `hash` is the start (16 hex digits) of the content hash it was computed from (another
-- is stale), `data` the int8 windows of library/descriptors.py (NULL when no joint map
-- names the clip's joints). A qa_flags row exists when the analysis found something: the
-- kinds (space-separated, for search), the share of missing marker samples, the flags as
-- zlib-compressed JSON. Both stay small: the catalogue grows by what docs/qa.md says.
CREATE TABLE IF NOT EXISTS descriptors (
    id INTEGER PRIMARY KEY REFERENCES clips(id) ON DELETE CASCADE,
    hash TEXT, version INTEGER NOT NULL, joint_map TEXT, frames30 INTEGER, data BLOB
);
CREATE TABLE IF NOT EXISTS qa_flags (
    id INTEGER PRIMARY KEY REFERENCES clips(id) ON DELETE CASCADE,
    kinds TEXT NOT NULL DEFAULT '', gaps REAL, flags BLOB
);
"""

# A clip's descriptors (and QA) are fresh when computed from its present content (SQL over
# `clips c` joined with `descriptors d`).
FRESH = "d.hash = substr(c.hash, 1, 16)"

# What a scan writes for a file (the probe's keys); tags, notes and ratios belong to the user.
SCANNED_COLUMNS = ("name", "format", "kind", "frames", "fps", "duration", "joints", "markers",
                   "channels", "units", "height", "up_axis", "size", "mtime_ns", "hash",
                   "skeleton", "error", "n_warnings", "validated")
_SCANNED_DEFAULTS = {"n_warnings": 0, "validated": 0}


@dataclass(slots=True)
class Clip:
    """One catalogued file, as the search and the TUI see it (one row of ``clips``; the
    joint names and warnings come from :meth:`Catalog.details`)."""

    id: int
    path: str
    name: str
    format: str | None = None
    kind: str | None = None
    frames: int | None = None
    fps: float | None = None
    duration: float | None = None
    joints: int | None = None
    markers: int | None = None
    channels: int | None = None
    units: str | None = None
    height: float | None = None
    up_axis: str | None = None
    size: int | None = None
    mtime_ns: int | None = None
    hash: str | None = None
    skeleton: str | None = None
    error: str | None = None
    n_warnings: int = 0
    validated: bool = False
    tags: list[str] = field(default_factory=list)
    note: str = ""
    ratio: float | None = None
    ratio_codec: str | None = None
    scanned_at: float | None = None
    deleted_at: float | None = None

    @classmethod
    def from_row(cls, row: tuple) -> "Clip":
        """From a row of CLIP_COLUMNS, in that order (positional: this runs for every row)."""
        clip = cls(*row)
        if isinstance(clip.path, bytes):
            clip.path = os.fsdecode(clip.path)
        clip.tags = clip.tags.split() if clip.tags else []
        clip.validated = bool(clip.validated)
        return clip

    @property
    def deleted(self) -> bool:
        return self.deleted_at is not None

    def to_json(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["deleted"] = self.deleted
        return d


def db_path(rel: str) -> str | bytes:
    """How a relative path is stored: itself, or its bytes when it is not valid UTF-8."""
    try:
        rel.encode("utf-8")
        return rel
    except UnicodeEncodeError:
        return os.fsencode(rel)


def from_db_path(value: str | bytes) -> str:
    return os.fsdecode(value) if isinstance(value, bytes) else value


def display_text(text: str) -> str:
    """Text that is valid UTF-8: undecodable bytes of a file name shown as \\xNN."""
    try:
        text.encode("utf-8")
        return text
    except UnicodeEncodeError:
        return os.fsencode(text).decode("utf-8", "backslashreplace")


CLIP_COLUMNS = tuple(f.name for f in fields(Clip))
_SELECT = "SELECT " + ", ".join("c." + c for c in CLIP_COLUMNS) + " FROM clips c"


def normalize_tag(tag: str) -> str:
    tag = tag.strip().lower()
    if not tag or any(c.isspace() or c in ',"' for c in tag):
        raise UsageError(f"bad tag {tag!r}: a tag is one word (no spaces, commas or quotes)")
    return tag


def _bounded_tag(tag: str) -> str:
    if len(tag) > MAX_TAG_LENGTH:
        raise UsageError(f"tag {tag[:20]}... is {len(tag)} characters long, more than "
                         f"{MAX_TAG_LENGTH}")
    return tag


class Catalog:
    """An open catalogue of one archive (``root``)."""

    def __init__(self, path: str | os.PathLike, root: str | os.PathLike | None = None,
                 *, create: bool = False):
        self.path = Path(path)
        if not create and not self.path.is_file():
            raise UsageError(f"no catalogue at {self.path}: run `mocapterm scan DIR` first")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.db = sqlite3.connect(self.path, timeout=10.0, check_same_thread=False)
            self.db.execute("PRAGMA foreign_keys=ON")
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")
            self._migrate()
        except (OSError, sqlite3.OperationalError) as exc:
            raise UsageError(f"{self.path}: cannot open the catalogue ({exc}); for a read-only "
                             "archive pass --catalog PATH") from None
        except sqlite3.DatabaseError as exc:
            raise UsageError(f"{self.path}: not a mocapterm catalogue ({exc})") from None
        self.root = self._bind_root(root)

    # --- set-up ----------------------------------------------------------------------------

    def _migrate(self):
        version = self.db.execute("PRAGMA user_version").fetchone()[0]
        if version > SCHEMA_VERSION:
            raise UsageError(f"{self.path}: catalogue schema {version} is newer than this "
                             f"mocapterm ({SCHEMA_VERSION}); upgrade mocapterm")
        with self.db:
            self.db.executescript(_SCHEMA)
            self.db.execute(f"PRAGMA user_version={SCHEMA_VERSION}")

    def _bind_root(self, root) -> Path:
        stored = self.get_meta("root")
        here = self.path.resolve().parent
        home = here.parent if here.name == CATALOG_DIR else None   # a catalogue inside its archive
        if stored and home and Path(stored) != home and (root is None or Path(root).resolve() == home):
            self.set_meta("root", str(home))   # the archive moved, its catalogue with it
            stored = str(home)
        if root is None:
            if stored is None:
                return self.path.parent.parent
            return Path(stored)
        root = Path(root).resolve()
        if stored is None:
            self.set_meta("root", str(root))
        elif Path(stored) != root:
            raise UsageError(f"{self.path} catalogues {stored}, not {root} "
                             "(pass another --catalog)")
        return root

    @contextlib.contextmanager
    def _writing(self):
        """One write transaction holding the write lock from its start, so a concurrent
        scan waits instead of reading first and then failing on this one's inserts."""
        self.db.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            self.db.rollback()
            raise
        self.db.commit()

    def get_meta(self, key: str) -> str | None:
        row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return row[0] if row else None

    def set_meta(self, key: str, value: str) -> None:
        with self.db:
            self.db.execute("INSERT OR REPLACE INTO meta(key, value) VALUES (?, ?)", (key, value))

    def close(self):
        self.db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # --- paths -----------------------------------------------------------------------------

    def relative(self, path: str | os.PathLike) -> str:
        """The catalogue key of a file: its path under the root, posix style."""
        p = Path(path)
        p = (p if p.is_absolute() else Path.cwd() / p)
        try:
            return Path(os.path.normpath(p)).relative_to(self.root).as_posix()
        except ValueError:
            raise UsageError(f"{path} is not inside the archive {self.root}") from None

    def absolute(self, rel: str) -> Path:
        return self.root / rel

    # --- what a scan needs -----------------------------------------------------------------

    def stat_index(self) -> dict[str, tuple[int, int, str | None, bool]]:
        """path -> (size, mtime_ns, hash, deleted) for every row."""
        rows = self.db.execute("SELECT path, size, mtime_ns, hash, deleted_at FROM clips")
        return {from_db_path(p): (s, m, h, d is not None) for p, s, m, h, d in rows}

    def record(self, results: list[dict]) -> None:
        """Write probe results (one transaction): insert or update, clear deletion, and let
        a new path inherit the tags and note of a deleted file with the same content."""
        now = time.time()
        cols = SCANNED_COLUMNS
        ids = []
        with self._writing():
            for r in results:
                values = [r.get(c, _SCANNED_DEFAULTS.get(c)) for c in cols]
                values[cols.index("name")] = display_text(values[cols.index("name")] or "")
                key = db_path(r["path"])
                row = self.db.execute("SELECT id FROM clips WHERE path = ?", (key,)).fetchone()
                if row:
                    self.db.execute(f"UPDATE clips SET {', '.join(c + ' = ?' for c in cols)}, "
                                    "scanned_at = ?, deleted_at = NULL WHERE id = ?",
                                    values + [now, row[0]])
                    clip_id = row[0]
                else:
                    clip_id = self.db.execute(
                        f"INSERT INTO clips(path, {', '.join(cols)}, scanned_at) VALUES "
                        f"(?, {', '.join('?' * len(cols))}, ?)", [key] + values + [now]).lastrowid
                    if r.get("hash"):
                        self._inherit(clip_id, r["hash"])
                self.db.execute("INSERT OR REPLACE INTO clip_text(id, joint_names, warnings) "
                                "VALUES (?, ?, ?)", (clip_id, r.get("joint_names") or "[]",
                                                     r.get("warnings") or "[]"))
                if "qa" in r:
                    self._record_insight(clip_id, r)
                ids.append(clip_id)
            self._reindex(ids)

    def _record_insight(self, clip_id: int, r: dict) -> None:
        """The descriptor and QA fields of a probe row (library/insight.py makes them)."""
        from .insight import descriptor_values, qa_values
        self.db.execute("INSERT OR REPLACE INTO descriptors(id, hash, version, joint_map, frames30, "
                        "data) VALUES (?, ?, ?, ?, ?, ?)", (clip_id, *descriptor_values(r)))
        self.db.execute("DELETE FROM qa_flags WHERE id = ?", (clip_id,))
        qa = qa_values(r)
        if qa is not None:
            self.db.execute("INSERT INTO qa_flags(id, kinds, gaps, flags) VALUES (?, ?, ?, ?)", (clip_id, *qa))

    def descriptor_rows(self):
        """(path, fps, frames, frames30, data) of every clip whose descriptor is fresh (its
        content hash is the clip's) and not empty, deleted clips left out."""
        from .descriptors import VERSION
        rows = self.db.execute(
            "SELECT c.path, c.fps, c.frames, d.frames30, d.data FROM clips c JOIN descriptors d "
            f"ON d.id = c.id WHERE c.deleted_at IS NULL AND {FRESH} AND d.version = ? "
            "AND d.data IS NOT NULL ORDER BY c.path", (VERSION,))
        return ((from_db_path(p), *rest) for p, *rest in rows)

    def without_insight(self) -> list[str]:
        """Paths of readable clips (not deleted, no error) with no fresh descriptor or QA."""
        from .descriptors import VERSION
        rows = self.db.execute(
            "SELECT c.path FROM clips c LEFT JOIN descriptors d ON d.id = c.id WHERE c.deleted_at "
            f"IS NULL AND c.error IS NULL AND (d.id IS NULL OR NOT {FRESH} OR d.version != ?) "
            "ORDER BY c.path", (VERSION,))
        return [from_db_path(p) for (p,) in rows]

    def qa_of(self, clip_id: int) -> dict | None:
        """The QA of a clip ({"kinds", "gaps", "flags"}), None if it has none or it is stale."""
        fresh = self.db.execute(f"SELECT 1 FROM clips c JOIN descriptors d ON d.id = c.id WHERE "
                                f"c.id = ? AND {FRESH}", (clip_id,)).fetchone()
        if fresh is None:
            return None
        row = self.db.execute("SELECT kinds, gaps, flags FROM qa_flags WHERE id = ?", (clip_id,)).fetchone()
        from .insight import unpack_flags
        if row is None:
            return {"kinds": [], "gaps": None, "flags": []}
        return {"kinds": row[0].split(), "gaps": row[1], "flags": unpack_flags(row[2])}

    def _inherit(self, clip_id: int, digest: str) -> None:
        old = self.db.execute(
            "SELECT tags, note, ratio, ratio_codec FROM clips WHERE hash = ? AND deleted_at "
            "IS NOT NULL AND (tags != '' OR note != '') ORDER BY deleted_at DESC LIMIT 1",
            (digest,)).fetchone()
        if old:
            self.db.execute("UPDATE clips SET tags = ?, note = ?, ratio = ?, ratio_codec = ? "
                            "WHERE id = ?", (*old, clip_id))

    def _reindex(self, ids: list[int]) -> None:
        """Bring the full-text index of these clips up to date (inside a transaction)."""
        for i in range(0, len(ids), 500):
            chunk = ids[i:i + 500]
            marks = ", ".join("?" * len(chunk))
            self.db.execute(f"DELETE FROM clips_fts WHERE rowid IN ({marks})", chunk)
            self.db.execute(
                "INSERT INTO clips_fts(rowid, name, path, tags, note, joint_names) "
                "SELECT c.id, c.name, CASE WHEN typeof(c.path) = 'blob' THEN c.name ELSE c.path END, "
                "c.tags, c.note, coalesce(t.joint_names, '') "
                f"FROM clips c LEFT JOIN clip_text t ON t.id = c.id WHERE c.id IN ({marks})", chunk)

    def touch(self, updates: list[tuple[str, int, int]]) -> None:
        """Files whose mtime changed but whose content did not: (path, size, mtime_ns)."""
        with self._writing():
            self.db.executemany("UPDATE clips SET size = ?, mtime_ns = ?, deleted_at = NULL "
                                "WHERE path = ?", [(s, m, db_path(p)) for p, s, m in updates])

    def mark_deleted(self, paths) -> int:
        now = time.time()
        with self._writing():
            cur = self.db.executemany("UPDATE clips SET deleted_at = ? WHERE path = ? AND "
                                      "deleted_at IS NULL", [(now, db_path(p)) for p in paths])
        return cur.rowcount

    # --- reading ---------------------------------------------------------------------------

    def get(self, rel: str) -> Clip | None:
        row = self.db.execute(_SELECT + " WHERE c.path = ?", (db_path(rel),)).fetchone()
        return Clip.from_row(row) if row else None

    def get_by_id(self, clip_id: int) -> Clip | None:
        row = self.db.execute(_SELECT + " WHERE c.id = ?", (clip_id,)).fetchone()
        return Clip.from_row(row) if row else None

    def details(self, clip_id: int) -> dict:
        """The long text of a clip: joint (or marker) names and reader warnings."""
        row = self.db.execute("SELECT joint_names, warnings FROM clip_text WHERE id = ?",
                              (clip_id,)).fetchone()
        names, warns = row if row else ("[]", "[]")
        return {"joint_names": json.loads(names), "warnings": json.loads(warns)}

    def count(self, include_deleted: bool = False) -> int:
        where = "" if include_deleted else " WHERE deleted_at IS NULL"
        return self.db.execute("SELECT count(*) FROM clips" + where).fetchone()[0]

    def search(self, query: str = "", limit: int | None = None) -> list[Clip]:
        from .query import parse_query
        sql, params = parse_query(query).to_sql(_SELECT, limit)
        return [Clip.from_row(r) for r in self.db.execute(sql, params)]

    def clips_under(self, rel_dir: str) -> list[str]:
        """Catalogued paths (not deleted) under a folder ('' for the whole archive)."""
        if not rel_dir or rel_dir == ".":
            rows = self.db.execute("SELECT path FROM clips WHERE deleted_at IS NULL ORDER BY path")
        else:
            prefix = rel_dir.rstrip("/") + "/"
            rows = self.db.execute("SELECT path FROM clips WHERE deleted_at IS NULL AND "
                                   "substr(path, 1, ?) = ? ORDER BY path", (len(prefix), prefix))
        return [from_db_path(r[0]) for r in rows]

    # --- what the user adds ----------------------------------------------------------------

    def require(self, rel: str) -> Clip:
        clip = self.get(rel)
        if clip is None:
            raise UsageError(f"{rel} is not in the catalogue {self.path} (run `mocapterm scan`)")
        return clip

    def change_tags(self, rels: list[str], add=(), remove=()) -> dict[str, list[str]]:
        add = [_bounded_tag(normalize_tag(t)) for t in add]
        remove = {normalize_tag(t) for t in remove}
        out = {}
        with self.db:
            for rel in rels:
                tags = set(self.require(rel).tags) - remove
                tags.update(add)
                out[rel] = sorted(tags)
                self.db.execute("UPDATE clips SET tags = ? WHERE path = ?",
                                (" ".join(out[rel]), db_path(rel)))
            self._reindex(self._ids(rels))
        return out

    def _ids(self, rels: list[str]) -> list[int]:
        return [self.db.execute("SELECT id FROM clips WHERE path = ?", (db_path(r),)).fetchone()[0]
                for r in rels]

    def set_note(self, rel: str, text: str) -> None:
        self.require(rel)
        with self.db:
            self.db.execute("UPDATE clips SET note = ? WHERE path = ?", (text.strip(), db_path(rel)))
            self._reindex(self._ids([rel]))

    def set_ratio(self, rel: str, ratio: float, codec: str) -> None:
        """Record a compression ratio a report measured (shown in the library table)."""
        with self.db:
            self.db.execute("UPDATE clips SET ratio = ?, ratio_codec = ? WHERE path = ?",
                            (float(ratio), codec, db_path(rel)))

    def all_tags(self) -> list[tuple[str, int]]:
        counts: dict[str, int] = {}
        for (tags,) in self.db.execute("SELECT tags FROM clips WHERE tags != '' AND deleted_at IS NULL"):
            for t in tags.split():
                counts[t] = counts.get(t, 0) + 1
        return sorted(counts.items())


def default_catalog_path(root: str | os.PathLike) -> Path:
    return Path(root) / CATALOG_DIR / CATALOG_NAME


def find_catalog(start: str | os.PathLike | None = None) -> Path:
    """The catalogue for a place: $MOCAPTERM_CATALOG, else the nearest
    ``.mocapterm/catalog.sqlite`` in ``start`` (default: the working directory) or above."""
    env = os.environ.get(CATALOG_ENV)
    if env:
        return Path(env)
    here = Path(start or Path.cwd()).resolve()
    if here.is_file() or not here.exists():
        here = here.parent
    for folder in (here, *here.parents):
        candidate = default_catalog_path(folder)
        if candidate.is_file():
            return candidate
    raise UsageError(f"no catalogue found in {here} or above: run `mocapterm scan DIR` "
                     "(or pass --catalog)")


def open_catalog(catalog: str | os.PathLike | None, near: str | os.PathLike | None = None) -> Catalog:
    return Catalog(catalog if catalog else find_catalog(near))
