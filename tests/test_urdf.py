import io

import mujoco
import numpy as np
import pytest
import yourdfpy

from pacer_plus_core import conventions as cv
from pacer_plus_core.humanoid import build_humanoid


@pytest.fixture(scope="module")
def body():
    return build_humanoid(1.64, 58.0, "female", fixed_base=True, floor=False)


@pytest.fixture(scope="module")
def robot(body):
    return yourdfpy.URDF.load(io.StringIO(body.urdf()), build_scene_graph=True, load_meshes=False)


def test_links_joints_and_masses_agree_with_mjcf(body, robot):
    model = body.model
    massive = {name: link.inertial.mass for name, link in robot.link_map.items() if link.inertial is not None}
    assert set(massive) == set(cv.BODY_NAMES)
    for name in cv.BODY_NAMES:
        assert massive[name] == pytest.approx(model.body(name).mass[0], rel=1e-5)
    assert sum(massive.values()) == pytest.approx(58.0, rel=1e-6)
    revolute = [j for j in robot.robot.joints if j.type == "revolute"]
    assert sorted(j.name for j in revolute) == sorted(cv.JOINT_NAMES)
    for j in revolute:
        lo, hi = model.joint(j.name).range
        assert (j.limit.lower, j.limit.upper) == pytest.approx((lo, hi), abs=1e-6)


def test_forward_kinematics_agree_with_mujoco(body, robot):
    model = body.model
    data = mujoco.MjData(model)
    rng = np.random.default_rng(11)
    for _ in range(3):
        lo, hi = model.jnt_range.T
        q = rng.uniform(lo, hi)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        robot.update_cfg({name: q[model.joint(name).qposadr[0]] for name in cv.JOINT_NAMES})
        pelvis = data.xpos[model.body("Pelvis").id]
        for name in cv.BODY_NAMES:
            t = robot.get_transform(name, "Pelvis")
            np.testing.assert_allclose(t[:3, 3], data.xpos[model.body(name).id] - pelvis, atol=1e-5)
            np.testing.assert_allclose(t[:3, :3], data.xmat[model.body(name).id].reshape(3, 3), atol=1e-5)
