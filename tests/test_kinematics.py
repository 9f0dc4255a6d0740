"""The compiled kinematics (forward kinematics, leg IK) against MuJoCo and against their own contracts."""

import mujoco
import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.humanoid import build_humanoid
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.clip import MotionClip
from pacer_plus_core.motion.ik import leg_ik
from pacer_plus_core.motion.skeleton import LEG_BODIES, forward_kinematics


def _pose(rng, frames=12, spread=0.4):
    """Random hinge angles within ``spread`` rad, as a clip (its rotations are hinge products)."""
    hinges = rng.uniform(-spread, spread, (frames, cv.NUM_DOF))
    local = np.concatenate([rot.quat_normalize(rng.normal(size=(frames, 1, 4))), mc.local_rot_from_hinges(hinges)], 1)
    root = rng.normal(0.0, 0.3, (frames, 3)) + np.array([0.0, 0.0, 1.0])
    return MotionClip(name="random", fps=30.0, root_pos=root, local_rot=local)


def test_forward_kinematics_is_mujocos():
    model = build_humanoid().model
    data = mujoco.MjData(model)
    clip = _pose(np.random.default_rng(0))
    pos, grot = forward_kinematics(clip.local_rot, clip.root_pos)
    for t, qpos in enumerate(mc.to_qpos(clip)):
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        # body b of the skeleton is MuJoCo body b + 1 (0 is the world); joints sit at the body origins
        # (to the MJCF's printed precision of the offsets)
        np.testing.assert_allclose(pos[t], data.xpos[1:], atol=1e-6)
        q = data.xquat[1:] * np.sign(np.sum(data.xquat[1:] * grot[t], axis=1, keepdims=True))
        np.testing.assert_allclose(grot[t], q, atol=1e-9)


def test_leg_ik_puts_each_ankle_on_a_reachable_target_and_keeps_the_feet():
    rng = np.random.default_rng(1)
    clip = _pose(rng, frames=40, spread=0.3)
    pos, grot = forward_kinematics(clip.local_rot, clip.root_pos, bodies=LEG_BODIES)
    ankles = [cv.BODY_INDEX["L_Ankle"], cv.BODY_INDEX["R_Ankle"]]
    hips = pos[:, [cv.BODY_INDEX["L_Hip"], cv.BODY_INDEX["R_Hip"]]]
    # 85-95 % of the hip-ankle distance, a few cm aside: within the leg's reach
    targets = hips + rng.uniform(0.85, 0.95, (40, 2, 1)) * (pos[:, ankles] - hips) + rng.normal(0.0, 0.02, (40, 2, 3))
    out = leg_ik(clip.local_rot, clip.root_pos, targets)
    new_pos, new_rot = forward_kinematics(out, clip.root_pos, bodies=LEG_BODIES)
    np.testing.assert_allclose(new_pos[:, ankles], targets, atol=1e-6)
    dot = np.abs(np.sum(new_rot[:, ankles] * grot[:, ankles], axis=-1))
    np.testing.assert_allclose(dot, 1.0, atol=1e-9)  # the feet keep their world orientation
    legs = np.arange(1, LEG_BODIES)
    rest = np.setdiff1d(np.arange(cv.NUM_BODIES), legs)
    assert np.array_equal(out[:, rest], clip.local_rot[:, rest])  # nothing but the legs moves
