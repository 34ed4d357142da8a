"""ASE: the thesis' Biped capture as one person-like skeleton, the conventions of 3ds Max's
exporter (checked on real data), key-controller variants, conversions and errors."""

import re

import numpy as np
import pytest

from mocapterm import FormatError, io
from mocapterm.core import quat
from mocapterm.core.motion import Motion
from mocapterm.formats.ase import read_ase, read_ase_info

ROM = "MotionCaptureROM.ase"
HEAD, PELVIS = "Bip01 Kopf", "Bip01 Becken"
TOES = ("Bip01 L Zeh0", "Bip01 R Zeh0")


@pytest.fixture(scope="module")
def rom(corpus) -> Motion:
    return read_ase(corpus / "ase" / ROM)


@pytest.fixture(scope="module")
def rom_text(corpus) -> str:
    return (corpus / "ase" / ROM).read_text()


def test_rom_is_one_skeleton_of_the_whole_scene(rom):
    sk = rom.skeleton
    assert (rom.n_frames, rom.fps, sk.n_joints) == (1359, 30.0, 31)
    assert sk.roots == [0] and sk.names[0] == "Bip01"
    assert len(rom.meta["ase_animated"]) == 23
    assert sk.up_axis == "z" and sk.units == "in"
    assert rom.meta["ase_sample_step_ticks"] == 800      # the exporter sampled every 5 frames


def test_rom_looks_like_a_person(rom):
    pos = rom.world_positions()
    names = rom.skeleton.names
    z = pos[..., 2]
    height = np.median(z[:, names.index(HEAD)]) - np.median(np.min(z, axis=1))
    assert 50 < height < 75                                     # inches: about 1.5 m
    for toe in TOES:                                            # the feet stay near the floor
        assert np.median(z[:, names.index(toe)]) < 0.05 * height
        assert np.percentile(z[:, names.index(toe)], 75) < 0.15 * height
    head, pelvis = z[:, names.index(HEAD)], z[:, names.index(PELVIS)]
    assert np.mean(head > pelvis) > 0.9                        # glitches mid-clip are in the data
    assert np.median(head - pelvis) > 0.3 * height
    bones = [j for j in range(1, rom.n_joints) if not rom.translated_joints()[j]]
    lengths = np.linalg.norm(pos[:, bones] - pos[:, rom.skeleton.parents[bones]], axis=-1)
    assert np.ptp(lengths, axis=0).max() < 1e-6 * height          # rigid bones


def _node_tm_positions(text: str) -> dict:
    out = {}
    for m in re.finditer(r'\*NODE_TM \{\s*\*NODE_NAME "([^"]*)".*?\*TM_ROW3\s+(\S+)\s+(\S+)\s+(\S+)', text, re.S):
        out.setdefault(m.group(1), np.array([float(x) for x in m.groups()[1:]]))
    return out


def test_rest_pose_and_frame_zero_are_the_node_tm_pose(rom, rom_text):
    tm = _node_tm_positions(rom_text)
    rest = rom.skeleton.rest_positions()
    frame0 = rom.world_positions()[0]
    for j, name in enumerate(rom.skeleton.names):
        assert np.allclose(rest[j], tm[name], atol=1e-3)
        assert np.allclose(frame0[j], tm[name], atol=0.02)   # samples print 4 decimals


def test_rom_to_bvh_keeps_world_positions(rom, tmp_path):
    io.save(rom, tmp_path / "rom.bvh")
    back = io.load(tmp_path / "rom.bvh")
    height = rom.skeleton.rest_height()
    assert back.skeleton.names == rom.skeleton.names and back.n_frames == rom.n_frames
    assert np.abs(back.world_positions() - rom.world_positions()).max() < 1e-4 * height


def test_info_agrees_with_read(corpus, rom):
    info = read_ase_info(corpus / "ase" / ROM)
    assert (info.frames, info.fps, info.joints, info.units, info.up_axis) == (
        rom.n_frames, rom.fps, rom.n_joints, rom.skeleton.units, "z")
    assert info.joint_names == rom.skeleton.names and info.channels == rom.n_channels
    assert info.skeleton == rom.skeleton.signature()
    assert info.height == pytest.approx(rom.skeleton.rest_height(), rel=1e-3)


@pytest.mark.parametrize("name,frames,joints", [
    ("anim.ASE", 101, 2), ("anim2.ASE", 101, 7), ("RotatingCube.ASE", 301, 1),
    ("CameraRollAnim.ase", 301, 3), ("CameraRollAnimWithChildObject.ase", 301, 4),
    ("TargetCameraAnim.ase", 301, 3)])
def test_small_scenes(corpus, name, frames, joints):
    m = io.load(corpus / "ase" / name)
    assert (m.n_frames, m.n_joints) == (frames, joints)
    assert np.isfinite(m.world_positions()).all()


def test_camera_target_is_a_node_that_moves(corpus):
    m = io.load(corpus / "ase" / "TargetCameraAnim.ase")
    assert "Camera01.Target" in m.skeleton.names
    cam = m.world_positions()[:, m.skeleton.index("Camera01")]
    assert np.ptp(cam[:, 2]) > 100                         # it rises and falls along z


def test_camera_child_follows_its_parent(corpus):
    m = io.load(corpus / "ase" / "CameraRollAnimWithChildObject.ase")
    sk = m.skeleton
    assert sk.names[sk.parents[sk.index("Box02")]] == "Camera01"


def test_rotating_cube_turns(corpus):
    m = io.load(corpus / "ase" / "RotatingCube.ASE")
    turn = quat.angle(m.rotations[0, 0], m.rotations[-1, 0])
    assert turn > 0.5


# --- the exporter's conventions, on edited copies of the real file -------------------------

def _track(text: str, node: str, kind: str = "ROT") -> re.Match:
    anim = re.search(r'\*TM_ANIMATION \{\s*\*NODE_NAME "' + re.escape(node) + r'"', text)
    return re.compile(r"\*CONTROL_" + kind + r"_TRACK \{(.*?)\n\t\t\}", re.S).search(text, anim.end())


def _rows(body: str) -> np.ndarray:
    return np.array([[float(x) for x in ln.split()[1:]] for ln in body.strip().splitlines()])


def _replace(text, m, head, lines):
    return text[:m.start()] + head + " {\n" + "\n".join(lines) + "\n\t\t}" + text[m.end():]


def test_skipped_samples_hold_the_previous_value(corpus, rom, rom_text, tmp_path):
    node = "Bip01 L Unterarm"                  # its track skips samples equal to the last
    m = _track(rom_text, node)
    rows = _rows(m.group(1))
    grid = np.arange(rows[0, 0], rows[-1, 0] + 1, 800)
    assert len(grid) > len(rows)
    have = {int(t): r for t, r in zip(rows[:, 0], rows)}
    filled = [have.get(int(t), np.array([t, 1.0, 0.0, 0.0, 0.0])) for t in grid]
    lines = ["\t\t\t*CONTROL_ROT_SAMPLE %d\t%.4f\t%.4f\t%.4f\t%.4f" % tuple(r) for r in filled]
    path = tmp_path / "filled.ase"
    path.write_text(_replace(rom_text, m, "*CONTROL_ROT_TRACK", lines))
    j = rom.skeleton.index(node)
    assert np.allclose(read_ase(path).rotations[:, j], rom.rotations[:, j], atol=1e-9)


def test_key_controllers_read_like_samples(rom, rom_text, tmp_path):
    node = "Bip01 L Hand"                      # every sample present: keys interpolate alike
    m = _track(rom_text, node)
    rows = _rows(m.group(1))
    tcb = ["\t\t\t*CONTROL_TCB_ROT_KEY %d\t%.4f\t%.4f\t%.4f\t%.4f\t25.0\t25.0\t25.0\t0.0\t0.0" % tuple(r)
           for r in rows]
    p = tmp_path / "tcb.ase"
    p.write_text(_replace(rom_text, m, "*CONTROL_ROT_TCB", tcb))
    tcb_motion = io.load(p)
    j = rom.skeleton.index(node)
    assert np.allclose(tcb_motion.rotations[:, j], rom.rotations[:, j], atol=1e-9)
    assert any("TCB ignored" in w for w in tcb_motion.meta["warnings"])
    # linear keys are absolute rotations: accumulate the relative samples (algorithm 4.1)
    absolute = quat.accumulate(quat.from_axis_angle(rows[:, 1:4], -rows[:, 4]), new_on="left")
    axis, angle = quat.to_axis_angle(absolute)
    lin = ["\t\t\t*CONTROL_ROT_KEY %d\t%.9f\t%.9f\t%.9f\t%.9f" % (t, *a, -g)
           for t, a, g in zip(rows[:, 0], axis, angle)]
    # 3ds Max's exporter writes Bezier rotation keys as *CONTROL_ROT_KEY too (absolute
    # quaternions as axis-angles, no tangents), under *CONTROL_ROT_BEZIER
    for controller in ("*CONTROL_ROT_LINEAR", "*CONTROL_ROT_BEZIER"):
        p = tmp_path / "linear.ase"
        p.write_text(_replace(rom_text, m, controller, lin))
        lin_motion = read_ase(p)
        assert quat.angle(lin_motion.rotations[:, j], rom.rotations[:, j]).max() < 1e-6


def test_position_keys(rom, rom_text, tmp_path):
    node = "Bip01"
    m = _track(rom_text, node, "POS")
    rows = _rows(m.group(1))
    keys = ["\t\t\t*CONTROL_BEZIER_POS_KEY %d\t%.4f\t%.4f\t%.4f\t0 0 0\t0 0 0\t0" % tuple(r) for r in rows]
    p = tmp_path / "bezier.ase"
    p.write_text(_replace(rom_text, m, "*CONTROL_POS_BEZIER", keys))
    assert np.allclose(read_ase(p).translations[:, 0], rom.translations[:, 0], atol=1e-9)
    # TCB position keys: tension, continuity, bias, ease in and out after the value
    keys = ["\t\t\t*CONTROL_TCB_POS_KEY %d\t%.4f\t%.4f\t%.4f\t25.0\t25.0\t25.0\t0.0\t0.0" % tuple(r)
            for r in rows]
    p.write_text(_replace(rom_text, m, "*CONTROL_POS_TCB", keys))
    assert np.allclose(read_ase(p).translations[:, 0], rom.translations[:, 0], atol=1e-9)


def test_version_110_samples_are_absolute(rom, rom_text, tmp_path):
    node = "Bip01 L Hand"
    m = _track(rom_text, node)
    rows = _rows(m.group(1))
    absolute = quat.accumulate(quat.from_axis_angle(rows[:, 1:4], -rows[:, 4]), new_on="left")
    axis, angle = quat.to_axis_angle(absolute)
    lines = ["\t\t\t*CONTROL_ROT_SAMPLE %d\t%.9f\t%.9f\t%.9f\t%.9f" % (t, *a, -g)
             for t, a, g in zip(rows[:, 0], axis, angle)]
    old = _replace(rom_text, m, "*CONTROL_ROT_TRACK", lines).replace("ASCIIEXPORT\t200", "ASCIIEXPORT\t110", 1)
    p = tmp_path / "v110.ase"
    p.write_text(old)
    j = rom.skeleton.index(node)
    assert quat.angle(read_ase(p).rotations[:, j], rom.rotations[:, j]).max() < 1e-6


# --- errors ------------------------------------------------------------------------------

def _broken(tmp_path, text):
    p = tmp_path / "bad.ase"
    p.write_text(text)
    with pytest.raises(FormatError) as e:
        read_ase(p)
    assert "\n" not in str(e.value)
    return e.value


def test_errors_name_the_line(corpus, tmp_path):
    text = (corpus / "ase" / "anim.ASE").read_text()
    assert _broken(tmp_path, "*NOT_ASE\n" + text).line == 1
    e = _broken(tmp_path, text.replace("*TM_ROW2", "*TM_ROWX", 1))
    assert "TM_ROW2" in e.message and e.line is not None
    e = _broken(tmp_path, text.rstrip().rstrip("}"))
    assert "not closed" in e.message
    e = _broken(tmp_path, text.replace("*CONTROL_ROT_TRACK", "*CONTROL_ROT_EULER", 1))
    assert "CONTROL_ROT_EULER" in e.message
    e = _broken(tmp_path, text.replace("*SCENE_TICKSPERFRAME 160", "*SCENE_TICKSPERFRAME 0"))
    assert "ticks" in e.message
    sample = re.search(r"\*CONTROL_POS_SAMPLE \d+\s+\S+", text).group()
    e = _broken(tmp_path, text.replace(sample, sample.rsplit(None, 1)[0] + " nan", 1))
    assert "nan" in e.message and e.line == text[:text.index(sample)].count("\n") + 1


def test_parent_loop(corpus, tmp_path):
    text = (corpus / "ase" / "CameraRollAnimWithChildObject.ase").read_text()
    looped = text.replace('*NODE_NAME "Camera01"\n\t*CAMERA_TYPE',
                          '*NODE_NAME "Camera01"\n\t*NODE_PARENT "Box02"\n\t*CAMERA_TYPE', 1)
    assert looped != text
    assert "ancestor" in _broken(tmp_path, looped).message


def test_an_empty_track_holds_the_node_tm(corpus, tmp_path):
    text = (corpus / "ase" / "anim.ASE").read_text()
    emptied = re.sub(r"(\*CONTROL_POS_TRACK \{).*?(\n\t\t\})", r"\1\2", text, count=1, flags=re.S)
    assert emptied != text
    (tmp_path / "e.ase").write_text(emptied)
    m = read_ase(tmp_path / "e.ase")
    assert m.n_frames == 101 and np.ptp(m.translations[:, 0], axis=0).max() == 0
