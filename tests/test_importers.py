import json

import numpy as np
import pytest

from pacer_plus_core import conventions as cv
from pacer_plus_core import rotations as rot
from pacer_plus_core.humanoid import anthropometry as an
from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.clip import MotionError
from pacer_plus_core.motion.importers.bvh import load_bvh
from pacer_plus_core.motion.importers.deepmimic import load_deepmimic
from pacer_plus_core.motion.importers.smpl import load_smpl_npz
from pacer_plus_core.motion.io import load_motion_file
from pacer_plus_core.motion.skeleton import Skeleton, default_skeleton

SMPL_PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21]


def _smpl_native_offsets():
    # (x, y, z)_smpl = (y, z, x)_zup, in SMPL joint order
    return np.array([[0, 0, 0] if n == "Pelvis" else np.array(an.SMPL_OFFSETS_ZUP[n])[[1, 2, 0]]
                     for n in cv.SMPL_BODY_NAMES], dtype=float)  # fmt: skip


def _smpl_fk(poses, trans):
    """Reference SMPL forward kinematics, written independently of the importer."""
    from scipy.spatial.transform import Rotation

    t = poses.shape[0]
    offs = _smpl_native_offsets()
    pos = np.zeros((t, 24, 3))
    mats = np.zeros((t, 24, 3, 3))
    for j in range(24):
        r = Rotation.from_rotvec(poses[:, 3 * j : 3 * j + 3]).as_matrix()
        p = SMPL_PARENTS[j]
        if p < 0:
            mats[:, j] = r
            pos[:, j] = trans + np.array([-0.0018, -0.2233, 0.0282])
        else:
            mats[:, j] = mats[:, p] @ r
            pos[:, j] = pos[:, p] + np.einsum("tij,j->ti", mats[:, p], offs[j])
    return pos


def _smpl_skeleton():
    offsets = np.array([[0, 0, 0] if n == "Pelvis" else an.SMPL_OFFSETS_ZUP[n] for n in cv.BODY_NAMES], dtype=float)
    d = default_skeleton()
    return Skeleton(offsets, d.sole_bodies, d.sole_local, d.sole_foot, d.pelvis_height)


@pytest.mark.parametrize("up", ["z", "y"])
def test_smpl_npz_fk_matches_reference_joints(tmp_path, up):
    rng = np.random.default_rng(5)
    poses = rng.normal(scale=0.4, size=(12, 72))
    trans = rng.normal(size=(12, 3))
    path = tmp_path / "clip.npz"
    np.savez(path, poses=np.concatenate([poses, np.zeros((12, 84))], 1), trans=trans, mocap_framerate=60.0)
    clip = load_smpl_npz(path, up=up)
    assert clip.fps == 60.0 and clip.num_frames == 12
    ours, _ = mc.fk(clip, _smpl_skeleton())
    ref = _smpl_fk(poses, trans)[:, list(cv.SMPL_TO_OURS)]
    if up == "y":
        ref = ref[..., [2, 0, 1]]  # the y-up world turned z-up: (x, y, z) = (z, x, y)
    np.testing.assert_allclose(ours, ref, atol=1e-9)


def test_video_confidence_becomes_the_mask(tmp_path):
    conf = np.ones((4, 24))
    conf[:, cv.SMPL_BODY_NAMES.index("L_Wrist")] = 0.2  # occluded wrist
    conf[2, cv.SMPL_BODY_NAMES.index("Head")] = 0.49
    path = tmp_path / "video.npz"
    np.savez(path, poses=np.zeros((4, 72)), trans=np.zeros((4, 3)), fps=30, confidence=conf)
    clip = load_smpl_npz(path, threshold=0.5)
    assert clip.category == "video"
    assert not clip.mask[:, cv.BODY_INDEX["L_Wrist"]].any()
    assert not clip.mask[2, cv.BODY_INDEX["Head"]] and clip.mask[1, cv.BODY_INDEX["Head"]]
    assert clip.mask.sum() == 4 * 24 - 4 - 1


def _write_bvh(path, up="y", unit=100.0, order=("Z", "X", "Y"), frames=None):
    """A tiny CMU-named skeleton whose zero pose is a T-pose facing +z (y-up) or -y... (z-up)."""
    def v(x, y, z):  # y-up coordinates -> file coordinates
        p = np.array([x, y, z]) * unit / 100.0
        return p if up == "y" else np.array([p[0], -p[2], p[1]])  # z-up: (x, y, z) = (x, -z, y)

    rot_ch = " ".join(f"{a}rotation" for a in order)
    joints = [("Hips", None, v(0, 0, 0)), ("LeftUpLeg", "Hips", v(10, -5, 0)), ("LeftLeg", "LeftUpLeg", v(0, -40, 0)),
              ("LeftFoot", "LeftLeg", v(0, -40, 0)), ("RightUpLeg", "Hips", v(-10, -5, 0)),
              ("RightLeg", "RightUpLeg", v(0, -40, 0)), ("RightFoot", "RightLeg", v(0, -40, 0)),
              ("Spine", "Hips", v(0, 10, 0)), ("Neck", "Spine", v(0, 40, 0)), ("Head", "Neck", v(0, 10, 0)),
              ("LeftArm", "Spine", v(15, 35, 0)), ("LeftForeArm", "LeftArm", v(25, 0, 0)),
              ("RightArm", "Spine", v(-15, 35, 0)), ("RightForeArm", "RightArm", v(-25, 0, 0))]  # fmt: skip
    children = {}
    for name, parent, _ in joints:
        children.setdefault(parent, []).append(name)
    offs = {n: o for n, _, o in joints}

    def block(name, depth):
        ind = "  " * depth
        kind = "ROOT" if depth == 0 else "JOINT"
        ch = (f"CHANNELS 6 Xposition Yposition Zposition {rot_ch}" if depth == 0 else f"CHANNELS 3 {rot_ch}")
        lines = [f"{ind}{kind} {name}", f"{ind}{{", f"{ind}  OFFSET {' '.join(f'{x:.6f}' for x in offs[name])}",
                 f"{ind}  {ch}"]  # fmt: skip
        for c in children.get(name, []):
            lines += block(c, depth + 1)
        if name not in children:
            lines += [f"{ind}  End Site", f"{ind}  {{", f"{ind}    OFFSET 0 0 0", f"{ind}  }}"]
        return [*lines, f"{ind}}}"]

    names = [n for n, _, _ in joints]
    frames = frames or [{}]
    rows = []
    for fr in frames:
        vals = []
        for n in names:
            if n == "Hips":
                vals += list(v(*fr.get("root", (0.0, 90.0, 0.0))))
            angles = dict(fr.get(n, {}))
            vals += [angles.get(a, 0.0) for a in order]
        rows.append(" ".join(f"{x:.6f}" for x in vals))
    text = "\n".join(["HIERARCHY", *block("Hips", 0), "MOTION", f"Frames: {len(rows)}", "Frame Time: 0.033333", *rows])
    path.write_text(text + "\n")
    return {"Pelvis": "Hips", "L_Hip": "LeftUpLeg", "L_Knee": "LeftLeg", "L_Ankle": "LeftFoot",
            "R_Hip": "RightUpLeg", "R_Knee": "RightLeg", "R_Ankle": "RightFoot", "Spine": "Spine",
            "Neck": "Neck", "Head": "Head", "L_Shoulder": "LeftArm", "L_Elbow": "LeftForeArm",
            "R_Shoulder": "RightArm", "R_Elbow": "RightForeArm"}  # fmt: skip


@pytest.mark.parametrize(("up", "unit", "order"), [("y", 100.0, ("Z", "X", "Y")), ("z", 1.0, ("X", "Y", "Z"))])
def test_bvh_known_rotations(tmp_path, up, unit, order):
    # frame 1: left knee flexed 30 deg (about the lateral axis, foot goes back), left arm lowered 90 deg
    lower_arm = -90.0  # about the forward axis (+z in y-up files; -y after the z-up conversion)
    forward_axis = "Z" if up == "y" else "Y"
    arm_angle = lower_arm if up == "y" else -lower_arm
    frames = [{}, {"LeftLeg": {"X": 30.0}, "LeftArm": {forward_axis: arm_angle}}]
    jmap = _write_bvh(tmp_path / "t.bvh", up=up, unit=unit, order=order, frames=frames)
    clip = load_bvh(tmp_path / "t.bvh", joint_map=jmap, reference="rest")
    assert clip.num_frames == 2 and clip.fps == pytest.approx(30.0, rel=1e-3)
    pos, _ = mc.fk(clip)
    b = cv.BODY_INDEX
    # frame 0 is the T-pose: our rest orientation above the hips; the legs differ by the few
    # degrees leg IK needs to put our (slightly bent) SMPL legs' ankles where the source's are
    angle = rot.quat_angle(clip.local_rot[0], rot.quat_identity((24,)))
    legs = [b[n] for n in ("L_Hip", "L_Knee", "L_Ankle", "R_Hip", "R_Knee", "R_Ankle")]
    upper = [i for i in range(1, 24) if i not in legs]
    assert angle[upper].max() < 1e-6 and angle[legs].max() < 0.12
    assert rot.heading_angle(clip.local_rot[0, 0]) == pytest.approx(0.0, abs=1e-6)  # faces +x
    shank = pos[1, b["L_Ankle"]] - pos[1, b["L_Knee"]]
    shank /= np.linalg.norm(shank)
    np.testing.assert_allclose(shank, [-np.sin(np.pi / 6), 0.0, -np.cos(np.pi / 6)], atol=0.03)
    assert mc.hinge_angles(clip)[1, cv.JOINT_NAMES.index("L_Knee_y")] == pytest.approx(np.pi / 6, abs=0.1)
    # the ankle sits where the scaled source ankle is, relative to the pelvis (no skating from proportions)
    scale = clip.meta["retarget_scale"]
    src = np.array([-np.sin(np.pi / 6) * 0.4, 0.1, -0.05 - 0.4 - np.cos(np.pi / 6) * 0.4])  # y-up source, our axes
    np.testing.assert_allclose(pos[1, b["L_Ankle"]] - pos[1, b["Pelvis"]], src * unit * scale, atol=3e-3)
    arm = pos[1, b["L_Elbow"]] - pos[1, b["L_Shoulder"]]
    np.testing.assert_allclose(arm / np.linalg.norm(arm), [0.0, 0.0, -1.0], atol=0.11)


def test_deepmimic_knee_sign_and_axes(tmp_path):
    frame = [0.0333, 0.0, 0.85, 0.0, 1, 0, 0, 0] + [1, 0, 0, 0] * 2 + [1, 0, 0, 0] + [-0.5] + [1, 0, 0, 0] * 2 + [0.0]
    frame += [1, 0, 0, 0] + [0.0] + [1, 0, 0, 0] * 2 + [0.0]
    assert len(frame) == 44
    path = tmp_path / "humanoid3d_test.txt"
    path.write_text(json.dumps({"Loop": "none", "Frames": [frame, frame]}))
    clip = load_deepmimic(path)
    assert clip.name == "test" and clip.fps == 30.0
    # DeepMimic flexes knees negatively about +z; ours positively about y
    assert mc.hinge_angles(clip)[0, cv.JOINT_NAMES.index("R_Knee_y")] == pytest.approx(0.5, abs=0.1)
    pos, _ = mc.fk(clip)
    arm = pos[0, cv.BODY_INDEX["L_Elbow"]] - pos[0, cv.BODY_INDEX["L_Shoulder"]]
    assert arm[2] < -0.2  # the I-pose reference: arms hang down


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("bad.txt", "{not json", "not a DeepMimic JSON"),
        ("short.txt", json.dumps({"Frames": [[0.1] * 43]}), "does not have 44"),
        ("empty.txt", json.dumps({"Frames": []}), "zero frames"),
        ("nan.txt", '{"Frames": [[' + ", ".join(["NaN"] * 44) + "]]}", "NaN"),
        ("nokey.txt", json.dumps({"frames": 1}), "no 'Frames'"),
        ("trunc.bvh", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0", "unexpected end"),
        ("garbage.bvh", "HIERARCHY\nROOT Hips\n{\n OFFSET a b c\n}", "expected a number"),
        ("bad.npz", "this is not a zip", "not a readable .npz"),
    ],
)  # fmt: skip
def test_bad_files_get_clear_errors(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(MotionError, match=message) as info:
        load_motion_file(path)
    assert name in str(info.value)


def test_bvh_truncated_motion_and_unknown_joints(tmp_path):
    jmap = _write_bvh(tmp_path / "t.bvh", frames=[{}, {}, {}])
    text = (tmp_path / "t.bvh").read_text()
    (tmp_path / "cut.bvh").write_text(text[: len(text) - 40])
    with pytest.raises(MotionError, match=r"cut.bvh.*truncated"):
        load_bvh(tmp_path / "cut.bvh", joint_map=jmap, reference="rest")
    with pytest.raises(MotionError, match="LeftHandd"):
        load_bvh(tmp_path / "t.bvh", joint_map={**jmap, "L_Wrist": "LeftHandd"}, reference="rest")
    assert load_bvh(tmp_path / "t.bvh", reference="rest").num_frames == 3  # CMU names: preset detected
    (tmp_path / "odd.bvh").write_text(text.replace("Hips", "Root0"))
    with pytest.raises(MotionError, match="unknown skeleton"):
        load_bvh(tmp_path / "odd.bvh")


def test_smpl_npz_bad_contents(tmp_path):
    path = tmp_path / "x.npz"
    np.savez(path, poses=np.zeros((3, 72)))
    with pytest.raises(MotionError, match=r"missing trans.*poses"):
        load_smpl_npz(path)
    np.savez(path, poses=np.zeros((3, 60)), trans=np.zeros((3, 3)), fps=30)
    with pytest.raises(MotionError, match=r"\(T, >=72\)"):
        load_smpl_npz(path)
    poses = np.zeros((3, 72))
    poses[1, 5] = np.nan
    np.savez(path, poses=poses, trans=np.zeros((3, 3)), fps=30)
    with pytest.raises(MotionError, match="NaN"):
        load_smpl_npz(path)
    np.savez(path, poses=np.zeros((0, 72)), trans=np.zeros((0, 3)), fps=30)
    with pytest.raises(MotionError, match="zero frames"):
        load_smpl_npz(path)


def test_missing_file_and_unknown_extension(tmp_path):
    with pytest.raises(MotionError, match="no such file"):
        load_motion_file(tmp_path / "nope.bvh")
    (tmp_path / "x.fbx").write_text("")
    with pytest.raises(MotionError, match="unknown motion format"):
        load_motion_file(tmp_path / "x.fbx")
