import numpy as np
import pytest

from pacer_plus_core import rotations as rot
from pacer_plus_core.motion.align import align_to_trajectory, blend_envelope
from pacer_plus_core.motion.clip import MotionError
from pacer_plus_core.motion.gestures import gesture_clips
from pacer_plus_core.motion.library import shipped_library
from pacer_plus_core.trajectory import Trajectory, TrajectoryError


def test_trajectory_from_waypoints():
    traj = Trajectory.from_waypoints([[0, 0], [4, 0], [4, 3]], speed=2.0)
    np.testing.assert_allclose(traj.times, [0, 2, 3.5])
    np.testing.assert_allclose(traj.position(1.0), [2, 0])
    np.testing.assert_allclose(traj.position([2.75, 10.0]), [[4, 1.5], [4, 3]])
    assert traj.heading(3.0) == pytest.approx(np.pi / 2)
    still = Trajectory.from_waypoints([[1, 2]])
    np.testing.assert_allclose(still.position(5.0), [1, 2])


@pytest.mark.parametrize(
    "points", [[], [[0, np.nan], [1, 1]], [[0, 0, 0]]],
)
def test_bad_trajectories(points):
    with pytest.raises(TrajectoryError):
        Trajectory.from_waypoints(points)
    with pytest.raises(TrajectoryError, match="increasing"):
        Trajectory(np.array([0.0, 0.0]), np.zeros((2, 2)))


def test_envelope_hand_values():
    w = blend_envelope(11, 10.0, blend_in=0.2, blend_out=0.4)
    assert w[0] == 0.0 and w[1] == pytest.approx(0.5) and w[2] == 1.0 and w[5] == 1.0
    assert w[-1] == 0.0 and w[8] == pytest.approx(0.5)


def test_anchor_alignment_places_and_turns_the_clip():
    walk = shipped_library()["dm_walk"]
    traj = Trajectory.from_waypoints([[0, 0], [0, 10]], speed=1.0)  # walking north
    aligned = align_to_trajectory(walk, traj, start_time=2.0)
    np.testing.assert_allclose(aligned.clip.root_pos[0, :2], [0, 2], atol=1e-9)
    assert rot.heading_angle(aligned.clip.local_rot[0, 0]) == pytest.approx(np.pi / 2, abs=1e-6)
    # its own forward motion now goes north
    assert aligned.clip.root_pos[-1, 1] - aligned.clip.root_pos[0, 1] > 1.0
    assert aligned.frame_at(2.0) == 0 and aligned.frame_at(1.0) is None


def test_follow_alignment_rides_the_trajectory():
    wave = gesture_clips()["wave_right"]
    traj = Trajectory.from_waypoints([[0, 0], [10, 10]], speed=1.0)
    aligned = align_to_trajectory(wave, traj, start_time=1.0, follow=True)
    times = 1.0 + np.arange(wave.num_frames) / wave.fps
    np.testing.assert_allclose(aligned.clip.root_pos[:, :2], traj.position(times), atol=1e-9)
    assert aligned.weight[0] == 0.0 and aligned.weight[wave.num_frames // 2] == 1.0
    # the masked arm's local rotations are untouched by alignment
    np.testing.assert_allclose(aligned.clip.local_rot[:, 1:], wave.local_rot[:, 1:])


def test_blend_windows_must_fit():
    wave = gesture_clips()["wave_right"]
    with pytest.raises(MotionError, match="blend windows"):
        align_to_trajectory(wave, Trajectory.from_waypoints([[0, 0]]), 0.0, blend_in=5, blend_out=5)
