import pytest

from pacer_plus_core import conventions as cv


def test_tree_is_topologically_ordered_and_complete():
    assert cv.NUM_BODIES == 24
    assert len(cv.PARENTS) == 24
    assert cv.PARENTS[0] == -1
    assert all(0 <= p < i for i, p in enumerate(cv.PARENTS) if i > 0)
    # hand-checked against the PHC table: L_Toe's parent is L_Ankle, R_Thorax's is Chest
    assert cv.BODY_NAMES[cv.PARENTS[cv.BODY_INDEX["L_Toe"]]] == "L_Ankle"
    assert cv.BODY_NAMES[cv.PARENTS[cv.BODY_INDEX["R_Thorax"]]] == "Chest"


def test_joint_names_are_three_hinges_per_non_root_body():
    assert cv.NUM_DOF == 69
    assert cv.JOINT_NAMES[:3] == ("L_Hip_x", "L_Hip_y", "L_Hip_z")
    assert cv.JOINT_NAMES[-1] == "R_Hand_z"
    assert len(set(cv.JOINT_NAMES)) == 69


def test_smpl_reorder_round_trip():
    ours = list(range(24))
    smpl = [ours[i] for i in cv.OURS_TO_SMPL]
    assert [smpl[i] for i in cv.SMPL_TO_OURS] == ours
    assert cv.SMPL_BODY_NAMES[cv.SMPL_TO_OURS[cv.BODY_INDEX["R_Knee"]]] == "R_Knee"


def test_mirror_is_an_involution_that_swaps_sides():
    m = cv.MIRROR_BODIES
    assert all(m[m[i]] == i for i in range(24))
    assert cv.BODY_NAMES[m[cv.BODY_INDEX["L_Wrist"]]] == "R_Wrist"
    assert m[cv.BODY_INDEX["Head"]] == cv.BODY_INDEX["Head"]


@pytest.mark.parametrize(
    ("part", "count", "member"),
    [("whole", 24, "L_Toe"), ("upper", 15, "Head"), ("lower", 9, "Pelvis"), ("left_arm", 5, "L_Hand"),
     ("right_arm", 5, "R_Elbow"), ("arms", 10, "L_Thorax"), ("head", 2, "Neck")],
)
def test_body_part_presets(part, count, member):
    mask = cv.body_part_mask(part)
    assert sum(mask) == count
    assert mask[cv.BODY_INDEX[member]]


def test_presets_upper_and_lower_partition_the_body():
    upper = cv.body_part_mask(cv.BodyPart.UPPER)
    lower = cv.body_part_mask(cv.BodyPart.LOWER)
    assert all(u != lo for u, lo in zip(upper, lower, strict=True))


def test_unknown_preset_lists_the_valid_ones():
    with pytest.raises(ValueError, match="left_arm"):
        cv.body_part_mask("left_leg")


def test_bodies_from_names_accepts_bodies_and_hinges_and_rejects_unknown():
    assert cv.bodies_from_names(["R_Elbow_y", "R_Elbow", "Head"]) == (cv.BODY_INDEX["R_Elbow"], cv.BODY_INDEX["Head"])
    with pytest.raises(ValueError, match="R_Elbo, Tail"):
        cv.bodies_from_names(["R_Elbo", "Head", "Tail"])


def test_rates():
    assert cv.CONTROL_HZ == 30
    assert pytest.approx(cv.CONTROL_DT) == cv.PHYSICS_DT * cv.PHYSICS_SUBSTEPS
