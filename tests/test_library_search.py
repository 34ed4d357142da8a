"""The search syntax over a small hand-made catalogue, and a fuzz of the query parser."""

from __future__ import annotations

import json
import sqlite3

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapterm.errors import UsageError
from mocapterm.library import Catalog, parse_query

ROWS = [
    # path, format, kind, frames, fps, joints, markers, size, skeleton, joint names, error
    ("cmu/05_20_modern_dance.bvh", "bvh", "skeleton", 1096, 120.0, 31, None, 835_423, "aaaa1111", ["Hips", "LeftHand"], None),
    ("cmu/01_01_walk.bvh", "bvh", "skeleton", 2752, 120.0, 31, None, 2_070_355, "aaaa1111", ["Hips", "LeftHand"], None),
    ("folk/samba.bvh", "bvh", "skeleton", 717, 30.0, 53, None, 913_498, "bbbb2222", ["mixamorig:Hips"], None),
    ("gait/walk trial.trc", "trc", "markers", 487, 60.0, None, 24, 50_000, None, ["LASI", "RASI"], None),
    ("broken/bad.bvh", "bvh", None, None, None, None, None, 8, None, [], "line 2: no MOTION section"),
]


@pytest.fixture
def cat(tmp_path):
    c = Catalog(tmp_path / "cat.sqlite", tmp_path, create=True)
    c.record([{
        "path": p, "name": p.rsplit("/", 1)[-1].split(".")[0], "format": f, "kind": k,
        "frames": fr, "fps": fps, "duration": fr / fps if fr else None, "joints": j,
        "markers": m, "size": size, "skeleton": sk, "joint_names": json.dumps(names),
        "error": err, "hash": f"{i:064x}", "n_warnings": int(i == 2),
    } for i, (p, f, k, fr, fps, j, m, size, sk, names, err) in enumerate(ROWS)])
    c.change_tags(["folk/samba.bvh", "cmu/05_20_modern_dance.bvh"], add=["Folk", "dance"])
    c.change_tags(["cmu/01_01_walk.bvh"], add=["draft"])
    c.set_note("gait/walk trial.trc", "Knee marker swapped halfway")
    yield c
    c.close()


def paths(cat, q):
    return [c.path for c in cat.search(q)]


@pytest.mark.parametrize("query, expected", [
    ("", [r[0] for r in sorted(ROWS)]),
    ("walk", ["cmu/01_01_walk.bvh", "gait/walk trial.trc"]),
    ("05_20", ["cmu/05_20_modern_dance.bvh"]),
    ('"walk trial"', ["gait/walk trial.trc"]),
    ("-walk format:bvh", ["broken/bad.bvh", "cmu/05_20_modern_dance.bvh", "folk/samba.bvh"]),
    ("format:trc", ["gait/walk trial.trc"]),
    ("format:trc,BVH has:error", ["broken/bad.bvh"]),
    ("kind:markers", ["gait/walk trial.trc"]),
    ("fps:>=60 kind:skeleton", ["cmu/01_01_walk.bvh", "cmu/05_20_modern_dance.bvh"]),
    ("fps:30", ["folk/samba.bvh"]),
    ("fps:!=120 has:tags", ["folk/samba.bvh"]),
    ("duration:>10", ["cmu/01_01_walk.bvh", "folk/samba.bvh"]),
    ("duration:5..10", ["cmu/05_20_modern_dance.bvh", "gait/walk trial.trc"]),
    ("duration:<0.2m duration:>8s", ["cmu/05_20_modern_dance.bvh", "gait/walk trial.trc"]),
    ("size:>1M", ["cmu/01_01_walk.bvh"]),
    ("size:<1k", ["broken/bad.bvh"]),
    ("joints:53", ["folk/samba.bvh"]),
    ("markers:>=24", ["gait/walk trial.trc"]),
    ("skeleton:aaaa", ["cmu/01_01_walk.bvh", "cmu/05_20_modern_dance.bvh"]),
    ("-skeleton:aaaa kind:skeleton", ["folk/samba.bvh"]),
    ("tag:folk", ["cmu/05_20_modern_dance.bvh", "folk/samba.bvh"]),
    ("tag:FOLK -tag:dance", []),
    ("tag:draft,dance", ["cmu/01_01_walk.bvh", "cmu/05_20_modern_dance.bvh", "folk/samba.bvh"]),
    ("folk", ["cmu/05_20_modern_dance.bvh", "folk/samba.bvh"]),   # a tag is text too
    ("knee", ["gait/walk trial.trc"]),                             # so is a note
    ("note:swapped", ["gait/walk trial.trc"]),
    ("path:cmu/*", ["cmu/01_01_walk.bvh", "cmu/05_20_modern_dance.bvh"]),
    ("name:samb", ["folk/samba.bvh"]),
    ("error:MOTION", ["broken/bad.bvh"]),
    ("joint:LASI", ["gait/walk trial.trc"]),
    ("joint:lefthand", ["cmu/01_01_walk.bvh", "cmu/05_20_modern_dance.bvh"]),
    ("has:warnings", ["folk/samba.bvh"]),
    ("has:note", ["gait/walk trial.trc"]),
    ("kind:skeleton sort:-frames", ["cmu/01_01_walk.bvh", "cmu/05_20_modern_dance.bvh", "folk/samba.bvh"]),
    ("kind:skeleton sort:fps sort:-size", ["folk/samba.bvh", "cmu/01_01_walk.bvh", "cmu/05_20_modern_dance.bvh"]),
    ("__", []),
])
def test_query(cat, query, expected):
    got = paths(cat, query)
    if "sort:" in query:
        assert got == expected
    else:
        assert sorted(got) == sorted(expected)


def test_deleted_rows_are_hidden_unless_asked(cat):
    cat.mark_deleted(["folk/samba.bvh"])
    assert "folk/samba.bvh" not in paths(cat, "")
    assert paths(cat, "deleted:yes") == ["folk/samba.bvh"]
    assert len(paths(cat, "deleted:any")) == len(ROWS)


def test_text_index_follows_tag_and_note_changes(cat):
    cat.change_tags(["folk/samba.bvh"], remove=["dance"])
    cat.set_note("folk/samba.bvh", "carnival")
    assert paths(cat, "dance") == ["cmu/05_20_modern_dance.bvh"]
    assert paths(cat, "carnival") == ["folk/samba.bvh"]


@pytest.mark.parametrize("query, message", [
    ("fsp:60", "unknown filter 'fsp' at column 1"),
    ("walk fps:fast", "fps:fast at column 6: expected a number"),
    ("size:10q", "units: b, k"),
    ('"open', "unclosed quote at column 1"),
    ("has:colour", "one of error"),
    ("sort:colour", "a sort field"),
    ("deleted:maybe", "no, yes or any"),
    ("tag:", "expected a value"),
])
def test_bad_queries_say_where(cat, query, message):
    with pytest.raises(UsageError, match=message.replace("(", r"\(")):
        cat.search(query)


def test_bad_tags_are_refused(cat):
    with pytest.raises(UsageError, match="one word"):
        cat.change_tags(["folk/samba.bvh"], add=["two words"])
    with pytest.raises(UsageError, match="not in the catalogue"):
        cat.change_tags(["nowhere.bvh"], add=["x"])


_ALPHABET = st.sampled_from(list('abc019 :-_"*?.,<>=!%\\\'()[]^{}') + ["fps:", "tag:", "sort:",
                                                                        "AND", "OR", "NOT", "NEAR"])


@settings(max_examples=300, deadline=None)
@given(st.lists(_ALPHABET, max_size=16).map("".join))
def test_fuzz_queries_raise_only_usage_errors(tmp_path_factory, query):
    """Any text: a result or a UsageError, never an SQLite error (FTS syntax included)."""
    cat = _FUZZ_CAT.get("cat")
    if cat is None:
        cat = _FUZZ_CAT["cat"] = Catalog(tmp_path_factory.mktemp("fuzz") / "c.sqlite",
                                         tmp_path_factory.getbasetemp(), create=True)
        cat.record([{"path": "a/b c.bvh", "name": "b c", "format": "bvh", "fps": 30.0}])
    try:
        cat.search(query)
    except UsageError:
        pass
    except sqlite3.Error as exc:  # pragma: no cover - the failure being looked for
        pytest.fail(f"{query!r}: {exc}")


_FUZZ_CAT: dict = {}


def test_query_parse_keeps_negation_and_quotes():
    terms = parse_query('-tag:x "a b" fps:>=60').terms
    assert [(t.negate, t.key, t.value, t.quoted) for t in terms] == [
        (True, "tag", "x", False), (False, None, "a b", True), (False, "fps", ">=60", False)]


def test_a_term_of_several_values_does_not_leak_its_or(tmp_path):
    # tag:a,b is (a OR b), ANDed with the other terms; unparenthesized, the OR split the
    # WHERE clause (and put the full-text MATCH where SQLite refuses it).
    from mocapterm.library.query import parse_query
    sql, _ = parse_query('walk tag:folk,draft format:bvh').to_sql("SELECT * FROM clips c", None)
    where = sql.split(" WHERE ", 1)[1].split(" ORDER BY ")[0]
    depth, top_level_or = 0, False
    for i, ch in enumerate(where):
        depth += ch == "("
        depth -= ch == ")"
        top_level_or |= depth == 0 and where.startswith(" OR ", i)
    assert not top_level_or, where
