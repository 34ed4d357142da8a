"""Files written by earlier vbr stream versions decode exactly as they did when written.

The fixtures in tests/data were written by main at d025c69 (stream versions 1 and 2, before
the C decoder) from CMU clips of the corpus (13_07: frames 0-99; 09_02_with_scale: all 26
frames, with scale tracks; CMU data, free for any use, as the corpus README says). The
digests are SHA-256 of the decoded rotations, translations and scales (float64,
little-endian) as that code decoded them.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from mocapterm.codecs import vbr_decode
from mocapterm.codecs.container import McZFile

DATA = Path(__file__).parent / "data"
DIGESTS = {
    "vbr_stream1_13_07.mcz": "a2191c17c36445dda8c637d75bcfd72f7c3b0c218314b55349c66e3f6075a80c",
    "vbr_stream2_13_07.mcz": "a2191c17c36445dda8c637d75bcfd72f7c3b0c218314b55349c66e3f6075a80c",
    "vbr_stream2_09_02_scale.mcz": "5fa7dd97f8fa5428ff7974617c7517408ecade9a801f862f1792dbd4c6503aea",
}


def _digest(m) -> str:
    h = hashlib.sha256()
    for a in (m.rotations, m.translations, m.scales):
        if a is not None:
            h.update(np.ascontiguousarray(a, "<f8").tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("accelerated", [True, False], ids=["c", "numpy"])
@pytest.mark.parametrize("name", sorted(DIGESTS))
def test_earlier_stream_versions_decode_unchanged(name, accelerated, monkeypatch):
    if accelerated and not vbr_decode.has_accelerator():
        pytest.skip("the C accelerator is not built")
    if not accelerated:
        monkeypatch.setattr(vbr_decode, "_c_decode", None)
    assert _digest(McZFile(DATA / name).read_all()) == DIGESTS[name]


def test_without_the_accelerator_the_codec_falls_back_to_numpy(corpus):
    """A process where mocapterm._vbr_speedups cannot be imported (not built) decodes the
    fixtures to the same digests and encodes a corpus clip to the same bytes."""
    import subprocess
    import sys
    import mocapterm
    from mocapterm.codecs import get_codec
    script = f"""
import sys, hashlib
sys.modules["mocapterm._vbr_speedups"] = None          # as if it had not been built
import numpy as np, mocapterm
from mocapterm.codecs import get_codec, vbr_decode
from mocapterm.codecs.container import McZFile
assert not vbr_decode.has_accelerator()
for name in {sorted(DIGESTS)!r}:
    m = McZFile({str(DATA)!r} + "/" + name).read_all()
    h = hashlib.sha256()
    for a in (m.rotations, m.translations, m.scales):
        if a is not None:
            h.update(np.ascontiguousarray(a, "<f8").tobytes())
    print(h.hexdigest())
m = mocapterm.load({str(corpus / "acl" / "13_07.acl.sjson")!r}).slice(0, 100)
codec = get_codec("vbr")
e = codec.encode(m, codec.resolve({{}}))
print(hashlib.sha256(e.codec_data + b"".join(e.chunks)).hexdigest())
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.split()
    assert lines[:-1] == [DIGESTS[n] for n in sorted(DIGESTS)]
    m = mocapterm.load(corpus / "acl" / "13_07.acl.sjson").slice(0, 100)
    codec = get_codec("vbr")
    e = codec.encode(m, codec.resolve({}))
    assert lines[-1] == hashlib.sha256(e.codec_data + b"".join(e.chunks)).hexdigest()
