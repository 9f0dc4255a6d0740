import numpy as np
import pytest

from pacer_plus_core.motion import clip as mc
from pacer_plus_core.motion.clip import MotionError
from pacer_plus_core.motion.library import get_clip, library_clips, load_library, save_library, shipped_library


@pytest.fixture(scope="module")
def lib():
    return shipped_library()


def test_shipped_library_has_locomotion_and_skills(lib):
    loco = [c for c in lib.values() if c.category == "locomotion"]
    minutes = sum(c.duration for c in loco) / 60
    assert minutes > 4.0
    names = set(lib)
    for needed in ("dm_walk", "dm_jog", "dm_run", "dm_turn_left0", "dm_turn_right0", "cmu_007_05_slow_walk",
                   "dm_long_walk1", "dm_zombie_walk", "dm_stealthy_walk", "dm_punch", "dm_cartwheel"):  # fmt: skip
        assert needed in names
    for c in lib.values():
        assert c.fps == 30.0 and c.licence and c.source.startswith("shared/motions/") and c.labels


def test_converted_locomotion_stands_on_the_ground(lib):
    for c in lib.values():
        if c.category != "locomotion":
            continue
        q = mc.quality(c)
        if q["mean_root_speed_mps"] < 2.0:  # runs spend a third of the time in the air
            assert abs(q["median_lowest_foot_m"]) <= 0.01, c.name
        if c.name.startswith("dm_") and "walk" in c.name and "zombie" not in c.name:
            assert q["foot_skating"] < 8.0, c.name  # mm/frame (< 0.24 m/s at 30 fps); DeepMimic walks are clean
        assert q["penetration_mm"] < 20.0, c.name


def test_deepmimic_walk_speed_as_measured_on_the_source(lib):
    walk = lib["dm_walk"]
    assert walk.meta["source_root_speed_mps"] == pytest.approx(0.98, abs=0.02)
    speed = mc.quality(walk)["mean_root_speed_mps"]
    assert speed == pytest.approx(0.98 * walk.meta["retarget_scale"], rel=0.03)  # strides scale with legs


def test_clips_are_canonical(lib):
    from pacer_plus_core import rotations as rot

    for c in lib.values():
        np.testing.assert_allclose(c.root_pos[0, :2], 0.0, atol=1e-4)
        assert abs(rot.heading_angle(c.local_rot[0, 0])) < 1e-3


def test_save_load_round_trip_with_mask(tmp_path, lib):
    walk = lib["dm_walk"]
    masked = walk.replace(name="masked", mask=np.tile(np.arange(24) % 2 == 0, (walk.num_frames, 1)))
    path = save_library([walk, masked], tmp_path / "lib.npz")
    back = load_library(path)
    assert list(back) == ["dm_walk", "masked"]
    assert back["dm_walk"].mask is None
    np.testing.assert_array_equal(back["masked"].mask, masked.mask)
    np.testing.assert_allclose(back["dm_walk"].local_rot, walk.local_rot, atol=1e-4)
    np.testing.assert_allclose(back["dm_walk"].root_pos, walk.root_pos, atol=1e-6)
    assert back["dm_walk"].labels == walk.labels and back["dm_walk"].meta == walk.meta


def test_corrupt_library_file(tmp_path):
    bad = tmp_path / "lib.npz"
    bad.write_bytes(b"PK\x03\x04 garbage")
    with pytest.raises(MotionError, match=r"lib\.npz"):
        load_library(bad)
    np.savez(bad, names=np.array(["a"]))
    with pytest.raises(MotionError, match="missing"):
        load_library(bad)


def test_get_clip_suggests_close_names():
    assert get_clip("wave_right").category == "gesture"
    with pytest.raises(MotionError, match=r"dm_walk"):
        get_clip("dm_wlak")


def test_library_clips_by_category():
    cats = {c.category for c in library_clips()}
    assert cats == {"locomotion", "skill", "gesture"}
    assert all(c.category == "gesture" for c in library_clips("gesture"))
