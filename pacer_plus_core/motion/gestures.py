"""Authored gesture clips for pedestrians: upper-body keyframes with natural timing and easing.

A gesture is keyed as *where the hands go* (targets near named landmarks of the body, e.g. "the
right ear", "in front of the chest"), an elbow direction, wrist angles, and spine / neck / head
angles. Between keys every channel eases with a smoothstep (zero velocity at each key, which is how
a wave or a talking hand pauses at its extremes); each frame the arms are solved by two-bone IK.
The keys live in this file as data, so a new gesture is a few lines.

Clips stand in place (root fixed, legs neutral) with a mask over the body part the gesture uses;
the planner composites that part onto locomotion.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.motion.clip import MotionClip
from pacer_plus_core.motion.skeleton import default_skeleton, forward_kinematics

FPS = 30.0
Vec = tuple[float, float, float]

# Landmarks of the default body in the standing rest pose (left side; y is mirrored for the right),
# metres in the pelvis-root frame. Targets are for the wrist joint.
LANDMARKS: dict[str, Vec] = {
    "side": (0.0, 0.20, 0.90),  # arm hanging, elbow slightly bent
    "ear": (0.01, 0.10, 1.58),
    "head_top": (0.03, 0.05, 1.74),
    "chest": (0.22, 0.02, 1.20),  # in front of the chest
    "belly": (0.26, 0.05, 1.02),
    "shoulder": (-0.046, 0.176, 1.399),
    "pocket": (0.03, 0.17, 0.86),
    "hip": (-0.02, 0.19, 0.96),
}


@dataclass(frozen=True)
class Hand:
    """Where one hand goes at a key.

    Attributes:
        at: landmark name (``LANDMARKS``).
        offset: added to the landmark (m; y is outward for either side).
        pole: direction the elbow points (x forward, y outward, z up).
        wrist: wrist hinge angles (deg, x y z, left-side signs; mirrored for the right).
    """

    at: str = "side"
    offset: Vec = (0.0, 0.0, 0.0)
    pole: Vec = (-0.6, 0.6, -0.3)
    wrist: Vec = (0.0, 0.0, 0.0)


REST = Hand()


@dataclass(frozen=True)
class Key:
    """One keyframe: time and pose. Angles are hinge angles in degrees (x, y, z)."""

    t: float
    left: Hand = REST
    right: Hand = REST
    spine: Vec = (0.0, 0.0, 0.0)  # spread over Torso, Spine, Chest
    neck: Vec = (0.0, 0.0, 0.0)
    head: Vec = (0.0, 0.0, 0.0)
    thorax: Vec = (0.0, 0.0, 0.0)  # both collars, left-side signs (shrug: -x raises? see below)


@dataclass(frozen=True)
class Gesture:
    """An authored gesture.

    Attributes:
        name: clip name.
        labels: descriptions for text matching; the first is the main one.
        part: the body-part preset tracked when this gesture is the content.
        keys: keyframes, increasing in time.
        loop: the gesture may repeat (its last key equals its first).
    """

    name: str
    labels: tuple[str, ...]
    part: cv.BodyPart
    keys: tuple[Key, ...]
    loop: bool = False
    meta: dict[str, object] = field(default_factory=dict)


def _smooth(u: np.ndarray) -> np.ndarray:
    return u * u * (3.0 - 2.0 * u)


_HAND_SLOTS = (12, 21)  # channel offsets of the two hand targets (shoulder-relative vectors)


def _channels(key: Key) -> np.ndarray:
    """A key as one flat vector of interpolated channels (hand targets relative to the shoulder)."""
    parts = [key.spine, key.neck, key.head, key.thorax]
    shoulder = np.asarray(LANDMARKS["shoulder"])
    for hand in (key.left, key.right):
        parts += [tuple(np.add(LANDMARKS[hand.at], hand.offset) - shoulder), hand.pole, hand.wrist]
    return np.concatenate([np.asarray(p, dtype=np.float64) for p in parts])


def _slerp_vectors(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Interpolate vectors by direction (great circle) and length (linear).

    Hands then move in arcs around the shoulder instead of cutting straight lines past it.
    """
    la, lb = np.linalg.norm(a, axis=-1, keepdims=True), np.linalg.norm(b, axis=-1, keepdims=True)
    ua, ub = a / np.maximum(la, 1e-9), b / np.maximum(lb, 1e-9)
    omega = np.arccos(np.clip(np.sum(ua * ub, axis=-1, keepdims=True), -1.0, 1.0))
    so = np.sin(omega)
    small = so < 1e-6
    wa = np.where(small, 1 - w, np.sin((1 - w) * omega) / np.where(small, 1.0, so))
    wb = np.where(small, w, np.sin(w * omega) / np.where(small, 1.0, so))
    return (wa * ua + wb * ub) * (la * (1 - w) + lb * w)


def _sample(keys: tuple[Key, ...], times: np.ndarray) -> np.ndarray:
    """Eased piecewise interpolation of the key channels at ``times``."""
    kt = np.array([k.t for k in keys])
    values = np.stack([_channels(k) for k in keys])
    idx = np.clip(np.searchsorted(kt, times, side="right") - 1, 0, len(keys) - 2)
    u = np.clip((times - kt[idx]) / np.maximum(kt[idx + 1] - kt[idx], 1e-9), 0.0, 1.0)
    w = _smooth(u)[:, None]
    out = values[idx] * (1 - w) + values[idx + 1] * w
    for s in _HAND_SLOTS:
        out[:, s : s + 3] = _slerp_vectors(values[idx, s : s + 3], values[idx + 1, s : s + 3], w)
    return out


def _frame_from(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation matrix whose columns are the orthonormal frame (a, b', a x b') from two directions."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b - np.sum(a * b, axis=-1, keepdims=True) * a
    b = b / np.maximum(np.linalg.norm(b, axis=-1, keepdims=True), 1e-9)
    return np.stack([a, b, np.cross(a, b)], axis=-1)


def _arm_ik(side: int, shoulder: np.ndarray, parent_rot: np.ndarray, target: np.ndarray, pole: np.ndarray):
    """Shoulder and elbow local rotations ``(T, 4)`` putting the wrist joint on ``target``.

    The elbow lies in the plane of shoulder, target and ``pole``; it flexes about its z hinge
    (-z on the left, +z on the right, as the anatomical ranges say).
    """
    skel = default_skeleton()
    name = "LR"[side]
    off_e = skel.offsets[cv.BODY_INDEX[f"{name}_Elbow"]]
    off_w = skel.offsets[cv.BODY_INDEX[f"{name}_Wrist"]]
    a, b = np.linalg.norm(off_e), np.linalg.norm(off_w)
    to_t = target - shoulder
    d = np.clip(np.linalg.norm(to_t, axis=-1), 0.3 * (a + b), 0.995 * (a + b))
    u = to_t / np.linalg.norm(to_t, axis=-1, keepdims=True)
    w = pole - np.sum(pole * u, axis=-1, keepdims=True) * u
    w = w / np.maximum(np.linalg.norm(w, axis=-1, keepdims=True), 1e-9)
    cos_a = np.clip((a * a + d * d - b * b) / (2 * a * d), -1.0, 1.0)
    elbow = shoulder + a * (cos_a[:, None] * u + np.sqrt(1 - cos_a**2)[:, None] * w)
    upper = elbow - shoulder
    fore = shoulder + d[:, None] * u - elbow
    hinge_sign = -1.0 if side == 0 else 1.0
    # In the rest frame the flexion axis is hinge_sign * z and the bone is the elbow offset.
    bend_axis = np.cross(upper, fore)
    rest = _frame_from(off_e[None], np.array([[0.0, 0.0, hinge_sign]]))
    now = _frame_from(upper, bend_axis)
    r_world = now @ np.swapaxes(rest, -1, -2)
    q_world = rot.matrix_to_quat(r_world)
    q_shoulder = rot.quat_mul(rot.quat_conjugate(parent_rot), q_world)
    cos_e = np.sum(upper * fore, axis=-1) / (np.linalg.norm(upper, axis=-1) * np.linalg.norm(fore, axis=-1))
    flex = np.arccos(np.clip(cos_e, -1.0, 1.0))
    q_elbow = rot.quat_from_axis_angle(np.outer(flex, [0.0, 0.0, hinge_sign]))
    return q_shoulder, q_elbow


def _mirror_angles(v: np.ndarray) -> np.ndarray:
    return v * np.array([-1.0, 1.0, -1.0])


def gesture_to_clip(g: Gesture) -> MotionClip:
    """Render a gesture's keys into a 30 fps clip."""
    skel = default_skeleton()
    times = np.arange(0.0, g.keys[-1].t + 1e-9, 1.0 / FPS)
    ch = _sample(g.keys, times)
    t = len(times)
    local = rot.quat_identity((t, cv.NUM_BODIES))
    deg = np.deg2rad
    spine, neck, head, thorax = (ch[:, i : i + 3] for i in (0, 3, 6, 9))
    for body in ("Torso", "Spine", "Chest"):
        local[:, cv.BODY_INDEX[body]] = rot.quat_from_euler_xyz(deg(spine) / 3.0)
    local[:, cv.BODY_INDEX["Neck"]] = rot.quat_from_euler_xyz(deg(neck))
    local[:, cv.BODY_INDEX["Head"]] = rot.quat_from_euler_xyz(deg(head))
    local[:, cv.BODY_INDEX["L_Thorax"]] = rot.quat_from_euler_xyz(deg(thorax))
    local[:, cv.BODY_INDEX["R_Thorax"]] = rot.quat_from_euler_xyz(deg(_mirror_angles(thorax)))
    root = np.tile([0.0, 0.0, skel.pelvis_height], (t, 1))
    pos, grot = forward_kinematics(local, root, skel)
    chest = cv.BODY_INDEX["Chest"]
    chest_rest = np.array([0.0, 0.0, 1.246])  # chest joint of the standing default body
    for side in (0, 1):
        base = 12 + side * 9
        target_rest = ch[:, base : base + 3] + np.asarray(LANDMARKS["shoulder"])
        pole, wrist = ch[:, base + 3 : base + 6], ch[:, base + 6 : base + 9]
        flip = np.array([1.0, 1.0 if side == 0 else -1.0, 1.0])
        # targets ride with the chest, so a leaning torso carries the hands along
        target = pos[:, chest] + rot.quat_apply(grot[:, chest], target_rest * flip - chest_rest)
        pole_w = rot.quat_apply(grot[:, chest], pole * flip)
        name = "LR"[side]
        thorax_i = cv.BODY_INDEX[f"{name}_Thorax"]
        q_s, q_e = _arm_ik(side, pos[:, cv.BODY_INDEX[f"{name}_Shoulder"]], grot[:, thorax_i], target, pole_w)
        local[:, cv.BODY_INDEX[f"{name}_Shoulder"]] = q_s
        local[:, cv.BODY_INDEX[f"{name}_Elbow"]] = q_e
        w = deg(wrist) if side == 0 else deg(_mirror_angles(wrist))
        local[:, cv.BODY_INDEX[f"{name}_Wrist"]] = rot.quat_from_euler_xyz(w)
    mask = np.tile(np.array(cv.body_part_mask(g.part)), (t, 1))
    return MotionClip(
        name=g.name, fps=FPS, root_pos=root, local_rot=local, mask=mask, labels=g.labels, category="gesture",
        source="authored (pacer_plus_core/motion/gestures.py)", licence="Apache-2.0 (project)", loop=g.loop,
        meta={"part": g.part.value, **g.meta},
    )  # fmt: skip


def _wave_keys(side: str, cycles: int = 4, period: float = 0.5) -> tuple[Key, ...]:
    up = Hand("shoulder", (0.10, 0.22, 0.42), (-0.2, 1.0, -0.6), (0.0, 0.0, 0.0))
    out = Hand("shoulder", (0.10, 0.36, 0.38), (-0.2, 1.0, -0.6), (0.0, 0.0, 0.0))
    keys = [Key(0.0), Key(0.7, **{side: up})]
    t = 0.7
    for i in range(cycles * 2):
        t += period / 2
        keys.append(Key(t, **{side: out if i % 2 == 0 else up}))
    keys.append(Key(t + 0.8))
    return tuple(keys)


def _both(hand: Hand) -> dict[str, Hand]:
    return {"left": hand, "right": hand}


def _hold(t_in: float, hold: float, t_out: float, **pose) -> tuple[Key, ...]:
    """Rest → pose (over ``t_in`` s) → hold → rest (over ``t_out`` s)."""
    return (Key(0.0), Key(t_in, **pose), Key(t_in + hold, **pose), Key(t_in + hold + t_out))


_PHONE = Hand("ear", (0.04, 0.05, -0.11), (0.2, 1.0, -1.0), (0.0, 0.0, -20.0))
_TEXT_L = Hand("belly", (-0.06, 0.03, 0.08), (-1.0, 0.3, -1.0), (0.0, 0.0, 0.0))
_TEXT_R = Hand("belly", (-0.06, -0.03, 0.08), (-1.0, 0.3, -1.0), (0.0, 0.0, 0.0))
_POINT = Hand("shoulder", (0.50, 0.18, 0.05), (0.0, 0.2, -1.0), (0.0, 0.0, 0.0))
_HAIL = Hand("shoulder", (0.25, 0.20, 0.42), (-0.3, 1.0, -0.4), (0.0, 0.0, 0.0))
_STOP = Hand("shoulder", (0.45, 0.05, 0.02), (0.0, 1.0, -1.0), (0.0, 0.0, 55.0))
_WATCH_L = Hand("chest", (0.0, 0.10, -0.02), (-0.2, 1.0, -0.6), (0.0, 0.0, 0.0))
_CROSS_L = Hand("chest", (-0.06, -0.16, -0.04), (0.6, 1.0, -0.5), (0.0, 0.0, 0.0))
_CROSS_R = Hand("chest", (-0.02, -0.14, -0.08), (0.6, 1.0, -0.5), (0.0, 0.0, 0.0))
_POCKET = Hand("pocket", (0.0, 0.0, 0.0), (-1.0, 0.5, -0.2), (0.0, 0.0, 0.0))
_BAG = Hand("side", (-0.02, 0.06, -0.02), (-1.0, 0.2, -0.1), (0.0, 0.0, 0.0))
_SCRATCH = Hand("head_top", (0.0, 0.06, -0.03), (0.2, 1.0, 0.3), (0.0, 0.0, 0.0))
_SHRUG = Hand("hip", (0.20, 0.12, 0.12), (-0.5, 1.0, -0.5), (0.0, 0.0, 0.0))


def _talk_keys() -> tuple[Key, ...]:
    a = Hand("belly", (0.0, 0.10, 0.05), (-0.6, 1.0, -0.8))
    b = Hand("belly", (0.06, 0.16, 0.12), (-0.6, 1.0, -0.8))
    c = Hand("belly", (0.02, 0.06, 0.14), (-0.6, 1.0, -0.8))
    keys = [Key(0.0), Key(0.6, left=a, right=c), Key(1.1, left=b, right=a), Key(1.6, left=c, right=b),
            Key(2.1, left=a, right=c), Key(2.6, left=b, right=a), Key(3.3)]  # fmt: skip
    return tuple(keys)


def _look_around_keys() -> tuple[Key, ...]:
    return (Key(0.0), Key(0.8, neck=(0, 0, 25), head=(0, 0, 25)), Key(1.6, neck=(0, 0, 25), head=(0, 0, 25)),
            Key(2.6, neck=(0, 0, -25), head=(0, 0, -25)), Key(3.4, neck=(0, 0, -25), head=(0, 0, -25)),
            Key(4.2))  # fmt: skip


def _sides(base: str, hand: Hand, labels_left: tuple[str, ...], labels_right: tuple[str, ...],
           part_l: cv.BodyPart, part_r: cv.BodyPart, **extra) -> list[Gesture]:  # fmt: skip
    return [
        Gesture(f"{base}_left", labels_left, part_l, _hold(0.8, 2.4, 0.8, left=hand, **extra)),
        Gesture(f"{base}_right", labels_right, part_r, _hold(0.8, 2.4, 0.8, right=hand, **extra)),
    ]


def _gestures() -> list[Gesture]:
    arm_l, arm_r, arms, upper, head = (cv.BodyPart.LEFT_ARM, cv.BodyPart.RIGHT_ARM, cv.BodyPart.ARMS,
                                       cv.BodyPart.UPPER, cv.BodyPart.HEAD)  # fmt: skip
    g = [
        Gesture("wave_right", ("wave with the right hand", "waving right hand", "say hello waving the right arm"),
                arm_r, _wave_keys("right")),
        Gesture("wave_left", ("wave with the left hand", "waving left hand", "say hi waving the left arm"),
                arm_l, _wave_keys("left")),
        Gesture("wave_both", ("wave with both hands", "waving both arms", "wave both arms in the air"),
                arms, tuple(Key(k.t, left=k.right, right=k.right) for k in _wave_keys("right"))),
        *_sides("phone_call", _PHONE,
                ("talk on the phone with the left hand", "phone call holding the phone to the left ear"),
                ("talk on the phone with the right hand", "phone call holding the phone to the right ear"),
                arm_l, arm_r, head=(0, 0, 0)),
        Gesture("texting", ("texting on a phone", "looking at the phone", "typing a message on a smartphone"),
                upper, _hold(0.8, 3.0, 0.8, left=_TEXT_L, right=_TEXT_R, neck=(0, 25, 0), head=(0, 15, 0))),
        *_sides("point", _POINT, ("point with the left hand", "pointing left arm at something"),
                ("point with the right hand", "pointing at something with the right arm"), arm_l, arm_r),
        Gesture("hail_taxi", ("hail a taxi", "raise the right arm to call a cab", "flag down a car"),
                arm_r, _hold(0.7, 2.0, 0.8, right=_HAIL)),
        Gesture("stop_palm",
                ("stop gesture with the palm", "hold up a hand to stop the car", "halt sign with the hand"),
                arm_r, _hold(0.6, 2.0, 0.7, right=_STOP)),
        Gesture("check_watch", ("check the watch", "look at the wristwatch", "what time is it"),
                upper, _hold(0.8, 1.6, 0.8, left=_WATCH_L, neck=(0, 30, 0), head=(0, 15, 0))),
        Gesture("carry_bag_right", ("carry a bag in the right hand", "holding a shopping bag", "carrying luggage"),
                arm_r, _hold(0.5, 3.0, 0.5, right=_BAG)),
        Gesture("hands_in_pockets", ("hands in pockets", "walk with both hands in the pockets"),
                arms, _hold(0.8, 3.0, 0.8, **_both(_POCKET))),
        Gesture("arms_crossed", ("arms crossed", "fold the arms across the chest"),
                arms, _hold(0.9, 2.5, 0.9, left=_CROSS_L, right=_CROSS_R)),
        Gesture("talking_hands", ("talking with hand gestures", "gesticulating while talking", "explaining something"),
                arms, _talk_keys()),
        Gesture("shrug", ("shrug the shoulders", "shrug, I don't know"),
                upper, _hold(0.5, 0.6, 0.6, **_both(_SHRUG), thorax=(20, 0, 0), head=(10, 0, 0))),
        Gesture("scratch_head", ("scratch the head", "scratching the head with the right hand", "puzzled"),
                arm_r, _hold(0.8, 1.8, 0.7, right=_SCRATCH)),
        Gesture("look_around", ("look around", "look left and right", "turn the head to look around"),
                head, _look_around_keys()),
        Gesture("stand_idle", ("stand still", "idle standing", "wait"), upper,
                (Key(0.0), Key(2.0, spine=(2, 2, 0), neck=(0, 3, 4)), Key(4.0)), loop=True),
    ]
    return g


@cache
def gesture_clips() -> dict[str, MotionClip]:
    """Every authored gesture as a clip, by name."""
    return {g.name: gesture_to_clip(g) for g in _gestures()}
