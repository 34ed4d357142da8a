"""Batches over archives as a user runs them: past bad files, resumed after a kill, non-UTF-8
names, ASF skeletons beside their takes, and two scans of one catalogue at once."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .conftest import corpus_files

ODD_NAME = os.fsdecode(b"caf\xe9_take.bvh")       # not valid UTF-8


def mocapterm(*args, cwd=None, timeout=300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mocapterm", *map(str, args)], capture_output=True,
                          text=True, errors="surrogateescape", cwd=cwd, timeout=timeout,
                          stdin=subprocess.DEVNULL)


def deep_bvh(joints: int) -> str:
    """A BVH whose joints each nest in the one before (a pathological hierarchy)."""
    head = ["HIERARCHY", "ROOT j0", "{", "OFFSET 0 0 0",
            "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    for i in range(1, joints):
        head += [f"JOINT j{i}", "{", "OFFSET 0 1 0", "CHANNELS 3 Zrotation Xrotation Yrotation"]
    head += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * joints
    values = " ".join(["0"] * (6 + 3 * (joints - 1)))
    return "\n".join(head + ["MOTION", "Frames: 1", "Frame Time: 0.01", values]) + "\n"


@pytest.fixture
def mixed_archive(tmp_path, corpus):
    """Good corpus clips beside junk, a 40,000-joint BVH, a 400,000-brace ASE, an empty file
    and a take whose name is not valid UTF-8."""
    root = tmp_path / "archive"
    (root / "sub").mkdir(parents=True)
    good = corpus_files("bvh", "Swagger*.bvh", "rest.bvh") + corpus_files("acl", "81_16*")
    for f in good:
        shutil.copyfile(f, root / "sub" / f.name)
    shutil.copyfile(corpus / "bvh" / "Swagger.bvh", root / ODD_NAME)
    (root / "junk.bvh").write_bytes(os.urandom(4000))
    (root / "empty.bvh").write_bytes(b"")
    (root / "deep.bvh").write_text(deep_bvh(40_000))
    (root / "braces.ase").write_text("*3DSMAX_ASCIIEXPORT 200\n" + "{" * 400_000 + "\n")
    return root, len(good) + 1, ["junk.bvh", "empty.bvh", "braces.ase"]


def test_compress_goes_past_every_bad_file_and_names_each_once(mixed_archive, tmp_path):
    """The 40,000-joint BVH is legal: it may be compressed or stopped at the time limit, but
    the batch ends in bounded time either way, and names it at most once."""
    root, n_good, bad = mixed_archive
    out = tmp_path / "packed" / "here"                  # a batch makes its output folder
    start = time.monotonic()
    r = mocapterm("compress", root, "-o", out, "--codec", "lossless", "--timeout", "20", timeout=600)
    assert time.monotonic() - start < 300
    assert r.returncode == 1, r.stderr
    made = sorted(p.name for p in out.rglob("*.mcz"))
    deep_done = "deep.mcz" in made
    assert len(made) == n_good + deep_done and os.fsdecode(b"caf\xe9_take.mcz") in made
    errors = [line for line in r.stderr.splitlines() if line.startswith("error: ")]
    for name in bad:
        assert sum(name in line for line in errors) == 1, (name, r.stderr)
    assert len(errors) == len(bad) + (not deep_done)
    assert f"{n_good + deep_done} done, {len(bad) + (not deep_done)} failed, 0 skipped" in r.stderr


def test_scan_catalogues_every_file_and_lists_the_bad_ones(mixed_archive):
    root, n_good, bad = mixed_archive
    r = mocapterm("scan", root, "--json", "--timeout", "20", timeout=600)
    assert r.returncode == 1, r.stderr
    *files, report = [json.loads(line) for line in r.stdout.splitlines()]   # then the report
    assert report["summary"] and report["found"] == len(files) == n_good + len(bad) + 1, r.stderr
    assert set(bad) <= set(report["error_paths"]) <= set(bad) | {"deep.bvh"}
    failed = sorted(Path(f["path"]).name for f in files if f["status"] == "failed")
    assert failed == sorted(report["error_paths"])                  # each bad file once
    from mocapterm.library import Catalog
    with Catalog(root / ".mocapterm" / "catalog.sqlite") as cat:
        odd = cat.get(ODD_NAME)
        assert odd is not None and odd.error is None and odd.frames > 0
        assert odd.name == "caf\\xe9_take"              # shown escaped
        assert ODD_NAME in {c.path for c in cat.search("")}
    again = mocapterm("scan", root, "--json")
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout.splitlines()[-1])["unchanged"] == n_good + len(bad) + 1


def test_a_killed_compress_resumes_without_rewriting_finished_outputs(tmp_path, corpus):
    src = tmp_path / "takes"
    src.mkdir()
    clips = corpus_files("bvh", "*.bvh")
    for i in range(3):
        for f in clips:
            shutil.copyfile(f, src / f"{i}_{f.name}")
    total = len(list(src.iterdir()))
    out = tmp_path / "out"
    ledger = out / ".mocapterm" / "outputs.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "mocapterm", "compress", str(src), "-o", str(out),
                             "--codec", "thesis", "--jobs", "2"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and (not ledger.exists() or len(ledger.read_text().splitlines()) < 5):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)               # the command and its workers, mid-batch
    proc.wait()
    finished = [json.loads(line)["target"] for line in ledger.read_text().splitlines() if line.strip()]
    assert 5 <= len(finished) < total
    before = {t: (out / t).stat().st_mtime_ns for t in finished}
    r = mocapterm("compress", src, "-o", out, "--codec", "thesis", "--jobs", "2")
    assert r.returncode == 0, r.stderr
    assert {t: (out / t).stat().st_mtime_ns for t in finished} == before      # none rewritten
    assert len(list(out.glob("*.mcz"))) == total
    assert f"{len(finished)} skipped" in r.stderr
    assert not [p for p in out.iterdir() if p.name.startswith(".") and p.name != ".mocapterm"]
    forced = mocapterm("compress", src, "-o", out, "--codec", "thesis", "--force", "--json")
    assert all(json.loads(line)["status"] == "done" for line in forced.stdout.splitlines())


def test_a_changed_source_or_setting_is_done_again(tmp_path, corpus):
    src = tmp_path / "takes"
    src.mkdir()
    for f in corpus_files("bvh", "Swagger*.bvh"):
        shutil.copyfile(f, src / f.name)
    out = tmp_path / "out"
    first = mocapterm("convert", src, "-o", out, "--to", "trc", "--json")
    assert first.returncode == 0, first.stderr
    statuses = lambda r: sorted(json.loads(line)["status"] for line in r.stdout.splitlines())  # noqa: E731
    assert statuses(mocapterm("convert", src, "-o", out, "--to", "trc", "--json")) == ["skipped"] * 2
    touched = src / "Swagger.bvh"
    os.utime(touched, ns=(0, 0))                      # touched only: the hash decides, still current
    assert statuses(mocapterm("convert", src, "-o", out, "--to", "trc", "--json")) == ["skipped"] * 2
    touched.write_text(touched.read_text() + "\n")             # changed: done again
    assert statuses(mocapterm("convert", src, "-o", out, "--to", "trc", "--json")) == ["done", "skipped"]
    assert statuses(mocapterm("convert", src, "-o", out, "--to", "trc", "--precision", "3",
                              "--json")) == ["done", "done"]


def test_an_asf_beside_its_takes_is_not_a_take(tmp_path, corpus):
    src = tmp_path / "lambada"
    src.mkdir()
    shutil.copyfile(corpus / "asfamc" / "zombie.asf", src / "zombie.asf")
    shutil.copyfile(corpus / "asfamc" / "zombie.amc", src / "zombie.amc")
    r = mocapterm("compress", src, "-o", tmp_path / "out", "--codec", "lossless")
    assert r.returncode == 0, r.stderr
    assert [p.name for p in (tmp_path / "out").glob("*.mcz")] == ["zombie.mcz"]
    assert "1 done, 0 failed, 0 skipped" in r.stderr


def test_two_scans_of_one_catalogue_at_once_both_finish(tmp_path, corpus):
    root = tmp_path / "archive"
    root.mkdir()
    for i in range(4):
        for f in corpus_files("bvh", "*.bvh"):
            shutil.copyfile(f, root / f"{i}_{f.name}")
    n = len(list(root.iterdir()))
    for trial in range(2):
        catalog = tmp_path / f"cat{trial}.sqlite"
        cmd = [sys.executable, "-m", "mocapterm", "scan", str(root), "--catalog", str(catalog), "--json"]
        procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for _ in range(2)]
        outs = [p.communicate(timeout=300) for p in procs]
        assert [p.returncode for p in procs] == [0, 0], [err for _, err in outs]
        from mocapterm.library import Catalog
        with Catalog(catalog) as cat:
            assert cat.count() == n


def test_decompress_a_folder_of_containers_and_run_it_again(tmp_path, corpus):
    src = tmp_path / "takes"
    (src / "sub").mkdir(parents=True)
    for f in corpus_files("bvh", "Swagger*.bvh"):
        shutil.copyfile(f, src / "sub" / f.name)
    packed, out = tmp_path / "packed", tmp_path / "decoded"
    assert mocapterm("compress", src, "-o", packed, "--codec", "lossless").returncode == 0
    (packed / "junk.mcz").write_bytes(b"MCZ\0not a container")
    r = mocapterm("decompress", packed, "-o", out, "--to", "bvh", "--json")
    assert r.returncode == 1, r.stderr
    lines = [json.loads(line) for line in r.stdout.splitlines()]
    assert sorted(x["status"] for x in lines) == ["done", "done", "failed"]
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*.bvh")) == ["sub/Swagger.bvh", "sub/Swagger2.bvh"]
    [failed] = [x for x in lines if x["status"] == "failed"]
    assert failed["path"].endswith("junk.mcz") and "junk.mcz" in failed["error"]
    again = mocapterm("decompress", packed, "-o", out, "--to", "bvh")
    assert "0 done, 1 failed, 2 skipped" in again.stderr
    assert sum("junk.mcz" in line for line in again.stderr.splitlines()) == 1   # named once
    refused = mocapterm("decompress", packed, "-o", out)
    assert refused.returncode == 1 and "needs --to FORMAT" in refused.stderr


def test_a_fifo_where_the_ledger_goes_is_refused_not_waited_on(tmp_path):
    """Reading a FIFO as the ledger would block the batch forever: one line instead."""
    src = tmp_path / "takes"
    src.mkdir()
    for name in ("a.bvh", "b.bvh"):
        shutil.copyfile(Path(__file__).resolve().parents[1] / "sample_data" / "xia_angry_walk.bvh", src / name)
    (tmp_path / "out" / ".mocapterm").mkdir(parents=True)
    os.mkfifo(tmp_path / "out" / ".mocapterm" / "outputs.jsonl")
    r = mocapterm("compress", src, "-o", tmp_path / "out", "--codec", "lossless", timeout=60)
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "outputs.jsonl" in r.stderr, r.stderr
