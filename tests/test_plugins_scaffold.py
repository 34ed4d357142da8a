"""`mocapterm plugins new`: the skeleton it writes installs and passes its own tests (the
conformance kit) without edits."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import tomllib

import pytest
from click.testing import CliRunner

from mocapterm.cli import cli

from .plugin_support import pip_install_target, run_cli

HAVE_CODECS = importlib.util.find_spec("mocapterm.codecs") is not None
KINDS = ["format", "synthesizer"] + (["codec"] if HAVE_CODECS else [])


def new(*args):
    return CliRunner().invoke(cli, ["plugins", "new", *map(str, args)])


def test_new_writes_a_plugin_folder(tmp_path):
    result = new("studio-take", "--dir", tmp_path, "--json")
    assert result.exit_code == 0, result.output
    made = json.loads(result.output)
    assert made == {"path": str(tmp_path / "mocapterm-studio-take"), "kind": "format",
                    "distribution": "mocapterm-studio-take", "package": "mocapterm_studio_take",
                    "entry_point": "studio_take", "registers": "studio_take",
                    "files": ["README.md", "pyproject.toml", "src/mocapterm_studio_take/__init__.py",
                              "src/mocapterm_studio_take/fileformat.py", "tests/test_studio_take.py"]}
    root = tmp_path / "mocapterm-studio-take"
    assert sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()) == made["files"]
    project = tomllib.loads((root / "pyproject.toml").read_text())
    assert project["project"]["entry-points"]["mocapterm"] == {"studio_take": "mocapterm_studio_take"}
    assert "{{" not in "".join(p.read_text() for p in root.rglob("*") if p.is_file())
    assert [p.name for p in tmp_path.iterdir()] == ["mocapterm-studio-take"]   # no temporary left


@pytest.mark.parametrize("args, words", [
    (["Bad Name"], "plugin name 'Bad Name'"),
    (["x", "--dir", "/no/such/dir"], "no such directory"),
] + ([] if HAVE_CODECS else [(["c", "--kind", "codec"], "build on mocapterm.codecs")]))
def test_new_refuses_with_one_line(tmp_path, args, words):
    result = run_cli("plugins", "new", *args, cwd=tmp_path)
    assert result.returncode == 1
    assert result.stderr.startswith("error: ") and words in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_new_never_overwrites(tmp_path):
    assert new("dup", "--dir", tmp_path).exit_code == 0
    again = new("dup", "--dir", tmp_path)
    assert again.exit_code == 1 and "already exists" in again.output


@pytest.mark.slow
def test_generated_plugins_install_and_pass_the_kit(tmp_path):
    """The issue's test: generate, pip install, see it, run its tests: no edits."""
    for kind in KINDS:
        made = run_cli("plugins", "new", f"gen-{kind}", "--kind", kind, cwd=tmp_path)
        assert made.returncode == 0, made.stderr
    site = tmp_path / "site"
    pip_install_target(site, *(tmp_path / f"mocapterm-gen-{kind}" for kind in KINDS))
    report = json.loads(run_cli("plugins", "--json", pythonpath=[site]).stdout)
    assert report["failures"] == []
    registers = {p["name"]: p["registers"] for p in report["plugins"] if not p["builtin"]}
    kinds = {"format": "formats", "codec": "codecs", "synthesizer": "synthesizers"}
    assert registers == {f"gen_{k}": {**{r: [] for r in ("formats", "codecs", "synthesizers",
                                                          "renderers", "commands")},
                                      kinds[k]: [f"gen_{k}"]} for k in KINDS}
    env = {**os.environ, "PYTHONPATH": str(site), "PYTHONDONTWRITEBYTECODE": "1"}
    for kind in KINDS:
        done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"],
                              cwd=tmp_path / f"mocapterm-gen-{kind}", env=env, capture_output=True,
                              text=True, timeout=300)
        assert done.returncode == 0, f"{kind}:\n{done.stdout[-3000:]}"
        assert "skipped" not in done.stdout and " passed" in done.stdout
