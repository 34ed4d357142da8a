"""The vbr search's batched bit count agrees with what the chunk writer spends."""

from __future__ import annotations

import numpy as np
import pytest

from mocapterm.codecs.base import split_frames
from mocapterm.codecs.vbr_stream import chunk_bits, plan


@pytest.mark.parametrize("frames,chunk", [(574, 64), (10, 64), (1, 64), (2, 64), (130, 4), (300, 7)])
def test_chunk_bits_equal_the_plans_bits(frames, chunk):
    rng = np.random.default_rng(frames)
    chunks = split_frames(frames, chunk)
    for scale in (0.01, 0.3, 10.0, 1e4, 1e9):
        walk = (rng.normal(0, 1, (frames, 3)).cumsum(0) * scale).astype(np.int64)
        noise = rng.laplace(0, scale, (frames, 3)).astype(np.int64)
        for n in (walk, noise):
            assert list(chunk_bits(n, chunks)) == [plan(n[a:b]).bits for a, b in chunks]
