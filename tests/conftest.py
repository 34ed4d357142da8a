"""Shared fixtures: where the real corpus and the samples are.

Tests that read the corpus (../shared/corpus beside the checkout, or MOCAPTERM_CORPUS) say
so: by taking the ``corpus`` fixture, or with ``@pytest.mark.corpus`` when they reach it
another way (``CORPUS``, ``corpus_files``). Without the corpus, a clone alone still gets a
green run: those tests are skipped with one reason. CI sets MOCAPTERM_REQUIRE_CORPUS=1,
which turns each of those skips into a failure, so CI never silently skips them.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SAMPLE_DATA = ROOT / "sample_data"
# CI has ../shared beside the checkout; MOCAPTERM_CORPUS points elsewhere if needed.
CORPUS = Path(os.environ.get("MOCAPTERM_CORPUS", ROOT.parent / "shared" / "corpus"))
REQUIRE_ENV = "MOCAPTERM_REQUIRE_CORPUS"


def corpus_files(subdir: str, *patterns: str) -> list[Path]:
    """Corpus files of one folder (sorted); empty when the corpus is not there (the tests
    that use them carry the ``corpus`` mark, which skips them then). With the corpus there,
    patterns that match nothing are a mistake in the test (a renamed file, a typo), raised
    here rather than left to give zero test cases that pass."""
    if not CORPUS.is_dir():
        return []
    folder = CORPUS / subdir
    out = set()
    for pat in patterns or ("*",):
        out.update(p for p in folder.glob(pat) if p.is_file())
    if not out:
        raise LookupError(f"no corpus files match {', '.join(patterns or ('*',))} in {folder}")
    return sorted(out)


def corpus_required() -> bool:
    return os.environ.get(REQUIRE_ENV) == "1"


def require_corpus() -> None:
    """Skip the calling test when the corpus is absent, or fail it when the environment
    says the corpus is required (MOCAPTERM_REQUIRE_CORPUS=1, as in CI)."""
    if CORPUS.is_dir():
        return
    reason = f"the real-data corpus is absent: expected it at {CORPUS} (set MOCAPTERM_CORPUS)"
    if corpus_required():
        pytest.fail(f"{reason}; {REQUIRE_ENV}=1 requires it", pytrace=False)
    pytest.skip(reason)


def needs_corpus(item: pytest.Item) -> bool:
    return item.get_closest_marker("corpus") is not None or "corpus" in getattr(item, "fixturenames", ())


def pytest_configure(config):
    config.addinivalue_line("markers", "corpus: reads the real-data corpus (skipped when it is "
                                       f"absent, a failure then with {REQUIRE_ENV}=1)")


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    """Before any skip mark is looked at, so that a test parametrized over corpus files,
    which has no cases without the corpus, gets this reason too (or fails under
    MOCAPTERM_REQUIRE_CORPUS=1) instead of pytest's 'got empty parameter set'."""
    if needs_corpus(item):
        require_corpus()


@pytest.fixture(scope="session")
def corpus() -> Path:
    require_corpus()
    return CORPUS


@pytest.fixture(scope="session")
def sample_data() -> Path:
    return SAMPLE_DATA
