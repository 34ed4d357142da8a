"""Descriptors and QA in the catalogue: what a validating scan stores, how compact it is,
the migration of a version 1 catalogue, the search terms qa: and gaps:, and the
register_joint_maps hook."""

from __future__ import annotations

import shutil
import sqlite3

import pytest

from mocapterm.errors import UsageError
from mocapterm.library import Catalog, scan
from mocapterm.library.catalog import default_catalog_path

from .plugin_support import fake_plugins  # noqa: F401

FILES = ("bvh/05_20-mb.bvh", "bvh/bandai_walk_happy_001.bvh", "c3d/sample01__Eb015pr.c3d",
         "trc/MOTEK__ballet_reduced.trc", "ase/anim.ASE")


@pytest.fixture
def archive(tmp_path, corpus):
    root = tmp_path / "archive"
    for rel in FILES:
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(corpus / rel, root / rel)
    return root


def test_a_validating_scan_stores_descriptors_and_qa(archive):
    scan(archive, validate=True, workers=1)
    with Catalog(default_catalog_path(archive)) as cat:
        rows = {p: (f30, data) for p, fps, frames, f30, data in cat.descriptor_rows()}
        assert set(rows) == {"bvh/05_20-mb.bvh", "bvh/bandai_walk_happy_001.bvh", "trc/MOTEK__ballet_reduced.trc"}
        f30, data = rows["bvh/05_20-mb.bvh"]
        assert f30 == 274 and len(data) == (274 // 15) * 10      # 10 int8 a 0.5 s window
        qa = cat.qa_of(cat.get("bvh/05_20-mb.bvh").id)
        assert "tpose" in qa["kinds"] and qa["flags"][0]["kind"] in qa["kinds"]
        gaps = cat.qa_of(cat.get("c3d/sample01__Eb015pr.c3d").id)
        assert abs(gaps["gaps"] - 0.0193) < 1e-3 and "gap" in gaps["kinds"]
        assert cat.without_insight() == []                          # a cube has QA, no descriptor


def test_search_terms_qa_and_gaps(archive):
    scan(archive, validate=True, workers=1)
    with Catalog(default_catalog_path(archive)) as cat:
        paths = lambda q: [c.path for c in cat.search(q)]   # noqa: E731
        assert paths("qa:tpose") == ["bvh/05_20-mb.bvh"]
        assert paths("qa:pop,gap") == ["bvh/05_20-mb.bvh", "c3d/sample01__Eb015pr.c3d"]
        assert paths("gaps:>1%") == ["c3d/sample01__Eb015pr.c3d"]
        assert paths("gaps:>5%") == []
        assert paths("gaps:0..0.5%") == ["trc/MOTEK__ballet_reduced.trc"]
        assert "bvh/bandai_walk_happy_001.bvh" in paths("-qa:any")
        with pytest.raises(UsageError, match="qa:poop at column 1: expected a QA kind"):
            cat.search("qa:poop")
        with pytest.raises(UsageError, match="gaps:lots"):
            cat.search("gaps:lots")


def test_a_changed_file_has_stale_insight_until_read_again(archive):
    scan(archive, validate=True, workers=1)
    target = archive / "bvh/bandai_walk_happy_001.bvh"
    target.write_text(target.read_text().replace("Frame Time", "Frame Time", 1) + "\n")
    scan(archive, workers=1)                                 # metadata only: no new descriptors
    with Catalog(default_catalog_path(archive)) as cat:
        assert cat.without_insight() == ["bvh/bandai_walk_happy_001.bvh"]
        assert "bvh/bandai_walk_happy_001.bvh" not in [p for p, *_ in cat.descriptor_rows()]
        from mocapterm.library.insight import fill_missing
        assert fill_missing(cat) == 1 and cat.without_insight() == []


def test_a_version_1_catalogue_is_migrated(tmp_path, archive):
    """A catalogue written before descriptors existed opens, gains the tables, keeps its
    rows, and reports its clips as lacking insight."""
    scan(archive, workers=1)
    path = default_catalog_path(archive)
    db = sqlite3.connect(path)
    db.executescript("DROP TABLE descriptors; DROP TABLE qa_flags; PRAGMA user_version=1;")
    db.close()
    with Catalog(path) as cat:
        assert cat.db.execute("PRAGMA user_version").fetchone()[0] == 2
        assert cat.count() == len(FILES)
        assert len(cat.without_insight()) == len(FILES)
        assert cat.search("qa:any") == []


def test_catalogue_bytes_per_hour_of_motion(tmp_path, corpus):
    """Descriptors and QA of the corpus' skeleton takes, flags and all, stay under 100 KB
    an hour of motion (what SQLite stores of each row, its record header aside)."""
    root = tmp_path / "skeletons"
    for sub in ("bvh", "acl", "asfamc", "ase"):
        shutil.copytree(corpus / sub, root / sub)
    scan(root, validate=True, workers=1)
    with Catalog(default_catalog_path(root)) as cat:
        used, seconds = cat.db.execute(
            "SELECT sum(length(d.data) + length(d.hash) + length(d.joint_map) + 8 + "
            "coalesce(length(q.flags) + length(q.kinds) + 8, 0)), sum(c.duration) FROM clips c "
            "JOIN descriptors d ON d.id = c.id LEFT JOIN qa_flags q ON q.id = c.id "
            "WHERE d.data IS NOT NULL").fetchone()
    assert used / seconds * 3600 < 100_000


@pytest.mark.corpus
def test_hook_register_joint_maps(fake_plugins, tmp_path):  # noqa: F811
    """A plugin's joint map names a convention the built-ins do not know (a rig with
    French joint names): its clips get descriptors."""
    fake_plugins("frenchrig", """
        from mocapterm.library.jointmap import JointMap
        from mocapterm.plugins import hookimpl

        @hookimpl
        def register_joint_maps(register):
            register(JointMap("french", "skeleton", {
                "root": ("bassin",), "head": ("tete",), "lshoulder": ("epaule_g",),
                "rshoulder": ("epaule_d",), "lelbow": ("coude_g",), "relbow": ("coude_d",),
                "lhand": ("main_g",), "rhand": ("main_d",), "lhip": ("hanche_g",),
                "rhip": ("hanche_d",), "lknee": ("genou_g",), "rknee": ("genou_d",),
                "lfoot": ("pied_g",), "rfoot": ("pied_d",)}))
            register("not a map")
    """)
    from mocapterm.library.insight import analyse
    from mocapterm.library.jointmap import BUILTIN_MAPS, best_map, registered_maps
    from mocapterm.plugins import get_plugins

    from .insight_support import load
    maps = registered_maps()
    assert [m.name for m in maps][-1] == "french" and "cmu-mixamo" in [m.name for m in maps]
    assert any(f.plugin == "frenchrig" and "refused" in f.error for f in get_plugins().failures)
    motion = load("bvh/bandai_walk_happy_001.bvh")
    french = {"Hips": "bassin", "Head": "tete", "UpperArm_L": "epaule_g", "UpperArm_R": "epaule_d",
              "LowerArm_L": "coude_g", "LowerArm_R": "coude_d", "Hand_L": "main_g", "Hand_R": "main_d",
              "UpperLeg_L": "hanche_g", "UpperLeg_R": "hanche_d", "LowerLeg_L": "genou_g",
              "LowerLeg_R": "genou_d", "Foot_L": "pied_g", "Foot_R": "pied_d"}
    motion.skeleton.names = [french.get(n, n + "_x") for n in motion.skeleton.names]
    assert best_map(BUILTIN_MAPS, motion.skeleton.names, "skeleton") is None
    assert analyse(motion)["descriptor_map"] == "french"
