"""Fake installed plugins for the plugin-system tests: a module and a .dist-info folder
with an entry point of group "mocapterm", in a temporary folder put on sys.path (or on
PYTHONPATH for a subprocess). importlib.metadata finds them as it finds real installs."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from mocapterm.plugins import reload_plugins

ROOT = Path(__file__).resolve().parents[1]


def write_fake_plugin(site: Path, module: str, source: str, *, entry_point: str | None = None,
                      distribution: str | None = None, version: str = "0.1") -> Path:
    """Write module.py and its distribution's metadata under ``site``."""
    site.mkdir(parents=True, exist_ok=True)
    (site / f"{module}.py").write_text(textwrap.dedent(source))
    dist = distribution or f"fake-{module}"
    info = site / f"{dist.replace('-', '_')}-{version}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: {version}\n")
    (info / "entry_points.txt").write_text(f"[mocapterm]\n{entry_point or module} = {module}\n")
    return site


@pytest.fixture
def fake_plugins(tmp_path, monkeypatch):
    """install(module, source, entry_point=, distribution=) -> the Plugins reloaded with it.
    Everything is undone after the test: sys.path, sys.modules, the loaded plugin set."""
    site = tmp_path / "site"
    monkeypatch.syspath_prepend(str(site))
    modules: list[str] = []

    def install(module: str, source: str, **kwargs):
        write_fake_plugin(site, module, source, **kwargs)
        modules.append(module)
        return reload_plugins()

    install.site = site
    yield install
    for m in modules:
        sys.modules.pop(m, None)
    monkeypatch.undo()
    reload_plugins()


def run_cli(*args, pythonpath: list[Path] = (), env: dict | None = None, cwd=None,
            timeout: float = 120) -> subprocess.CompletedProcess:
    """`mocapterm ARGS` in a fresh interpreter with extra folders on PYTHONPATH."""
    full_env = {k: v for k, v in os.environ.items()
                if k not in ("MOCAPTERM_LOAD_PLUGINS", "MOCAPTERM_PREFER", "MOCAPTERM_DEBUG")}
    paths = [str(p) for p in pythonpath] + ([full_env["PYTHONPATH"]] if full_env.get("PYTHONPATH") else [])
    if paths:
        full_env["PYTHONPATH"] = os.pathsep.join(paths)
    full_env.update(env or {})
    return subprocess.run([sys.executable, "-m", "mocapterm", *map(str, args)], env=full_env,
                          cwd=cwd, capture_output=True, text=True, timeout=timeout)


def pip_install_target(target: Path, *projects: Path) -> None:
    """`pip install --no-deps --target` of project folders (their flit build backend writes
    nothing into the folders themselves). No build isolation: flit_core comes from the test
    extra, so the tests need no package index."""
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-input",
                    "--no-build-isolation", "--disable-pip-version-check", "--target", str(target),
                    *map(str, projects)],
                   check=True, capture_output=True, text=True, timeout=300)


def installed_site_fixture(project: Path):
    """A module-scoped fixture: the plugin project pip-installed into a folder of its own."""
    @pytest.fixture(scope="module")
    def site(tmp_path_factory):
        folder = tmp_path_factory.mktemp(f"{project.name}-site")
        pip_install_target(folder, project)
        yield folder
        shutil.rmtree(folder, ignore_errors=True)
    return site


def plugin_entry(report: dict, name: str):
    """The plugin called ``name`` in `mocapterm plugins --json`, or None."""
    return next((p for p in report["plugins"] if p["name"] == name), None)


def run_plugin_tests(site: Path, project: Path) -> subprocess.CompletedProcess:
    """The plugin's own test suite, in a fresh interpreter that sees its install folder."""
    paths = [str(site)] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else [])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(paths), "PYTHONDONTWRITEBYTECODE": "1"}
    env.pop("MOCAPTERM_LOAD_PLUGINS", None)
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           str(project / "tests")], env=env, capture_output=True, text=True, timeout=300)
