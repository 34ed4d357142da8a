"""The search syntax: free words (full text over names, paths, tags, notes, joint names)
and filters, all ANDed.

    walk format:bvh fps:>=60 duration:>10 skeleton:3fa2 tag:folk -tag:draft sort:-duration

- ``word`` matches a word prefix anywhere (``05_20`` matches the words "05" "20" in a row);
  ``"two words"`` a phrase; ``-word`` excludes.
- numbers: ``fps: duration: frames: joints: markers: channels: size: height: ratio:`` with
  ``=`` (default) ``!=`` ``>`` ``>=`` ``<`` ``<=`` or a range ``a..b``; sizes take ``k M G``
  (KiB, MiB, GiB), durations ``s m h``.
- exact words (``a,b`` for either): ``format: kind: units: codec: tag:``.
- ``skeleton:`` and ``hash:`` take a prefix; ``name: path: note: error:`` a substring or
  a glob (``path:cmu/*``); ``joint:`` a joint or marker name.
- ``has:error|warnings|note|tags|ratio``, ``deleted:no|yes|any`` (default no),
  ``sort:FIELD`` or ``sort:-FIELD`` (descending).
- capture QA (a clip read in full, see docs/qa.md): ``qa:KIND`` (``qa:pop``, ``qa:gap,nan``
  for either, ``qa:any`` for any flag, ``-qa:any`` for none) and ``gaps:`` the share of
  missing marker samples (``gaps:>5%``, ``gaps:>0.05``, ``gaps:1%..10%``).

Any filter takes a leading ``-`` to negate it. Bad syntax raises UsageError saying where.
A term given twice counts once; a query of more than MAX_TERMS terms (a filter's ``a,b``
values each count) or MAX_QUERY_CHARS characters is refused, since the full-text index's
work grows faster than the number of terms.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from ..errors import UsageError

NUMERIC = {"fps": "fps", "duration": "duration", "dur": "duration", "frames": "frames",
           "joints": "joints", "markers": "markers", "channels": "channels", "size": "size",
           "height": "height", "ratio": "ratio"}
EXACT = {"format": "format", "kind": "kind", "units": "units", "codec": "ratio_codec"}
PREFIX = {"skeleton": "skeleton", "skel": "skeleton", "hash": "hash"}
SUBSTRING = {"name": "name", "path": "path", "note": "note", "error": "error"}
HAS = {"error": "c.error IS NOT NULL", "warnings": "c.n_warnings > 0", "note": "c.note != ''",
       "tags": "c.tags != ''", "ratio": "c.ratio IS NOT NULL"}
SORTS = {"name": "c.name", "path": "c.path", "format": "c.format", "kind": "c.kind",
         "duration": "c.duration", "fps": "c.fps", "frames": "c.frames", "joints": "c.joints",
         "markers": "c.markers", "size": "c.size", "ratio": "c.ratio", "tags": "c.tags",
         "mtime": "c.mtime_ns", "scanned": "c.scanned_at"}
# The QA of clip c, when it is not stale (catalog.FRESH).
_FRESH_QA = ("SELECT 1 FROM qa_flags q JOIN descriptors d ON d.id = q.id WHERE q.id = c.id "
             "AND d.hash = substr(c.hash, 1, 16)")
QA_KINDS = ("nan", "frozen", "pop", "teleport", "skate", "tpose", "gap")   # library/qa.py KINDS
KEYS = sorted({*NUMERIC, *EXACT, *PREFIX, *SUBSTRING, "tag", "joint", "has", "deleted", "sort",
               "qa", "gaps"})

_SIZE_UNITS = {"": 1, "b": 1, "k": 1024, "kb": 1024, "kib": 1024, "m": 1024 ** 2, "mb": 1024 ** 2,
               "mib": 1024 ** 2, "g": 1024 ** 3, "gb": 1024 ** 3, "gib": 1024 ** 3}
_TIME_UNITS = {"": 1, "s": 1, "m": 60, "min": 60, "h": 3600}
_NUMBER = re.compile(r"^([0-9]*\.?[0-9]+(?:e[+-]?[0-9]+)?)\s*([a-z]*)$", re.I)
_OPS = (">=", "<=", "!=", ">", "<", "=")
_TOKEN = re.compile(r'\s*(-?)(?:([A-Za-z_]+):)?("(?:[^"]|"")*"?|[^\s"]*)')
_BLANK_TO_END = re.compile(r"\s*\Z")
MAX_TERMS = 64
MAX_QUERY_CHARS = 4096


@dataclass
class Term:
    negate: bool
    key: str | None
    value: str
    column: int          # where the term starts in the query, for error messages
    quoted: bool = False


@dataclass
class Query:
    text: str
    terms: list[Term] = field(default_factory=list)

    def to_sql(self, select: str = "SELECT c.* FROM clips c", limit: int | None = None) -> tuple[str, list]:
        """The statement (``select`` over ``clips c``, then this query's conditions and
        order) and its parameters."""
        return _Compiler(self).compile(select, limit)


def tokenize(text: str) -> list[Term]:
    terms, pos = [], 0
    while pos < len(text):
        if _BLANK_TO_END.match(text, pos):   # (no copy of the rest: linear in the text)
            break
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise UsageError(f"search: cannot read the query at column {pos + 1}: {text[pos:pos + 20]!r}")
        neg, key, value = m.group(1), m.group(2), m.group(3)
        start = m.start(1) if neg else (m.start(2) if key else m.start(3))
        quoted = value.startswith('"')
        if quoted:
            if len(value) < 2 or not value.endswith('"'):
                raise UsageError(f"search: unclosed quote at column {m.start(3) + 1}")
            value = value[1:-1].replace('""', '"')
        if key is not None:
            key = key.lower()
            if key not in KEYS:
                raise UsageError(f"search: unknown filter {key!r} at column {start + 1} "
                                 f"(filters: {', '.join(KEYS)})")
        if key is not None or value or quoted:     # a lone "-" says nothing
            terms.append(Term(bool(neg), key, value, start, quoted))
        pos = m.end()
    return terms


def parse_query(text: str) -> Query:
    text = text or ""
    if len(text) > MAX_QUERY_CHARS:
        raise UsageError(f"search: the query is {len(text)} characters long, more than "
                         f"{MAX_QUERY_CHARS}")
    terms = _distinct(tokenize(text))
    count = sum(_weight(t) for t in terms)
    if count > MAX_TERMS:
        raise UsageError(f"search: the query has {count} terms, more than {MAX_TERMS} "
                         "(a filter's values a,b,c count one each)")
    return Query(text, terms)


def _distinct(terms: list[Term]) -> list[Term]:
    """The terms without repeats (the first kept): a repeated term asks nothing more."""
    seen, out = set(), []
    for t in terms:
        key = (t.negate, t.key, t.value, t.quoted)
        if key not in seen:
            seen.add(key)
            out.append(t)
    return out


def _weight(term: Term) -> int:
    """What a term costs the query: one, or one a value for ``tag:a,b,c`` and the like."""
    if term.key in EXACT or term.key == "tag":
        return term.value.count(",") + 1
    return 1


class _Compiler:
    def __init__(self, query: Query):
        self.query = query
        self.where: list[str] = []
        self.params: list = []
        self.match: list[str] = []       # FTS expressions that must match
        self.exclude: list[str] = []     # FTS expressions that must not
        self.order: list[str] = []
        self.deleted = "no"

    def compile(self, select: str, limit: int | None) -> tuple[str, list]:
        for term in self.query.terms:
            self._term(term)
        sql = select
        params: list = []
        if self.match:
            sql += " JOIN clips_fts f ON f.rowid = c.id"
            self.where.insert(0, "clips_fts MATCH ?")
            self.params.insert(0, " AND ".join(self.match))
        if self.exclude:
            self.where.append("c.id NOT IN (SELECT rowid FROM clips_fts WHERE clips_fts MATCH ?)")
            self.params.append(" OR ".join(self.exclude))
        if self.deleted != "any":
            self.where.append("c.deleted_at IS " + ("NOT NULL" if self.deleted == "yes" else "NULL"))
        if self.where:
            sql += " WHERE " + " AND ".join(self.where)
        params += self.params
        order = self.order or (["bm25(clips_fts)"] if self.match else [])
        sql += " ORDER BY " + ", ".join(order + ["c.path"])
        if limit is not None:
            sql += " LIMIT ?"
            params.append(int(limit))
        return sql, params

    def _add(self, term: Term, cond: str, *params):
        # Parenthesized: a condition of several values is an OR, and the terms are ANDed.
        self.where.append(f"NOT ({cond})" if term.negate else f"({cond})")
        self.params.extend(params)

    def _error(self, term: Term, expected: str) -> UsageError:
        return UsageError(f"search: {term.key}:{term.value} at column {term.column + 1}: "
                          f"expected {expected}")

    def _term(self, t: Term):
        if t.key is None:
            return self._text(t, t.value)
        if t.key == "joint":
            return self._text(t, t.value, column="joint_names")
        if t.key in NUMERIC:
            return self._numeric(t, NUMERIC[t.key])
        if t.key in EXACT or t.key == "tag":
            return self._exact(t)
        if t.key in PREFIX:
            return self._add(t, f"c.{PREFIX[t.key]} LIKE ? ESCAPE '\\'", _like_escape(t.value.lower()) + "%")
        if t.key in SUBSTRING:
            return self._substring(t, SUBSTRING[t.key])
        if t.key == "qa":
            return self._qa(t)
        if t.key == "gaps":
            return self._gaps(t)
        if t.key == "has":
            cond = HAS.get(t.value.lower())
            if cond is None:
                raise self._error(t, f"one of {', '.join(HAS)}")
            return self._add(t, cond)
        if t.key == "deleted":
            value = t.value.lower()
            if value not in ("no", "yes", "any"):
                raise self._error(t, "no, yes or any")
            self.deleted = {"no": "yes", "yes": "no"}.get(value, value) if t.negate else value
            return None
        return self._sort(t)

    def _text(self, t: Term, value: str, column: str | None = None):
        words = value.split() if t.quoted else [value]
        if not any(ch.isalnum() for ch in value):
            # No word characters for the index: look for the literal text in paths.
            return self._add(t, "c.path LIKE ? ESCAPE '\\'", "%" + _like_escape(value) + "%")
        phrase = '"' + " ".join(words).replace('"', '""') + '"' + ("" if t.quoted else "*")
        expr = f"{column} : {phrase}" if column else phrase
        (self.exclude if t.negate else self.match).append(expr)

    def _numeric(self, t: Term, column: str):
        value = t.value.strip()
        units = _SIZE_UNITS if column == "size" else _TIME_UNITS if column == "duration" else {"": 1}
        if ".." in value:
            lo, _, hi = value.partition("..")
            return self._add(t, f"c.{column} BETWEEN ? AND ?", self._number(t, lo, units),
                             self._number(t, hi, units))
        op = next((o for o in _OPS if value.startswith(o)), "=")
        number = self._number(t, value[len(op):] if value.startswith(op) else value, units)
        return self._add(t, f"c.{column} {op} ?", number)

    def _number(self, t: Term, text: str, units: dict) -> float:
        m = _NUMBER.match(text.strip())
        if not m or m.group(2).lower() not in units:
            suffixes = ", ".join(u for u in units if u) or "no unit"
            raise self._error(t, f"a number, a comparison (>=60) or a range (60..120); units: {suffixes}")
        return float(m.group(1)) * units[m.group(2).lower()]

    def _exact(self, t: Term):
        values = [v.strip().lower() for v in t.value.split(",") if v.strip()]
        if not values:
            raise self._error(t, "a value")
        if t.key == "tag":
            cond = " OR ".join(["(' ' || c.tags || ' ') LIKE ? ESCAPE '\\'"] * len(values))
            return self._add(t, cond, *["% " + _like_escape(v) + " %" for v in values])
        column = EXACT[t.key]
        return self._add(t, f"lower(c.{column}) IN ({', '.join('?' * len(values))})", *values)

    def _qa(self, t: Term):
        kinds = [v.strip().lower() for v in t.value.split(",") if v.strip()]
        bad = [k for k in kinds if k not in QA_KINDS and k != "any"]
        if not kinds or bad:
            raise self._error(t, f"a QA kind: {', '.join(QA_KINDS)} or any (a,b for either)")
        if "any" in kinds:
            return self._add(t, f"EXISTS ({_FRESH_QA} AND q.kinds != '')")
        cond = " OR ".join(["(' ' || q.kinds || ' ') LIKE ?"] * len(kinds))
        return self._add(t, f"EXISTS ({_FRESH_QA} AND ({cond}))", *[f"% {k} %" for k in kinds])

    def _gaps(self, t: Term):
        column = f"({_FRESH_QA.replace('SELECT 1', 'SELECT q.gaps')})"
        value = t.value.strip()
        share = lambda text: self._number(t, text.rstrip("%"), {"": 1}) / (100.0 if text.strip().endswith("%") else 1.0)  # noqa: E731
        if ".." in value:
            lo, _, hi = value.partition("..")
            return self._add(t, f"{column} BETWEEN ? AND ?", share(lo), share(hi))
        op = next((o for o in _OPS if value.startswith(o)), "=")
        return self._add(t, f"{column} {op} ?", share(value[len(op):] if value.startswith(op) else value))

    def _substring(self, t: Term, column: str):
        if any(ch in t.value for ch in "*?["):
            return self._add(t, f"c.{column} GLOB ?", t.value)
        return self._add(t, f"c.{column} LIKE ? ESCAPE '\\'", "%" + _like_escape(t.value) + "%")

    def _sort(self, t: Term):
        key = t.value.lower()
        desc = t.negate or key.startswith("-")
        key = key.lstrip("-")
        if key not in SORTS:
            raise self._error(t, f"a sort field: {', '.join(SORTS)}")
        self.order.append(f"{SORTS[key]} {'DESC' if desc else 'ASC'}")


def _like_escape(text: str) -> str:
    return text.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_")
