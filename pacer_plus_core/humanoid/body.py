"""The parametric pedestrian body: stature, mass and sex in, a simulator-neutral body spec out.

``design_body`` decides every number (segment lengths, geometry, masses, inertias, joint ranges,
PD gains); ``mjcf.py`` and ``urdf.py`` only write that spec in their formats, so the MuJoCo model
and the URDF always agree.

Proportions are the SMPL neutral joint offsets scaled uniformly so that sole-to-vertex equals the
requested stature; masses and inertias are de Leva (1996) fractions of the requested mass; limb
radii grow with mass at fixed stature. The rest pose (all hinges 0) is SMPL's T-pose, so SMPL /
AMASS joint rotations map onto the hinges without retargeting.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.humanoid import anthropometry as an

HEIGHT_RANGE_M = (1.2, 2.2)
MASS_RANGE_KG = (30.0, 200.0)


class Sex(enum.StrEnum):
    """Selects the de Leva table (mass distribution and inertia)."""

    MALE = "male"
    FEMALE = "female"


class GainGroup(enum.StrEnum):
    """PD gain groups (PACER+/PHC grouping of the SMPL joints)."""

    LEGS = "legs"  # hips, knees, ankles
    TOES = "toes"
    SPINE = "spine"  # torso, spine, chest
    UPPER = "upper"  # neck, head, thoraces, shoulders, elbows
    HANDS = "hands"  # wrists, hands


@dataclass(frozen=True)
class Gains:
    """PD gains of one group for the reference 70 kg, 1.72 m body.

    Attributes:
        kp: stiffness (N m / rad) of the gear-1 position actuator.
        kd: damping (N m s / rad), written as joint damping so MuJoCo integrates it implicitly.
        force_limit: actuator torque limit (N m); bounds only the kp term (see perf-probe.md).
    """

    kp: float
    kd: float
    force_limit: float


DEFAULT_GAINS: dict[GainGroup, Gains] = {
    GainGroup.LEGS: Gains(800.0, 80.0, 500.0),
    GainGroup.TOES: Gains(500.0, 50.0, 100.0),
    GainGroup.SPINE: Gains(1000.0, 100.0, 500.0),
    GainGroup.UPPER: Gains(500.0, 50.0, 200.0),
    GainGroup.HANDS: Gains(300.0, 30.0, 60.0),
}
"""kp/kd from PACER+ ``skeleton_local.py::GAINS`` (same in PHC / ProtoMotions); torque limits after
the stable configuration of ``shared/reference/perf-probe.md``."""

GAIN_REFERENCE_MASS = 70.0
GAIN_REFERENCE_HEIGHT = 1.72
ARMATURE = 0.04
"""Hinge armature (kg m^2). PACER+ and PHC use 0.02; at 0.02 the light toes and hands (kp 500 and
300) are past the explicit-stability limit of the kp term at 60 Hz and the feet chatter until the
body falls; 0.04 keeps 60 Hz physics quiet (README, performance). The physics now runs at 120 Hz for
another reason (``conventions.PHYSICS_SUBSTEPS``)."""


def _group(body: str) -> GainGroup:
    base = body[2:] if body[:2] in ("L_", "R_") else body
    if base in ("Hip", "Knee", "Ankle"):
        return GainGroup.LEGS
    if base == "Toe":
        return GainGroup.TOES
    if base in ("Torso", "Spine", "Chest"):
        return GainGroup.SPINE
    if base in ("Wrist", "Hand"):
        return GainGroup.HANDS
    return GainGroup.UPPER


Range = tuple[float, float]

# Anatomical hinge ranges (rad) in the T-pose frame, for the left side and the midline.
# Signs (z-up, x-forward): hip/knee flexion is -y/+y, ankle plantarflexion +y, spine flexion +y,
# left-shoulder +x raises the arm above the T-pose, left-elbow -z flexes the forearm forward.
_RANGES_LEFT: dict[str, tuple[Range, Range, Range]] = {
    "Hip": ((-0.6, 0.9), (-2.3, 0.6), (-0.7, 0.8)),
    "Knee": ((-0.15, 0.15), (-0.05, 2.6), (-0.3, 0.3)),
    "Ankle": ((-0.5, 0.5), (-0.6, 0.9), (-0.5, 0.5)),
    "Toe": ((-0.15, 0.15), (-1.0, 0.5), (-0.15, 0.15)),
    "Torso": ((-0.45, 0.45), (-0.45, 0.8), (-0.55, 0.55)),
    "Spine": ((-0.45, 0.45), (-0.45, 0.8), (-0.55, 0.55)),
    "Chest": ((-0.45, 0.45), (-0.45, 0.8), (-0.55, 0.55)),
    "Neck": ((-0.5, 0.5), (-0.6, 0.8), (-0.9, 0.9)),
    "Head": ((-0.45, 0.45), (-0.5, 0.6), (-0.7, 0.7)),
    "Thorax": ((-0.4, 0.6), (-0.5, 0.5), (-0.6, 0.5)),
    "Shoulder": ((-1.8, 1.6), (-1.6, 1.6), (-2.2, 1.0)),
    "Elbow": ((-0.6, 0.6), (-1.7, 1.7), (-2.7, 0.1)),
    "Wrist": ((-0.9, 0.9), (-1.2, 1.2), (-1.0, 1.0)),
    "Hand": ((-0.6, 0.6), (-0.5, 0.5), (-0.6, 0.6)),
}


def joint_ranges(body: str) -> tuple[Range, Range, Range]:
    """Hinge ranges (x, y, z) of a non-root body; the right side mirrors the left.

    Mirroring through the sagittal (x-z) plane negates rotations about x and z and keeps y.
    """
    if body.startswith("R_"):
        (xl, xh), y, (zl, zh) = _RANGES_LEFT[body[2:]]
        return (-xh, -xl), y, (-zh, -zl)
    return _RANGES_LEFT[body[2:] if body.startswith("L_") else body]


@dataclass(frozen=True)
class BodyParams:
    """What a user chooses about a pedestrian's body.

    Attributes:
        height: stature, sole to vertex (m), 1.2-2.2.
        mass: total mass (kg), 30-200.
        sex: selects the de Leva mass distribution.
    """

    height: float = 1.72
    mass: float = 68.0
    sex: Sex = Sex.MALE

    def __post_init__(self) -> None:
        """Validate, with the valid range in the message."""
        lo, hi = HEIGHT_RANGE_M
        if not (isinstance(self.height, int | float) and lo <= self.height <= hi):
            raise ValueError(f"height must be within {lo}-{hi} m, got {self.height}")
        lo, hi = MASS_RANGE_KG
        if not (isinstance(self.mass, int | float) and lo <= self.mass <= hi):
            raise ValueError(f"mass must be within {lo:g}-{hi:g} kg, got {self.mass}")
        try:
            object.__setattr__(self, "sex", Sex(self.sex))
        except ValueError:
            raise ValueError(f"sex must be one of: male, female; got {self.sex!r}") from None


class GeomKind(enum.StrEnum):
    """Collision/visual primitive of a link."""

    SPHERE = "sphere"
    CAPSULE = "capsule"
    BOX = "box"


@dataclass(frozen=True)
class Geom:
    """A primitive in its link's frame (the joint frame, world-aligned in the rest pose).

    Attributes:
        kind: sphere, capsule or box.
        pos: centre (m).
        size: sphere (r,), capsule (r, half_length), box (hx, hy, hz).
        axis: unit direction of a capsule's segment (None otherwise).
    """

    kind: GeomKind
    pos: tuple[float, float, float]
    size: tuple[float, ...]
    axis: tuple[float, float, float] | None = None

    def endpoints(self) -> tuple[np.ndarray, np.ndarray]:
        """Capsule segment ends ``(p0, p1)`` in the link frame."""
        assert self.kind is GeomKind.CAPSULE and self.axis is not None
        c, a = np.array(self.pos), np.array(self.axis)
        return c - a * self.size[1], c + a * self.size[1]


@dataclass(frozen=True)
class Link:
    """One of the 24 bodies.

    Attributes:
        name: body name (``conventions.BODY_NAMES``).
        parent: parent body name, None for the pelvis.
        offset: joint position in the parent's frame (m).
        geom: its primitive.
        mass: kg.
        com: centre of mass in the link frame (m).
        inertia: principal moments about the CM along the link axes (kg m^2).
        ranges: hinge ranges (x, y, z) in rad; empty for the root.
        gains: PD gains already scaled to this body.
    """

    name: str
    parent: str | None
    offset: tuple[float, float, float]
    geom: Geom
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]
    ranges: tuple[Range, ...] = ()
    gains: Gains | None = None


@dataclass(frozen=True)
class BodySpec:
    """A designed body: everything the MJCF and URDF writers need.

    Attributes:
        params: the requested parameters.
        scale: uniform scale applied to the SMPL proportions.
        links: the 24 links in ``BODY_NAMES`` order.
        pelvis_height: pelvis joint height above the soles in the rest pose (m).
        stature: sole-to-vertex height of the rest pose (m).
    """

    params: BodyParams
    scale: float
    links: tuple[Link, ...]
    pelvis_height: float
    stature: float
    exclude_pairs: tuple[tuple[str, str], ...] = field(default=())

    @property
    def total_mass(self) -> float:
        """Sum of link masses (kg)."""
        return float(sum(link.mass for link in self.links))

    def link(self, name: str) -> Link:
        """The link called ``name``."""
        return self.links[cv.BODY_INDEX[name]]


# How the de Leva segments are shared among the 24 bodies: (segment, share of its mass).
_MASS_SHARES: dict[str, tuple[str, float]] = {
    "Pelvis": ("lower_trunk", 1.0),
    "Torso": ("mid_trunk", 0.5),
    "Spine": ("mid_trunk", 0.5),
    "Chest": ("upper_trunk", 0.85),
    "Thorax": ("upper_trunk", 0.075),  # each side; clavicle/scapula region
    "Neck": ("head", 0.2),
    "Head": ("head", 0.8),
    "Shoulder": ("upper_arm", 1.0),
    "Elbow": ("forearm", 1.0),
    "Wrist": ("hand", 0.6),  # palm
    "Hand": ("hand", 0.4),  # fingers
    "Hip": ("thigh", 1.0),
    "Knee": ("shank", 1.0),
    "Ankle": ("foot", 0.8),
    "Toe": ("foot", 0.2),
}

# Long bones whose CM is placed at de Leva's fraction along the bone; others at the geom centre.
_LONG_BONES = {"Hip": "Knee", "Knee": "Ankle", "Shoulder": "Elbow", "Elbow": "Wrist"}


def _base(name: str) -> str:
    return name[2:] if name[:2] in ("L_", "R_") else name


def _symmetric_offsets() -> dict[str, np.ndarray]:
    """SMPL offsets made left/right symmetric: pairs averaged, midline bodies centred (y = 0).

    SMPL's mean shape is a few millimetres asymmetric (the right ankle sits 7 mm lower); a
    symmetric body keeps both soles on one plane and makes mirrored motion exact.
    """
    flip = np.array([1.0, -1.0, 1.0])
    out: dict[str, np.ndarray] = {}
    for name, off in an.SMPL_OFFSETS_ZUP.items():
        off = np.array(off)
        if name.startswith(("L_", "R_")):
            other = np.array(an.SMPL_OFFSETS_ZUP[("R_" if name[0] == "L" else "L_") + name[2:]])
            out[name] = 0.5 * (off + other * flip)
        else:
            out[name] = off * np.array([1.0, 0.0, 1.0])
    return out


OFFSETS = _symmetric_offsets()
"""Unit-scale joint offsets (m) of the body, parent-relative, z-up."""


def _child_of(name: str) -> str | None:
    idx = cv.BODY_INDEX[name]
    children = [cv.BODY_NAMES[i] for i, p in enumerate(cv.PARENTS) if p == idx]
    return children[0] if len(children) == 1 else None


TOE_LENGTH = 0.05
"""Toe box length past the toe (metatarsal) joint at unit scale (m)."""


def _foot_geoms(side: str, s: float, ankle_height: float) -> tuple[Geom, Geom]:
    """Foot (heel to toe joint) and toe boxes whose bottoms lie exactly on the sole plane."""
    toe = OFFSETS[f"{side}_Toe"] * s
    foot_len = an.WINTER_FOOT_LENGTH * s * UNIT_STATURE
    heel_x = toe[0] + TOE_LENGTH * s - foot_len
    top = 0.035 * s
    sole = -ankle_height
    foot = Geom(
        GeomKind.BOX,
        (0.5 * (heel_x + toe[0]), 0.5 * toe[1], 0.5 * (top + sole)),
        (0.5 * (toe[0] - heel_x), 0.045 * s, 0.5 * (top - sole)),
    )
    toe_top = 0.025 * s
    toe_sole = sole - toe[2]  # sole height in the toe joint's frame
    toe_box = Geom(
        GeomKind.BOX,
        (0.5 * TOE_LENGTH * s, 0.0, 0.5 * (toe_top + toe_sole)),
        (0.5 * TOE_LENGTH * s, 0.045 * s, 0.5 * (toe_top - toe_sole)),
    )
    return foot, toe_box


def _capsule(p0: np.ndarray, p1: np.ndarray, radius: float, trim: float) -> Geom:
    d = p1 - p0
    length = float(np.linalg.norm(d))
    axis = d / length
    half = 0.5 * length * (1.0 - 2.0 * trim)
    c = 0.5 * (p0 + p1)
    return Geom(GeomKind.CAPSULE, tuple(c), (radius, half), tuple(axis))


def _lateral_capsule(centre: np.ndarray, radius: float, half: float) -> Geom:
    return Geom(GeomKind.CAPSULE, tuple(centre), (radius, half), (0.0, 1.0, 0.0))


def _geom(name: str, s: float, w: float, ankle_height: float) -> Geom:
    """The primitive of one body, in its joint frame."""
    base = _base(name)
    side = name[:1]
    child = _child_of(name)
    child_off = OFFSETS[child] * s if child else None
    if base == "Pelvis":
        # A lateral capsule between the hip joints reads as hips better than PHC's sphere.
        hip_y = OFFSETS["L_Hip"][1] * s
        centre = np.array([0.0, 0.0, 0.3 * OFFSETS["L_Hip"][2] * s])
        return _lateral_capsule(centre, an.SMPL_RADII["Pelvis"] * s * w, 0.7 * hip_y)
    if base == "Ankle":
        return _foot_geoms(side, s, ankle_height)[0]
    if base == "Toe":
        return _foot_geoms(side, s, ankle_height)[1]
    if base == "Head":
        return Geom(GeomKind.SPHERE, (0.02 * s, 0.0, 0.09 * s), (0.10 * s,))
    if base in ("Torso", "Spine"):
        return _lateral_capsule(0.5 * child_off, an.SMPL_RADII[base] * s * w, 0.05 * s * w)
    if base == "Chest":
        neck = OFFSETS["Neck"] * s
        centre = np.array([0.0, 0.0, 0.45 * neck[2]])
        return _lateral_capsule(centre, an.SMPL_RADII["Chest"] * s * w, 0.06 * s * w)
    if base == "Hand":
        half_y = 0.0585 * s
        direction = 1.0 if side == "L" else -1.0
        return Geom(GeomKind.BOX, (0.0, direction * half_y, 0.0), (0.045 * s, half_y, 0.0158 * s))
    radius = an.SMPL_RADII[base] * s * (1.0 if base == "Wrist" else w)
    trim = 0.1 if base in ("Thorax", "Wrist", "Neck") else 0.15
    return _capsule(np.zeros(3), child_off, radius, trim)


def _inertia(base: str, seg: an.Segment, mass: float, length: float) -> tuple[float, float, float]:
    """Principal moments (about link x, y, z) from de Leva radii of gyration."""
    i_sag = mass * (seg.r_sag * length) ** 2
    i_trans = mass * (seg.r_trans * length) ** 2
    i_long = mass * (seg.r_long * length) ** 2
    if base in ("Thorax", "Shoulder", "Elbow", "Wrist", "Hand"):  # bones along y in the T-pose
        return (i_trans, i_long, i_sag)
    if base in ("Ankle", "Toe"):  # bones along x
        return (i_long, i_sag, i_trans)
    return (i_trans, i_sag, i_long)  # vertical bones and the trunk


def _unit_stature() -> float:
    """Sole-to-vertex height of the unscaled (s = 1) rest pose."""
    head_z = sum(OFFSETS[b][2] for b in ("Torso", "Spine", "Chest", "Neck", "Head"))
    ankle_z = sum(OFFSETS[b][2] for b in ("L_Hip", "L_Knee", "L_Ankle"))
    head = _geom("Head", 1.0, 1.0, 0.0)
    vertex = head_z + head.pos[2] + head.size[0]
    # ankle height is a fraction of stature, so stature = vertex - ankle_z + a*stature.
    return (vertex - ankle_z) / (1.0 - an.WINTER_ANKLE_HEIGHT)


UNIT_STATURE = _unit_stature()


def _exclude_pairs() -> tuple[tuple[str, str], ...]:
    """Body pairs whose contacts are ignored: all pairs within two steps in the tree.

    Parent-child contacts are already filtered by MuJoCo; grandparents and siblings overlap at
    the joints of this capsule body (hips with torso, thoraces with neck) and would fight the PD.
    """
    depth_two: set[tuple[str, str]] = set()
    names = cv.BODY_NAMES
    for i, pi in enumerate(cv.PARENTS):
        if pi < 0:
            continue
        gp = cv.PARENTS[pi]
        if gp >= 0:
            depth_two.add((names[gp], names[i]))
        for j, pj in enumerate(cv.PARENTS):
            if j > i and pj == pi:
                depth_two.add((names[i], names[j]))
    return tuple(sorted(depth_two))


def design_body(params: BodyParams) -> BodySpec:
    """Decide every number of a pedestrian body.

    Args:
        params: stature, mass and sex (validated by ``BodyParams``).

    Returns:
        The spec, with links in ``BODY_NAMES`` order. Total mass equals ``params.mass`` and the
        rest-pose stature equals ``params.height`` (both to float precision).
    """
    s = params.height / UNIT_STATURE
    w = math.sqrt(params.mass / (an.SMPL_REFERENCE_MASS * s**3))
    w = min(max(w, 0.75), 1.5)
    ankle_height = an.WINTER_ANKLE_HEIGHT * params.height
    table = an.DE_LEVA[params.sex.value]
    length_scale = params.height / an.DE_LEVA_REFERENCE_STATURE[params.sex.value]
    # The published fractions sum to 1 within rounding (female: 0.9999); normalise exactly.
    total_fraction = sum(table[seg].mass * share for seg, share in (_MASS_SHARES[_base(n)] for n in cv.BODY_NAMES))
    gain_scale = (params.mass / GAIN_REFERENCE_MASS) * (params.height / GAIN_REFERENCE_HEIGHT) ** 2

    links: list[Link] = []
    for idx, name in enumerate(cv.BODY_NAMES):
        base = _base(name)
        parent = None if cv.PARENTS[idx] < 0 else cv.BODY_NAMES[cv.PARENTS[idx]]
        offset = (0.0, 0.0, 0.0) if parent is None else tuple(OFFSETS[name] * s)
        geom = _geom(name, s, w, ankle_height)
        seg_name, share = _MASS_SHARES[base]
        seg = table[seg_name]
        mass = seg.mass * share * params.mass / total_fraction
        if base in _LONG_BONES:
            child = (OFFSETS[name[:2] + _LONG_BONES[base]]) * s
            com = tuple(seg.cm * child)
            length = float(np.linalg.norm(child))
        else:
            com = geom.pos
            length = seg.length * length_scale * (share if share < 1.0 else 1.0)
        ranges: tuple[Range, ...] = ()
        gains = None
        if parent is not None:
            ranges = joint_ranges(name)
            g = DEFAULT_GAINS[_group(name)]
            gains = Gains(g.kp * gain_scale, g.kd * gain_scale, g.force_limit * gain_scale)
        links.append(
            Link(name, parent, offset, geom, mass, com, _inertia(base, seg, mass, length), ranges, gains)
        )

    pelvis_height = ankle_height - sum(OFFSETS[b][2] for b in ("L_Hip", "L_Knee", "L_Ankle")) * s
    return BodySpec(params, s, tuple(links), pelvis_height, params.height, _exclude_pairs())
