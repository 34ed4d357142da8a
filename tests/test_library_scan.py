"""Scanning real archives into the catalogue: metadata, incremental rescans, resume, workers."""

from __future__ import annotations

import os
import shutil
import threading
import warnings

import pytest

from .conftest import corpus_files
from mocapterm import io
from mocapterm.library import Catalog, scan
from mocapterm.library import scanner as scan_module


def _archive(tmp_path, files, copies: int = 1):
    root = tmp_path / "archive"
    for k in range(copies):
        folder = root / f"set{k}"
        folder.mkdir(parents=True)
        for f in files:
            shutil.copyfile(f, folder / f.name)
    return root


@pytest.fixture
def corpus_bvh(corpus):
    files = corpus_files("bvh", "*.bvh")
    assert files, "the corpus has no BVH files"
    return files


def test_first_scan_records_what_info_reports(tmp_path, corpus):
    """Every corpus file a format claims, in every format: the row is what `info` says, or
    the error `info` raises."""
    from mocapterm.errors import MocaptermError
    from mocapterm.library.probe import describe_error
    from mocapterm.library.scanner import walk
    root = tmp_path / "archive"
    shutil.copytree(corpus, root, ignore=shutil.ignore_patterns("LICENSES", "*.md"))
    report = scan(root, workers=2)
    files = walk(root)
    assert report.found == report.new == len(files) and len(files) > 40
    with Catalog(root / ".mocapterm" / "catalog.sqlite") as cat:
        for rel, (path, size, _) in files.items():
            clip = cat.get(rel)
            try:
                with warnings.catch_warnings(record=True):
                    warnings.simplefilter("always")
                    expected = io.info(path)
            except MocaptermError as exc:
                assert clip.error == describe_error(exc, path), rel
                continue
            assert clip.error is None, (rel, clip.error)
            assert (clip.format, clip.kind, clip.frames) == (expected.format, expected.kind, expected.frames), rel
            assert clip.fps == pytest.approx(expected.fps) and clip.size == size
            if expected.kind == "skeleton":
                assert (clip.joints, clip.skeleton) == (expected.joints, expected.skeleton), rel
                assert cat.details(clip.id)["joint_names"] == expected.joint_names
            else:
                assert clip.markers == expected.markers, rel
                assert cat.details(clip.id)["joint_names"] == expected.marker_names
            assert clip.n_warnings == len(expected.warnings), rel
        tolerated = cat.get("bvh/t-pose.bvh")
        assert tolerated.n_warnings and "read as ROOT" in " ".join(cat.details(tolerated.id)["warnings"])
        assert {c.format for c in cat.search("")} >= {"bvh", "trc", "c3d"}


def test_shared_skeletons_are_found(tmp_path, corpus_bvh):
    root = _archive(tmp_path, corpus_bvh)
    scan(root, workers=1)
    with Catalog(root / ".mocapterm" / "catalog.sqlite") as cat:
        a = cat.get("set0/60_01_scaled.bvh")
        same = {c.path for c in cat.search(f"skeleton:{a.skeleton}")}
        assert {"set0/60_01_scaled.bvh", "set0/61_01_scaled.bvh"} <= same
        assert all(cat.get(p).skeleton == a.skeleton for p in same)


def test_rescan_reads_nothing_when_nothing_changed(tmp_path, corpus_bvh, monkeypatch):
    root = _archive(tmp_path, corpus_bvh[:5])
    scan(root, workers=1)
    calls = []
    monkeypatch.setattr(scan_module, "probe_batch", lambda jobs, v: calls.append(jobs) or [])
    report = scan(root, workers=1)
    assert calls == [] and report.unchanged == 5 and report.read == 0


def test_touched_file_is_hashed_not_reread(tmp_path, corpus_bvh):
    root = _archive(tmp_path, corpus_bvh[:3])
    scan(root, workers=1)
    target = root / "set0" / corpus_bvh[0].name
    st = target.stat()
    os.utime(target, ns=(st.st_atime_ns, st.st_mtime_ns + 5_000_000_000))
    report = scan(root, workers=1)
    assert (report.touched, report.changed, report.unchanged) == (1, 0, 2)
    with Catalog(root / ".mocapterm" / "catalog.sqlite") as cat:
        assert cat.get(f"set0/{target.name}").mtime_ns == target.stat().st_mtime_ns


def test_changed_file_is_reread(tmp_path, corpus_bvh):
    root = _archive(tmp_path, corpus_bvh[:3])
    scan(root, workers=1)
    target = root / "set0" / corpus_bvh[0].name
    shutil.copyfile(corpus_bvh[1], target)
    report = scan(root, workers=1)
    assert report.changed == 1
    with Catalog(root / ".mocapterm" / "catalog.sqlite") as cat:
        assert cat.get(f"set0/{target.name}").frames == io.info(corpus_bvh[1]).frames


def test_deleted_and_moved_files_keep_tags_and_notes(tmp_path, corpus_bvh):
    root = _archive(tmp_path, corpus_bvh[:3])
    scan(root, workers=1)
    cat_path = root / ".mocapterm" / "catalog.sqlite"
    a, b = (f"set0/{f.name}" for f in corpus_bvh[:2])
    with Catalog(cat_path) as cat:
        cat.change_tags([a, b], add=["folk"])
        cat.set_note(a, "take two is better")
    (root / a).unlink()
    (root / b).rename(root / "set0" / "renamed.bvh")
    report = scan(root, workers=1)
    assert report.deleted == 2 and report.new == 1
    with Catalog(cat_path) as cat:
        assert {c.path for c in cat.search("deleted:yes")} == {a, b}
        assert cat.get(a).note == "take two is better" and cat.get(a).deleted
        moved = cat.get("set0/renamed.bvh")
        assert moved.tags == ["folk"] and not moved.deleted
        assert a not in {c.path for c in cat.search("tag:folk")}


def test_interrupted_scan_keeps_its_work_and_resumes(tmp_path, corpus_bvh, monkeypatch):
    monkeypatch.setattr(scan_module, "BATCH", 4)
    root = _archive(tmp_path, corpus_bvh, copies=2)
    total = 2 * len(corpus_bvh)
    cancel = threading.Event()
    first = scan(root, workers=1, cancel=cancel, progress=lambda done, n: done >= 8 and cancel.set())
    assert first.interrupted and 8 <= first.new < total
    second = scan(root, workers=1)
    assert second.new == total - first.new and second.unchanged == first.new
    with Catalog(root / ".mocapterm" / "catalog.sqlite") as cat:
        assert cat.count() == total


def test_a_scan_from_a_thread_on_workers_stops_when_cancelled(tmp_path, corpus_bvh, monkeypatch):
    """As the TUI runs it: from a worker thread, on worker processes; setting ``cancel``
    stops it after the batches in flight, keeps what it committed, and the next scan reads
    only the rest."""
    monkeypatch.setattr(scan_module, "BATCH", 2)
    root = _archive(tmp_path, corpus_bvh, copies=2)
    total = 2 * len(corpus_bvh)
    cancel, reports = threading.Event(), []
    stop_after_two = lambda done, n: done >= 4 and cancel.set()  # noqa: E731
    thread = threading.Thread(target=lambda: reports.append(
        scan(root, workers=2, cancel=cancel, progress=stop_after_two)))
    thread.start()
    thread.join(120)
    assert not thread.is_alive() and cancel.is_set()
    [first] = reports
    assert first.interrupted and 4 <= first.new < total
    second = scan(root, workers=1)
    assert (second.new, second.unchanged, second.interrupted) == (total - first.new, first.new, False)


def test_parallel_workers_give_the_serial_rows(tmp_path, corpus_bvh, monkeypatch):
    monkeypatch.setattr(scan_module, "BATCH", 5)
    root = _archive(tmp_path, corpus_bvh[:8], copies=2)
    serial = scan(root, tmp_path / "serial.sqlite", workers=1)
    parallel = scan(root, tmp_path / "parallel.sqlite", workers=2)
    assert serial.new == parallel.new == 16
    with Catalog(tmp_path / "serial.sqlite") as s, Catalog(tmp_path / "parallel.sqlite") as p:
        key = lambda c: (c.path, c.format, c.frames, c.fps, c.joints, c.hash, c.skeleton, c.error)  # noqa: E731
        assert sorted(map(key, s.search(""))) == sorted(map(key, p.search("")))


def test_a_batch_that_kills_its_worker_costs_only_the_file_at_fault(tmp_path, corpus_bvh, monkeypatch):
    """A probe that kills its worker: its batch is probed again file by file, and only the
    file at fault is recorded with the cause; the others of its batch are catalogued."""
    monkeypatch.setattr(scan_module, "BATCH", 3)
    monkeypatch.setattr(scan_module, "probe_batch", killing_probe_batch)
    root = _archive(tmp_path, corpus_bvh[:5])
    (root / "kill_me.bvh").write_bytes(corpus_bvh[0].read_bytes())
    report = scan(root, workers=2)
    assert report.new == 6 and report.error_paths == ["kill_me.bvh"]
    with Catalog(root / ".mocapterm" / "catalog.sqlite") as cat:
        assert "SIGKILL" in cat.get("kill_me.bvh").error
        assert all(c.error is None for c in cat.search("") if c.path != "kill_me.bvh")


def killing_probe_batch(jobs, validate=False):
    """probe_batch, except that a file named kill_me kills the process probing it."""
    import signal
    from mocapterm.library.probe import probe_batch
    if any("kill_me" in rel for _, rel, _ in jobs):
        os.kill(os.getpid(), signal.SIGKILL)
    return probe_batch(jobs, validate)


def test_broken_files_are_recorded_never_raised(tmp_path, corpus_bvh):
    """Mutated real files: truncations, garbage, deleted delimiters, NaN text."""
    root = tmp_path / "bad"
    root.mkdir()
    src = corpus_bvh[0].read_bytes()
    cut = src.index(b"MOTION")
    variants = {
        "truncated_header.bvh": src[:cut // 2],
        "no_motion.bvh": src[:cut],
        "garbage.bvh": os.urandom(3000),
        "empty.bvh": b"",
        "no_braces.bvh": src.replace(b"{", b"", 3),
        "nan_frames.bvh": src[:cut] + b"MOTION\nFrames: nan\nFrame Time: 0.01\n",
        "huge_frames.bvh": src[:cut] + b"MOTION\nFrames: 99999999999999999999\nFrame Time: 1e-300\n",
    }
    for name, data in variants.items():
        (root / name).write_bytes(data)
    report = scan(root, workers=1, validate=True)
    assert report.found == len(variants)
    with Catalog(root / ".mocapterm" / "catalog.sqlite") as cat:
        errors = {c.path: c.error for c in cat.search("has:error")}
    assert {"truncated_header.bvh", "no_motion.bvh", "garbage.bvh", "empty.bvh",
            "no_braces.bvh", "nan_frames.bvh"} <= set(errors)
    assert all(isinstance(e, str) and e for e in errors.values())


def test_catalog_elsewhere_is_bound_to_its_archive(tmp_path, corpus_bvh):
    root = _archive(tmp_path, corpus_bvh[:2])
    other = _archive(tmp_path / "o", corpus_bvh[:1])
    cat_path = tmp_path / "elsewhere.sqlite"
    scan(root, cat_path, workers=1)
    assert not (root / ".mocapterm").exists()
    from mocapterm.errors import UsageError
    with pytest.raises(UsageError, match="catalogues"):
        scan(other, cat_path, workers=1)


def test_garbage_catalogue_is_a_usage_error(tmp_path):
    from mocapterm.errors import UsageError
    bad = tmp_path / "catalog.sqlite"
    bad.write_bytes(b"not a database" * 100)
    with pytest.raises(UsageError, match="not a mocapterm catalogue"):
        Catalog(bad)


def test_a_catalogue_that_cannot_be_created_is_a_usage_error(tmp_path, corpus_bvh):
    from mocapterm.errors import UsageError
    root = _archive(tmp_path, corpus_bvh[:1])
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("")
    with pytest.raises(UsageError, match="cannot open the catalogue"):
        scan(root, blocker / "catalog.sqlite", workers=1)


def test_all_files_sniffs_whatever_the_extension(tmp_path, corpus_bvh):
    root = tmp_path / "archive"
    root.mkdir()
    shutil.copyfile(corpus_bvh[0], root / "take_without_extension")
    (root / "readme.txt").write_text("not motion capture\n")
    assert scan(root, workers=1).found == 0
    report = scan(root, workers=1, all_files=True)
    with Catalog(root / ".mocapterm" / "catalog.sqlite") as cat:
        assert [(c.path, c.format) for c in cat.search("")] == [("take_without_extension", "bvh")]
    assert report.errors == 0


def test_an_archive_moves_with_its_catalogue(tmp_path, corpus):
    """The default catalogue lives in the archive: moved together, it scans and finds the
    files at their new place (docs/library.md)."""
    root = _archive(tmp_path, [corpus / "bvh" / "rest.bvh"])
    scan(root, workers=1)
    moved = root.rename(tmp_path / "moved")
    report = scan(moved, workers=1)
    assert (report.found, report.new, report.deleted) == (1, 0, 0)
    with Catalog(moved / ".mocapterm" / "catalog.sqlite") as cat:
        assert cat.root == moved.resolve() and cat.absolute("set0/rest.bvh") == moved.resolve() / "set0" / "rest.bvh"
