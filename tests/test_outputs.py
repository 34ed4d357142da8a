"""Outputs: never over an input, through a link to its target, never over a device or a
FIFO, one rule for folders, `-` for standard output, nothing left by SIGTERM or SIGKILL.

Every command that writes is run here on the sample clips (no corpus needed)."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from mocapterm import io
from mocapterm.cli import cli
from mocapterm.errors import UsageError

from .conftest import SAMPLE_DATA

WALK = SAMPLE_DATA / "xia_angry_walk.bvh"
DANCE = SAMPLE_DATA / "cmu_05_20_modern_dance.bvh"


def outputs():
    """mocapterm.outputs, imported by the tests that call it (the others run on any version)."""
    from mocapterm import outputs as module
    return module


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def mocapterm(*args, **kwargs):
    """A real process: real standard output (bytes), real signals."""
    return subprocess.run([sys.executable, "-m", "mocapterm", *map(str, args)],
                          capture_output=True, timeout=120, **kwargs)


def one_error(res, *needles):
    """The command failed with one `error:` line holding every needle."""
    out = res.output if hasattr(res, "output") else res.stderr.decode()
    assert res.exit_code if hasattr(res, "exit_code") else res.returncode, out
    lines = out.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), out
    assert "Traceback" not in out and "internal error" not in out, out
    for needle in needles:
        assert needle in lines[0], out
    return lines[0]


def fingerprint(path: Path):
    st = os.stat(path)
    return path.read_bytes(), st.st_mtime_ns, st.st_ino


def hidden(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


@pytest.fixture
def walk(tmp_path) -> Path:
    p = tmp_path / "walk.bvh"
    shutil.copyfile(WALK, p)
    return p


@pytest.fixture
def mcz(tmp_path, walk) -> Path:
    p = tmp_path / "walk.mcz"
    assert run("compress", walk, "-o", p).exit_code == 0
    return p


@pytest.fixture
def plan(tmp_path, walk) -> Path:
    p = tmp_path / "piece.toml"
    p.write_text(f'[options]\nmin_segment = "0.3s"\n[[clip]]\npath = "{walk.name}"\n'
                 f'[[clip]]\npath = "{DANCE}"\n')
    return p


# --- the same file as an input -----------------------------------------------------------------

def test_convert_refuses_to_write_over_its_source(walk, tmp_path):
    before = fingerprint(walk)
    one_error(run("convert", walk, walk), "walk.bvh is the same file as the input")
    (tmp_path / "hard.bvh").hardlink_to(walk)
    (tmp_path / "soft.bvh").symlink_to(walk)
    for other in ("hard.bvh", "soft.bvh"):           # device and inode, not names
        one_error(run("convert", walk, tmp_path / other), "same file as the input")
        one_error(run("convert", tmp_path / other, walk), "same file as the input")
    (tmp_path / "sub").mkdir()
    one_error(run("convert", walk, tmp_path / "sub" / ".." / "walk.bvh"), "same file")
    assert fingerprint(walk) == before


def test_every_command_refuses_an_input_as_its_output(tmp_path, walk, mcz, plan):
    graph = tmp_path / "g.json"
    shutil.copyfile(DANCE, tmp_path / "dance.bvh")
    inputs = {walk: fingerprint(walk), mcz: fingerprint(mcz), plan: fingerprint(plan)}
    cases = [
        (["decompress", mcz, "-o", mcz], "walk.mcz"),
        (["preview", walk, "--png", walk], "walk.bvh"),
        (["preview", walk, "--gif", walk], "walk.bvh"),
        (["transition", walk, DANCE, "-o", walk], "walk.bvh"),
        (["transition", DANCE, walk, "-o", tmp_path / "x.bvh", "--report", walk], "walk.bvh"),
        (["transition", DANCE, walk, "-o", tmp_path / "x.bvh", "--preview", walk], "walk.bvh"),
        (["choreo", plan, "-o", plan], "piece.toml"),
        (["choreo", plan, "-o", walk], "walk.bvh"),            # a clip the plan names
        (["graph", "build", walk, tmp_path / "dance.bvh", "-o", walk], "walk.bvh"),
    ]
    for args, name in cases:
        one_error(run(*args), f"{name} is the same file as the input")
    assert run("graph", "build", walk, tmp_path / "dance.bvh", "-o", graph, "--threshold", "1000").exit_code == 0
    inputs[graph] = fingerprint(graph)
    one_error(run("graph", "walk", graph, "-o", graph), "g.json is the same file as the input")
    one_error(run("graph", "walk", graph, "-o", walk), "walk.bvh is the same file as the input")
    for path, before in inputs.items():
        assert fingerprint(path) == before, path


def test_two_outputs_of_one_command_are_refused(tmp_path, walk):
    out = tmp_path / "x.bvh"
    one_error(run("transition", walk, DANCE, "-o", out, "--report", out), "named for two outputs")
    one_error(run("preview", walk, "--png", tmp_path / "p.png", "--gif", tmp_path / "p.png"),
              "named for two outputs")
    assert not out.exists()


def test_the_api_refuses_an_input_too(walk):
    with pytest.raises(UsageError, match="same file as the input"):
        io.save(io.load(walk), walk, inputs=[walk])
    with pytest.raises(UsageError, match="same file as the input"):
        with io.atomic_output(walk, [walk]):
            pass


# --- links, devices, FIFOs, sockets --------------------------------------------------------------

def test_a_symlink_output_is_written_through_to_its_target(tmp_path, walk):
    real = tmp_path / "data" / "take.trc"
    real.parent.mkdir()
    real.write_text("old")
    link = tmp_path / "take.trc"
    link.symlink_to(real)
    res = run("convert", walk, link)
    assert res.exit_code == 0, res.output
    assert link.is_symlink() and os.readlink(link) == str(real)      # the link kept
    assert io.load(link).n_frames == io.load(walk).n_frames            # its target updated
    assert hidden(tmp_path) == [] and hidden(real.parent) == []


def test_a_dangling_symlink_output_creates_its_target(tmp_path, walk):
    link = tmp_path / "out.bvh"
    link.symlink_to(tmp_path / "made.bvh")
    assert run("convert", walk, link).exit_code == 0
    assert link.is_symlink() and (tmp_path / "made.bvh").is_file()


def test_a_symlink_loop_is_one_line(tmp_path, walk):
    (tmp_path / "a.bvh").symlink_to(tmp_path / "b.bvh")
    (tmp_path / "b.bvh").symlink_to(tmp_path / "a.bvh")
    one_error(run("convert", walk, tmp_path / "a.bvh"), "a.bvh")


def test_a_fifo_is_never_replaced(tmp_path, walk, mcz):
    fifo = tmp_path / "out.bvh"
    os.mkfifo(fifo)
    for args in (["convert", walk, fifo], ["decompress", mcz, "-o", fifo],
                 ["transition", walk, DANCE, "-o", fifo], ["preview", walk, "--png", fifo]):
        one_error(run(*args), "out.bvh is a FIFO (named pipe)", "never written over")
        assert fifo.is_fifo()
    with pytest.raises(UsageError, match="FIFO"):            # a plugin's writer, through io
        with io.atomic_output(fifo):
            pass


def test_a_device_is_never_replaced():
    if not os.path.exists(os.devnull):
        pytest.skip("no null device here")
    one_error(run("convert", WALK, os.devnull), f"{os.devnull} is a character device")
    assert not Path(os.devnull).is_file()


def test_a_socket_is_never_replaced(walk):
    folder = Path(tempfile.mkdtemp(prefix="mt-"))       # a socket's path must be short
    try:
        path = folder / "s.bvh"
        with socket.socket(socket.AF_UNIX) as s:
            s.bind(str(path))
            one_error(run("convert", walk, path), "s.bvh is a socket")
    finally:
        shutil.rmtree(folder)


def test_a_folder_is_never_written_over(tmp_path, walk):
    (tmp_path / "d.bvh").mkdir()
    (tmp_path / "link.bvh").symlink_to(tmp_path / "d.bvh")
    for target in ("d.bvh", "link.bvh"):      # click refuses the first; the link gets past it
        with pytest.raises(UsageError, match=f"{target} is a folder, not a file"):
            outputs().check_output(tmp_path / target)


# --- folders ----------------------------------------------------------------------------------

def test_one_file_needs_its_folder(tmp_path, walk, mcz, plan):
    missing = tmp_path / "nope" / "sub" / "x.bvh"
    for args in (["convert", walk, missing], ["decompress", mcz, "-o", missing],
                 ["preview", walk, "--png", missing.with_suffix(".png")],
                 ["transition", walk, DANCE, "-o", missing], ["choreo", plan, "-o", missing],
                 ["graph", "build", walk, DANCE, "-o", missing.with_suffix(".json")]):
        one_error(run(*args), "the folder", "nope/sub does not exist")
    assert not (tmp_path / "nope").exists()


def test_a_parent_that_is_a_file_is_named(tmp_path, walk, mcz):
    for args in (["convert", walk, walk / "x.bvh"], ["decompress", mcz, "-o", walk / "x.bvh"],
                 ["preview", walk, "--png", walk / "deeper" / "x.png"],
                 ["transition", walk, DANCE, "-o", walk / "x.bvh"]):
        line = one_error(run(*args), f"{walk} is a file, not a folder")
        assert "FileExistsError" not in line and "does not exist" not in line


def test_a_batch_folder_is_created_with_its_parents(tmp_path):
    made = outputs().prepare_batch_folder(tmp_path / "packed" / "a" / "b")
    assert made.is_dir()
    assert outputs().prepare_batch_folder(made) == made                  # an existing one is fine
    (tmp_path / "file").write_text("x")
    for bad in (tmp_path / "file", tmp_path / "file" / "sub" / "deeper"):
        with pytest.raises(UsageError, match=f"^{tmp_path / 'file'} is a file, not a folder$"):
            outputs().prepare_batch_folder(bad)


def test_check_outputs_keeps_the_order_and_the_absent_ones(tmp_path):
    a, b = tmp_path / "a.bvh", tmp_path / "b.json"
    assert outputs().check_outputs([a, None, b]) == [a, None, b]
    assert outputs().check_output("-") == Path("-")


# --- standard output ---------------------------------------------------------------------------

@pytest.mark.parametrize("to, suffix", [("bvh", ".bvh"), ("trc", ".trc"), ("acl-sjson", ".acl.sjson")])
def test_dash_writes_standard_output(tmp_path, to, suffix):
    proc = mocapterm("convert", WALK, "-", "--to", to)
    assert proc.returncode == 0, proc.stderr
    got = tmp_path / f"got{suffix}"
    got.write_bytes(proc.stdout)
    assert io.load(got).n_frames == io.load(WALK).n_frames
    assert hidden(tmp_path) == []


def test_dash_for_decompress_and_preview(tmp_path, mcz):
    proc = mocapterm("decompress", mcz, "-o", "-", "--to", "bvh", "--frames", "0:10")
    assert proc.returncode == 0 and proc.stdout.startswith(b"HIERARCHY"), proc.stderr
    proc = mocapterm("preview", WALK, "--png", "-", "--renderer", "soft", "--size", "64x48")
    assert proc.returncode == 0 and proc.stdout.startswith(b"\x89PNG"), proc.stderr


def test_dash_needs_a_format_and_no_json(walk):
    one_error(run("convert", walk, "-"), "standard output", "--to")
    one_error(run("convert", walk, "-", "--to", "bvh", "--json"), "--json")


# --- interruption and stale temporaries ----------------------------------------------------------

KILLER = """
import os, signal, sys, time
from mocapterm import io
from mocapterm.cli import main
bvh = io.format_named("bvh")
write = type(bvh).write

def interrupted(self, data, path, **options):
    write(self, data, path, **options)           # the temporary is whole on disk...
    os.kill(os.getpid(), getattr(signal, sys.argv[1]))
    time.sleep(30)                               # ...when the signal comes

type(bvh).write = interrupted
main(["convert", sys.argv[2], sys.argv[3]])
"""


@pytest.mark.parametrize("signame, status, word", [("SIGTERM", 143, "terminated"),
                                                   ("SIGINT", 130, "interrupted")])
def test_a_signal_during_a_write_leaves_nothing(tmp_path, signame, status, word):
    out = tmp_path / "out" / "x.bvh"
    out.parent.mkdir()
    proc = subprocess.run([sys.executable, "-c", KILLER, signame, str(WALK), str(out)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == status, proc.stderr
    assert proc.stderr.strip() == f"error: {word}"
    assert list(out.parent.iterdir()) == []


def test_finding_stale_temporaries_costs_one_look_whatever_the_folder_holds(tmp_path, monkeypatch):
    """A batch writes thousands of files into one folder: no write lists that folder."""
    for i in range(200):
        (tmp_path / f"f{i}.mcz").write_bytes(b"")
    looked = []
    real_scandir = os.scandir
    def scandir(p="."):
        looked.append(p if isinstance(p, int) else Path(p))   # shutil.rmtree passes descriptors
        return real_scandir(p)
    monkeypatch.setattr(os, "scandir", scandir)
    for i in range(20):
        with outputs().atomic_write(tmp_path / f"out{i}.bvh") as tmp:
            tmp.write_text("x")
    assert tmp_path not in looked


def test_temporaries_are_named_for_their_target(tmp_path):
    target = tmp_path / "x.bvh"
    with outputs().atomic_write(target) as tmp:
        folder = tmp.parent
        assert tmp.name == "x.bvh" and folder.parent == tmp_path / ".x.bvh.mocapterm-tmp"
        assert folder.name.startswith(f"{os.getpid()}-")
        tmp.write_text("x")
    assert target.read_text() == "x" and hidden(tmp_path) == []


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_stale_temporaries_of_a_target_are_cleaned_on_its_next_write(tmp_path, walk):
    target = tmp_path / "x.bvh"
    root = outputs().temp_folder(target)
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        dead = root / f"{_dead_pid()}-0a1b2c3d"           # a SIGKILLed writer's
        old = root / f"{sleeper.pid}-00000000"          # a reused pid, hours old
        live = root / f"{sleeper.pid}-11111111"         # a write in progress
        other = outputs().temp_folder(tmp_path / "y.bvh") / f"{_dead_pid()}-22222222"
        for folder in (dead, old, live, other):
            folder.mkdir(parents=True)
            (folder / "x.bvh").write_bytes(b"\0" * 1000)
        hours_ago = time.time() - outputs().STALE_AFTER_S - 60
        os.utime(old, (hours_ago, hours_ago))
        res = run("convert", walk, target)
        assert res.exit_code == 0, res.output
        assert sorted(p.name for p in root.iterdir()) == [live.name]
        assert other.is_dir()                           # another target's: its own write cleans it
        assert outputs().remove_stale_temporaries(tmp_path / "y.bvh") == [other]
        assert hidden(tmp_path) == [root.name]          # the empty folder of y's removed
    finally:
        sleeper.kill()
        sleeper.wait()


def test_a_killed_write_is_cleaned_by_the_next_one(tmp_path):
    """SIGKILL cannot be caught: the hidden temporary stays until the same target is written."""
    out = tmp_path / "x.bvh"
    script = KILLER.replace('getattr(signal, sys.argv[1])', 'signal.SIGKILL')
    proc = subprocess.run([sys.executable, "-c", script, "SIGKILL", str(WALK), str(out)],
                          capture_output=True, timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert hidden(tmp_path) == [".x.bvh.mocapterm-tmp"]
    assert run("convert", WALK, out).exit_code == 0
    assert hidden(tmp_path) == [] and out.is_file()


def test_tui_exports_follow_the_same_rules(tmp_path):
    from mocapterm.tui.export import export_report
    writers = {".json": lambda rows: "[]\n"}
    report = tmp_path / "report.json"
    report.write_text("{}")                                    # say, an input of the report
    with pytest.raises(UsageError, match="same file as the input"):
        export_report([], report, writers, inputs=[report])
    os.mkfifo(tmp_path / "pipe.json")
    with pytest.raises(UsageError, match="FIFO"):
        export_report([], tmp_path / "pipe.json", writers)
    with pytest.raises(UsageError, match="does not exist"):
        export_report([], tmp_path / "missing" / "r.json", writers)
    assert export_report([], tmp_path / "r.json", writers).read_text() == "[]\n"
