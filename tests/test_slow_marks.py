"""The long tests carry the ``slow`` mark (they still run by default; ``-m "not slow"``
leaves them out): those that drive the program in tmux or pip-install a plugin."""

from __future__ import annotations

import importlib

SLOW = [
    "tests.test_tui_tmux::test_mocapterm_sample_data_in_a_terminal",
    "tests.render.test_render_play_tmux::test_play_in_tmux_keys_change_the_picture_and_q_exits",
    "tests.test_plugins_scaffold::test_generated_plugins_install_and_pass_the_kit",
    "tests.test_plugins_csv::test_install_see_convert_and_back_then_uninstall",
    "tests.test_plugins_csv::test_the_plugins_own_tests_pass_when_installed",
    "tests.test_plugins_half::test_the_plugins_own_tests_pass_when_installed",
    "tests.test_plugins_wire::test_the_plugins_own_tests_pass_when_installed",
]


def _marks(*objects) -> set[str]:
    """The names of the marks on functions and modules (a module's pytestmark may be one
    mark or a list)."""
    names = set()
    for obj in objects:
        marks = getattr(obj, "pytestmark", [])
        names.update(m.name for m in (marks if isinstance(marks, list) else [marks]))
    return names


def test_tmux_and_pip_install_tests_are_marked_slow():
    unmarked = []
    for name in SLOW:
        module_name, _, function_name = name.partition("::")
        module = importlib.import_module(module_name)
        if "slow" not in _marks(module, getattr(module, function_name)):
            unmarked.append(name)
    assert not unmarked
