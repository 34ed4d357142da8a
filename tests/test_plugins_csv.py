"""The third-party CSV plugin (plugins/mocapterm-csv), installed the way a user installs it:
pip into a folder of its own, seen by `mocapterm plugins`, converting corpus BVH files to
CSV and back, then uninstalled, leaving the test environment as it was."""

from __future__ import annotations

import json
import shutil
import sys
from importlib import metadata

import numpy as np
import pytest

from mocapterm import Markers, io
from mocapterm.plugins import reload_plugins
from mocapterm.testing import format_checks, run_format_check

from .conftest import corpus_files
from .plugin_support import (ROOT, installed_site_fixture, pip_install_target, plugin_entry,
                             run_cli, run_plugin_tests)

PLUGIN = ROOT / "plugins" / "mocapterm-csv"


def distributions() -> set[str]:
    return {d.metadata["Name"] for d in metadata.distributions()}


def csv_entry(report: dict):
    return plugin_entry(report, "csv")


csv_site = installed_site_fixture(PLUGIN)


@pytest.mark.slow
def test_install_see_convert_and_back_then_uninstall(tmp_path, corpus):
    before = distributions()
    assert "mocapterm-csv" not in before, "uninstall mocapterm-csv from the test environment first"
    assert csv_entry(json.loads(run_cli("plugins", "--json").stdout)) is None
    site = tmp_path / "site"
    pip_install_target(site, PLUGIN)

    report = json.loads(run_cli("plugins", "--json", pythonpath=[site]).stdout)
    entry = csv_entry(report)
    assert entry == {"name": "csv", "builtin": False, "distribution": "mocapterm-csv", "version": "0.1.0",
                     "hooks": ["register_formats"],
                     "registers": {"formats": ["csv"], "codecs": [], "synthesizers": [],
                                   "renderers": [], "commands": []}}
    assert report["failures"] == [] and report["clashes"] == {}

    src = corpus / "bvh" / "131_01.bvh"
    out, back = tmp_path / "131_01.csv", tmp_path / "back.csv"
    for args in (("convert", src, out), ("validate", out), ("convert", out, back)):
        done = run_cli(*args, pythonpath=[site])
        assert done.returncode == 0, done.stderr
    info = json.loads(run_cli("info", "--json", out, pythonpath=[site]).stdout)[0]
    motion = io.load(src)
    assert (info["format"], info["kind"], info["frames"], info["fps"]) == ("csv", "markers", motion.n_frames, 120)
    joints = Markers.from_motion(motion)
    assert info["marker_names"] == joints.names
    for path in (out, back):      # read with numpy, not with the plugin: an independent check
        values = np.loadtxt(path, delimiter=",", skiprows=1)
        np.testing.assert_allclose(values[:, 0], motion.times, atol=1e-9)
        np.testing.assert_allclose(values[:, 1:].reshape(joints.positions.shape), joints.positions, atol=1e-6)

    shutil.rmtree(site)           # uninstalled
    assert csv_entry(json.loads(run_cli("plugins", "--json", pythonpath=[site]).stdout)) is None
    gone = run_cli("info", "--json", out, pythonpath=[site])
    assert gone.returncode == 1 and "no format plugin recognises this file" in json.loads(gone.stdout)[0]["error"]
    assert distributions() == before


@pytest.mark.slow
def test_the_kit_passes_on_csv_files_of_the_corpus(csv_site, corpus, tmp_path):
    sources = ["rest.bvh", "walk-cycle.bvh", "Brekel_03_11_2016_15_47_42_body1.bvh", "samba_dancing.bvh"]
    sys.path.insert(0, str(csv_site))
    try:
        reload_plugins()
        samples = []
        for name in sources:
            samples.append(tmp_path / f"{name[:-4]}.csv")
            io.save_as(io.load(corpus / "bvh" / name), samples[-1])
        others = [p for d in ("bvh", "trc", "c3d", "ase", "asfamc", "acl") for p in corpus_files(d)]
        for check in format_checks("csv"):
            run_format_check(check, "csv", samples, tmp_path / check, foreign=others)
    finally:
        sys.path.remove(str(csv_site))
        for m in [m for m in sys.modules if m.startswith("mocapterm_csv")]:
            del sys.modules[m]
        reload_plugins()
    assert "csv" not in io.formats()


@pytest.mark.slow
def test_the_plugins_own_tests_pass_when_installed(csv_site):
    done = run_plugin_tests(csv_site, PLUGIN)
    assert done.returncode == 0, done.stdout[-3000:]
    assert " passed" in done.stdout and "failed" not in done.stdout
