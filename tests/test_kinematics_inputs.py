"""Forward kinematics leaves its inputs alone on both paths (the C accelerator and numpy),
a single frame included: the numpy path once wrote world positions into the caller's
local translations when they were already laid out as it works (one frame)."""

from __future__ import annotations

import numpy as np
import pytest

from mocapterm.core import kinematics


@pytest.mark.parametrize("use_c", [False, None])
@pytest.mark.parametrize("frames", [1, 3])
def test_forward_kinematics_does_not_change_its_inputs(use_c, frames):
    parents = np.array([-1, 0, 1])
    rotations = np.tile([np.cos(0.3), 0.0, 0.0, np.sin(0.3)], (frames, 3, 1))
    translations = np.tile([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 0.0, 0.0]], (frames, 1, 1))
    scales = np.full((frames, 3, 3), 2.0)
    given = [a.copy() for a in (rotations, translations, scales)]
    first = kinematics.forward_arrays(parents, rotations, translations, scales, use_c=use_c)
    for a, b in zip((rotations, translations, scales), given):
        np.testing.assert_array_equal(a, b)
    again = kinematics.forward_arrays(parents, rotations, translations, scales, use_c=use_c)
    for a, b in zip(first, again):
        np.testing.assert_array_equal(a, b)
