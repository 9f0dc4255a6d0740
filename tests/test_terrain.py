import mujoco
import numpy as np
import pytest

from pacer_plus_core.env.scene import ray_height, scene_model
from pacer_plus_core.humanoid.body import BodyParams, design_body
from pacer_plus_core.terrain import TerrainKind, make_terrain


@pytest.mark.parametrize("kind", [k.value for k in TerrainKind])
def test_every_kind_builds_and_is_seeded(kind):
    a, b = make_terrain(kind, seed=4), make_terrain(kind, seed=4)
    np.testing.assert_array_equal(a.heights, b.heights)
    assert a.heights.min() == 0.0 and np.isfinite(a.heights).all()
    assert a.heights.max() < 1.5


def test_curb_height_and_bilinear_query():
    t = make_terrain("curb", seed=1)
    road, walk = t.height_at(np.array([[0.0, -5.0]])), t.height_at(np.array([[0.0, 5.0]]))
    assert 0.10 <= float((walk - road)[0]) <= 0.20
    # bilinear: halfway between two grid heights
    x0, y0 = t.origin
    mid = t.height_at(np.array([[x0 + 0.05, y0 + 0.05]]))
    np.testing.assert_allclose(mid, t.heights[:2, :2].mean())


def test_mujoco_height_field_matches_the_query():
    t = make_terrain("stairs_up", seed=0)
    model = scene_model(design_body(BodyParams()), t)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    pts = np.random.default_rng(0).uniform(-8, 8, size=(100, 2))
    np.testing.assert_allclose(ray_height(model, data, pts), t.height_at(pts), atol=1e-6)


def test_walkable_samples_stay_inside():
    t = make_terrain("mixed", seed=2)
    pts = t.sample_walkable(np.random.default_rng(0), 50, margin=3.0)
    assert np.all(np.abs(pts) < t.size[0] / 2 - 2.5)
