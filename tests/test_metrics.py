import numpy as np
import pytest

from pacer_plus_core.metrics import distribution, tracking


def test_mpjpe_hand_values():
    gt = np.zeros((2, 3, 3))
    pred = gt.copy()
    pred[:, 1, 0] = 0.01  # joint 1 off by 1 cm
    pred[:, 2, 2] = 0.03  # joint 2 off by 3 cm
    assert tracking.mpjpe_mm(pred, gt, root_relative=False) == pytest.approx((0 + 10 + 30) / 3)
    assert tracking.mpjpe_mm(pred, gt, mask=np.array([False, True, False])) == pytest.approx(10.0)
    shifted = pred + np.array([1.0, 0.0, 0.0])  # a global offset only
    assert tracking.mpjpe_mm(shifted, gt, root_relative=True) == pytest.approx((0 + 10 + 30) / 3)
    assert tracking.mpjpe_mm(shifted, gt, root_relative=False) > 990


def test_velocity_acceleration_and_jitter():
    t = np.arange(5, dtype=float)
    gt = np.zeros((5, 1, 3))
    pred = np.zeros((5, 1, 3))
    pred[:, 0, 0] = 0.001 * t**2  # x = 1 mm * t^2
    # velocity diffs 1, 3, 5, 7 mm -> mean 4; second differences 2 mm each
    assert tracking.velocity_error_mm(pred, gt) == pytest.approx(4.0)
    assert tracking.acceleration_error_mm(pred, gt) == pytest.approx(2.0)
    assert tracking.jitter(pred[:, :, :], fps=10.0) == pytest.approx(0.0, abs=1e-9)  # no jerk in a parabola
    cubic = np.zeros((5, 1, 3))
    cubic[:, 0, 0] = t**3
    assert tracking.jitter(cubic, fps=1.0) == pytest.approx(6.0)  # third difference of t^3


def test_trajectory_error_and_success():
    assert tracking.trajectory_error_m(np.array([[0, 0], [3, 4]]), np.zeros((2, 2))) == pytest.approx(2.5)
    gt = np.zeros((3, 2, 3))
    ok = gt + 0.4
    bad = ok.copy()
    bad[1, :, 0] = 2.0
    assert tracking.tracking_success(gt + np.array([0.2, 0.0, 0.0]), gt)
    assert not tracking.tracking_success(bad, gt)


def test_fid_and_diversity():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(500, 4))
    assert distribution.fid(a, a) == pytest.approx(0.0, abs=1e-6)
    shifted = a + np.array([2.0, 0, 0, 0])
    assert distribution.fid(shifted, a) == pytest.approx(4.0, abs=1e-3)  # |Δmu|^2, same covariance
    pts = np.array([[0.0, 0.0], [3.0, 4.0], [0.0, 0.0]])
    assert distribution.diversity(pts) == pytest.approx((5 + 0 + 5) / 3)


def test_kinetic_features_of_constant_velocity():
    t = np.arange(30) / 30.0
    pos = np.zeros((30, 24, 3))
    pos[..., 0] = t[:, None] * 1.5  # 1.5 m/s along x for every joint
    f = distribution.kinetic_features(pos, 30.0).reshape(24, 3)
    np.testing.assert_allclose(f[:, 0], 1.5**2, rtol=1e-6)  # horizontal kinetic energy (unit mass)
    np.testing.assert_allclose(f[:, 1:], 0.0, atol=1e-9)


def test_geometric_features_of_standing_and_constant_reference():
    from pacer_plus_core.motion import clip as mc
    from pacer_plus_core.motion.library import shipped_library

    pos, _ = mc.fk(shipped_library()["dm_walk"])
    f = distribution.geometric_features(pos, 30.0)
    assert f.shape == (32,) and np.all((f >= 0) & (f <= 1))
    assert f[28] == 0.0  # the body is never horizontal while walking
    ref = np.tile(f, (5, 1))
    gen, _ = distribution.normalise(np.tile(f, (5, 1)) + 0.5, ref)
    assert np.all(np.isfinite(gen)) and np.abs(gen).max() == pytest.approx(0.5)  # constant dims keep unit scale
