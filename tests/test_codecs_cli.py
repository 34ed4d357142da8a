"""compress / decompress / report on the command line: outputs, formats, one-line errors."""

from __future__ import annotations

import csv
import io
import json

from click.testing import CliRunner

import mocapterm
from mocapterm.cli import cli
from mocapterm.codecs import metrics


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_compress_decompress_to_bvh_and_acl(corpus, tmp_path):
    src = corpus / "acl" / "102_09.acl.sjson"
    r = run("compress", src, "-o", tmp_path / "c.mcz", "--max-error", "0.1mm", "--json")
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)                  # one file: one object
    assert out["codec"] == "vbr" and out["ratio_acl"] > 5
    r = run("decompress", tmp_path / "c.mcz", "-o", tmp_path / "back.acl.sjson")
    assert r.exit_code == 0, r.output
    back, orig = mocapterm.load(tmp_path / "back.acl.sjson"), mocapterm.load(src)
    assert metrics.object_space_error(orig, back).max() <= 0.01
    r = run("decompress", tmp_path / "c.mcz", "-o", tmp_path / "part.bvh", "--frames", "2:5")
    assert r.exit_code == 0 and mocapterm.load(tmp_path / "part.bvh").n_frames == 3


def test_compress_a_directory(corpus, tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    for name in ("81_16.acl.sjson", "90_10.acl.sjson"):
        (src / name).write_bytes((corpus / "acl" / name).read_bytes())
    out = tmp_path / "out"
    out.mkdir()
    r = run("compress", src, "-o", out, "--codec", "lossless")
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in out.iterdir()) == [".mocapterm", "81_16.mcz", "90_10.mcz"]   # .mocapterm: the ledger


def test_compress_keeps_the_folders_and_never_writes_two_files_to_one(corpus, tmp_path):
    src, out = tmp_path / "in", tmp_path / "out"
    for folder in ("a", "b"):
        (src / folder).mkdir(parents=True)
        (src / folder / "x.acl.sjson").write_bytes((corpus / "acl" / "81_16.acl.sjson").read_bytes())
    out.mkdir()
    r = run("compress", src, "-o", out, "--codec", "lossless")
    assert r.exit_code == 0, r.output
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*.mcz")) == ["a/x.mcz", "b/x.mcz"]
    (src / "a" / "x.bvh").write_bytes((corpus / "bvh" / "rest.bvh").read_bytes())
    again = tmp_path / "again"
    r = run("compress", src, "-o", again, "--codec", "lossless")
    assert r.exit_code == 1, r.output               # the two a/x files fail, b/x goes on
    errors = [line for line in r.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 2 and all("would both be written to" in line for line in errors), r.stderr
    assert sorted(p.relative_to(again).as_posix() for p in again.rglob("*.mcz")) == ["b/x.mcz"]


def test_walking_a_directory_leaves_marker_files_out(corpus, tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    (src / "81_16.acl.sjson").write_bytes((corpus / "acl" / "81_16.acl.sjson").read_bytes())
    (src / "Knee.trc").write_bytes((corpus / "trc" / "Knee.trc").read_bytes())
    out = tmp_path / "out"
    out.mkdir()
    r = run("compress", src, "-o", out, "--codec", "lossless")
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in out.iterdir()) == [".mocapterm", "81_16.mcz"]
    r = run("report", src, "--codec", "lossless", "--json")
    assert r.exit_code == 0, r.output
    assert [row["path"] for row in json.loads(r.stdout)] == [str(src / "81_16.acl.sjson"), "TOTAL"]


def test_compressing_a_marker_file_is_one_error_line(corpus, tmp_path):
    r = run("compress", corpus / "trc" / "Knee.trc", "-o", tmp_path / "k.mcz")
    assert r.exit_code == 1 and not (tmp_path / "k.mcz").exists()
    assert r.output == f"error: {corpus / 'trc' / 'Knee.trc'}: holds markers, not a skeleton; codecs compress skeleton motion\n"


def test_report_formats_and_totals(corpus, tmp_path):
    args = ["report", corpus / "acl" / "81_16.acl.sjson", corpus / "acl" / "90_10.acl.sjson",
            "--codec", "lossless", "--codec", "vbr", "--jobs", "2"]
    rows = json.loads(run(*args, "--json").stdout)
    assert [r["path"] for r in rows][-2:] == ["TOTAL", "TOTAL"]
    vbr_total = [r for r in rows if r["path"] == "TOTAL" and r["codec"] == "vbr"][0]
    assert vbr_total["raw_acl_bytes"] == 44 * 3 * 40 and vbr_total["max_error_cm"] <= 0.01
    parsed = list(csv.DictReader(io.StringIO(run(*args, "--csv").stdout)))
    assert len(parsed) == 6 and "bits_per_joint_sample" in parsed[0]
    md = run(*args, "--markdown").stdout
    assert md.startswith("| path | codec |") and md.count("\n") == 8


def test_errors_are_one_line(corpus, tmp_path):
    bad = tmp_path / "bad.mcz"
    bad.write_bytes(b"MCZ\x00" + b"\x01" * 40)
    for args in (["decompress", bad, "-o", tmp_path / "x.bvh"],
                 ["compress", corpus / "acl" / "81_16.acl.sjson", "-o", tmp_path / "y.mcz", "--max-error", "fast"],
                 ["compress", corpus / "acl" / "81_16.acl.sjson", "-o", tmp_path / "z.mcz", "--codec", "zip"]):
        r = run(*args)
        assert r.exit_code == 1, r.output
        assert "Traceback" not in r.output and len(r.output.strip().splitlines()) == 1, r.output
        assert r.output.startswith("error: ")
    assert not (tmp_path / "x.bvh").exists() and not (tmp_path / "y.mcz").exists()


def test_a_parameter_no_codec_takes_is_refused(corpus, tmp_path):
    src = corpus / "acl" / "81_16.acl.sjson"
    r = run("compress", src, "-o", tmp_path / "x.mcz", "--param", "max_eror=0.1")
    assert r.exit_code == 1 and not (tmp_path / "x.mcz").exists()
    assert r.output == "error: --param max_eror=0.1: no codec of vbr takes max_eror\n"
    r = run("report", src, "--codec", "lossless", "--codec", "vbr", "--param", "chunk_frames=32")
    assert r.exit_code == 0, r.output   # a key some codec takes goes to those that take it


def test_decompress_refuses_negative_frames(corpus, tmp_path):
    assert run("compress", corpus / "acl" / "90_10.acl.sjson", "-o", tmp_path / "c.mcz").exit_code == 0
    r = run("decompress", tmp_path / "c.mcz", "-o", tmp_path / "x.bvh", "--frames", "-5:2")
    assert r.exit_code == 1 and r.output == "error: --frames expects START:STOP of frames from 0, got '-5:2'\n"
    assert not (tmp_path / "x.bvh").exists()


def test_report_api_cancels(corpus):
    import threading
    from mocapterm.codecs.report import run_report
    cancel = threading.Event()
    seen = []

    def progress(done, total, row):
        seen.append(done)
        cancel.set()
    rows = run_report([corpus / "acl"], ["lossless"], progress=progress, cancel=cancel)
    assert len(rows) == 1 and seen == [1]


def test_report_interrupted_drops_the_queued_work(corpus):
    """Ctrl-C in a report of several workers: the queued (file, codec) tasks are dropped and
    the workers stopped, not run to the end before the command can exit."""
    import multiprocessing
    import pytest
    from mocapterm.codecs import report
    seen = []

    def progress(done, total, row):
        seen.append((done, total))
        raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        report.run_report([corpus / "acl"], ["lossless", "thesis"], progress=progress, jobs=2)
    assert seen[0][0] == 1 and seen[0][1] >= 14
    assert not multiprocessing.active_children()       # every worker stopped


def test_report_table_fits_80_columns(corpus, tmp_path, monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT x {\n")
    r = run("report", "--codec", "lossless", corpus / "acl" / "81_16.acl.sjson", bad)
    assert r.exit_code == 1                              # one file failed
    lines = r.stdout.splitlines()
    assert max(len(line.rstrip()) for line in lines) <= 80, r.stdout
    assert any(line.endswith("81_16.acl.sjson") for line in lines) and "TOTAL" in lines
    packed = "".join(r.stdout.split())                  # long lines wrap anywhere at 80
    assert "lossless:" in packed and "bad.bvh:3:missing'}'" in packed
    row = next(line for line in lines if line.startswith("lossless "))
    assert row.split()[1] == "2"                         # frames of 81_16, then the ratio


def test_report_reads_an_amc_with_asf_in_its_workers(corpus, tmp_path):
    """--asf reaches measure() in the worker processes, not only this one."""
    amcs = [tmp_path / "02_01.amc", tmp_path / "copy.amc"]
    for amc in amcs:
        amc.write_bytes((corpus / "asfamc" / "02_01.amc").read_bytes())
    alone = run("report", "--codec", "lossless", "--json", "--jobs", "1", amcs[0])
    assert alone.exit_code == 1 and "--asf PATH" in json.loads(alone.stdout)[0]["error"]
    r = run("report", "--codec", "lossless", "--json", "--jobs", "2",
            "--asf", corpus / "asfamc" / "12.asf", *amcs)
    assert r.exit_code == 0, r.output
    rows = json.loads(r.stdout)
    assert [row["frames"] for row in rows] == [343, 343, 686] and not any(row["error"] for row in rows)
