"""Rotation retargeting from any source skeleton onto ours.

The source's own forward kinematics gives world rotations of its joints. In a *reference frame*
where the source and our body hold the same posture (a T-pose for most mocap, arms-down for
DeepMimic), each of our bodies is tied to one source joint; at every other frame our body turns
from its reference orientation by the rotation the source joint made from *its* reference:

    G_ours(t) = B · G_src(t) · G_src(ref)⁻¹ · B⁻¹ · G_ours(ref)

with B the change of basis from the source world to ours (found from the reference posture: up is
feet → head, left is right hip → left hip). Bone lengths never enter, so sources with other
proportions or units retarget without scaling. The root path is scaled by the ratio of leg
lengths, and leg IK puts our ankles on the equally scaled source ankle paths, which keeps planted
feet planted on a body whose thigh/shank proportions differ from the source's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.motion.ik import leg_ik
from pacer_plus_core.motion.skeleton import Skeleton, default_skeleton, forward_kinematics, global_to_local


@dataclass(frozen=True)
class SourceMotion:
    """A source clip after its own FK, in its own world coordinates and units.

    Attributes:
        joint_names: source joint names.
        positions: ``(T, J, 3)`` world joint positions.
        rotations: ``(T, J, 4)`` world joint rotations, w-first.
        ref_positions: ``(J, 3)`` positions in the reference posture.
        ref_rotations: ``(J, 4)`` rotations in the reference posture.
    """

    joint_names: tuple[str, ...]
    positions: np.ndarray
    rotations: np.ndarray
    ref_positions: np.ndarray
    ref_rotations: np.ndarray


@dataclass(frozen=True)
class JointMap:
    """How our bodies take their rotation from a source.

    Attributes:
        bodies: our body name → source joint name. Must include Pelvis, Head, both hips and ankles
            (they define the basis and the leg length).
        blends: our body → (body a, body b, t): world rotation slerped between two of our bodies,
            for chains the source has fewer joints in (DeepMimic's single spine joint).
        our_reference: our bodies' local hinge rotations in the reference posture, as
            body → (x, y, z) hinge angles; bodies not listed are 0 (T-pose).
    """

    bodies: dict[str, str]
    blends: dict[str, tuple[str, str, float]] = field(default_factory=dict)
    our_reference: dict[str, tuple[float, float, float]] = field(default_factory=dict)


ARMS_DOWN_REFERENCE = {"L_Shoulder": (-np.pi / 2, 0.0, 0.0), "R_Shoulder": (np.pi / 2, 0.0, 0.0)}
"""Our posture matching an I-pose source (arms hanging, palms facing the thighs)."""

_REQUIRED = ("Pelvis", "Head", "L_Hip", "R_Hip", "L_Ankle", "R_Ankle")


def basis_from_reference(src: SourceMotion, jmap: JointMap) -> np.ndarray:
    """Rotation matrix ``B`` (rows: forward, left, up in source coordinates) from the reference posture."""
    idx = {n: src.joint_names.index(jmap.bodies[n]) for n in _REQUIRED}
    p = src.ref_positions
    up = p[idx["Head"]] - 0.5 * (p[idx["L_Ankle"]] + p[idx["R_Ankle"]])
    up = up / np.linalg.norm(up)
    left = p[idx["L_Hip"]] - p[idx["R_Hip"]]
    left = left - np.dot(left, up) * up
    left = left / np.linalg.norm(left)
    fwd = np.cross(left, up)
    return np.stack([fwd, left, up])


def _our_reference(jmap: JointMap, skeleton: Skeleton) -> tuple[np.ndarray, np.ndarray]:
    local = rot.quat_identity((1, cv.NUM_BODIES))
    for name, angles in jmap.our_reference.items():
        local[0, cv.BODY_INDEX[name]] = rot.quat_from_euler_xyz(np.array(angles))
    _, grot = forward_kinematics(local, np.zeros((1, 3)), skeleton)
    return local[0], grot[0]


def retarget(
    src: SourceMotion, jmap: JointMap, skeleton: Skeleton | None = None
) -> tuple[np.ndarray, np.ndarray, float]:
    """Our local rotations and root path for a source motion.

    Args:
        src: the source after its FK.
        jmap: which source joint drives which of our bodies.
        skeleton: our body (``default_skeleton()`` when None), for the leg-length ratio.

    Returns:
        ``(local_rot (T, 24, 4), root_pos (T, 3), scale)``: rotations in our conventions, the
        source pelvis path in our frame scaled by ``scale`` (our leg length / source leg length).
        The root height is not yet ground-aligned.

    Raises:
        ValueError: when a required body is unmapped or names a joint the source lacks.
    """
    skel = skeleton or default_skeleton()
    missing = [b for b in _REQUIRED if b not in jmap.bodies]
    unknown = [j for j in jmap.bodies.values() if j not in src.joint_names]
    if missing or unknown:
        raise ValueError(f"joint map: unmapped {missing or '-'}; unknown source joints {unknown or '-'}")
    basis = basis_from_reference(src, jmap)
    q_b = rot.matrix_to_quat(basis)
    ref_local, ref_global = _our_reference(jmap, skel)
    t = src.rotations.shape[0]
    glob = np.zeros((t, cv.NUM_BODIES, 4))
    done = np.zeros(cv.NUM_BODIES, dtype=bool)
    for name, joint in jmap.bodies.items():
        j, s = cv.BODY_INDEX[name], src.joint_names.index(joint)
        delta = rot.quat_mul(src.rotations[:, s], rot.quat_conjugate(src.ref_rotations[s]))
        glob[:, j] = rot.quat_mul(rot.quat_mul(rot.quat_mul(q_b, delta), rot.quat_conjugate(q_b)), ref_global[j])
        done[j] = True
    for name, (a, b, w) in jmap.blends.items():
        j = cv.BODY_INDEX[name]
        glob[:, j] = rot.quat_slerp(glob[:, cv.BODY_INDEX[a]], glob[:, cv.BODY_INDEX[b]], np.full(t, w))
        done[j] = True
    for j in range(1, cv.NUM_BODIES):  # unmapped bodies keep their reference local rotation
        if not done[j]:
            glob[:, j] = rot.quat_mul(glob[:, cv.PARENTS[j]], ref_local[j])
    local = global_to_local(glob)

    pelvis = src.joint_names.index(jmap.bodies["Pelvis"])
    ankles = [src.joint_names.index(jmap.bodies[n]) for n in ("L_Ankle", "R_Ankle")]
    up = basis[2]
    src_leg = float(np.dot(src.ref_positions[pelvis] - src.ref_positions[ankles].mean(0), up))
    our_leg = -float(sum(skel.offsets[cv.BODY_INDEX[n]][2] for n in ("L_Hip", "L_Knee", "L_Ankle")))
    scale = our_leg / src_leg
    root = (src.positions[:, pelvis] @ basis.T) * scale
    # Rotations alone put our ankles where *our* leg proportions take them; IK onto the scaled
    # source ankle paths keeps the source's planted feet planted.
    ankle_targets = (src.positions[:, ankles] @ basis.T) * scale
    local = leg_ik(local, root, ankle_targets, skel)
    return local, root, scale
