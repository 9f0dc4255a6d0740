import dataclasses
import itertools

import mujoco
import numpy as np
import pytest

from pacer_plus_core import conventions as cv
from pacer_plus_core.humanoid import build_humanoid
from pacer_plus_core.humanoid.body import DEFAULT_GAINS, BodyParams, GainGroup, joint_ranges

GRID = list(itertools.product((1.50, 1.72, 1.95), (45.0, 75.0, 110.0), ("male", "female")))


def _box_corners(data, gid, size):
    signs = np.array(list(itertools.product((-1, 1), repeat=3)))
    return data.geom_xpos[gid] + (signs * size) @ data.geom_xmat[gid].reshape(3, 3).T


def _rest(model):
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return data


def _measured_stature_and_soles(model):
    data = _rest(model)
    head = model.geom("Head_geom").id
    top = data.geom_xpos[head][2] + model.geom_size[head][0]
    soles = [
        _box_corners(data, model.geom(f"{s}_{b}_geom").id, model.geom_size[model.geom(f"{s}_{b}_geom").id])[:, 2].min()
        for s in "LR"
        for b in ("Ankle", "Toe")
    ]
    return top - min(soles), soles


@pytest.mark.parametrize(("height", "mass", "sex"), GRID)
def test_mass_stature_and_soles(height, mass, sex):
    model = build_humanoid(height, mass, sex).model
    assert model.nbody - 1 == 24
    assert model.nu == 69 and model.nq == 76 and model.nv == 75
    assert model.body_subtreemass[1] == pytest.approx(mass, rel=0.01)
    stature, soles = _measured_stature_and_soles(model)
    assert stature == pytest.approx(height, rel=0.01)
    for z in soles:
        assert abs(z) <= 0.005


def test_body_order_and_names_follow_conventions():
    model = build_humanoid().model
    assert [model.body(i + 1).name for i in range(24)] == list(cv.BODY_NAMES)
    hinge_names = [model.joint(i).name for i in range(1, model.njnt)]
    assert hinge_names == list(cv.JOINT_NAMES)
    assert [model.actuator(i).name for i in range(model.nu)] == list(cv.JOINT_NAMES)
    parents = [model.body_parentid[i + 1] - 1 for i in range(24)]
    assert tuple(parents) == cv.PARENTS


def test_actuators_are_gear_one_position_servos_with_joint_damping():
    body = build_humanoid(1.72, 70.0, "male")  # gains reference mass and stature: unscaled
    model = body.model
    np.testing.assert_array_equal(model.actuator_gear[:, 0], 1.0)
    hip = model.actuator("L_Hip_y").id
    assert model.actuator_gainprm[hip, 0] == pytest.approx(DEFAULT_GAINS[GainGroup.LEGS].kp)
    assert model.actuator_biasprm[hip, 1] == pytest.approx(-DEFAULT_GAINS[GainGroup.LEGS].kp)
    assert model.actuator_biasprm[hip, 2] == 0.0  # no kv: damping lives in the joint
    assert model.dof_damping[model.joint("L_Hip_y").dofadr[0]] == pytest.approx(DEFAULT_GAINS[GainGroup.LEGS].kd)
    wrist = model.actuator("R_Wrist_z").id
    assert model.actuator_gainprm[wrist, 0] == pytest.approx(DEFAULT_GAINS[GainGroup.HANDS].kp)
    assert model.actuator_forcerange[wrist, 1] == pytest.approx(DEFAULT_GAINS[GainGroup.HANDS].force_limit)
    assert np.all(model.dof_armature[6:] > 0)


def test_heavier_body_gets_stiffer_gains_and_wider_limbs():
    light, heavy = build_humanoid(1.72, 50.0).model, build_humanoid(1.72, 100.0).model
    a = light.actuator("L_Knee_y").id
    assert heavy.actuator_gainprm[a, 0] == pytest.approx(2 * light.actuator_gainprm[a, 0], rel=1e-4)
    g = light.geom("L_Hip_geom").id
    assert heavy.geom_size[g, 0] > light.geom_size[g, 0]


def test_joint_ranges_are_anatomical_and_mirrored():
    (lx, ly, lz), (rx, ry, rz) = joint_ranges("L_Shoulder"), joint_ranges("R_Shoulder")
    assert rx == (-lx[1], -lx[0]) and ry == ly and rz == (-lz[1], -lz[0])
    knee_y = joint_ranges("L_Knee")[1]
    assert knee_y[0] <= 0.0 < 2.0 < knee_y[1] < np.pi  # bends one way only
    model = build_humanoid().model
    assert np.all(model.jnt_limited[1:])
    assert np.all(np.abs(model.jnt_range[1:]) <= np.pi)


def test_rest_pose_has_no_self_contact_and_feet_touch_the_floor():
    model = build_humanoid().model
    data = _rest(model)
    floor = model.geom("floor").id
    touching = {model.geom(c.geom2 if c.geom1 == floor else c.geom1).name for c in data.contact[: data.ncon]}
    assert all(floor in (c.geom1, c.geom2) for c in data.contact[: data.ncon])
    assert touching == {"L_Ankle_geom", "L_Toe_geom", "R_Ankle_geom", "R_Toe_geom"}


def test_out_of_range_parameters_name_the_valid_range():
    with pytest.raises(ValueError, match=r"1.2-2.2 m"):
        BodyParams(height=2.3)
    with pytest.raises(ValueError, match=r"30-200 kg"):
        BodyParams(mass=12.0)
    with pytest.raises(ValueError, match="male, female"):
        BodyParams(sex="robot")
    with pytest.raises(ValueError, match=r"1.2-2.2 m"):
        BodyParams(height=float("nan"))


@pytest.mark.parametrize(("height", "mass", "sex"), [(1.50, 45.0, "female"), (1.95, 110.0, "male")])
def test_pd_tracks_random_targets_with_welded_pelvis(height, mass, sex):
    """5 s of random in-range targets redrawn at 30 Hz: no NaN, bounded speeds; then it settles."""
    model = build_humanoid(height, mass, sex, fixed_base=True, floor=False).model
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    lo, hi = model.actuator_ctrlrange.T
    for _ in range(5 * cv.CONTROL_HZ):
        data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data, nstep=cv.PHYSICS_SUBSTEPS)
        assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
        assert np.abs(data.qvel).max() < 50.0  # rad/s; diverging PD reaches hundreds
    # Settling is measured without contacts, which would block some targets physically.
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    target = mid + rng.uniform(-0.8, 0.8, size=lo.shape) * half
    data.ctrl[:] = target
    mujoco.mj_step(model, data, nstep=cv.CONTROL_HZ * cv.PHYSICS_SUBSTEPS)  # 1 s
    err = np.abs(data.qpos - target)
    assert err.max() < 0.1  # rad: gravity sag of the torso under the upper body
    assert err.mean() < 0.01
    assert np.abs(data.qvel).max() < 0.05


def test_standing_body_is_quiet_on_the_ground():
    """Holding the rest pose on flat ground for 3 s: feet stay put, no sinking, it comes to rest.

    The pelvis may sway a few cm forward (ankle compliance of the PD) but must not fall or jitter.
    """
    model = build_humanoid().model
    data = _rest(model)
    feet = [model.body("L_Ankle").id, model.body("R_Ankle").id]
    pelvis0, feet0 = data.xpos[1].copy(), data.xpos[feet].copy()
    mujoco.mj_step(model, data, nstep=3 * cv.CONTROL_HZ * cv.PHYSICS_SUBSTEPS)
    assert abs(data.xpos[1, 2] - pelvis0[2]) < 0.01
    assert np.linalg.norm(data.xpos[1, :2] - pelvis0[:2]) < 0.08
    assert np.abs(data.xpos[feet] - feet0).max() < 0.005
    assert np.abs(data.qvel).max() < 0.05


def test_pd_alone_holds_a_relaxed_standing_pose():
    """The idle pose (arms down), PD targets held, on the simulator's (height-field) flat ground:
    upright after 5 s.

    At 60 Hz physics this body tips forward on the height field and falls in ~2.4 s (on a plane it
    stands) — why the physics runs at 90 Hz or more (``conventions.PHYSICS_SUBSTEPS``).
    """
    from pacer_plus_core.env.scene import scene_model
    from pacer_plus_core.humanoid.body import design_body
    from pacer_plus_core.motion import clip as mc
    from pacer_plus_core.motion.gestures import gesture_clips
    from pacer_plus_core.terrain import make_terrain

    g = gesture_clips()["stand_idle"]
    idle = mc.MotionClip("idle", 30.0, g.root_pos[:1].copy(), g.local_rot[:1].copy())
    root = idle.root_pos[0] - [0.0, 0.0, mc.soles(idle)[..., 2].min()]
    model = scene_model(design_body(BodyParams()), make_terrain("flat"))
    data = mujoco.MjData(model)
    lo, hi = model.actuator_ctrlrange.T
    hinge = np.clip(mc.hinge_angles(idle)[0], lo, hi)
    data.qpos[:] = np.concatenate([root, idle.local_rot[0, 0], hinge])
    data.ctrl[:] = hinge
    mujoco.mj_forward(model, data)
    pelvis0 = data.xpos[1].copy()
    mujoco.mj_step(model, data, nstep=5 * cv.CONTROL_HZ * cv.PHYSICS_SUBSTEPS)
    assert abs(data.xpos[1, 2] - pelvis0[2]) < 0.02
    assert np.linalg.norm(data.xpos[1, :2] - pelvis0[:2]) < 0.1
    assert np.abs(data.qvel).max() < 0.05


def _drop(physics, drop: float) -> tuple[float, float, float]:
    """The rest pose held by its PD, released ``drop`` m above flat ground, 3 s: deepest contact (mm
    inside the ground), highest pelvis rise above the release height after the impact (m), and the
    final pelvis height (m)."""
    from pacer_plus_core.env.scene import scene_model
    from pacer_plus_core.humanoid.body import design_body
    from pacer_plus_core.terrain import make_terrain

    model = scene_model(design_body(BodyParams()), make_terrain("flat"), physics=physics)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    low = min(data.geom_xpos[g][2] - model.geom_size[g][2] for g in range(1, model.ngeom))
    data.qpos[2] += drop - low
    release, deep, peak = float(data.qpos[2]), 0.0, -np.inf
    for k in range(3 * cv.CONTROL_HZ * physics.substeps):
        mujoco.mj_step(model, data)
        if data.ncon:
            deep = max(deep, -1000.0 * min(data.contact[i].dist for i in range(data.ncon)))
        if k > cv.CONTROL_HZ * physics.substeps // 2:  # after the impact
            peak = max(peak, float(data.qpos[2]))
    return deep, peak - release, float(data.qpos[2])


def test_default_contacts_keep_the_feet_out_of_the_ground_and_are_stable():
    """2026-12-18: MuJoCo's default contact (``solref`` 0.02 s, the physics of files before then)
    lets a landing foot sink 5-9 mm (a kinematic planner's feet: 0.1 mm); the default 240 Hz
    physics with a 0.006 s contact keeps it within 1.5 mm, and the body settles on its feet instead
    of bouncing (at 120 Hz the same contact throws it up: 0.3 m above its release height on MuJoCo
    4.2.0, more than 0.5 m on 4.0.1)."""
    from pacer_plus_core.humanoid.mjcf import PhysicsConfig

    physics, legacy = PhysicsConfig(), PhysicsConfig.legacy(120.0)
    assert physics.hz == 240.0 and not physics.refsafe and physics.solver == "newton"
    for drop in (0.05, 0.2):
        assert _drop(legacy, drop)[0] > 4.0, drop
    for stiff in (physics, dataclasses.replace(physics, solver="pgs")):
        for drop in (0.05, 0.2, 0.4):
            deep, rise, end = _drop(stiff, drop)
            assert deep < 1.5, (stiff, drop, deep)
            assert rise < 0.0, (stiff, drop, rise)  # never above where it was released
            assert end > 0.8, (stiff, drop, end)  # on its feet
    # a 180 Hz step with the same contact sinks a 20 cm drop 6 mm and the body falls
    assert _drop(dataclasses.replace(physics, substeps=6), 0.2)[2] < 0.5
    unstable = PhysicsConfig(substeps=4, contact_timeconst=physics.contact_timeconst, refsafe=False)
    assert _drop(unstable, 0.05)[1] > 0.2  # why the stiff contact needs the 240 Hz step
