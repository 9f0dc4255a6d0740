"""``pacer-plus bench reliability``: a small version of every part here, the full one behind ``slow``."""

import json
import os

import pytest

from pacer_plus_core import reliability as rel
from pacer_plus_core.cli import main
from pacer_plus_core.reliability.channels import CHANNEL_NAMES

CHANNELS = {"ros_path", "ros_joint_trajectory", "ros_command", "scenario_yaml", "suite_yaml", "motion_file",
            "track_file", "policy_file", "cli_args", "sumo_network", "sumo_config"}  # fmt: skip
END_TO_END = {"cli_run": 0.1, "sumo_run": 0.002}
"""Channels that run whole commands, and the share of the inputs they take."""


def _clean(channels: dict, inputs: int) -> None:
    assert set(channels) == CHANNELS | set(END_TO_END)
    for name, c in channels.items():
        n = max(1, round(inputs * END_TO_END.get(name, 1.0)))
        assert c["inputs"] == n and c["accepted"] + c["rejected"] == n, (name, c)
        assert c["crashes"] == c["hangs"] == c["silent_accepts"] == 0, (name, c)
    assert sum(c["accepted"] for c in channels.values()) > 0 and all(channels[k]["rejected"] for k in CHANNELS)


def test_fuzzed_channels_accept_or_reject_cleanly():
    assert set(CHANNEL_NAMES) == CHANNELS | set(END_TO_END)
    before = set(os.listdir())
    _clean(rel.fuzz_channels(60, seed=1), 60)
    assert set(os.listdir()) == before  # the commands it runs write into its own work folder only
    with pytest.raises(ValueError, match="unknown channels: nope"):
        rel.fuzz_channels(1, only=("nope",))


def test_a_killed_recording_repairs_with_at_most_a_second_lost():
    out = rel.bag_kill(2, seed=1)
    assert out["trials"] == out["repaired"] == 2 and out["max_lost_s"] <= 1.0, out


def test_path_flood_keeps_the_frame_rate_and_churn_leaks_nothing():
    f = rel.flood(pedestrians=20, seconds=3.0)
    # the requesting thread floods at up to 1 kHz (over 400/s on a loaded machine, 10x the frame rate)
    assert f["request_rate_hz"] > 300 and f["min_rate_hz"] >= 29.0 and f["rss_growth_pct"] < 10, f
    c = rel.churn(120)
    assert c["leaked_pedestrians"] == c["leaked_threads"] == c["leaked_fds"] == 0, c


def test_bench_reliability_json_has_every_part(tmp_path, capsys):
    rc = main(["bench", "reliability", "--inputs", "5", "--trials", "1", "--churn", "10", "--flood-seconds", "2",
               "--soak-minutes", "1", "--soak-pedestrians", "3", "--soak-mode", "kinematic", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and set(out) >= {"channels", "bag_kill", "disk_full", "flood", "churn", "soak"}
    assert {"trials", "repaired", "max_lost_s"} <= set(out["bag_kill"])
    assert {"clear_error", "frames_readable"} <= set(out["disk_full"])
    assert {"min_rate_hz", "rss_growth_pct"} <= set(out["flood"])
    assert {"leaked_pedestrians", "leaked_threads", "leaked_fds"} <= set(out["churn"])
    assert out["soak"]["minutes"] == 1 and {"rss_growth_pct", "rate_drop_pct"} <= set(out["soak"])


@pytest.mark.slow
def test_full_reliability_figures():
    _clean(rel.fuzz_channels(10000), 10000)
    k = rel.bag_kill(20)
    assert k["repaired"] == 20 and k["max_lost_s"] <= 1.0, k
    f = rel.flood(pedestrians=20, seconds=30.0)
    assert f["min_rate_hz"] >= 29.0, f
    c = rel.churn(1000)
    assert c["leaked_pedestrians"] == c["leaked_threads"] == c["leaked_fds"] == 0, c
