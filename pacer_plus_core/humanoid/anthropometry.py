"""Published anthropometry the body builder is made from (facts, with sources).

* de Leva, P. (1996). Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters.
  J. Biomechanics 29(9), 1223-1230, table 4: segment mass fractions, CM positions (fraction of
  length from the proximal endpoint), radii of gyration (fraction of length) and mean lengths for
  the male (1.741 m, 73.0 kg) and female (1.735 m, 61.9 kg) reference subjects. Values as collected
  in ``shared/reference/anthropometry.md`` (cross-checked in several public tables).
* Winter, D. A. Biomechanics and Motor Control of Human Movement, Fig. 4.1 (after Drillis &
  Contini): ankle height 0.039 H, foot length 0.152 H.
* SMPL neutral mean-shape (beta = 0) joint offsets, parent-relative, in the z-up frame of PHC /
  ProtoMotions ``smpl_humanoid.xml``; collision radii of the same files. Numbers only.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Segment:
    """One de Leva segment row.

    Attributes:
        mass: fraction of total body mass.
        cm: centre of mass from the proximal (first) endpoint, fraction of length.
        r_sag: radius of gyration about the sagittal axis (fraction of length).
        r_trans: radius of gyration about the transverse axis.
        r_long: radius of gyration about the longitudinal axis.
        length: mean segment length of the reference subject (m).
    """

    mass: float
    cm: float
    r_sag: float
    r_trans: float
    r_long: float
    length: float


DE_LEVA_REFERENCE_STATURE = {"male": 1.741, "female": 1.735}
DE_LEVA_REFERENCE_MASS = {"male": 73.0, "female": 61.9}

# Trunk is split into its three sub-segments (upper / mid / lower), whose masses sum to the trunk's.
DE_LEVA: dict[str, dict[str, Segment]] = {
    "male": {
        "head": Segment(0.0694, 0.5002, 0.303, 0.315, 0.261, 0.2429),  # VERT-CERV (head + neck)
        "upper_trunk": Segment(0.1596, 0.2999, 0.716, 0.454, 0.659, 0.1707),
        "mid_trunk": Segment(0.1633, 0.4502, 0.482, 0.383, 0.468, 0.2155),
        "lower_trunk": Segment(0.1117, 0.6115, 0.615, 0.551, 0.587, 0.1457),
        "upper_arm": Segment(0.0271, 0.5772, 0.285, 0.269, 0.158, 0.2817),
        "forearm": Segment(0.0162, 0.4574, 0.276, 0.265, 0.121, 0.2689),
        "hand": Segment(0.0061, 0.7900, 0.628, 0.513, 0.401, 0.0862),
        "thigh": Segment(0.1416, 0.4095, 0.329, 0.329, 0.149, 0.4222),
        "shank": Segment(0.0433, 0.4459, 0.255, 0.249, 0.103, 0.4340),
        "foot": Segment(0.0137, 0.4415, 0.257, 0.245, 0.124, 0.2581),
    },
    "female": {
        "head": Segment(0.0668, 0.4841, 0.271, 0.295, 0.261, 0.2437),
        "upper_trunk": Segment(0.1545, 0.2077, 0.746, 0.502, 0.718, 0.1425),
        "mid_trunk": Segment(0.1465, 0.4512, 0.433, 0.354, 0.415, 0.2053),
        "lower_trunk": Segment(0.1247, 0.4920, 0.433, 0.402, 0.444, 0.1815),
        "upper_arm": Segment(0.0255, 0.5754, 0.278, 0.260, 0.148, 0.2751),
        "forearm": Segment(0.0138, 0.4559, 0.261, 0.257, 0.094, 0.2643),
        "hand": Segment(0.0056, 0.7474, 0.531, 0.454, 0.335, 0.0780),
        "thigh": Segment(0.1478, 0.3612, 0.369, 0.364, 0.162, 0.3685),
        "shank": Segment(0.0481, 0.4416, 0.271, 0.267, 0.093, 0.4323),
        "foot": Segment(0.0129, 0.4014, 0.299, 0.279, 0.139, 0.2283),
    },
}

WINTER_ANKLE_HEIGHT = 0.039
"""Ankle joint height above the sole as a fraction of stature (Winter, Fig. 4.1)."""
WINTER_FOOT_LENGTH = 0.152
"""Heel-to-toe-tip length as a fraction of stature (Winter, Fig. 4.1)."""

SMPL_OFFSETS_ZUP: dict[str, tuple[float, float, float]] = {
    "L_Hip": (-0.0068, 0.0695, -0.0914),
    "L_Knee": (-0.0045, 0.0343, -0.3752),
    "L_Ankle": (-0.0437, -0.0136, -0.3980),
    "L_Toe": (0.1193, 0.0264, -0.0558),
    "R_Hip": (-0.0043, -0.0677, -0.0905),
    "R_Knee": (-0.0089, -0.0383, -0.3826),
    "R_Ankle": (-0.0423, 0.0158, -0.3984),
    "R_Toe": (0.1233, -0.0254, -0.0481),
    "Torso": (-0.0267, -0.0025, 0.1090),
    "Spine": (0.0011, 0.0055, 0.1352),
    "Chest": (0.0254, 0.0015, 0.0529),
    "Neck": (-0.0429, -0.0028, 0.2139),
    "Head": (0.0513, 0.0052, 0.0650),
    "L_Thorax": (-0.0341, 0.0788, 0.1217),
    "L_Shoulder": (-0.0089, 0.0910, 0.0305),
    "L_Elbow": (-0.0275, 0.2596, -0.0128),
    "L_Wrist": (-0.0012, 0.2492, 0.0090),
    "L_Hand": (-0.0149, 0.0840, -0.0082),
    "R_Thorax": (-0.0386, -0.0818, 0.1188),
    "R_Shoulder": (-0.0091, -0.0960, 0.0326),
    "R_Elbow": (-0.0214, -0.2537, -0.0133),
    "R_Wrist": (-0.0056, -0.2553, 0.0078),
    "R_Hand": (-0.0103, -0.0846, -0.0061),
}
"""SMPL neutral joint offsets from the parent joint (m), z-up / x-forward / y-left."""

SMPL_RADII: dict[str, float] = {
    "Pelvis": 0.0942,
    "Hip": 0.0615,
    "Knee": 0.0541,
    "Torso": 0.0769,
    "Spine": 0.0755,
    "Chest": 0.1002,
    "Neck": 0.0436,
    "Head": 0.1011,
    "Thorax": 0.0521,
    "Shoulder": 0.0517,
    "Elbow": 0.0405,
    "Wrist": 0.0318,
}
"""Collision radii (m) of the PHC SMPL humanoid, keyed by body name without side prefix."""

SMPL_REFERENCE_MASS = 68.0
"""Mass (kg) taken as that of the unscaled SMPL geometry; limb radii scale with
``sqrt(mass / (SMPL_REFERENCE_MASS * s**3))`` so heavier bodies of one stature are wider
(PHC's SMPL MJCFs weigh 63-74 kg at this size)."""
