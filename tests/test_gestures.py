import numpy as np
import pytest

from pacer_plus_core import conventions as cv
from pacer_plus_core.humanoid.body import joint_ranges
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.gestures import gesture_clips

REQUIRED = ["wave_left", "wave_right", "wave_both", "phone_call_left", "phone_call_right", "texting", "point_left",
            "point_right", "hail_taxi", "stop_palm", "check_watch", "carry_bag_right", "hands_in_pockets",
            "arms_crossed", "talking_hands", "shrug", "scratch_head", "look_around"]  # fmt: skip


@pytest.fixture(scope="module")
def clips():
    return gesture_clips()


def test_every_required_gesture_exists_with_several_labels(clips):
    for name in REQUIRED:
        assert name in clips
        assert len(clips[name].labels) >= 2
        assert clips[name].category == "gesture" and clips[name].mask is not None


def test_masks_follow_the_gesture_part(clips):
    wave = clips["wave_right"]
    assert wave.mask[:, cv.BODY_INDEX["R_Elbow"]].all() and not wave.mask[:, cv.BODY_INDEX["L_Elbow"]].any()
    assert clips["look_around"].mask[:, cv.BODY_INDEX["Head"]].all()


def test_gestures_stay_within_joint_ranges(clips):
    hinges = np.array([r for b in cv.JOINT_BODIES for r in joint_ranges(b)])
    for c in clips.values():
        angles = mc.hinge_angles(c)
        margin = 0.15  # rad of slack: Euler decomposition of IK results
        assert np.all(angles >= hinges[:, 0] - margin), c.name
        assert np.all(angles <= hinges[:, 1] + margin), c.name


def test_wave_raises_the_hand_above_the_head_and_moves_it(clips):
    pos, _ = mc.fk(clips["wave_right"])
    wrist, head = pos[:, cv.BODY_INDEX["R_Wrist"]], pos[:, cv.BODY_INDEX["Head"]]
    middle = slice(30, 90)
    assert np.all(wrist[middle, 2] > head[middle, 2] - 0.05)
    assert np.ptp(wrist[middle, 1]) > 0.10  # side-to-side waving
    assert wrist[0, 2] < 1.0 and wrist[-1, 2] < 1.0  # starts and ends with the arm down


def test_phone_call_brings_the_hand_to_the_ear(clips):
    pos, _ = mc.fk(clips["phone_call_left"])
    k = clips["phone_call_left"].num_frames // 2
    hand, head = pos[k, cv.BODY_INDEX["L_Hand"]], pos[k, cv.BODY_INDEX["Head"]]
    assert np.linalg.norm(hand - (head + np.array([0.02, 0.1, 0.07]))) < 0.12


def test_motion_is_smooth(clips):
    for c in clips.values():
        pos, _ = mc.fk(c)
        acc = np.diff(pos, n=2, axis=0) * c.fps**2
        assert np.abs(acc).max() < 30.0, c.name  # m/s^2: no pops between keys
