"""The third-party renderer plugin (plugins/mocapterm-wire), installed as a user installs
it: pip into a folder of its own, seen by `mocapterm plugins`, drawing a corpus BVH with
`mocapterm preview --renderer wire --png`, its own tests passing; absent without the folder."""

from __future__ import annotations

import json

import numpy as np
import pytest

from .plugin_support import ROOT, installed_site_fixture, plugin_entry, run_cli, run_plugin_tests

PLUGIN = ROOT / "plugins" / "mocapterm-wire"


def wire_entry(report: dict):
    return plugin_entry(report, "wire")


wire_site = installed_site_fixture(PLUGIN)


@pytest.mark.slow
def test_installed_it_is_listed_and_previews_a_corpus_file(wire_site, corpus, tmp_path):
    assert wire_entry(json.loads(run_cli("plugins", "--json").stdout)) is None
    report = json.loads(run_cli("plugins", "--json", pythonpath=[wire_site]).stdout)
    assert wire_entry(report) == {
        "name": "wire", "builtin": False, "distribution": "mocapterm-wire", "version": "0.1.0",
        "hooks": ["register_renderers"],
        "registers": {"formats": [], "codecs": [], "synthesizers": [], "renderers": ["wire"], "commands": []}}
    assert report["failures"] == []

    png = tmp_path / "131_01.png"
    done = run_cli("preview", corpus / "bvh" / "131_01.bvh", "--renderer", "wire", "--png", png,
                   "--size", "200x150", "--json", pythonpath=[wire_site])
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["renderer"] == "wire"
    from PIL import Image
    image = np.asarray(Image.open(png).convert("RGB"))
    assert image.shape == (150, 200, 3) and len(np.unique(image.reshape(-1, 3), axis=0)) > 3

    auto = run_cli("preview", corpus / "bvh" / "131_01.bvh", "--png", tmp_path / "auto.png",
                   "--json", pythonpath=[wire_site])
    assert json.loads(auto.stdout)["renderer"] != "wire"        # only when asked for by name


def test_without_it_asking_for_it_is_a_one_line_error(tmp_path, corpus):
    done = run_cli("preview", corpus / "bvh" / "131_01.bvh", "--renderer", "wire", "--png", tmp_path / "x.png")
    assert done.returncode == 1 and "wire" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.slow
def test_the_plugins_own_tests_pass_when_installed(wire_site):
    done = run_plugin_tests(wire_site, PLUGIN)
    assert done.returncode == 0, done.stdout[-3000:]
    assert " passed" in done.stdout and "failed" not in done.stdout
