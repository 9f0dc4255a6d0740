import numpy as np
import pytest

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.metrics import foot
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.clip import MotionClip, MotionError
from pacer_plus_core.motion.skeleton import default_skeleton


def _clip(t=10, fps=30.0, seed=0, **kw):
    rng = np.random.default_rng(seed)
    local = rot.quat_from_axis_angle(rng.normal(scale=0.3, size=(t, 24, 3)))
    root = np.cumsum(np.tile([0.04, 0.01, 0.0], (t, 1)), axis=0) + np.array([0, 0, 0.95])
    return MotionClip("test", fps, root, local, **kw)


def test_validation_names_the_clip_and_problem():
    good = _clip()
    with pytest.raises(MotionError, match=r"'test'.*\(T, 24, 4\)"):
        MotionClip("test", 30, good.root_pos, good.local_rot[:, :10])
    with pytest.raises(MotionError, match="zero-length"):
        MotionClip("test", 30, np.zeros((0, 3)), np.zeros((0, 24, 4)))
    bad = good.root_pos.copy()
    bad[3, 1] = np.nan
    with pytest.raises(MotionError, match=r"NaN.*\[3\]"):
        MotionClip("test", 30, bad, good.local_rot)
    with pytest.raises(MotionError, match="fps"):
        MotionClip("test", 0, good.root_pos, good.local_rot)
    with pytest.raises(MotionError, match="zero quaternion"):
        MotionClip("test", 30, good.root_pos, np.zeros_like(good.local_rot))


def test_quaternions_are_normalised_on_a_copy():
    c = _clip()
    raw = c.local_rot * 2.0
    clip = MotionClip("x", 30, c.root_pos, raw)
    np.testing.assert_allclose(np.linalg.norm(clip.local_rot, axis=-1), 1.0)
    np.testing.assert_allclose(np.linalg.norm(raw, axis=-1), 2.0)


def test_resample_keeps_duration_and_interpolates():
    c = _clip(t=31, fps=60.0)
    r = mc.resample(c, 30.0)
    assert r.num_frames == 16 and r.duration == pytest.approx(c.duration)
    np.testing.assert_allclose(r.root_pos[1], c.root_pos[2])  # frame 1 at 30 fps = frame 2 at 60 fps
    up = mc.resample(c, 120.0)
    mid = rot.quat_slerp(c.local_rot[0], c.local_rot[1], np.full(24, 0.5))
    np.testing.assert_allclose(np.abs(np.sum(up.local_rot[1] * mid, -1)), 1.0, atol=1e-9)


def test_mirror_twice_is_identity_and_reflects_positions():
    c = _clip()
    back = mc.mirror(mc.mirror(c))
    np.testing.assert_allclose(back.local_rot, c.local_rot)
    pos, _ = mc.fk(c)
    mpos, _ = mc.fk(mc.mirror(c))
    swapped = pos[:, list(cv.MIRROR_BODIES)] * np.array([1, -1, 1])
    np.testing.assert_allclose(mpos, swapped, atol=1e-9)  # exact because our body is symmetric


def test_trim_loop_and_canonicalize():
    c = _clip(t=31)
    t = mc.trim(c, 0.2, 0.5)
    assert t.num_frames == 10
    np.testing.assert_allclose(t.root_pos[0], c.root_pos[6])
    with pytest.raises(MotionError, match="no frame"):
        mc.trim(c, 5.0, 6.0)
    looped = mc.loop(c, 3)
    assert looped.num_frames == 31 + 2 * 30
    disp = c.root_pos[-1, :2] - c.root_pos[0, :2]
    # pure-rotation-free heading: each cycle continues from the previous last frame
    np.testing.assert_allclose(looped.root_pos[30, :2], c.root_pos[-1, :2])
    assert np.linalg.norm(looped.root_pos[-1, :2] - c.root_pos[0, :2]) > 2.5 * np.linalg.norm(disp) * 0.5
    can = mc.canonicalize(c)
    np.testing.assert_allclose(can.root_pos[0, :2], 0.0, atol=1e-12)
    assert rot.heading_angle(can.local_rot[0, 0]) == pytest.approx(0.0, abs=1e-9)


def test_loop_of_a_straight_walk_is_straight():
    t = 11
    root = np.stack([np.linspace(0, 1, t), np.zeros(t), np.full(t, 0.9)], 1)
    c = MotionClip("walk", 10, root, rot.quat_identity((t, 24)), loop=True)
    looped = mc.loop(c, 3)
    np.testing.assert_allclose(looped.root_pos[:, 0], np.linspace(0, 3, 31), atol=1e-12)


def test_hinge_angles_round_trip():
    rng = np.random.default_rng(2)
    angles = rng.uniform(-1.0, 1.0, size=(5, 69))
    local = np.concatenate([rot.quat_identity((5, 1)), mc.local_rot_from_hinges(angles)], axis=1)
    c = MotionClip("h", 30, np.zeros((5, 3)), local)
    np.testing.assert_allclose(mc.hinge_angles(c), angles, atol=1e-9)


def test_ground_align_puts_the_soles_on_the_floor():
    c = MotionClip("stand", 30, np.tile([0, 0, 1.3], (20, 1)), rot.quat_identity((20, 24)))
    aligned = mc.ground_align(c)
    assert aligned.root_pos[0, 2] == pytest.approx(default_skeleton().pelvis_height, abs=1e-6)
    q = mc.quality(aligned)
    assert abs(q["median_lowest_foot_m"]) < 1e-6 and q["penetration_mm"] == 0.0 and q["foot_skating"] == 0.0


def test_foot_metrics_hand_values():
    # one sole point, on the ground for frames 0-2 sliding 1 cm/frame, then lifted
    pts = np.array([[[0.00, 0, 0.0]], [[0.01, 0, 0.0]], [[0.02, 0, -0.004]], [[0.03, 0, 0.10]]])
    # pairs (0,1) and (1,2) in contact: 10 mm each; pair (2,3) not: 0 -> mean 20/3 mm
    assert foot.foot_skate_mm(pts) == pytest.approx(20 / 3)
    assert foot.penetration_mm(pts) == pytest.approx(4 / 4)
    assert foot.floating_mm(pts) == pytest.approx((0.10 - 0.005) * 1000 / 4)


def test_contacts_and_velocities_of_a_standing_clip():
    c = mc.ground_align(MotionClip("stand", 30, np.tile([0, 0, 1.0], (10, 1)), rot.quat_identity((10, 24))))
    assert mc.foot_contacts(c).all()
    pos, grot = mc.fk(c)
    np.testing.assert_allclose(mc.linear_velocity(pos, 30), 0.0, atol=1e-12)
    np.testing.assert_allclose(mc.angular_velocity(grot, 30), 0.0, atol=1e-12)


def test_smooth_pops_spreads_a_pelvis_seam_and_keeps_the_legs():
    from pacer_plus_core.motion.skeleton import forward_kinematics

    t = 30
    pitch = np.concatenate([np.linspace(0.0, -0.05, 15), np.linspace(0.07, 0.03, 15)])  # a 0.12 rad seam
    local = np.tile(rot.quat_identity((1, 24)), (t, 1, 1))
    local[:, 0] = rot.quat_from_axis_angle(np.stack([np.zeros(t), pitch, np.zeros(t)], axis=1))
    hip = cv.BODY_INDEX["L_Hip"]
    local[:, hip] = rot.quat_from_axis_angle(np.stack([np.zeros(t), -pitch, np.zeros(t)], axis=1))  # leg stays still
    clip = MotionClip("seam", 30.0, np.tile([0.0, 0.0, 0.95], (t, 1)), local)
    out = mc.smooth_pops(clip)
    step = rot.quat_angle(out.local_rot[1:, 0], out.local_rot[:-1, 0])
    assert rot.quat_angle(local[15, 0], local[14, 0]) > 0.1 and step.max() < 0.04
    _, before = forward_kinematics(clip.local_rot, clip.root_pos)
    _, after = forward_kinematics(out.local_rot, out.root_pos)
    np.testing.assert_allclose(rot.quat_angle(before[:, hip], after[:, hip]), 0.0, atol=1e-6)
    smooth = clip.replace(local_rot=rot.quat_from_axis_angle(np.stack([np.zeros(t), np.linspace(0, 0.2, t),
                                                                       np.zeros(t)], axis=1))[:, None].repeat(24, 1))
    assert mc.smooth_pops(smooth) is smooth  # nothing to do: the same clip back


def test_the_shipped_walk_has_no_trunk_pop():
    from pacer_plus_core.motion.library import get_clip

    walk = get_clip("dm_walk")
    _, grot = mc.fk(walk)
    trunk = [cv.BODY_INDEX[n] for n in mc.TRUNK]
    w = np.linalg.norm(mc.angular_velocity(grot[:, trunk], walk.fps), axis=-1)
    assert w.max() < 2.5  # 7.2 rad/s at the source's mid-cycle seam before smooth_pops


def test_hinge_velocity_is_numpys_unwrapped_gradient():
    rng = np.random.default_rng(2)
    wrapped = rng.uniform(-np.pi, np.pi, (300, 69))  # every step a candidate for unwrapping
    walk = (np.cumsum(rng.normal(0.0, 0.8, (300, 69)), axis=0) + np.pi) % (2 * np.pi) - np.pi
    for hinges in (wrapped, walk, walk[:2], walk[:3]):
        expect = np.gradient(np.unwrap(hinges, axis=0), 1.0 / 30.0, axis=0)
        assert np.array_equal(mc.hinge_velocity(hinges, 30.0), expect)
