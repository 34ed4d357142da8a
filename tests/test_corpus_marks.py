"""Every test that reaches the corpus says so, so a clone without it skips the test rather
than failing it: a test function that uses ``CORPUS`` or ``corpus_files`` (itself, through
its parametrize arguments, a module-level name built from them, or a module-level helper
that uses one) takes the ``corpus`` fixture or carries ``@pytest.mark.corpus``. A static
check of the test sources, so it holds with the corpus present too."""

from __future__ import annotations

import ast
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOTS = {"CORPUS", "corpus_files", "require_corpus"}


def _names(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def _imported_corpus_names(tree: ast.Module, seen: frozenset[str]) -> set[str]:
    """Names imported from a sibling test module (``from .support import load``, at the top
    or inside a test) that reach the corpus there."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module \
                and node.module not in seen and (HERE / f"{node.module}.py").is_file():
            theirs = _corpus_names(ast.parse((HERE / f"{node.module}.py").read_text()),
                                   seen | {node.module})
            out |= {a.asname or a.name for a in node.names if a.name in theirs}
    return out


def _corpus_names(tree: ast.Module, seen: frozenset[str] = frozenset()) -> set[str]:
    """Module-level names whose value or body reaches the corpus (to a fixed point: a
    helper calling a helper that reads CORPUS counts, here or in a sibling module)."""
    found = set(ROOTS) | _imported_corpus_names(tree, seen)
    changed = True
    while changed:
        changed = False
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name.startswith("test_"):
                continue
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                targets, used = {node.name}, _names(node)
                if any(_is_fixture(d) for d in node.decorator_list) and _takes_corpus(node):
                    continue     # the tests that use it get the corpus fixture through it
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = {t.id for t in getattr(node, "targets", [getattr(node, "target", None)])
                           if isinstance(t, ast.Name)}
                used = _names(node.value) if node.value is not None else set()
            else:
                continue
            if used & found and not targets <= found:
                found |= targets
                changed = True
    return found


def _takes_corpus(fn: ast.FunctionDef) -> bool:
    return "corpus" in {a.arg for a in fn.args.args}


def _is_fixture(decorator: ast.AST) -> bool:
    text = ast.unparse(decorator)
    return text.startswith("pytest.fixture") or text.endswith("_fixture")


def _declares_corpus(fn: ast.FunctionDef, tree: ast.Module, fixtures_on_corpus: set[str]) -> bool:
    marks = {ast.unparse(d) for d in fn.decorator_list}
    module_marks = {ast.unparse(n.value) for n in tree.body if isinstance(n, ast.Assign)
                    and any(isinstance(t, ast.Name) and t.id == "pytestmark" for t in n.targets)}
    args = {a.arg for a in fn.args.args}
    return ("pytest.mark.corpus" in marks or any("pytest.mark.corpus" in m for m in module_marks)
            or bool(args & ({"corpus"} | fixtures_on_corpus)))


def _fixtures_on_corpus(tree: ast.Module) -> set[str]:
    return {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
            and any(_is_fixture(d) for d in n.decorator_list)
            and "corpus" in {a.arg for a in n.args.args}}


def undeclared_corpus_tests(source: str) -> list[str]:
    tree = ast.parse(source)
    reach = _corpus_names(tree)
    on_corpus = _fixtures_on_corpus(tree)
    out = []
    for fn in tree.body:
        if not (isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)) and fn.name.startswith("test_")):
            continue
        args = {a.arg for a in fn.args.args}
        if (_names(fn) | args) & reach and not _declares_corpus(fn, tree, on_corpus):
            out.append(fn.name)
    return out


def test_every_test_that_reaches_the_corpus_says_so():
    missing = [f"{path.relative_to(HERE.parent)}::{name}"
               for path in sorted(HERE.rglob("test_*.py"))
               for name in undeclared_corpus_tests(path.read_text())]
    assert not missing, ("these tests read the corpus without the corpus fixture or "
                         f"@pytest.mark.corpus, so a clone without it fails them: {missing}")


def test_the_check_sees_the_ways_a_test_reaches_the_corpus():
    source = '''
import pytest
from .conftest import CORPUS, corpus_files
FILES = corpus_files("bvh", "*.bvh")
REST = CORPUS / "bvh" / "rest.bvh"
def helper():
    return REST.read_bytes()
@pytest.fixture
def amc(corpus):
    return corpus / "a.amc"
@pytest.fixture(scope="module")
def loaded():
    return [p.read_bytes() for p in FILES]
def test_through_a_fixture(loaded):
    pass
def test_direct():
    CORPUS.is_dir()
@pytest.mark.parametrize("path", FILES)
def test_parametrized(path):
    pass
def test_through_a_helper():
    helper()
@pytest.mark.corpus
def test_marked():
    helper()
def test_fixture(corpus):
    helper()
def test_fixture_on_corpus(amc):
    helper()
def test_alone():
    pass
'''
    assert undeclared_corpus_tests(source) == ["test_through_a_fixture", "test_direct",
                                               "test_parametrized", "test_through_a_helper"]
