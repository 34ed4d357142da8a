"""`mocapterm preview --play` in a real terminal: tmux runs it, we type keys and read the
screen back (capture-pane), as a person at a terminal would."""

import os
import re
import shutil
import subprocess
import sys
import time

import pytest

from ..conftest import ROOT, SAMPLE_DATA

pytestmark = pytest.mark.slow    # drives the program in tmux

COUNTER = re.compile(r"([\u25b6\u2016]) frame (\d+)/(\d+)")


class Tmux:
    def __init__(self, tmp_path):
        assert shutil.which("tmux"), "tmux is needed (apt-get install tmux)"
        self.socket = f"mocapterm-test-{os.getpid()}-{time.monotonic_ns()}"
        self.exit_file = tmp_path / "exit-status"

    def __call__(self, *args) -> str:
        res = subprocess.run(["tmux", "-L", self.socket, "-f", "/dev/null", *args],
                             capture_output=True, text=True, timeout=20)
        assert res.returncode == 0, res.stderr
        return res.stdout

    def start(self, *args, cols=100, rows=40):
        argv = " ".join([sys.executable, "-m", "mocapterm", "preview", *map(str, args), "--play"])
        self("new-session", "-d", "-x", str(cols), "-y", str(rows), "-c", str(ROOT),
             f"{argv} 2>{self.exit_file}.err; echo $? > {self.exit_file}")

    def screen(self) -> str:
        return self("capture-pane", "-p", "-e", "-N")

    def counter(self, screen: str | None = None) -> tuple[str, int, int]:
        m = COUNTER.search(screen or self.screen())
        assert m, f"no frame counter on the screen:\n{screen}"
        return m.group(1), int(m.group(2)), int(m.group(3))

    def picture(self, screen: str) -> str:
        return "\n".join(screen.split("\n")[:38])

    def wait_for(self, predicate, timeout=20.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            screen = self.screen()
            if predicate(screen):
                return screen
            time.sleep(0.1)
        raise AssertionError(f"timed out; the screen shows:\n{self.screen()}")

    def keys(self, *keys, settle=0.4):
        self("send-keys", *keys)
        time.sleep(settle)

    def kill(self):
        subprocess.run(["tmux", "-L", self.socket, "kill-server"], capture_output=True, timeout=10)


@pytest.fixture
def tmux(tmp_path):
    t = Tmux(tmp_path)
    yield t
    t.kill()


def test_play_in_tmux_keys_change_the_picture_and_q_exits(tmux):
    tmux.start(SAMPLE_DATA / "cmu_05_20_modern_dance.bvh", "--renderer", "gl")
    first = tmux.wait_for(lambda s: COUNTER.search(s) and "\u2580" in s)
    assert "WASD orbit" in first and "Q quit" in first
    mode, a, last = tmux.counter(first)
    assert mode == "\u25b6" and last == 1095
    later = tmux.wait_for(lambda s: tmux.counter(s)[1] != a)
    assert tmux.picture(later) != tmux.picture(first), "playing should change the picture"

    tmux.keys("Space")
    paused = tmux.screen()
    mode, c, _ = tmux.counter(paused)
    assert mode == "\u2016"
    time.sleep(0.5)
    assert tmux.counter()[1] == c, "paused: the frame stays"

    tmux.keys("Right")
    assert tmux.counter()[1] == c + 1
    tmux.keys("Left", "Left")
    assert tmux.counter()[1] == c - 1
    tmux.keys("Home")
    assert tmux.counter()[1] == 0
    tmux.keys("End")
    assert tmux.counter()[1] == 1095

    before = tmux.screen()
    tmux.keys("d", "d", "w")
    orbited = tmux.screen()
    assert tmux.counter(orbited)[1] == 1095
    assert tmux.picture(orbited) != tmux.picture(before), "W/A/S/D should orbit"
    tmux.keys("Up", "Up")
    assert tmux.picture(tmux.screen()) != tmux.picture(orbited), "Up should zoom"
    tmux.keys("r")
    tmux.keys("+", "+")
    assert "1.56x" in tmux.screen()

    tmux.keys("q", settle=0.0)
    deadline = time.monotonic() + 10
    while not tmux.exit_file.exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert tmux.exit_file.exists(), "Q did not end the player"
    assert tmux.exit_file.read_text().strip() == "0"
    assert open(f"{tmux.exit_file}.err").read() == "", "nothing on stderr"


def test_play_in_a_small_window_with_the_software_renderer(tmux):
    tmux.start(SAMPLE_DATA / "xia_angry_walk.bvh", "--renderer", "soft", "--follow", cols=60, rows=20)
    screen = tmux.wait_for(lambda s: COUNTER.search(s) and "\u2580" in s)
    lines = screen.split("\n")
    assert COUNTER.search(lines[18]), "the status line sits under the picture"
    assert "soft halfblock" in lines[18] and "follow" in lines[18]
    tmux.keys("q", settle=0.0)
    deadline = time.monotonic() + 10
    while not tmux.exit_file.exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert tmux.exit_file.read_text().strip() == "0"
