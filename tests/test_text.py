import csv
import fnmatch
import time
from pathlib import Path

import pytest

from pacer_plus_core import conventions as cv
from pacer_plus_core.motion.clip import MotionError
from pacer_plus_core.motion.text import body_part_from_text, content_from_text

PROMPTS = Path(__file__).parent / "data" / "text_prompts.csv"


@pytest.mark.parametrize(
    ("text", "part"),
    [("wave with the right hand", cv.BodyPart.RIGHT_ARM), ("use the left arm", cv.BodyPart.LEFT_ARM),
     ("both hands up", cv.BodyPart.ARMS), ("with the upper body", cv.BodyPart.UPPER),
     ("nod the head", cv.BodyPart.HEAD), ("whole body dance with the right arm", cv.BodyPart.WHOLE),
     ("walk", None)],
)  # fmt: skip
def test_body_part_phrases(text, part):
    assert body_part_from_text(text) is part


def test_prompt_set_accuracy():
    t0 = time.perf_counter()
    content_from_text("wave")  # cold load of the embedding model
    load_s = time.perf_counter() - t0
    rows = list(csv.DictReader(PROMPTS.open()))
    assert len(rows) >= 30
    hits = 0
    for r in rows:
        c = content_from_text(r["prompt"])
        hits += fnmatch.fnmatch(c.clip.name, r["clip"]) and fnmatch.fnmatch(c.part.value, r["part"])
    accuracy = hits / len(rows)
    print(f"text prompts: {hits}/{len(rows)} = {accuracy:.0%}, cold load {load_s:.1f} s")
    assert accuracy >= 0.9


def test_sides_are_never_swapped():
    for prompt in ("talk on the phone with the left hand", "call someone, phone on the left ear",
                   "point left", "wave the left hand"):  # fmt: skip
        assert not content_from_text(prompt).clip.name.endswith("_right")


def test_mask_and_joints_follow_the_part():
    c = content_from_text("talk on the phone with the left hand")
    assert c.clip.name == "phone_call_left" and c.part is cv.BodyPart.LEFT_ARM
    assert c.joints == ["L_Thorax", "L_Shoulder", "L_Elbow", "L_Wrist", "L_Hand"]
    assert c.clip.mask[:, cv.BODY_INDEX["L_Elbow"]].all() and not c.clip.mask[:, cv.BODY_INDEX["Head"]].any()
    assert c.duration == pytest.approx(c.clip.duration) and 0 <= c.score <= 1.0 + 1e-6


def test_unmatched_prompt_lists_closest_labels():
    with pytest.raises(MotionError, match=r"closest: '.*' \(0\.\d\d\)"):
        content_from_text("recite the periodic table backwards in latin")
    with pytest.raises(MotionError, match="empty"):
        content_from_text("   ")
