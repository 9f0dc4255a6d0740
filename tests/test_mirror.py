"""The left/right mirror of observations and actions against the observation code and MuJoCo."""

import mujoco
import numpy as np
import pytest

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.env.layout import observation_layout, observation_size
from pacer_plus_core.env.mirror import action_mirror, mirror_actions, mirror_observations, observation_mirror
from pacer_plus_core.env.observations import BodyState, compute_observations
from pacer_plus_core.humanoid.body import BodyParams, design_body
from pacer_plus_core.humanoid.mjcf import to_mjcf
from pacer_plus_core.terrain import Terrain

S = np.array([1.0, -1.0, 1.0])
SWAP = list(cv.MIRROR_BODIES)


def _mirror_state(s: BodyState) -> BodyState:
    """The world reflected through the x-z plane, sides swapped (what a mirrored pedestrian is)."""
    q = s.rot[:, SWAP] * np.array([1.0, -1.0, 1.0, -1.0])
    return BodyState(s.pos[:, SWAP] * S, q, s.vel[:, SWAP] * S, -s.angvel[:, SWAP] * S)


def _mirror_terrain(t: Terrain) -> Terrain:
    """Heights h'(x, y) = h(x, -y)."""
    oy = -(t.origin[1] + t.size[1])
    return Terrain(t.heights[::-1].copy(), t.cell, (t.origin[0], oy), t.walkable[::-1].copy(), t.kind)


@pytest.mark.parametrize(("with_prior", "preview"), [(True, 0), (False, 0), (True, 3)])
def test_mirrors_are_involutions_and_signed_permutations(with_prior, preview):
    perm, sign = observation_mirror(with_prior, preview)
    assert sorted(perm) == list(range(observation_size(with_prior, preview)))
    assert set(np.unique(sign)) <= {-1.0, 1.0}
    x = np.random.default_rng(0).normal(size=(5, observation_size(with_prior, preview))).astype(np.float32)
    np.testing.assert_array_equal(mirror_observations(mirror_observations(x, with_prior, preview), with_prior,
                                                      preview), x)  # fmt: skip
    a = np.random.default_rng(1).normal(size=(5, 69))
    np.testing.assert_array_equal(mirror_actions(mirror_actions(a)), a)
    assert not np.allclose(mirror_actions(a), a)


def test_observation_of_the_mirrored_world_is_the_mirrored_observation():
    """Random bodies, a reference and a prior on a random (asymmetric) terrain, then the same mirrored."""
    rng = np.random.default_rng(3)
    heights = np.cumsum(np.cumsum(rng.normal(scale=0.01, size=(101, 101)), axis=0), axis=1)
    terrain = Terrain(heights - heights.min(), 0.1, (0.0, 0.0), np.ones((101, 101), dtype=bool))
    n = 6

    def state(scale):
        pos = rng.normal(scale=0.3, size=(n, 24, 3)) + np.array([4.0, 5.0, 0.9])
        q = rot.quat_normalize(rng.normal(size=(n, 24, 4)))
        return BodyState(pos, q, rng.normal(scale=scale, size=(n, 24, 3)), rng.normal(scale=scale, size=(n, 24, 3)))

    sim, ref, prior = state(1.0), state(1.0), state(1.0)
    mask = rng.random((n, 24)) < 0.5
    traj = rng.normal(size=(n, 10, 2)) + np.array([4.0, 5.0])
    obs = compute_observations(sim, ref, mask, traj, terrain, prior)
    assert np.abs(obs[:, observation_layout()["height_map"].slice]).max() > 0.01  # the height map sees slopes
    mirrored = compute_observations(_mirror_state(sim), _mirror_state(ref), mask[:, SWAP], traj * S[:2],
                                    _mirror_terrain(terrain), _mirror_state(prior))  # fmt: skip
    np.testing.assert_allclose(mirror_observations(obs), mirrored, atol=2e-5)
    # the paper layout (no prior block) and the CPU layout's shared prior
    obs = compute_observations(sim, ref, mask, traj, terrain)
    mirrored = compute_observations(_mirror_state(sim), _mirror_state(ref), mask[:, SWAP], traj * S[:2],
                                    _mirror_terrain(terrain))  # fmt: skip
    np.testing.assert_allclose(mirror_observations(obs, with_prior=False), mirrored, atol=2e-5)
    # with a reference preview of three frames ahead
    ahead = [state(1.0) for _ in range(3)]
    preview = (np.stack([a.pos for a in ahead], 1), np.stack([a.rot for a in ahead], 1))
    m_ahead = [_mirror_state(a) for a in ahead]
    m_preview = (np.stack([a.pos for a in m_ahead], 1), np.stack([a.rot for a in m_ahead], 1))
    obs = compute_observations(sim, ref, mask, traj, terrain, prior, preview)
    assert obs.shape[1] == observation_size(True, 3)
    mirrored = compute_observations(_mirror_state(sim), _mirror_state(ref), mask[:, SWAP], traj * S[:2],
                                    _mirror_terrain(terrain), _mirror_state(prior), m_preview)  # fmt: skip
    np.testing.assert_allclose(mirror_observations(obs, preview=3), mirrored, atol=2e-5)


def test_mirrored_hinges_give_the_mirrored_body_in_mujoco():
    """The action mirror (on hinge angles) against MuJoCo's kinematics and the actuators' ranges."""
    model = mujoco.MjModel.from_xml_string(to_mjcf(design_body(BodyParams())))
    data = mujoco.MjData(model)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    perm, sign = action_mirror()
    np.testing.assert_allclose(np.where(sign > 0, lo[perm], -hi[perm]), lo, atol=1e-9)
    rng = np.random.default_rng(4)
    hinges = lo + (hi - lo) * rng.random(69)
    root = np.array([0.3, 0.7, 1.0])
    root_q = rot.quat_normalize(rng.normal(size=4))

    def bodies(root, root_q, hinges):
        data.qpos[:3], data.qpos[3:7], data.qpos[7:] = root, root_q, hinges
        mujoco.mj_kinematics(model, data)
        return data.xpos[1:25].copy(), data.xquat[1:25].copy()

    pos, quat = bodies(root, root_q, hinges)
    mpos, mquat = bodies(root * S, root_q * np.array([1.0, -1.0, 1.0, -1.0]), mirror_actions(hinges))
    np.testing.assert_allclose(mpos, pos[SWAP] * S, atol=1e-9)
    want = quat[SWAP] * np.array([1.0, -1.0, 1.0, -1.0])
    np.testing.assert_allclose(np.abs(np.sum(mquat * want, axis=-1)), 1.0, atol=1e-9)


def test_torch_and_numpy_mirrors_agree():
    torch = pytest.importorskip("torch")
    x = np.random.default_rng(5).normal(size=(3, observation_size(True))).astype(np.float32)
    np.testing.assert_allclose(mirror_observations(torch.from_numpy(x)).numpy(), mirror_observations(x))
