"""Paths that reader options and plans name get the checks inputs get: a pipe would block
the reader for ever and a device (the zero device) would be read until memory runs out, so
each is one error line, quickly. Every case runs in a subprocess with a timeout, so a
regression fails instead of hanging the suite."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import textwrap

import pytest

TIMEOUT = 30
ZERO = "/dev/zero"
MEMORY = 4 << 30    # a regression reading the zero device stops here, not at the machine's end
# One BLAS thread: each reserves address space, which on a many-core machine would count
# against the limit before anything is read.
ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


@pytest.fixture
def amc(corpus, tmp_path):
    """02_01.amc alone in a folder (its skeleton is not beside it)."""
    path = tmp_path / "02_01.amc"
    path.write_bytes((corpus / "asfamc" / "02_01.amc").read_bytes())
    return path


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "pipe.asf"
    os.mkfifo(path)
    return path


def mocapterm(*args, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mocapterm", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=TIMEOUT, preexec_fn=_limit_memory,
                          env=ENV)


def assert_one_line_refusal(proc, path, what: str):
    """Exit status 1 and one line saying what the path is (validate lists its files on
    standard output, the others say it on standard error)."""
    output = proc.stdout + proc.stderr
    assert proc.returncode == 1 and "Traceback" not in output, output
    said = [line for line in output.splitlines() if f"{path} is {what}, expected a regular file" in line]
    assert len(said) == 1, output


@pytest.mark.parametrize("special", ["fifo", "zero"])
@pytest.mark.parametrize("flag", ["--asf", "--read-option"])
def test_a_special_file_given_as_asf_is_refused(amc, fifo, special, flag):
    path, what = (fifo, "a pipe") if special == "fifo" else (ZERO, "a device")
    option = [flag, path] if flag == "--asf" else [flag, f"asf={path}"]
    for command in (["info"], ["validate"], ["convert"]):
        extra = [amc.parent / "out.bvh"] if command == ["convert"] else []
        proc = mocapterm(*command, *option, amc, *extra)
        assert_one_line_refusal(proc, path, what)
    assert not (amc.parent / "out.bvh").exists()


def test_a_directory_given_as_asf_is_refused(amc, tmp_path):
    proc = mocapterm("info", "--read-option", f"asf={tmp_path}", amc)
    assert_one_line_refusal(proc, tmp_path, "a directory")


@pytest.mark.parametrize("special", ["fifo", "zero"])
def test_the_library_refuses_a_special_file_as_asf(amc, fifo, special):
    path = fifo if special == "fifo" else ZERO
    code = textwrap.dedent(f"""
        import mocapterm
        from mocapterm.errors import UsageError
        try:
            mocapterm.load({str(amc)!r}, asf={str(path)!r})
        except UsageError as exc:
            print(exc)
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=TIMEOUT,
                          preexec_fn=_limit_memory, env=ENV)
    assert proc.returncode == 0, proc.stderr
    assert "read option asf" in proc.stdout and "expected a regular file" in proc.stdout


def _plan(tmp_path, amc, asf) -> os.PathLike:
    plan = tmp_path / "plan.toml"
    plan.write_text(f'[[clip]]\npath = "{amc.name}"\nread = {{ asf = "{asf}" }}\n'
                    f'[[clip]]\npath = "{amc.name}"\nread = {{ asf = "{asf}" }}\n')
    return plan


@pytest.mark.parametrize("special", ["fifo", "zero"])
def test_a_plan_naming_a_special_file_as_asf_is_refused(amc, fifo, tmp_path, special):
    path, what = (fifo, "a pipe") if special == "fifo" else (ZERO, "a device")
    asf = fifo.name if special == "fifo" else ZERO      # relative to the plan, and absolute
    proc = mocapterm("choreo", _plan(tmp_path, amc, asf), "-o", tmp_path / "out.bvh", cwd=tmp_path)
    assert_one_line_refusal(proc, path, what)
    assert not (tmp_path / "out.bvh").exists()


def test_a_plan_that_is_a_pipe_or_whose_clip_is_one_is_refused(amc, tmp_path):
    pipe_plan = tmp_path / "pipe.toml"
    os.mkfifo(pipe_plan)
    proc = mocapterm("choreo", pipe_plan, "-o", tmp_path / "out.bvh")
    assert proc.returncode == 1 and proc.stderr.count("\n") == 1, proc.stderr
    assert "not a regular file" in proc.stderr and str(pipe_plan) in proc.stderr
    os.mkfifo(tmp_path / "clip.bvh")
    plan = tmp_path / "plan.toml"
    plan.write_text('[[clip]]\npath = "clip.bvh"\n[[clip]]\npath = "clip.bvh"\n')
    proc = mocapterm("choreo", plan, "-o", tmp_path / "out.bvh")
    assert proc.returncode == 1 and proc.stderr.count("\n") == 1, proc.stderr
    assert "not a regular file" in proc.stderr and "clip.bvh" in proc.stderr
