import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation, Slerp

from pacer_plus_core import rotations as rot
from pacer_plus_core import rotations_torch as trot

N = 500


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def _random(rng, n=N):
    r = Rotation.random(n, random_state=rng)
    return r, rot.xyzw_to_wxyz(r.as_quat())


def _same_rotation(q1, q2, atol=1e-9):
    # q and -q are the same rotation
    dots = np.abs(np.sum(q1 * q2, axis=-1))
    np.testing.assert_allclose(dots, 1.0, atol=atol)


def test_mul_matches_scipy(rng):
    ra, qa = _random(rng)
    rb, qb = _random(rng)
    _same_rotation(rot.quat_mul(qa, qb), rot.xyzw_to_wxyz((ra * rb).as_quat()))


def test_apply_and_matrix_match_scipy(rng):
    r, q = _random(rng)
    v = rng.normal(size=(N, 3))
    np.testing.assert_allclose(rot.quat_apply(q, v), r.apply(v), atol=1e-12)
    np.testing.assert_allclose(rot.quat_to_matrix(q), r.as_matrix(), atol=1e-12)
    _same_rotation(rot.matrix_to_quat(r.as_matrix()), q)
    assert np.all(rot.matrix_to_quat(r.as_matrix())[:, 0] >= 0)


def test_conjugate_inverts(rng):
    _, q = _random(rng)
    _same_rotation(rot.quat_mul(q, rot.quat_inverse(q)), rot.quat_identity((N,)))


def test_axis_angle_round_trip_and_scipy(rng):
    r, q = _random(rng)
    aa = r.as_rotvec()
    _same_rotation(rot.quat_from_axis_angle(aa), q)
    np.testing.assert_allclose(rot.quat_to_axis_angle(q), aa, atol=1e-9)
    tiny = np.array([[1e-9, -2e-9, 3e-10], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(rot.quat_to_axis_angle(rot.quat_from_axis_angle(tiny)), tiny, atol=1e-15)


def test_euler_xyz_is_intrinsic_like_mujoco_hinges(rng):
    angles = rng.uniform(-1.4, 1.4, size=(N, 3))
    expected = Rotation.from_euler("XYZ", angles)  # uppercase = intrinsic
    _same_rotation(rot.quat_from_euler_xyz(angles), rot.xyzw_to_wxyz(expected.as_quat()))
    np.testing.assert_allclose(rot.quat_to_euler_xyz(rot.quat_from_euler_xyz(angles)), angles, atol=1e-9)


def test_sixd_round_trip_and_columns(rng):
    r, q = _random(rng)
    d6 = rot.quat_to_sixd(q)
    m = r.as_matrix()
    np.testing.assert_allclose(d6, np.concatenate([m[:, :, 0], m[:, :, 1]], -1), atol=1e-12)
    _same_rotation(rot.sixd_to_quat(d6 + rng.normal(scale=1e-3, size=d6.shape)), q, atol=1e-4)
    _same_rotation(rot.sixd_to_quat(d6), q)


def test_heading_of_pure_yaw_and_tilted_frames():
    yaw = np.array([0.0, 0.5, -2.0, 3.0])
    q = rot.quat_from_heading(yaw)
    np.testing.assert_allclose(rot.heading_angle(q), yaw, atol=1e-12)
    # a pitch under the yaw does not change the heading (x axis still projects onto yaw)
    tilted = rot.quat_mul(q, rot.quat_from_axis_angle(np.array([0.0, 0.4, 0.0])))
    np.testing.assert_allclose(rot.heading_angle(tilted), yaw, atol=1e-12)


def test_heading_frame_removes_global_yaw(rng):
    _, root = _random(rng, 50)
    v = rng.normal(size=(50, 24, 3))
    local = rot.to_heading_frame(root[:, None], v)
    spin = rot.quat_from_heading(rng.uniform(-np.pi, np.pi, size=50))
    local_spun = rot.to_heading_frame(rot.quat_mul(spin, root)[:, None], rot.quat_apply(spin[:, None], v))
    np.testing.assert_allclose(local_spun, local, atol=1e-10)
    np.testing.assert_allclose(rot.from_heading_frame(root[:, None], local), v, atol=1e-12)
    # the root's own forward axis points along +x of its heading frame (z dropped)
    fwd = rot.to_heading_frame(root, rot.quat_apply(root, np.array([1.0, 0.0, 0.0])))
    np.testing.assert_allclose(fwd[:, 1], 0.0, atol=1e-12)
    assert np.all(fwd[:, 0] >= 0)


def test_slerp_matches_scipy(rng):
    r, q = _random(rng, 2)
    t = np.linspace(0, 1, 11)
    expected = rot.xyzw_to_wxyz(Slerp([0, 1], r)(t).as_quat())
    _same_rotation(rot.quat_slerp(q[0], q[1], t), expected)


def test_angular_velocity_of_a_constant_spin():
    q0 = rot.quat_from_axis_angle(np.array([0.0, 0.0, 0.3]))
    q1 = rot.quat_mul(rot.quat_from_axis_angle(np.array([0.2, 0.0, 0.0])), q0)
    np.testing.assert_allclose(rot.angular_velocity(q0, q1, 0.1), [2.0, 0.0, 0.0], atol=1e-12)


def test_quat_angle_hand_value():
    a = rot.quat_identity()
    b = rot.quat_from_axis_angle(np.array([0.0, 0.0, 0.25]))
    assert rot.quat_angle(a, b) == pytest.approx(0.25)


def test_inputs_are_not_modified(rng):
    _, q = _random(rng, 10)
    q_scaled = q * 3.0
    before = q_scaled.copy()
    rot.quat_normalize(q_scaled)
    rot.quat_to_axis_angle(q_scaled)
    np.testing.assert_array_equal(q_scaled, before)


def test_torch_versions_match_numpy(rng):
    _, qa = _random(rng)
    _, qb = _random(rng)
    v = rng.normal(size=(N, 3))
    ta, tb, tv = (torch.from_numpy(x) for x in (qa, qb, v))
    pairs = [
        (trot.quat_mul(ta, tb), rot.quat_mul(qa, qb)),
        (trot.quat_conjugate(ta), rot.quat_conjugate(qa)),
        (trot.quat_apply(ta, tv), rot.quat_apply(qa, v)),
        (trot.quat_to_matrix(ta), rot.quat_to_matrix(qa)),
        (trot.quat_to_sixd(ta), rot.quat_to_sixd(qa)),
        (trot.quat_to_axis_angle(ta), rot.quat_to_axis_angle(qa)),
        (trot.quat_from_axis_angle(tv), rot.quat_from_axis_angle(v)),
        (trot.heading_angle(ta), rot.heading_angle(qa)),
        (trot.heading_quat_inv(ta), rot.heading_quat_inv(qa)),
        (trot.to_heading_frame(ta, tv), rot.to_heading_frame(qa, v)),
        (trot.quat_normalize(ta * 2), rot.quat_normalize(qa * 2)),
    ]
    for got, want in pairs:
        np.testing.assert_allclose(got.numpy(), want, atol=1e-10)
    # broadcasting: one root per env against 24 body vectors
    tv24 = torch.from_numpy(rng.normal(size=(N, 24, 3)))
    np.testing.assert_allclose(
        trot.to_heading_frame(ta[:, None], tv24).numpy(), rot.to_heading_frame(qa[:, None], tv24.numpy()), atol=1e-10
    )


def test_the_compiled_one_element_rotations_are_the_numpy_ones():
    from pacer_plus_core import rotations_jit as rj

    rng = np.random.default_rng(7)
    qs = rot.quat_normalize(rng.normal(size=(200, 4)))
    ps = rot.quat_normalize(rng.normal(size=(200, 4)))
    vs = rng.normal(size=(200, 3))
    ts = rng.uniform(0.0, 1.0, 200)
    qs[0], ps[0] = [1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]  # the small-angle branches
    qs[1] = rot.quat_from_euler_xyz(np.array([0.3, np.pi / 2, 0.2]))  # gimbal lock
    for k in range(200):
        q, p, v = tuple(qs[k]), tuple(ps[k]), tuple(vs[k])
        # products and sums: the same bits
        assert rj.quat_mul(q, p) == tuple(rot.quat_mul(qs[k], ps[k]))
        assert rj.quat_apply(q, v) == tuple(rot.quat_apply(qs[k], vs[k]))
        # trigonometry: the C library's, within rounding of numpy's
        np.testing.assert_allclose(rj.quat_slerp(q, p, ts[k]), rot.quat_slerp(qs[k], ps[k], ts[k]), atol=1e-14)
        np.testing.assert_allclose(rj.quat_to_axis_angle(q), rot.quat_to_axis_angle(qs[k]), atol=1e-14)
        np.testing.assert_allclose(rj.quat_from_axis_angle(v), rot.quat_from_axis_angle(vs[k]), atol=1e-14)
        np.testing.assert_allclose(rj.quat_to_euler_xyz(q), rot.quat_to_euler_xyz(qs[k]), atol=1e-12)
