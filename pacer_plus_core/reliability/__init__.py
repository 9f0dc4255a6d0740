"""``pacer-plus bench reliability``: bad input, faults and long runs, measured.

Every part is sized by its caller (``inputs`` per channel, ``trials``, ``soak_minutes``) so that the
default test suite runs a small version and the ``slow`` tests and the README the full one.

* **channels**: seeded generated inputs (valid, boundary and hostile: mutated valid files, random
  bytes, NaN/inf, wrong shapes and types) through each parser: ROS messages through
  ``pacer_plus_ros.convert`` (``nav_msgs/Path``, ``trajectory_msgs/JointTrajectory``,
  ``PedestrianCommand``), scenario and suite YAML, motion files (BVH, DeepMimic text, SMPL
  ``.npz``), track logs (CSV, ETH, TrajNet++), policy files, the command line (``cli_args``: every
  subcommand's parser; ``cli_run``: the cheap subcommands run end to end, a tenth of the inputs) and
  SUMO's files (``sumo_network``, ``sumo_config``: mutated networks and configurations through what
  the bridge reads before SUMO starts; ``sumo_run``: ``pacer-plus sumo --net`` on mutated networks in
  a child process, a five-hundredth of the inputs). An input is *accepted* (and its
  value checked), *rejected* with the parser's error class and a message of one line per problem,
  each naming its field, a *crash* (any other exception, or a message that is not that), a *hang*
  (over ``HANG_S``) or a *silent accept* (accepted, but the value is invalid). The generator is
  numpy's, not hypothesis's, so the command runs in the product's environment;
  ``tests/test_fuzz.py`` drives the same parsers with hypothesis.
* **bag_kill**: a recording child process SIGKILLed at a random moment, its bag repaired
  (``recording.repair``) and opened with ``rosbags`` and the ``mcap`` reader; ``max_lost_s`` is the
  largest gap between the last frame the child reported written and the last frame in the repaired
  bag.
* **disk_full**: a recording onto a 600 kB tmpfs (needs root; None otherwise).
* **flood**: a runtime of kinematic pedestrians paced at 30 Hz while another thread requests new
  paths at 1 kHz (``Simulation.request_path``, what the node's path topic calls).
* **churn**: add/remove cycles; what is left over.
* **soak**: pedestrians with recording for ``soak_minutes`` simulated minutes; resident memory
  each simulated minute.
"""

from __future__ import annotations

import sys

from pacer_plus_core.reliability.channels import HANG_S, fuzz_channels
from pacer_plus_core.reliability.faults import bag_kill, churn, disk_full, flood, soak

__all__ = ["HANG_S", "bag_kill", "churn", "disk_full", "flood", "fuzz_channels", "run_all", "soak"]


def run_all(inputs: int, trials: int, churn_cycles: int, flood_seconds: float, soak_minutes: float,
            soak_pedestrians: int, physics: bool, channels: tuple[str, ...] = ()) -> dict:  # fmt: skip
    """Every part at the given size (``soak_minutes`` 0: no soak; ``channels``: only these input channels)."""
    out = {"channels": fuzz_channels(inputs, only=channels), "bag_kill": bag_kill(trials), "disk_full": disk_full(),
           "flood": flood(seconds=flood_seconds), "churn": churn(churn_cycles)}  # fmt: skip
    def minute(m: int, rss: float, rate: float, falls: int) -> None:
        print(f"soak minute {m}: {rss:.1f} MB resident, x{rate:.2f} realtime, {falls} falls", file=sys.stderr)

    out["soak"] = soak(soak_minutes, soak_pedestrians, physics, minute) if soak_minutes > 0 else None
    return out
