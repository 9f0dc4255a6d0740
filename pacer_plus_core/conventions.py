"""The project's conventions, decided once.

Every importer, exporter and simulator boundary converts to these; nothing inside the core uses
another convention.

* Frame: z-up, x-forward, y-left (REP 103). Metres, radians, seconds.
* Quaternions: ``(w, x, y, z)``, w first (MuJoCo's order). scipy uses x-y-z-w: convert at the call.
* Bodies: the 24 SMPL bodies in PHC/MJCF depth-first order (``BODY_NAMES``). The pelvis is the root.
* Joints: every non-root body has three hinges named ``<Body>_x``, ``<Body>_y``, ``<Body>_z``
  about the parent frame's axes in the rest (T-) pose, applied in that order (intrinsic x-y-z:
  ``R = Rx(a) @ Ry(b) @ Rz(c)``), which is how MuJoCo composes several joints in one body.
* Control: the policy and the runtime step at 30 Hz.
"""

from __future__ import annotations

import enum

CONTROL_HZ: int = 30
"""Policy / runtime rate (Hz). The paper's rate; the SUMO bridge relies on 3 frames per 0.1 s."""

CONTROL_DT: float = 1.0 / CONTROL_HZ

PHYSICS_SUBSTEPS: int = 8
"""Default MuJoCo steps per control step; ``PHYSICS_DT = CONTROL_DT / PHYSICS_SUBSTEPS`` (240 Hz).

Chosen by measurement (``training/lab/LOG.md``): at 60 Hz (the paper's rate, used until 2026-12-15)
the PD alone cannot hold a relaxed standing pose — the explicitly integrated kp term lags and the
body tips forward and falls in ~2.4 s; from 90 Hz it stands, and 120 Hz was the rate until session
15. At 240 Hz the same 120 Hz-trained policy stays within the suite's bounds ~50 % longer (480 Hz
adds nothing), and a contact stiff enough to keep the feet out of the ground
(``CONTACT_TIMECONST``) is stable; at 180 Hz a 20 cm drop with that contact sinks 6 mm and
the body falls (``docs/performance.md``). Policy files record the physics they were trained with
(``humanoid.mjcf.PhysicsConfig``) and are run with it."""

PHYSICS_SOLVER: str = "newton"
"""Default MuJoCo constraint solver (``newton``, ``pgs`` or ``cg``). PGS steps a walking pedestrian
within ±10 % of Newton's time here and drops settle the same way (``docs/performance.md``), so the
default stays Newton, which every policy file was trained with."""

CONTACT_TIMECONST: float = 0.006
"""Default contact ``solref`` time constant (s). MuJoCo's default 0.02 lets a walking foot sink ~5
mm into the ground (a kinematic planner's feet: 0.1 mm); 0.006 s keeps it near 0.1 mm and is
stable at 240 Hz (drops from 5-40 cm settle), not at 120 Hz (a 5 cm drop bounces metres)."""

CONTACT_REFSAFE: bool = False
"""MuJoCo's ``refsafe`` (time constants below 2 physics steps raised to 2 steps) is off by
default, since ``CONTACT_TIMECONST`` is 1.44 steps at 240 Hz."""

PHYSICS_DT: float = CONTROL_DT / PHYSICS_SUBSTEPS

GRAVITY: tuple[float, float, float] = (0.0, 0.0, -9.81)
UP: tuple[float, float, float] = (0.0, 0.0, 1.0)
FORWARD: tuple[float, float, float] = (1.0, 0.0, 0.0)
LEFT: tuple[float, float, float] = (0.0, 1.0, 0.0)

BODY_NAMES: tuple[str, ...] = (
    "Pelvis",
    "L_Hip", "L_Knee", "L_Ankle", "L_Toe",
    "R_Hip", "R_Knee", "R_Ankle", "R_Toe",
    "Torso", "Spine", "Chest", "Neck", "Head",
    "L_Thorax", "L_Shoulder", "L_Elbow", "L_Wrist", "L_Hand",
    "R_Thorax", "R_Shoulder", "R_Elbow", "R_Wrist", "R_Hand",
)  # fmt: skip
"""The 24 bodies in PHC order (depth first); index ``i`` is used for every (…, 24, …) array."""

NUM_BODIES: int = len(BODY_NAMES)
BODY_INDEX: dict[str, int] = {name: i for i, name in enumerate(BODY_NAMES)}

PARENTS: tuple[int, ...] = (
    -1,
    0, 1, 2, 3,
    0, 5, 6, 7,
    0, 9, 10, 11, 12,
    11, 14, 15, 16, 17,
    11, 19, 20, 21, 22,
)  # fmt: skip
"""Parent index of each body in ``BODY_NAMES`` order (-1 for the root)."""

JOINT_BODIES: tuple[str, ...] = BODY_NAMES[1:]
"""The 23 actuated joints, named after the child body they move."""

NUM_JOINTS: int = len(JOINT_BODIES)
HINGE_AXES: tuple[str, ...] = ("x", "y", "z")
JOINT_NAMES: tuple[str, ...] = tuple(f"{b}_{a}" for b in JOINT_BODIES for a in HINGE_AXES)
"""The 69 hinge names ``<Body>_x/_y/_z``; the order of actions, qpos[7:] and JointState."""

NUM_DOF: int = len(JOINT_NAMES)

SMPL_BODY_NAMES: tuple[str, ...] = (
    "Pelvis", "L_Hip", "R_Hip", "Torso", "L_Knee", "R_Knee", "Spine", "L_Ankle", "R_Ankle",
    "Chest", "L_Toe", "R_Toe", "Neck", "L_Thorax", "R_Thorax", "Head", "L_Shoulder",
    "R_Shoulder", "L_Elbow", "R_Elbow", "L_Wrist", "R_Wrist", "L_Hand", "R_Hand",
)  # fmt: skip
"""SMPL's canonical joint order (AMASS ``poses``), under PHC names."""

SMPL_TO_OURS: tuple[int, ...] = tuple(SMPL_BODY_NAMES.index(b) for b in BODY_NAMES)
"""``ours = smpl[..., SMPL_TO_OURS, :]`` reorders an SMPL-order array into ``BODY_NAMES`` order."""

OURS_TO_SMPL: tuple[int, ...] = tuple(BODY_NAMES.index(b) for b in SMPL_BODY_NAMES)


def _mirror_name(name: str) -> str:
    if name.startswith("L_"):
        return "R_" + name[2:]
    if name.startswith("R_"):
        return "L_" + name[2:]
    return name


MIRROR_BODIES: tuple[int, ...] = tuple(BODY_INDEX[_mirror_name(b)] for b in BODY_NAMES)
"""Index of each body's left/right counterpart (itself on the midline)."""


class BodyPart(enum.StrEnum):
    """Named body-part presets: the masks of the paper's tracking settings."""

    WHOLE = "whole"
    UPPER = "upper"
    LOWER = "lower"
    LEFT_ARM = "left_arm"
    RIGHT_ARM = "right_arm"
    ARMS = "arms"
    HEAD = "head"


_LEFT_ARM = ("L_Thorax", "L_Shoulder", "L_Elbow", "L_Wrist", "L_Hand")
_RIGHT_ARM = ("R_Thorax", "R_Shoulder", "R_Elbow", "R_Wrist", "R_Hand")
_UPPER = ("Torso", "Spine", "Chest", "Neck", "Head", *_LEFT_ARM, *_RIGHT_ARM)
_LOWER = ("Pelvis", "L_Hip", "L_Knee", "L_Ankle", "L_Toe", "R_Hip", "R_Knee", "R_Ankle", "R_Toe")

BODY_PART_BODIES: dict[BodyPart, tuple[str, ...]] = {
    BodyPart.WHOLE: BODY_NAMES,
    BodyPart.UPPER: _UPPER,
    BodyPart.LOWER: _LOWER,
    BodyPart.LEFT_ARM: _LEFT_ARM,
    BodyPart.RIGHT_ARM: _RIGHT_ARM,
    BodyPart.ARMS: _LEFT_ARM + _RIGHT_ARM,
    BodyPart.HEAD: ("Neck", "Head"),
}
"""Bodies in each preset. The upper body is the spine chain, head and both arms (16 bodies with
the pelvis in PACER+'s upper-body test; we leave the pelvis to the trajectory goal)."""


def body_part_mask(part: BodyPart | str) -> tuple[bool, ...]:
    """Per-body mask of a preset, in ``BODY_NAMES`` order.

    Args:
        part: a ``BodyPart`` or its string value (``"left_arm"``, ...).

    Returns:
        24 booleans, True for the bodies the preset tracks.

    Raises:
        ValueError: for an unknown preset name, listing the valid ones.
    """
    try:
        preset = BodyPart(part)
    except ValueError:
        valid = ", ".join(p.value for p in BodyPart)
        raise ValueError(f"unknown body part {part!r}; valid: {valid}") from None
    chosen = set(BODY_PART_BODIES[preset])
    return tuple(name in chosen for name in BODY_NAMES)


def bodies_from_names(names: list[str] | tuple[str, ...]) -> tuple[int, ...]:
    """Body indices for a list of body or hinge names (``"R_Elbow"`` or ``"R_Elbow_y"``).

    Raises:
        ValueError: naming every unknown entry.
    """
    indices: list[int] = []
    unknown: list[str] = []
    for name in names:
        base = name[:-2] if name[-2:] in ("_x", "_y", "_z") and name[:-2] in BODY_INDEX else name
        if base in BODY_INDEX:
            if BODY_INDEX[base] not in indices:
                indices.append(BODY_INDEX[base])
        else:
            unknown.append(name)
    if unknown:
        raise ValueError(f"unknown joint/body names: {', '.join(unknown)}")
    return tuple(indices)
