"""Which joint (or which markers) of a clip is the body's hip, head, left hand, ...

Descriptors compare clips of different skeletons, so they use a small canonical body
(``CANONICAL``: the root, the head, and each side's shoulder, elbow, hand, hip, knee and
foot). A :class:`JointMap` names, for one naming convention (CMU, Mixamo, Bandai, DAZ,
3ds Max Biped, ASF, Vicon's Plug-in Gait markers, ...), the joints or markers that stand for
each canonical point. Plugins add conventions through the ``register_joint_maps`` hook; the
built-in ones below are registered the same way (``mocapterm.library.insight_commands``).

Names are compared after :func:`normalise`: the namespace (``Beta:``, ``mixamorig:``) is
dropped, case is ignored and so are spaces, underscores, dots and hyphens, so one entry
``leftarm`` matches ``LeftArm``, ``Left_Arm`` and ``mixamorig:LeftArm``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cached_property

CANONICAL = ("root", "head", "lshoulder", "rshoulder", "lelbow", "relbow", "lhand", "rhand",
             "lhip", "rhip", "lknee", "rknee", "lfoot", "rfoot")
# A clip is described only when its map finds at least these (the rest may be estimated).
REQUIRED = ("root", "lhand", "rhand", "lfoot", "rfoot")
MIN_FOUND = 11

_SEPARATORS = re.compile(r"[\s_.\-]+")


def normalise(name: str) -> str:
    """A name as maps compare it: no namespace, lower case, no separators."""
    local = re.split(r"[:|]", name)[-1]
    return _SEPARATORS.sub("", local).lower()


@dataclass(frozen=True)
class JointMap:
    """One naming convention. ``points`` maps a canonical point (see ``CANONICAL``) to the
    names that stand for it: for a skeleton the first name present is used; for markers
    (``kind="markers"``) every present marker of the tuple is averaged (a head is its four
    head markers' centre)."""

    name: str
    kind: str                                   # "skeleton" or "markers"
    points: dict[str, tuple[str, ...]] = field(default_factory=dict)

    def resolve(self, names: list[str]) -> dict[str, list[int]]:
        """canonical point -> indices into ``names`` (one for a skeleton, all present for
        markers); points the clip lacks are left out."""
        return self.resolve_index(name_index(names))

    @cached_property
    def _normalised(self) -> dict[str, tuple[str, ...]]:
        return {point: tuple(map(normalise, names)) for point, names in self.points.items()}

    def resolve_index(self, index: dict[str, int], kind: str | None = None) -> dict[str, list[int]]:
        """``resolve`` for names already normalised (``name_index``); ``kind`` is what the
        clip is (markers average all present names, a skeleton takes the first)."""
        every = (kind or self.kind) == "markers"
        out = {}
        for point, candidates in self._normalised.items():
            found = [index[c] for c in candidates if c in index]
            if found:
                out[point] = found if every else found[:1]
        return out


def name_index(names: list[str]) -> dict[str, int]:
    """normalised name -> the first index it has in ``names``."""
    index: dict[str, int] = {}
    for i, n in enumerate(names):
        index.setdefault(normalise(n), i)
    return index


def problem(obj) -> str | None:
    """Why ``obj`` is not a usable joint map (None if it is): the registry's check."""
    if getattr(obj, "kind", None) not in ("skeleton", "markers"):
        return "kind must be 'skeleton' or 'markers'"
    points = getattr(obj, "points", None)
    if not isinstance(points, dict) or not points:
        return "points must be a non-empty dict of canonical point -> names"
    unknown = sorted(set(points) - set(CANONICAL))
    if unknown:
        return f"unknown canonical points {', '.join(unknown)} (expected some of {', '.join(CANONICAL)})"
    if not all(isinstance(v, tuple) and v and all(isinstance(s, str) for s in v) for v in points.values()):
        return "each point must map to a non-empty tuple of names"
    if not callable(getattr(obj, "resolve", None)):
        return "missing method resolve"
    return None


def best_map(maps, names: list[str], kind: str) -> tuple[str, dict[str, list[int]]] | None:
    """The map that finds the most canonical points among ``names`` (the first in
    precedence order on a tie), with what it found; None when no map finds enough to
    describe the clip (``REQUIRED`` and ``MIN_FOUND`` points). A skeleton is named by
    skeleton maps only; markers by marker maps, or by a skeleton map when the markers are
    joint positions (a skeleton exported as a TRC keeps its joint names)."""
    best = None
    index = name_index(names)
    for m in maps:
        if m.kind != kind and not (kind == "markers" and m.kind == "skeleton"):
            continue
        found = m.resolve_index(index) if hasattr(m, "resolve_index") else m.resolve(names)
        if best is None or len(found) > len(best[1]):
            best = (m.name, found)
    if best is None or len(best[1]) < MIN_FOUND or not all(p in best[1] for p in REQUIRED):
        return None
    return best


def _both(point: str, *left: str) -> dict[str, tuple[str, ...]]:
    """{"lPOINT": left names, "rPOINT": the same with Left->Right, L->R} for names written
    with a marker ``{L}`` / ``{Left}`` where the side goes."""
    return {"l" + point: tuple(n.format(L="L", Left="Left", l="l", left="left") for n in left),
            "r" + point: tuple(n.format(L="R", Left="Right", l="r", left="right") for n in left)}


def _table(name: str, kind: str, root: tuple[str, ...], head: tuple[str, ...], **sides) -> JointMap:
    points = {"root": root, "head": head}
    for point, names in sides.items():
        points.update(_both(point, *names))
    return JointMap(name, kind, points)


BUILTIN_MAPS: tuple[JointMap, ...] = (
    # CMU (cgspeed BVH), Mixamo, Brekel, MotionBuilder: the shoulder joint is "LeftArm".
    _table("cmu-mixamo", "skeleton", ("Hips", "Hip", "pelvis"), ("Head",),
           shoulder=("{Left}Arm",), elbow=("{Left}ForeArm",), hand=("{Left}Hand",),
           hip=("{Left}UpLeg",), knee=("{Left}Leg",), foot=("{Left}Foot",)),
    # Perfume, Boxing, biomechanics-style BVH (and CMU 131/94): Shoulder, Elbow, Wrist.
    _table("perfume-biomech", "skeleton", ("Hips", "Hip", "Pelvis"), ("Head",),
           shoulder=("{Left}Shoulder",), elbow=("{Left}Elbow",), hand=("{Left}Wrist", "{Left}Hand"),
           hip=("{Left}Hip",), knee=("{Left}Knee",), foot=("{Left}Ankle", "{Left}Foot")),
    # Bandai-Namco research motion, Unity humanoid style: UpperArm_L, LowerLeg_R.
    _table("bandai", "skeleton", ("Hips",), ("Head",),
           shoulder=("UpperArm_{L}", "{Left}UpperArm"), elbow=("LowerArm_{L}", "{Left}LowerArm"),
           hand=("Hand_{L}", "{Left}Hand"), hip=("UpperLeg_{L}", "{Left}UpperLeg"),
           knee=("LowerLeg_{L}", "{Left}LowerLeg"), foot=("Foot_{L}", "{Left}Foot")),
    # DAZ / Poser (the CMU conversions in the ACL and salsa files): lShldr, rShin.
    _table("daz-poser", "skeleton", ("hip", "hips"), ("head",),
           shoulder=("{l}Shldr",), elbow=("{l}ForeArm",), hand=("{l}Hand",),
           hip=("{l}Thigh",), knee=("{l}Shin",), foot=("{l}Foot",)),
    # CMU ASF/AMC and BVH exported from it: bones named after the bone (humerus, femur).
    _table("asf", "skeleton", ("root",), ("head",),
           shoulder=("{l}humerus",), elbow=("{l}radius",), hand=("{l}wrist", "{l}hand"),
           hip=("{l}femur",), knee=("{l}tibia",), foot=("{l}foot",)),
    # 3ds Max Biped, English and German node names.
    _table("biped", "skeleton", ("Bip01 Pelvis", "Bip01 Becken", "Bip01"), ("Bip01 Head", "Bip01 Kopf"),
           shoulder=("Bip01 {L} UpperArm", "Bip01 {L} Oberarm"),
           elbow=("Bip01 {L} Forearm", "Bip01 {L} Unterarm"), hand=("Bip01 {L} Hand",),
           hip=("Bip01 {L} Thigh", "Bip01 {L} Oberschenkel"),
           knee=("Bip01 {L} Calf", "Bip01 {L} Unterschenkel"),
           foot=("Bip01 {L} Foot", "Bip01 {L} Fu_", "Bip01 {L} Fuß")),
    # Vicon Plug-in Gait and its relatives (MOTEK, BTK's gait samples): averaged markers.
    _table("vicon-plug-in-gait", "markers",
           ("LASI", "RASI", "LPSI", "RPSI", "LFWT", "RFWT", "LBWT", "RBWT", "SACR", "VSAC"),
           ("LFHD", "RFHD", "LBHD", "RBHD"),
           shoulder=("{L}SHO",), elbow=("{L}ELB",), hand=("{L}WRA", "{L}WRB", "{L}WRI"),
           hip=("{L}ASI", "{L}PSI", "{L}FWT", "{L}BWT"), knee=("{L}KNE",),
           foot=("{L}ANK", "{L}HEE")),
    # The long names of BTK's TRC gait sample (R.Shoulder, L.ASIS, ...).
    _table("long-marker-names", "markers", ("L.ASIS", "R.ASIS", "V.Sacral"), ("Head", "C7"),
           shoulder=("{L}.Shoulder",), elbow=("{L}.Elbow",), hand=("{L}.Wrist",),
           hip=("{L}.ASIS",), knee=("{L}.Knee",), foot=("{L}.Ankle", "{L}.Heel")),
)


def registered_maps(plugins=None) -> list[JointMap]:
    """Every joint map the plugins register through ``register_joint_maps``, in precedence
    order (``Plugins.rank``: a preferred plugin's convention wins a tie). An object that is
    not a usable map is refused and recorded as the plugin's failure; a plugin whose hook
    raises keeps none of its maps."""
    from ..plugins.manager import PluginFailure, get_plugins
    plugins = plugins if plugins is not None else get_plugins()
    got: list[tuple[str, JointMap]] = []

    def make_kwargs(plugin_name):
        def register(obj):
            why = problem(obj)
            if why:
                plugins.failures.append(PluginFailure(
                    plugin_name, "register_joint_maps", f"registered {obj!r} as a joint map, refused: {why}"))
                return
            got.append((plugin_name, obj))
        return {"register": register}

    failed = plugins.call_each("register_joint_maps", make_kwargs)
    return [m for plugin, m in got if plugin not in failed]
