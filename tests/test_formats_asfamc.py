"""ASF/AMC: the CMU files, the Acclaim transform chain as an independent reference, the
mismatched pair, the ASF lookup and the errors."""

import numpy as np
import pytest

from mocapterm import FormatError, io
from mocapterm.errors import MocaptermWarning
from mocapterm.formats.asfamc import find_asf, parse_asf, read_amc


def _rot(axis: str, degrees: float) -> np.ndarray:
    c, s = np.cos(np.deg2rad(degrees)), np.sin(np.deg2rad(degrees))
    i = "xyz".index(axis)
    m = np.eye(3)
    j, k = (i + 1) % 3, (i + 2) % 3            # cyclic, so each is a right-handed turn
    m[j, j], m[j, k], m[k, j], m[k, k] = c, -s, s, c
    return m


def _euler(x, y, z, order="XYZ") -> np.ndarray:
    """Rotations applied in `order`, first letter first."""
    m = np.eye(3)
    for a in order:
        m = _rot(a.lower(), {"X": x, "Y": y, "Z": z}[a]) @ m
    return m


def _acclaim_positions(asf_path, amc_path, frame: int) -> dict:
    """Bone end points of one AMC frame by the Acclaim recipe, with 3x3 matrices:
    W_b = W_parent C_b M_b C_b^-1, end_b = end_parent + length_b W_b direction_b."""
    asf = parse_asf(asf_path)
    lines = amc_path.read_text().splitlines()
    starts = [i for i, ln in enumerate(lines) if ln.strip().isdigit()]
    values = {}
    for ln in lines[starts[frame] + 1:starts[frame + 1]]:
        toks = ln.split()
        values[toks[0]] = [float(x) for x in toks[1:]]
    root = dict(zip(asf.root_order, values["root"]))
    world = {"root": _euler(root["rx"], root["ry"], root["rz"], asf.root_axis)}
    end = {"root": np.array([root["tx"], root["ty"], root["tz"]])}
    parent = {c: p for p, cs in asf.children.items() for c in cs}
    order = []
    todo = list(asf.children.get("root", []))
    while todo:
        b = todo.pop(0)
        order.append(b)
        todo += asf.children.get(b, [])
    for b in order:
        bone = asf.bones[b]
        angles = dict(zip(bone.dof, values.get(b, [])))
        c = _euler(*bone.axis, bone.axis_order)
        m = _euler(angles.get("rx", 0.0), angles.get("ry", 0.0), angles.get("rz", 0.0), bone.axis_order)
        world[b] = world[parent[b]] @ c @ m @ c.T
        end[b] = end[parent[b]] + bone.length * world[b] @ bone.direction
    return end


@pytest.mark.parametrize("stem", ["zombie", "backflip"])
def test_matches_the_acclaim_recipe(corpus, stem):
    asf, amc = corpus / "asfamc" / f"{stem}.asf", corpus / "asfamc" / f"{stem}.amc"
    motion = io.load(amc)
    pos = motion.world_positions(include_end_sites=True)
    sk = motion.skeleton
    ends = {j: sk.n_joints + k for k, j in enumerate(sk.end_sites)}
    for frame in (0, motion.n_frames // 2):
        ref = _acclaim_positions(asf, amc, frame)
        for b, p in ref.items():
            if b == "root":
                assert np.allclose(pos[frame, 0], p, atol=1e-6)
                continue
            children = sk.children(sk.index(b))
            where = ends[sk.index(b)] if not children else children[0]
            assert np.allclose(pos[frame, where], p, atol=1e-6), (b, frame)


def test_cmu_files(corpus):
    for stem, frames in (("zombie", 1558), ("backflip", 247)):
        m = io.load(corpus / "asfamc" / f"{stem}.amc")
        assert (m.n_frames, m.n_joints, m.fps, m.skeleton.units) == (frames, 31, 120.0, "cmu")
        assert m.meta["fps_assumed"] and len(m.skeleton.end_sites) == 7
        info = io.info(corpus / "asfamc" / f"{stem}.amc")
        assert (info.frames, info.joints, info.units, info.channels) == (frames, 31, "cmu", m.n_channels)


def test_person_proportions(corpus):
    m = io.load(corpus / "asfamc" / "zombie.amc")
    pos = m.world_positions()
    names = m.skeleton.names
    y = pos[..., 1]
    height_m = (np.median(y[:, names.index("head")]) - np.median(y.min(axis=1))) * 0.0254 / 0.45
    assert 1.3 < height_m < 2.0
    assert np.mean(y[:, names.index("head")] > y[:, 0]) > 0.95


def test_asf_alone_is_its_rest_pose(corpus):
    m = io.load(corpus / "asfamc" / "12.asf")
    assert m.n_frames == 1 and m.n_joints == 31
    assert np.allclose(m.world_positions()[0], m.skeleton.rest_positions())


def test_mismatched_pair_reads_when_the_bones_match(corpus):
    motion = read_amc(corpus / "asfamc" / "02_01.amc", asf=corpus / "asfamc" / "12.asf")
    assert motion.n_frames == 343
    loaded = io.load(corpus / "asfamc" / "02_01.amc", asf=corpus / "asfamc" / "12.asf")
    assert any("TakeoMonday" in w for w in loaded.meta["warnings"])


def test_mismatched_pair_fails_clearly_when_they_do_not(corpus, tmp_path):
    asf = (corpus / "asfamc" / "12.asf").read_text()
    (tmp_path / "other.asf").write_text(asf.replace("name lradius", "name lforearm")
                                        .replace("lhumerus lradius", "lhumerus lforearm")
                                        .replace("lradius lwrist", "lforearm lwrist"))
    with pytest.raises(FormatError) as e:
        read_amc(corpus / "asfamc" / "02_01.amc", asf=tmp_path / "other.asf")
    assert "'lradius' is not in other.asf" in e.value.message and e.value.line == 21
    fewer = asf.replace("dof rx ry rz\n    limits (-160.0 20.0)", "dof rx ry\n    limits (-160.0 20.0)", 1)
    assert fewer != asf
    (tmp_path / "fewer.asf").write_text(fewer)
    with pytest.raises(FormatError) as e:
        read_amc(corpus / "asfamc" / "02_01.amc", asf=tmp_path / "fewer.asf")
    assert "expected 2 values for 'lfemur'" in e.value.message


def test_amc_without_its_asf(corpus):
    with pytest.raises(FormatError) as e:
        io.load(corpus / "asfamc" / "02_01.amc")
    assert "02.asf" in e.value.message and "asf=" in e.value.message


def test_asf_lookup(tmp_path):
    amc = tmp_path / "07_12.amc"
    amc.write_text("#!OML:ASF C:\\data\\Subject7.ASF\n:FULLY-SPECIFIED\n")
    assert find_asf(amc, amc.read_bytes())[0] is None
    (tmp_path / "subject7.asf").write_text("")
    assert find_asf(amc, amc.read_bytes())[0].name == "subject7.asf"
    (tmp_path / "07.ASF").write_text("")
    assert find_asf(amc, amc.read_bytes())[0].name == "07.ASF"


def test_amc_errors_name_the_line(corpus, tmp_path):
    (tmp_path / "z.asf").write_bytes((corpus / "asfamc" / "zombie.asf").read_bytes())
    lines = (corpus / "asfamc" / "zombie.amc").read_text().splitlines()
    bad = list(lines)
    bad[10] = bad[10] + " 1.0"
    (tmp_path / "z.amc").write_text("\n".join(bad) + "\n")
    with pytest.raises(FormatError) as e:
        io.load(tmp_path / "z.amc")
    assert e.value.line == 11
    bad = list(lines)
    bad[40] = bad[40].split()[0] + " 1e999 2 3"
    (tmp_path / "z.amc").write_text("\n".join(bad) + "\n")
    with pytest.raises(FormatError) as e:
        io.load(tmp_path / "z.amc")
    assert "not finite" in e.value.message or "values" in e.value.message


def test_asf_errors(corpus, tmp_path):
    asf = (corpus / "asfamc" / "12.asf").read_text()
    cases = [(asf.replace(":hierarchy", ":nothing"), ":hierarchy"),
             (asf.replace("dof rx ry rz", "dof rx ry rz l", 1), "not supported"),
             (asf.replace("direction 0.34202 -0.939693 0", "direction 0.34 x 0", 1), "direction"),
             (asf.replace("lfemur ltibia", "lfemur lshin", 1), "lshin")]
    for text, words in cases:
        p = tmp_path / "bad.asf"
        p.write_text(text)
        with pytest.raises(FormatError) as e:
            io.load(p)
        assert words in str(e.value)


def test_to_bvh_keeps_world_positions(corpus, tmp_path):
    m = io.load(corpus / "asfamc" / "backflip.amc")
    io.save(m, tmp_path / "b.bvh")
    back = io.load(tmp_path / "b.bvh")
    err = np.abs(back.world_positions(True) - m.world_positions(True)).max()
    assert err < 1e-4 * m.skeleton.rest_height()


def test_asf_found_by_a_prefix_of_the_amc_name(corpus, tmp_path):
    """charleston.asf beside charleston1.amc (and no file named like the take)."""
    import shutil
    import warnings
    shutil.copyfile(corpus / "asfamc" / "backflip.asf", tmp_path / "charleston.asf")
    shutil.copyfile(corpus / "asfamc" / "zombie.asf", tmp_path / "char.asf")      # shorter prefix
    shutil.copyfile(corpus / "asfamc" / "zombie.asf", tmp_path / "other.asf")
    amc = tmp_path / "charleston1.amc"
    shutil.copyfile(corpus / "asfamc" / "backflip.amc", amc)
    assert find_asf(amc, amc.read_bytes())[0].name == "charleston.asf"
    with warnings.catch_warnings():
        warnings.simplefilter("error", MocaptermWarning)       # its own skeleton: no warning
        motion = io.load(amc)
    assert motion.skeleton.meta["asf"].endswith("charleston.asf")
    assert io.info(amc).frames == motion.n_frames


def test_asf_found_as_the_only_one_in_the_folder(corpus, tmp_path):
    import shutil
    shutil.copyfile(corpus / "asfamc" / "backflip.asf", tmp_path / "skeleton.asf")
    amc = tmp_path / "take.amc"
    amc.write_bytes((corpus / "asfamc" / "backflip.amc").read_bytes().split(b"\n", 1)[1])   # no #!OML line
    assert io.load(amc).skeleton.meta["asf"].endswith("skeleton.asf")
    (tmp_path / "second.asf").write_bytes(b"")
    with pytest.raises(FormatError, match="no skeleton file beside it"):
        io.load(amc)
