"""The third-party codec plugin (plugins/mocapterm-half), installed as a user installs it:
pip into a folder of its own, seen by `mocapterm plugins`, compressing a corpus BVH within
its declared bound and decompressing it, its own tests passing; absent without the folder."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mocapterm import io
from mocapterm.core import units

from .plugin_support import ROOT, installed_site_fixture, plugin_entry, run_cli, run_plugin_tests

PLUGIN = ROOT / "plugins" / "mocapterm-half"


def half_entry(report: dict):
    return plugin_entry(report, "half")


half_site = installed_site_fixture(PLUGIN)


@pytest.mark.slow
def test_installed_it_is_listed_and_compresses_within_its_bound(half_site, corpus, tmp_path):
    assert half_entry(json.loads(run_cli("plugins", "--json").stdout)) is None
    report = json.loads(run_cli("plugins", "--json", pythonpath=[half_site]).stdout)
    assert half_entry(report) == {
        "name": "half", "builtin": False, "distribution": "mocapterm-half", "version": "0.1.0",
        "hooks": ["register_codecs"],
        "registers": {"formats": [], "codecs": ["half"], "synthesizers": [], "renderers": [], "commands": []}}
    assert report["failures"] == []

    src = corpus / "bvh" / "131_01.bvh"
    mcz, back = tmp_path / "131_01.mcz", tmp_path / "back.bvh"
    for args in (("compress", src, "-o", mcz, "--codec", "half", "--max-error", "0.05cm"),
                 ("decompress", mcz, "-o", back)):
        done = run_cli(*args, pythonpath=[half_site])
        assert done.returncode == 0, done.stderr
    a, b = io.load(src), io.load(back)
    # joints move by at most the object-space bound (plus the BVH text's six decimals)
    err_cm = np.linalg.norm(a.world_positions() - b.world_positions(), axis=-1).max() * units.scale(a.skeleton.units, "cm")
    assert 0 < err_cm < 0.05 + 1e-3


@pytest.mark.slow
def test_the_plugins_own_tests_pass_when_installed(half_site):
    done = run_plugin_tests(half_site, PLUGIN)
    assert done.returncode == 0, done.stdout[-3000:]
    assert " passed" in done.stdout and "failed" not in done.stdout
