"""A clone alone, without ../shared/corpus: the corpus tests are skipped with one reason
(never failed, never passed with zero cases), and MOCAPTERM_REQUIRE_CORPUS=1 (CI) turns
each of those skips into a failure. Runs tests/conftest.py on a small suite in a fresh
pytest, with the corpus pointed at a folder that does not exist."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent

SUITE = '''
import pytest
from conftest import CORPUS, SAMPLE_DATA, corpus_files


@pytest.mark.corpus
def test_marked():
    assert (CORPUS / "bvh" / "rest.bvh").read_bytes()


@pytest.mark.corpus
@pytest.mark.parametrize("path", corpus_files("bvh", "*.bvh"))
def test_parametrized(path):
    assert path.read_bytes()


@pytest.mark.corpus
def test_loop():
    for path in corpus_files("bvh", "*.bvh"):
        assert path.read_bytes()


def test_fixture(corpus):
    assert (corpus / "bvh").is_dir()


def test_alone():
    assert True
'''


def _outcomes(tmp_path: Path, **env) -> dict[str, tuple[str, str]]:
    """{test name: (passed | skipped | failed, message)} of the small suite."""
    suite = tmp_path / "suite"
    suite.mkdir(exist_ok=True)
    shutil.copy(HERE / "conftest.py", suite / "conftest.py")
    (suite / "test_small.py").write_text(textwrap.dedent(SUITE))
    report = tmp_path / f"report-{len(env)}.xml"
    full_env = {k: v for k, v in os.environ.items() if k != "MOCAPTERM_REQUIRE_CORPUS"}
    full_env.update(MOCAPTERM_CORPUS=str(tmp_path / "no-corpus"), **env)
    subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                    f"--junitxml={report}", str(suite)], cwd=suite, env=full_env,
                   capture_output=True, text=True, timeout=120)
    out = {}
    for case in ET.parse(report).iter("testcase"):
        kind = next((c for c in case if c.tag in ("skipped", "failure", "error")), None)
        outcome = {"skipped": "skipped", "failure": "failed", "error": "failed", None: "passed"}[
            kind.tag if kind is not None else None]
        out[case.get("name").split("[")[0]] = (outcome, kind.get("message", "") if kind is not None else "")
    return out


def test_without_the_corpus_its_tests_are_skipped_with_one_reason(tmp_path):
    got = _outcomes(tmp_path)
    assert got["test_alone"][0] == "passed"
    corpus_tests = {k: v for k, v in got.items() if k != "test_alone"}
    assert set(corpus_tests) == {"test_marked", "test_parametrized", "test_loop", "test_fixture"}
    assert {outcome for outcome, _ in corpus_tests.values()} == {"skipped"}, got
    reasons = {message for _, message in corpus_tests.values()}
    assert len(reasons) == 1 and "the real-data corpus is absent" in reasons.pop(), got


def test_when_the_corpus_is_required_its_absence_fails_them(tmp_path):
    got = _outcomes(tmp_path, MOCAPTERM_REQUIRE_CORPUS="1")
    assert got["test_alone"][0] == "passed"
    assert {k: v[0] for k, v in got.items() if k != "test_alone"} == {
        "test_marked": "failed", "test_parametrized": "failed", "test_loop": "failed",
        "test_fixture": "failed"}, got
    assert all("MOCAPTERM_REQUIRE_CORPUS=1" in message for k, (_, message) in got.items()
               if k != "test_alone"), got


@pytest.mark.corpus
def test_a_pattern_that_matches_nothing_is_a_mistake_in_the_test():
    from .conftest import corpus_files
    with pytest.raises(LookupError, match="no corpus files match nothing-\\*.bvh"):
        corpus_files("bvh", "nothing-*.bvh")
