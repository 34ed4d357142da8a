"""Playback straight from a .mcz file: frames decoded as the player reaches them.

Work is counted (chunks decoded), never timed: the chunks decoded before the first frame
must not grow with the clip's length."""

from __future__ import annotations

import os

import numpy as np
import pytest

import mocapterm
from mocapterm.codecs import container, get_codec
from mocapterm.codecs.base import ClipHeader, Encoded
from mocapterm.render.scene import CACHED_CHUNKS, SAMPLE_CHUNKS, ChunkedPoints, Scene


class CountingFile(container.McZFile):
    """An McZFile that counts the chunks it decodes."""

    decoded = 0

    def decode_chunks(self, ids):
        self.decoded += len(ids)
        return super().decode_chunks(ids)


@pytest.fixture(scope="module")
def take(corpus):
    return mocapterm.load(corpus / "bvh" / "01_01.bvh").slice(0, 256)


def _long(take, repeats: int, path) -> None:
    codec = get_codec("vbr")
    params = codec.resolve({})
    enc = codec.encode(take, params)
    header = ClipHeader.of(take)
    header.n_frames = take.n_frames * repeats
    long = Encoded(enc.codec_data, enc.chunks * repeats, enc.chunk_frames * repeats)
    path.write_bytes(container.pack(header, "vbr", params, long, motion=take))


def test_the_first_frame_decodes_a_few_chunks_whatever_the_length(take, tmp_path):
    counts = []
    for repeats in (4, 400):                                    # 1 024 and 102 400 frames
        path = tmp_path / f"r{repeats}.mcz"
        _long(take, repeats, path)
        f = CountingFile(path)
        scene = Scene.from_data(f)
        scene.frame(0)
        counts.append(f.decoded)
        assert scene.n_frames == take.n_frames * repeats
    assert counts[0] == counts[1] <= SAMPLE_CHUNKS


def test_frames_on_demand_are_the_whole_clip_frames(corpus, tmp_path):
    motion = mocapterm.load(corpus / "acl" / "27_06.acl.sjson")
    path = tmp_path / "c.mcz"
    container.write(path, motion, "vbr", {"chunk_frames": 32})
    whole = Scene.from_motion(container.McZFile(path).read_all())
    lazy = Scene.from_data(container.McZFile(path))
    assert isinstance(lazy.points, ChunkedPoints) and lazy.n_frames == whole.n_frames
    for i in (0, 31, 32, 300, whole.n_frames - 1, 5):
        assert np.array_equal(lazy.points[i], whole.points[i])
        assert np.allclose(lazy.root_track[i], whole.root_track[i], atol=1e-5)
    frames = np.arange(0, whole.n_frames, 7)
    assert np.array_equal(lazy.points[frames, 3], whole.points[frames, 3])
    trail = lazy.frame(400, trail=lazy.root_index)
    assert trail.n_capsules == whole.frame(400, trail=whole.root_index).n_capsules


def test_the_cache_stays_small_and_a_trail_decodes_each_chunk_once(take, tmp_path):
    path = tmp_path / "r.mcz"
    _long(take, 50, path)                                        # 200 chunks
    f = CountingFile(path)
    scene = Scene.from_data(f)
    for i in range(0, scene.n_frames, 97):
        scene.frame(i)
    assert len(scene.points._chunks) <= CACHED_CHUNKS
    scene.frame(scene.n_frames - 1, trail=scene.root_index)
    before = f.decoded
    scene.frame(scene.n_frames - 2, trail=scene.root_index)
    assert f.decoded - before <= 1          # the path's points are kept: at most the frame's own chunk


def test_the_player_and_preview_play_from_the_file(take, tmp_path, monkeypatch):
    from mocapterm.render import command
    from mocapterm.render.player import Player
    from mocapterm.render.soft import SoftRenderer
    path = tmp_path / "r.mcz"
    _long(take, 20, path)
    data = command._open(path, None, {})
    assert isinstance(data, container.McZFile)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        player = Player(Scene.from_data(data), SoftRenderer(), protocol="halfblock", cells=(60, 20),
                        out_fd=null, in_fd=null)
        assert player.render_frame()
        player.state.seek(4000)
        assert player.render_frame()
    finally:
        os.close(null)


def test_the_tui_previews_an_mcz_from_the_file(take, tmp_path):
    from mocapterm.library import scan
    from mocapterm.tui.session import ArchiveSession
    root = tmp_path / "archive"
    root.mkdir()
    _long(take, 20, root / "long.mcz")
    mocapterm.save(take, root / "take.bvh")
    scan(root, workers=1)
    session = ArchiveSession(root)
    clips = {c.path: c for c in session.clips()}
    assert isinstance(session.open_for_preview(clips["long.mcz"]), container.McZFile)
    assert isinstance(session.open_for_preview(clips["take.bvh"]), mocapterm.Motion)
