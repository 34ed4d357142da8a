"""A third-party plugin cannot spoil what the program prints or raises: what it prints while
it loads goes to standard error (standard output carries --json), and what its format's
read, read_info or write raises, or a wrong type it returns, is one error naming it."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

import mocapterm
from mocapterm.errors import FormatError, PluginError

from .plugin_support import fake_plugins, run_cli, write_fake_plugin  # noqa: F401

CHATTY = """
    print("chatty plugin: imported")
    from mocapterm.plugins import hookimpl

    @hookimpl
    def register_formats(register):
        print("chatty plugin: registering formats")

    @hookimpl
    def register_commands(cli):
        print("chatty plugin: registering commands")
"""


def test_a_plugin_that_prints_while_it_loads_leaves_json_output_clean(tmp_path, sample_data):
    site = write_fake_plugin(tmp_path / "site", "chatty", CHATTY)
    archive = tmp_path / "archive"
    archive.mkdir()
    shutil.copyfile(sample_data / "xia_angry_walk.bvh", archive / "walk.bvh")
    runs = {
        "plugins": ["plugins", "--json"],
        "info": ["info", "--json", archive / "walk.bvh"],
        "scan": ["scan", archive, "--json"],
        "search": ["search", "--archive", archive, "--json"],
    }
    for name, args in runs.items():
        proc = run_cli(*args, pythonpath=[site])
        assert proc.returncode == 0, (name, proc.stderr)
        if name == "scan":               # JSON lines: one object a file, then the report
            assert [json.loads(line) for line in proc.stdout.splitlines()][-1]["summary"]
        else:
            json.loads(proc.stdout)      # nothing but the JSON
        assert "chatty plugin: imported" in proc.stderr, name
        assert "chatty plugin" not in proc.stdout, name


BOOM = """
    import numpy as np
    from mocapterm import Markers
    from mocapterm.formats import FormatPlugin
    from mocapterm.plugins import hookimpl

    class Boom(FormatPlugin):
        name = "boom"
        extensions = (".boom",)
        kind = "markers"
        writes = ("markers",)

        def sniff(self, head):
            return 1.0 if head.startswith(b"BOOM") else 0.0

        def read(self, path, **options):
            if b"none" in open(path, "rb").read():
                return None
            return None.positions          # AttributeError, a plugin's bug

        def read_info(self, path):
            return None                    # not a ClipInfo

        def write(self, data, path, **options):
            open(path, "wb").write(b"BOOM half")
            raise AttributeError("no such thing")

    @hookimpl
    def register_formats(register):
        register(Boom())
"""


@pytest.fixture
def boom(fake_plugins, tmp_path):
    fake_plugins("boomplug", BOOM)
    path = tmp_path / "a.boom"
    path.write_bytes(b"BOOM 1 2 3\n")
    return path


def test_a_plugin_reader_that_raises_is_one_error_naming_the_plugin(boom):
    with pytest.raises(PluginError) as caught:
        mocapterm.load(boom)
    message = str(caught.value)
    assert message.startswith(f"{boom}: plugin boomplug failed in the read of its format boom "
                              "(AttributeError: 'NoneType' object has no attribute 'positions')")
    assert "\n" not in message


def test_a_plugin_whose_read_or_read_info_returns_none_is_named(boom, tmp_path):
    with pytest.raises(PluginError, match=r"plugin boomplug: the read_info of its format boom "
                                          r"returned NoneType, expected ClipInfo"):
        mocapterm.info(boom)
    none = tmp_path / "b.boom"
    none.write_bytes(b"BOOM none\n")
    with pytest.raises(PluginError, match=r"plugin boomplug: the read of its format boom returned "
                                          r"NoneType, expected Motion or Markers"):
        mocapterm.load(none)


def test_a_plugin_writer_that_raises_is_named_and_leaves_no_file(boom, tmp_path):
    data = mocapterm.Markers(["p"], 10.0, np.zeros((2, 1, 3)))
    with pytest.raises(PluginError, match=r"plugin boomplug failed in the write of its format boom "
                                          r"\(AttributeError: no such thing\)"):
        mocapterm.save(data, tmp_path / "out.boom")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.boom", "site"]


def test_the_cli_says_which_plugin_failed_in_one_line(tmp_path):
    site = write_fake_plugin(tmp_path / "site", "boomplug", BOOM)
    path = tmp_path / "a.boom"
    path.write_bytes(b"BOOM 1 2 3\n")
    for command in ("info", "validate"):
        proc = run_cli(command, path, pythonpath=[site])
        output = proc.stdout + proc.stderr
        assert proc.returncode == 1 and "internal error" not in output and "Traceback" not in output, output
        assert "plugin boomplug" in output


def test_built_in_readers_keep_their_errors(tmp_path):
    """Only installed plugins' stray exceptions are reworded: a built-in's bad file is still
    a FormatError naming the file."""
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n")
    with pytest.raises(FormatError) as caught:
        mocapterm.load(bad)
    assert str(caught.value).startswith(str(bad))
