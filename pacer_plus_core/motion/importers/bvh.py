"""BVH import: any channel order, any length unit, y-up or z-up, retargeted by joint names.

Parsing and the source FK are here; the mapping onto our bodies is a ``JointMap`` (presets for the
CMU iClone conversion, the original CMU/Motionbuilder naming and Mixamo, or one given by the
caller). Up axis, facing and unit need no flags: the basis comes from the reference posture
(feet → head is up, right → left hip is left) and only the leg-length ratio scales the root.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from pacer_plus_core import rotations as rot
from pacer_plus_core.motion.clip import MotionClip, MotionError
from pacer_plus_core.motion.retarget import ARMS_DOWN_REFERENCE, JointMap, SourceMotion, retarget


@dataclass(frozen=True)
class BvhData:
    """A parsed BVH file.

    Attributes:
        names: joint names (End Sites excluded), parents before children.
        parents: parent index per joint (-1 for the root).
        offsets: ``(J, 3)`` offsets in the parent's frame (file units).
        channels: per joint, its channel names in file order.
        frame_time: seconds per frame.
        motion: ``(T, C)`` channel values.
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: np.ndarray
    channels: tuple[tuple[str, ...], ...]
    frame_time: float
    motion: np.ndarray


def _side_map(prefix: str, names: dict[str, str]) -> dict[str, str]:
    out = {}
    for ours, theirs in names.items():
        if "{s}" in theirs or "{S}" in theirs:
            out["L_" + ours] = prefix + theirs.format(s="L", S="Left")
            out["R_" + ours] = prefix + theirs.format(s="R", S="Right")
        else:
            out[ours] = prefix + theirs
    return out


PRESETS: dict[str, dict[str, str]] = {
    # CMU mocap converted by iClone / Character Creator (shared/motions/cmu_bvh).
    "cc_base": _side_map("CC_Base_", {
        "Pelvis": "Hip", "Torso": "Waist", "Spine": "Spine01", "Chest": "Spine02", "Neck": "NeckTwist01",
        "Head": "Head", "Hip": "{s}_Thigh", "Knee": "{s}_Calf", "Ankle": "{s}_Foot", "Toe": "{s}_ToeBase",
        "Thorax": "{s}_Clavicle", "Shoulder": "{s}_Upperarm", "Elbow": "{s}_Forearm", "Wrist": "{s}_Hand",
        "Hand": "{s}_Mid1",
    }),
    # The original CMU BVH conversions and Motionbuilder-style skeletons.
    "cmu": _side_map("", {
        "Pelvis": "Hips", "Torso": "LowerBack", "Spine": "Spine", "Chest": "Spine1", "Neck": "Neck",
        "Head": "Head", "Hip": "{S}UpLeg", "Knee": "{S}Leg", "Ankle": "{S}Foot", "Toe": "{S}ToeBase",
        "Thorax": "{S}Shoulder", "Shoulder": "{S}Arm", "Elbow": "{S}ForeArm", "Wrist": "{S}Hand",
        "Hand": "{S}HandIndex1",
    }),
    "mixamo": _side_map("mixamorig:", {
        "Pelvis": "Hips", "Torso": "Spine", "Spine": "Spine1", "Chest": "Spine2", "Neck": "Neck",
        "Head": "Head", "Hip": "{S}UpLeg", "Knee": "{S}Leg", "Ankle": "{S}Foot", "Toe": "{S}ToeBase",
        "Thorax": "{S}Shoulder", "Shoulder": "{S}Arm", "Elbow": "{S}ForeArm", "Wrist": "{S}Hand",
    }),
}  # fmt: skip
_REQUIRED = ("Pelvis", "Head", "L_Hip", "R_Hip", "L_Ankle", "R_Ankle")


def parse_bvh(text: str, where: str = "<bvh>") -> BvhData:
    """Parse BVH text.

    Raises:
        MotionError: for truncated or malformed files, naming ``where`` and the problem.
    """
    tokens = text.split()
    pos = 0

    def take() -> str:
        nonlocal pos
        if pos >= len(tokens):
            raise MotionError(f"{where}: unexpected end of file (truncated?)")
        pos += 1
        return tokens[pos - 1]

    def expect(word: str) -> None:
        got = take()
        if got != word:
            raise MotionError(f"{where}: expected {word!r}, found {got!r} (token {pos})")

    def number() -> float:
        tok = take()
        try:
            return float(tok)
        except ValueError:
            raise MotionError(f"{where}: expected a number, found {tok!r} (token {pos})") from None

    names, parents, offsets, channels = [], [], [], []

    def joint(parent: int) -> None:
        name = take()
        expect("{")
        idx = len(names)
        names.append(name)
        parents.append(parent)
        chans: tuple[str, ...] = ()
        offset = (0.0, 0.0, 0.0)
        while True:
            tok = take()
            if tok == "OFFSET":
                offset = (number(), number(), number())
            elif tok == "CHANNELS":
                n = int(number())
                chans = tuple(take() for _ in range(n))
            elif tok == "JOINT":
                joint(idx)
            elif tok == "End":
                expect("Site")
                expect("{")
                expect("OFFSET")
                number(), number(), number()
                expect("}")
            elif tok == "}":
                break
            else:
                raise MotionError(f"{where}: unexpected {tok!r} in joint {name!r}")
        offsets.append(offset)
        channels.append(chans)
        # offsets/channels were appended after children: reorder below by joint index
        order.append(idx)

    order: list[int] = []
    expect("HIERARCHY")
    expect("ROOT")
    joint(-1)
    inv = np.argsort(order)
    offsets_arr = np.array(offsets)[inv]
    channels_t = tuple(channels[i] for i in inv)
    expect("MOTION")
    expect("Frames:")
    n_frames = int(number())
    expect("Frame")
    expect("Time:")
    frame_time = number()
    n_ch = sum(len(c) for c in channels_t)
    values = tokens[pos:]
    if n_frames <= 0:
        raise MotionError(f"{where}: zero frames")
    if len(values) < n_frames * n_ch:
        raise MotionError(f"{where}: {len(values)} motion values for {n_frames} frames x {n_ch} channels (truncated?)")
    try:
        motion = np.array(values[: n_frames * n_ch], dtype=np.float64).reshape(n_frames, n_ch)
    except ValueError:
        raise MotionError(f"{where}: non-numeric motion values") from None
    if not np.all(np.isfinite(motion)):
        raise MotionError(f"{where}: NaN or infinite values in frame {int(np.argwhere(~np.isfinite(motion))[0, 0])}")
    if not (frame_time > 0):
        raise MotionError(f"{where}: frame time must be positive, got {frame_time}")
    return BvhData(tuple(names), tuple(parents), offsets_arr, channels_t, frame_time, motion)


def bvh_fk(bvh: BvhData, motion: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """World positions ``(T, J, 3)`` and rotations ``(T, J, 4)`` (w-first) in file coordinates."""
    motion = bvh.motion if motion is None else motion
    t = motion.shape[0]
    j_count = len(bvh.names)
    pos = np.empty((t, j_count, 3))
    grot = np.empty((t, j_count, 4))
    col = 0
    for j, chans in enumerate(bvh.channels):
        values = motion[:, col : col + len(chans)]
        col += len(chans)
        rot_axes = "".join(c[0].upper() for c in chans if c.endswith("rotation"))
        rot_cols = [i for i, c in enumerate(chans) if c.endswith("rotation")]
        local_q = rot.quat_identity((t,))
        if rot_axes:
            r = Rotation.from_euler(rot_axes, values[:, rot_cols], degrees=True)  # uppercase: intrinsic
            local_q = rot.xyzw_to_wxyz(r.as_quat())
        trans = np.tile(bvh.offsets[j], (t, 1))
        for i, c in enumerate(chans):
            if c.endswith("position"):
                trans[:, "XYZ".index(c[0].upper())] += values[:, i]
        p = bvh.parents[j]
        if p < 0:
            pos[:, j], grot[:, j] = trans, local_q
        else:
            pos[:, j] = pos[:, p] + rot.quat_apply(grot[:, p], trans)
            grot[:, j] = rot.quat_mul(grot[:, p], local_q)
    return pos, grot


def _reference_from_file(path: Path, names: tuple[str, ...], needed) -> tuple[np.ndarray, np.ndarray]:
    """Frame-0 world positions/rotations of another file, looked up by joint name."""
    other = parse_bvh(path.read_text(), str(path))
    missing = sorted(n for n in needed if n not in other.names)
    if missing:
        raise MotionError(f"{path}: reference file lacks joints {', '.join(missing)}")
    pos, grot = bvh_fk(other, other.motion[:1])
    ref_pos = np.zeros((len(names), 3))
    ref_rot = rot.quat_identity((len(names),))
    for j, n in enumerate(names):
        if n in other.names:
            ref_pos[j], ref_rot[j] = pos[0, other.names.index(n)], grot[0, other.names.index(n)]
    return ref_pos, ref_rot


def detect_preset(names: tuple[str, ...]) -> str | None:
    """The first preset whose required joints all appear in ``names``."""
    for key, mapping in PRESETS.items():
        if all(mapping[b] in names for b in _REQUIRED):
            return key
    return None


def load_bvh(
    path: str | Path,
    joint_map: dict[str, str] | None = None,
    reference: str | Path = "first",
    reference_pose: str = "tpose",
    name: str | None = None,
) -> MotionClip:
    """Import a BVH clip onto our skeleton at its own frame rate (not ground-aligned).

    Args:
        path: the file.
        joint_map: our body name → BVH joint name; a preset is detected when None.
        reference: ``"first"``: frame 0 is the reference posture and is dropped from the clip
            (most CMU iClone files start with a T-pose); ``"rest"``: the zero-channel pose is;
            or the path of another BVH of the same rig (same joint names and world axes) whose
            frame 0 is the reference, for files of that rig that lack one.
        reference_pose: the posture of that reference: ``"tpose"`` or ``"ipose"`` (arms down).
        name: clip name (default: the file stem).

    Raises:
        MotionError: for unreadable files, unknown joint names or an unknown skeleton.
    """
    path = Path(path)
    try:
        text = path.read_text(errors="strict")
    except UnicodeDecodeError:
        raise MotionError(f"{path}: not a text BVH file") from None
    bvh = parse_bvh(text, str(path))
    if joint_map is None:
        preset = detect_preset(bvh.names)
        if preset is None:
            raise MotionError(f"{path}: unknown skeleton (no preset matches); pass a joint map")
        # a preset maps every joint its rig usually has; keep those this file has
        joint_map = {ours: theirs for ours, theirs in PRESETS[preset].items() if theirs in bvh.names}
    unknown = sorted(j for j in joint_map.values() if j not in bvh.names)
    if unknown:
        raise MotionError(f"{path}: joint map names joints not in the file: {', '.join(unknown)}")
    if reference_pose not in ("tpose", "ipose"):
        raise MotionError(f"{path}: reference_pose must be tpose or ipose, got {reference_pose!r}")
    pos, grot = bvh_fk(bvh)
    if reference not in ("first", "rest"):
        ref_pos, ref_rot = _reference_from_file(Path(reference), bvh.names, joint_map.values())
    elif reference == "first":
        if bvh.motion.shape[0] < 2:
            raise MotionError(f"{path}: reference='first' needs at least 2 frames")
        ref_pos, ref_rot = pos[0], grot[0]
        pos, grot = pos[1:], grot[1:]
    else:
        rest = np.zeros((1, bvh.motion.shape[1]))
        ref_pos, ref_rot = (a[0] for a in bvh_fk(bvh, rest))
    jmap = JointMap(bodies=dict(joint_map), our_reference=ARMS_DOWN_REFERENCE if reference_pose == "ipose" else {})
    try:
        local, root, scale = retarget(SourceMotion(bvh.names, pos, grot, ref_pos, ref_rot), jmap)
    except ValueError as exc:
        raise MotionError(f"{path}: {exc}") from None
    return MotionClip(
        name=name or path.stem,
        fps=float(round(1.0 / bvh.frame_time, 3)),
        root_pos=root,
        local_rot=local,
        source=f"BVH {path.name}",
        meta={"retarget_scale": round(scale, 4)},
    )
