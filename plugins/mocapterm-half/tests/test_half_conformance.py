"""mocapterm's conformance kit on the half codec: all a codec plugin needs to run it."""

from pathlib import Path

from mocapterm.testing import CodecConformance

DATA = Path(__file__).parent / "data"


class TestHalfConformance(CodecConformance):
    codec_name = "half"
    motions = (DATA / "xia_angry_walk_60.bvh",)
    params = ({}, {"max_error": 0.01, "chunk_frames": 16})
