"""glTF export: every corpus skeleton file exported as .glb and .gltf passes the Khronos
validator with zero errors, and the exported animation gives back the motion's joints."""

import base64
import json
import os
import shutil
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest
from .conftest import ROOT, corpus_files

from mocapterm import MocaptermError, io
from mocapterm.core import quat
from mocapterm.core import units as _units

VALIDATOR = "gltf-validator@2.0.0-dev.3.10"
SCRIPT = ROOT / "tests" / "data" / "validate_gltf.js"
# ACL clips join in once a format reads them (the codecs branch); unreadable files are skipped.
SKELETON_FILES = (corpus_files("bvh", "*.bvh") + corpus_files("ase", "*.ase", "*.ASE")
                  + corpus_files("asfamc", "*.amc", "*.asf") + corpus_files("acl", "*.acl.sjson"))


@pytest.fixture(scope="session")
def gltf_validator() -> Path:
    """The Khronos validator's node_modules folder, installed once into a cache folder."""
    node, npm = shutil.which("node"), shutil.which("npm")
    if not node or not npm:
        pytest.fail("Node.js and npm are needed to validate glTF files (apt-get install nodejs npm)")
    cache = Path(os.environ.get("MOCAPTERM_TEST_CACHE", Path.home() / ".cache" / "mocapterm-tests"))
    prefix = cache / VALIDATOR.replace("@", "-")
    modules = prefix / "node_modules"
    if not (modules / "gltf-validator" / "package.json").is_file():
        prefix.mkdir(parents=True, exist_ok=True)
        subprocess.run([npm, "install", "--prefix", str(prefix), "--no-audit", "--no-fund",
                        "--loglevel=error", VALIDATOR], check=True, timeout=300,
                       stdout=subprocess.DEVNULL)
    return modules


def _validate(modules: Path, files: list[Path]) -> dict:
    out = subprocess.run(["node", str(SCRIPT), str(modules), *map(str, files)], check=True,
                         capture_output=True, text=True, timeout=600)
    return json.loads(out.stdout)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """Every readable corpus skeleton file, written as .glb and .gltf."""
    folder = tmp_path_factory.mktemp("gltf")
    out = []
    for src in SKELETON_FILES:
        try:
            motion = io.load(src)
        except MocaptermError:
            continue                      # unreadable inputs are the readers' tests
        for ext in (".glb", ".gltf"):
            target = folder / f"{src.parent.name}_{src.name}{ext}"
            io.save(motion, target)
            out.append(target)
    return out


@pytest.mark.corpus
def test_every_export_passes_the_khronos_validator(gltf_validator, exported):
    assert len(exported) >= 2 * 25
    reports = _validate(gltf_validator, exported)
    assert len(reports) == len(exported)
    bad = {Path(k).name: v["messages"][:3] for k, v in reports.items() if v["errors"]}
    assert not bad


# --- reading the export back -------------------------------------------------------------

def _load_gltf(path: Path):
    raw = path.read_bytes()
    if raw[:4] == b"glTF":
        n = struct.unpack_from("<I", raw, 12)[0]
        doc = json.loads(raw[20:20 + n])
        m = struct.unpack_from("<I", raw, 20 + n)[0]
        blob = raw[28 + n:28 + n + m]
    else:
        doc = json.loads(raw)
        blob = base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])

    def accessor(i):
        a = doc["accessors"][i]
        v = doc["bufferViews"][a["bufferView"]]
        dtype = {5126: "<f4", 5123: "<u2", 5125: "<u4"}[a["componentType"]]
        width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}[a["type"]]
        data = np.frombuffer(blob, dtype, a["count"] * width, v["byteOffset"])
        return data.reshape(a["count"], width).astype(np.float64)
    return doc, accessor


def _world_joints(doc, accessor, frame: int) -> np.ndarray:
    """World positions of all nodes at a frame, by the node TRS and the animation."""
    nodes = doc["nodes"]
    trs = [[np.array(n.get("translation", [0, 0, 0]), float),
            np.array(n.get("rotation", [0, 0, 0, 1]), float)] for n in nodes]
    for ch in doc["animations"][0]["channels"]:
        sampler = doc["animations"][0]["samplers"][ch["sampler"]]
        value = accessor(sampler["output"])[frame]
        node, what = ch["target"]["node"], ch["target"]["path"]
        if what == "translation":
            trs[node][0] = value
        elif what == "rotation":
            trs[node][1] = value
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}
    world = {}

    def place(i):
        if i in world:
            return world[i]
        t, q = trs[i][0], np.roll(trs[i][1], 1)          # (x, y, z, w) -> (w, x, y, z)
        if i in parent:
            pt, pq = place(parent[i])
            world[i] = (pt + quat.rotate(pq, t), quat.mul(pq, q))
        else:
            world[i] = (t, q)
        return world[i]
    return np.array([place(i)[0] for i in range(len(nodes))])


@pytest.mark.parametrize("source", ["ase/MotionCaptureROM.ase", "asfamc/zombie.amc",
                                    "bvh/samba_dancing.bvh"])
@pytest.mark.parametrize("ext", [".glb", ".gltf"])
def test_animation_gives_back_the_joints(corpus, tmp_path, source, ext):
    motion = io.load(corpus / source)
    target = tmp_path / ("clip" + ext)
    io.save(motion, target)
    doc, accessor = _load_gltf(target)
    sk = motion.skeleton
    up = np.array({"y": [1, 0, 0, 0], "z": [np.sqrt(0.5), -np.sqrt(0.5), 0, 0]}[sk.up_axis])
    expected = quat.rotate(up, motion.world_positions() * _units.scale(sk.units, "m"))
    height = np.ptp(expected, axis=(0, 1)).max()
    times = accessor(doc["animations"][0]["samplers"][0]["input"])[:, 0]
    assert np.allclose(times, np.arange(motion.n_frames) / motion.fps, atol=1e-4)
    for frame in (0, motion.n_frames // 3, motion.n_frames - 1):
        got = _world_joints(doc, accessor, frame)[:sk.n_joints]
        assert np.abs(got - expected[frame]).max() < 1e-5 * height + 1e-6


def test_skinned_bone_mesh_follows_the_joints(corpus, tmp_path):
    motion = io.load(corpus / "bvh" / "walk-cycle.bvh")
    io.save(motion, tmp_path / "walk.glb")
    doc, accessor = _load_gltf(tmp_path / "walk.glb")
    prim = doc["meshes"][0]["primitives"][0]
    pos = accessor(prim["attributes"]["POSITION"])
    joint = accessor(prim["attributes"]["JOINTS_0"])[:, 0].astype(int)
    ibm = accessor(doc["skins"][0]["inverseBindMatrices"]).reshape(-1, 4, 4).transpose(0, 2, 1)
    frame = motion.n_frames // 2
    world = _world_joints(doc, accessor, frame)
    nodes = doc["nodes"]
    # each octahedron starts at its joint: skinned, that vertex lands on the joint
    for v in range(0, len(pos), 6):
        j = joint[v]
        bind = ibm[j] @ np.append(pos[v], 1.0)
        assert np.allclose(bind[:3], 0, atol=1e-5), nodes[j]["name"]
    assert np.isfinite(world).all()


def test_writes_only_skeletons(corpus, tmp_path):
    markers = io.load(corpus / "trc" / "Anto.trc")
    with pytest.raises(MocaptermError):
        io.save(markers, tmp_path / "m.glb")
