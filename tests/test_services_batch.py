"""Batches over archives as a user runs them: past bad files (unreadable ones too), resumed
after a kill, non-UTF-8 names, ASF skeletons beside their takes, and two scans of one
catalogue at once."""

from __future__ import annotations

import ctypes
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
SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "xia_angry_walk.bvh"


def mocapterm(*args, cwd=None, timeout=300, **run) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mocapterm", *map(str, args)], capture_output=True,
                          text=True, errors="surrogateescape", cwd=cwd, timeout=timeout,
                          stdin=subprocess.DEVNULL, **run)


# Linux's prctl(PR_CAPBSET_DROP, cap) and the two capabilities that let root read any file.
PR_CAPBSET_DROP, CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH = 24, 1, 2


@pytest.fixture(scope="module")
def locked_out(tmp_path_factory) -> dict:
    """Arguments for ``mocapterm(...)`` under which a chmod 000 file really cannot be read.

    Not root: none, the permission bits bind already. Root reads every file through
    CAP_DAC_OVERRIDE and CAP_DAC_READ_SEARCH, so the command's process drops both from its
    capability bounding set before it starts, and its worker processes inherit that: it
    stays root (it owns the test's folders and can run this interpreter, which may live in
    root's private home where the user nobody cannot), but the permission bits bind it as
    they bind anyone. Skips when that cannot be done (not Linux, or no CAP_SETPCAP)."""
    locked = tmp_path_factory.mktemp("probe") / "locked"
    locked.write_bytes(b"x")
    locked.chmod(0)
    run = {}
    if os.geteuid() == 0:
        try:
            prctl = ctypes.CDLL(None, use_errno=True).prctl
        except (OSError, AttributeError):
            pytest.skip("running as root and no prctl to drop the capability to read any file")

        def drop_read_anything():
            for cap in (CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH):
                if prctl(PR_CAPBSET_DROP, cap, 0, 0, 0) != 0:
                    raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")

        run = {"preexec_fn": drop_read_anything}
    try:
        probe = subprocess.run([sys.executable, "-c", "import sys; open(sys.argv[1])", str(locked)],
                               capture_output=True, text=True, timeout=60, **run)
    except subprocess.SubprocessError as exc:
        pytest.skip(f"running as root and cannot drop the capability to read any file: {exc}")
    if "PermissionError" not in probe.stderr:
        pytest.skip("a chmod 000 file stays readable here (root without a way to drop the "
                    "capability to read any file)")
    return run


def locked_copy(path: Path) -> Path:
    """A good clip at ``path`` that nobody may read (chmod 000)."""
    shutil.copyfile(SAMPLE, path)
    path.chmod(0)
    return path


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
    """Good corpus clips beside junk, a 40,000-joint BVH, a 400,000-brace ASE, an empty file,
    an unreadable file (run the commands with ``locked_out``) and a take whose name is not
    valid UTF-8."""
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
    locked_copy(root / "sub" / "locked.bvh")
    return root, len(good) + 1, ["junk.bvh", "empty.bvh", "braces.ase", "locked.bvh"]


def test_compress_goes_past_every_bad_file_and_names_each_once(mixed_archive, tmp_path, locked_out):
    """The 40,000-joint BVH is legal: it may be compressed or stopped at the time limit, but
    the batch ends in bounded time either way, and names it at most once."""
    root, n_good, bad = mixed_archive
    out = tmp_path / "packed" / "here"                  # a batch makes its output folder
    start = time.monotonic()
    r = mocapterm("compress", root, "-o", out, "--codec", "lossless", "--timeout", "20", timeout=600,
                  **locked_out)
    assert time.monotonic() - start < 300
    assert r.returncode == 1, r.stderr
    made = sorted(p.name for p in out.rglob("*.mcz"))
    deep_done = "deep.mcz" in made
    assert len(made) == n_good + deep_done and os.fsdecode(b"caf\xe9_take.mcz") in made
    errors = [line for line in r.stderr.splitlines() if line.startswith("error: ")]
    for name in bad:
        assert sum(name in line for line in errors) == 1, (name, r.stderr)
    assert len(errors) == len(bad) + (not deep_done)
    assert f"error: {root / 'sub' / 'locked.bvh'}: cannot read: permission denied" in errors
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr
    assert f"{n_good + deep_done} done, {len(bad) + (not deep_done)} failed, 0 skipped" in r.stderr


def test_scan_catalogues_every_file_and_lists_the_bad_ones(mixed_archive, locked_out):
    root, n_good, bad = mixed_archive
    r = mocapterm("scan", root, "--json", "--timeout", "20", timeout=600, **locked_out)
    assert r.returncode == 1, r.stderr
    *files, report = [json.loads(line) for line in r.stdout.splitlines()]   # then the report
    assert report["summary"] and report["found"] == len(files) == n_good + len(bad) + 1, r.stderr
    errors = {Path(p).name for p in report["error_paths"]}
    assert len(errors) == len(report["error_paths"])            # each once
    assert set(bad) <= errors <= set(bad) | {"deep.bvh"}
    failed = sorted(Path(f["path"]).name for f in files if f["status"] == "failed")
    assert failed == sorted(errors)                             # each bad file failed once
    from mocapterm.library import Catalog
    with Catalog(root / ".mocapterm" / "catalog.sqlite") as cat:
        assert cat.get("sub/locked.bvh").error == "cannot read: permission denied"
        odd = cat.get(ODD_NAME)
        assert odd is not None and odd.error is None and odd.frames > 0
        assert odd.name == "caf\\xe9_take"              # shown escaped
        assert ODD_NAME in {c.path for c in cat.search("")}
    again = mocapterm("scan", root, "--json", **locked_out)
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout.splitlines()[-1])["unchanged"] == n_good + len(bad) + 1


LOCKED = os.path.join("takes", "locked.bvh")
# Each batch command over a folder of a good file and an unreadable one, or over the
# unreadable file alone: the stream its failures go to, what starts a failure's line there
# (every line there for validate), and what says the good file was done.
UNREADABLE_CASES = {
    "info": (["info", "takes"], "stderr", "error: ", "good.bvh"),
    "info one file": (["info", LOCKED], "stderr", "error: ", None),
    "validate": (["validate", "takes"], "stdout", "", "2 files, 1 bad"),
    "validate one file": (["validate", LOCKED], "stdout", "", None),
    "convert": (["convert", "takes", "-o", "out", "--to", "trc"], "stderr", "error: ",
                "1 done, 1 failed, 0 skipped"),
    "convert one file": (["convert", LOCKED, "out.trc"], "stderr", "error: ", None),
    "compress": (["compress", "takes", "-o", "out", "--codec", "lossless"], "stderr", "error: ",
                 "1 done, 1 failed, 0 skipped"),
    "compress one file": (["compress", LOCKED, "-o", "out.mcz", "--codec", "lossless"], "stderr",
                          "error: ", None),
    "report": (["report", "takes", "--codec", "lossless"], "stdout", "lossless: ", "good.bvh"),
}


@pytest.mark.parametrize("case", UNREADABLE_CASES)
def test_an_unreadable_file_is_one_line_naming_it(case, tmp_path, locked_out):
    args, stream, starts, done = UNREADABLE_CASES[case]
    (tmp_path / "takes").mkdir()
    shutil.copyfile(SAMPLE, tmp_path / "takes" / "good.bvh")
    locked_copy(tmp_path / LOCKED)
    r = mocapterm(*args, cwd=tmp_path, timeout=120, **locked_out)
    assert r.returncode == 1, r.stderr
    failures = [line for line in getattr(r, stream).splitlines() if line.startswith(starts)]
    assert failures == [f"{starts}{LOCKED}: cannot read: permission denied"], r.stdout + r.stderr
    assert (r.stdout + r.stderr).count("cannot read") == 1, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr
    assert done is None or done in r.stdout + r.stderr, r.stdout + r.stderr
    assert not (tmp_path / "out.trc").exists() and not (tmp_path / "out.mcz").exists()


@pytest.fixture
def locked_folder(tmp_path):
    """``takes/good.bvh`` beside ``takes/locked/``, a folder nobody may list (a take in it);
    its permissions are given back afterwards, so that the test's folder can be removed."""
    (tmp_path / "takes" / "locked").mkdir(parents=True)
    shutil.copyfile(SAMPLE, tmp_path / "takes" / "good.bvh")
    shutil.copyfile(SAMPLE, tmp_path / "takes" / "locked" / "hidden.bvh")
    (tmp_path / "takes" / "locked").chmod(0)
    yield tmp_path
    (tmp_path / "takes" / "locked").chmod(0o755)


FOLDER_LINE = (f"{os.path.join('takes', 'locked')}: cannot read this folder: permission denied; "
               "its files were left out")


@pytest.mark.parametrize("args, done", [
    (["compress", "takes", "-o", "out", "--codec", "lossless"], "1 done, 1 failed, 0 skipped"),
    (["convert", "takes", "-o", "out", "--to", "trc"], "1 done, 1 failed, 0 skipped"),
    (["info", "takes"], "good.bvh"),
    (["validate", "takes"], "2 files, 1 bad"),
    (["report", "takes", "--codec", "lossless"], "good.bvh"),
], ids=lambda a: a[0] if isinstance(a, list) else "")
def test_a_folder_that_cannot_be_listed_fails_naming_it(args, done, locked_folder, locked_out):
    r = mocapterm(*args, cwd=locked_folder, timeout=120, **locked_out)
    assert r.returncode == 1, r.stdout + r.stderr
    both = " ".join((r.stdout + r.stderr).split())     # report's table folds long lines
    assert both.count(FOLDER_LINE) == 1 and done in both, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr


def test_a_scan_keeps_the_files_of_a_folder_it_cannot_list(locked_folder, locked_out):
    (locked_folder / "takes" / "locked").chmod(0o755)
    assert mocapterm("scan", "takes", cwd=locked_folder).returncode == 0
    (locked_folder / "takes" / "locked").chmod(0)
    r = mocapterm("scan", "takes", "--json", cwd=locked_folder, **locked_out)
    assert r.returncode == 1, r.stderr
    *files, report = [json.loads(line) for line in r.stdout.splitlines()]
    failed = [(f["path"], f["error"]) for f in files if f["status"] == "failed"]
    assert failed == [(os.path.join("takes", "locked"),
                       FOLDER_LINE.split(": ", 1)[1] + " (and kept in the catalogue)")]
    assert report["deleted"] == 0 and report["unreadable_folders"] == [os.path.join("takes", "locked")]
    fast = mocapterm("scan", "takes", "--json", "--fail-fast", cwd=locked_folder, **locked_out)
    *files, report = [json.loads(line) for line in fast.stdout.splitlines()]
    assert fast.returncode == 1 and [f["status"] for f in files] == ["failed"], fast.stderr
    assert report["interrupted"]                        # it stopped at the folder
    from mocapterm.library import Catalog
    with Catalog(locked_folder / "takes" / ".mocapterm" / "catalog.sqlite") as cat:
        kept = cat.get("locked/hidden.bvh")
        assert kept is not None and not kept.deleted
    (locked_folder / "takes" / "locked").chmod(0o755)
    again = mocapterm("scan", "takes", "--json", cwd=locked_folder, **locked_out)
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout.splitlines()[-1])["unchanged"] == 2


def test_decompress_says_an_unreadable_container_in_one_line(tmp_path, locked_out):
    (tmp_path / "takes").mkdir()
    for name in ("good", "locked"):
        shutil.copyfile(SAMPLE, tmp_path / "takes" / f"{name}.bvh")
    assert mocapterm("compress", "takes", "-o", "packed", "--codec", "lossless", cwd=tmp_path).returncode == 0
    (tmp_path / "packed" / "locked.mcz").chmod(0)
    r = mocapterm("decompress", "packed", "-o", "out", "--to", "bvh", cwd=tmp_path, **locked_out)
    assert r.returncode == 1 and "1 done, 1 failed, 0 skipped" in r.stderr, r.stderr
    named = [line for line in r.stderr.splitlines() if "locked" in line]
    assert named == [f"error: {os.path.join('packed', 'locked.mcz')}: cannot read: permission denied"], r.stderr
    assert [p.name for p in (tmp_path / "out").glob("*.bvh")] == ["good.bvh"]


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
    named = mocapterm("compress", src / "zombie.asf", src / "zombie.amc", "-o", tmp_path / "named",
                      "--codec", "lossless")                  # named, not walked: the same
    assert named.returncode == 0 and "1 done, 0 failed, 0 skipped" in named.stderr, named.stderr
    assert [p.name for p in (tmp_path / "named").glob("*.mcz")] == ["zombie.mcz"]


def clash_folder(tmp_path, corpus, *names: str) -> Path:
    """A folder of corpus clips copied under ``names`` (the corpus file of each's extension),
    with a good ``b.bvh`` beside them."""
    src = tmp_path / "takes"
    src.mkdir()
    clips = {".bvh": corpus / "bvh" / "rest.bvh", ".sjson": corpus / "acl" / "81_16.acl.sjson",
             ".trc": corpus / "trc" / "Knee.trc"}
    for name in (*names, "b.bvh"):
        shutil.copyfile(clips[Path(name).suffix], src / name)
    return src


def test_files_sharing_an_output_fail_and_the_others_go_on(tmp_path, corpus):
    src = clash_folder(tmp_path, corpus, "a.bvh", "a.acl.sjson")
    out = tmp_path / "out"
    r = mocapterm("compress", src, "-o", out, "--codec", "lossless")
    assert r.returncode == 1, r.stderr
    assert sorted(p.name for p in out.glob("*.mcz")) == ["b.mcz"]       # neither wrote a.mcz
    errors = [line for line in r.stderr.splitlines() if line.startswith("error: ")]
    assert sorted(errors) == [
        f"error: {src / 'a.acl.sjson'} and {src / 'a.bvh'} would both be written to "
        f"{out / 'a.mcz'}; rename one or move it to another folder",
        f"error: {src / 'a.bvh'} and {src / 'a.acl.sjson'} would both be written to "
        f"{out / 'a.mcz'}; rename one or move it to another folder"], r.stderr
    assert "1 done, 2 failed, 0 skipped" in r.stderr
    (src / "a.acl.sjson").unlink()                   # the clash resolved: the ledger goes on
    again = mocapterm("compress", src, "-o", out, "--codec", "lossless", "--json")
    statuses = {Path(x["path"]).name: x["status"] for x in map(json.loads, again.stdout.splitlines())}
    assert again.returncode == 0 and statuses == {"a.bvh": "done", "b.bvh": "skipped"}, again.stderr


def test_convert_fails_a_marker_file_and_a_take_sharing_an_output(tmp_path, corpus):
    src = clash_folder(tmp_path, corpus, "a.bvh", "a.trc")
    out = tmp_path / "out"
    r = mocapterm("convert", src, "-o", out, "--to", "trc", "--json")
    assert r.returncode == 1, r.stderr
    lines = [json.loads(line) for line in r.stdout.splitlines()]
    assert sorted((Path(x["path"]).name, x["status"]) for x in lines) == [
        ("a.bvh", "failed"), ("a.trc", "failed"), ("b.bvh", "done")]
    assert all("a.bvh" in x["error"] and "a.trc" in x["error"] for x in lines if x["status"] == "failed")
    assert sorted(p.name for p in out.glob("*.trc")) == ["b.trc"]
    assert "1 done, 2 failed, 0 skipped" in r.stderr


def test_a_file_named_twice_is_one_file_not_a_clash(tmp_path, corpus):
    src = clash_folder(tmp_path, corpus, "a.bvh")
    out = tmp_path / "out"
    r = mocapterm("compress", "a.bvh", "./a.bvh", src / "a.bvh", src, "-o", out,
                  "--codec", "lossless", cwd=src)
    assert r.returncode == 0, r.stderr
    assert "2 done, 0 failed, 0 skipped" in r.stderr
    assert sorted(p.name for p in out.glob("*.mcz")) == ["a.mcz", "b.mcz"]


def test_three_files_sharing_an_output_each_name_the_other_two():
    from mocapterm.services.files import split_clashes
    out = Path("out/a.mcz")
    files = [Path("in/a.bvh"), Path("in/a.acl.sjson"), Path("in/a.ase"), Path("in/b.bvh")]
    targets, clashes = split_clashes({f: out if f.name.startswith("a") else Path("out/b.mcz")
                                      for f in files})
    assert list(targets) == files and list(clashes) == files[:3]
    assert clashes[files[1]] == ("in/a.acl.sjson, in/a.bvh and in/a.ase would all be written to "
                                 "out/a.mcz; rename all but one or move them to other folders")


def test_a_skeleton_named_with_its_take_is_left_out_not_a_clash():
    from mocapterm.services.files import split_clashes
    asf, amc, bvh = Path("in/walk.asf"), Path("in/walk.amc"), Path("in/walk.bvh")
    out = Path("out/walk.mcz")
    assert split_clashes({asf: out, amc: out}) == ({amc: out}, {})
    targets, clashes = split_clashes({asf: out, amc: out, bvh: out})     # the take still clashes
    assert list(targets) == [amc, bvh] and list(clashes) == [amc, bvh]
    assert split_clashes({asf: out}) == ({asf: out}, {})                # alone it is a clip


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
