"""Every hook in hookspecs has an entry in docs/plugins.md (signature, when it is called,
what it must return, an example) and a test that exercises it (test_hook_<name>)."""

from __future__ import annotations

import inspect
import re

import pytest

from mocapterm.plugins import hookspecs

from .conftest import ROOT

DOC = ROOT / "docs" / "plugins.md"
HOOKS = sorted(name for name, fn in vars(hookspecs).items()
               if callable(fn) and hasattr(fn, "mocapterm_spec"))


def sections() -> dict[str, str]:
    """'### `hook(args)`' heading -> the text up to the next heading of any level 2-3."""
    text = DOC.read_text()
    out = {}
    for m in re.finditer(r"^### `(\w+)\(([^)]*)\)`\n(.*?)(?=^##)", text + "\n##", re.M | re.S):
        out[m.group(1)] = (m.group(2), m.group(3))
    return out


def test_the_hooks_are_found():
    assert HOOKS == ["register_codecs", "register_commands", "register_formats",
                     "register_joint_maps", "register_renderers", "register_synthesizers"]


@pytest.mark.parametrize("hook", HOOKS)
def test_every_hook_has_a_reference_entry(hook):
    entries = sections()
    assert hook in entries, f"docs/plugins.md has no '### `{hook}(...)`' entry"
    args, body = entries[hook]
    expected = ", ".join(inspect.signature(getattr(hookspecs, hook)).parameters)
    assert args == expected, f"docs/plugins.md gives {hook}({args}), the hookspec is {hook}({expected})"
    for label in ("**Called:**", "**Arguments:**", "**Must return:**", "**Example:**"):
        assert label in body, f"the {hook} entry lacks {label}"
    example = re.search(r"```python\n(.*?)```", body, re.S)
    assert example and "@hookimpl" in example.group(1) and f"def {hook}(" in example.group(1), \
        f"the {hook} entry needs a python example implementing it"


@pytest.mark.parametrize("hook", HOOKS)
def test_every_hook_has_a_test(hook):
    tests = "".join(p.read_text() for p in (ROOT / "tests").rglob("test_*.py"))
    assert re.search(rf"^def test_hook_{hook}\(", tests, re.M), \
        f"no test named test_hook_{hook} exercises the {hook} hook"


def test_the_reference_documents_no_hook_that_does_not_exist():
    assert sorted(sections()) == HOOKS
