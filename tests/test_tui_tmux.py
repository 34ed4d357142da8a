"""End to end: `mocapterm sample_data/` in a real terminal (tmux, 80x24), driven by keys.

Reads the screen off the captured pane: the library lists the samples, the filter narrows
it, the detail pane follows the cursor, and the compression screen runs a report when a
codec is installed (else says which plugin it needs).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
import uuid

import pytest

from .tui_helpers import SAMPLE_DATA

TMUX = shutil.which("tmux")


class Pane:
    def __init__(self, cwd, command: list[str], size=(80, 24)):
        self.socket = f"mocapterm-test-{uuid.uuid4().hex[:8]}"
        env = dict(os.environ, TERM="xterm-256color", COLUMNS=str(size[0]), LINES=str(size[1]))
        self._tmux("new-session", "-d", "-s", "t", "-x", str(size[0]), "-y", str(size[1]),
                   "-c", str(cwd), *command, env=env)

    def _tmux(self, *args, env=None) -> str:
        out = subprocess.run([TMUX, "-L", self.socket, *args], capture_output=True, text=True,
                             env=env, timeout=20)
        return out.stdout

    def keys(self, *keys: str, pause: float = 0.4) -> None:
        for k in keys:
            self._tmux("send-keys", "-t", "t", k)
            time.sleep(pause)

    def text(self) -> str:
        return self._tmux("capture-pane", "-t", "t", "-p")

    def wait_for(self, needle: str, timeout: float = 30.0, *, line: bool = False) -> str:
        """The screen once ``needle`` is on it (with ``line``: as the whole text of a line or
        of a pane's line, past its border)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            screen = self.text()
            lines = [s.replace("▕", "▏").split("▏")[-1].strip() for s in screen.splitlines()]
            lines += [s.strip() for s in screen.splitlines()]
            if (needle in lines) if line else (needle in screen):
                return screen
            time.sleep(0.2)
        raise AssertionError(f"{needle!r} never appeared; the pane shows:\n{self.text()}")

    def close(self) -> None:
        self._tmux("kill-server")


@pytest.fixture
def pane(tmp_path):
    if TMUX is None:
        pytest.fail("tmux is needed for the end-to-end test (apt-get install tmux)")
    shutil.copytree(SAMPLE_DATA, tmp_path / "sample_data")
    p = Pane(tmp_path, [sys.executable, "-m", "mocapterm.cli", "sample_data/"])
    yield p
    p.close()


def test_mocapterm_sample_data_in_a_terminal(pane):
    from mocapterm.codecs import codec_names
    from mocapterm.library.scanner import walk
    n = len(walk(SAMPLE_DATA))
    pane.wait_for(f"{n} clips", line=True)
    screen = pane.wait_for("xia_angry_walk")
    assert "mocapterm · sample_data" in screen and "cmu_05_20" in screen
    assert "Filter" in screen                                   # the footer
    pane.keys("/", *"format:bvh", "Enter")                      # the search syntax, typed
    pane.wait_for(f"2 of {n} clips", line=True)
    pane.keys("Down")
    assert "xia_angry_walk.bvh" in pane.wait_for("frames   140")
    pane.keys("/", "C-u", *"dance", "Enter")
    screen = pane.wait_for(f"1 of {n} clips", line=True)
    assert "xia_angry_walk" not in screen.split("\n", 4)[4].split("▏")[0]
    pane.keys("/", "C-u", *"format:bvh", "Enter")
    pane.wait_for(f"2 of {n} clips", line=True)
    pane.keys("Home", "Space", "Space", pause=0.6)              # mark both
    pane.wait_for(f"2 of {n} clips · 2 marked", line=True)
    pane.keys("c")                                              # compress them
    pane.wait_for("2 clips chosen · g runs the report", line=True)
    first = codec_names()[0]
    pane.keys("g")                                              # the first codec, both clips
    screen = pane.wait_for("2 results · e exports", timeout=120, line=True)
    rows = [line.split("▕", 1)[-1] for line in screen.splitlines() if ".bvh" in line]
    assert len(rows) == 2 and all(first in line for line in rows)
    ratios = [float(line.split(first)[1].split()[0]) for line in rows]
    assert all(r > 1 for r in ratios)                           # compressed, read off the pane
    pane.keys("1", "q")
    time.sleep(0.5)
