"""Probe: does the simulated body turn with its reference? Heading, root lag and pelvis height per frame.

One standard case, falls only, from frame 0; every 3rd frame from FROM until the fall: the
reference and simulated pelvis headings (deg), the root's horizontal distance from the reference
root (m) and the simulated / reference pelvis height (m). CAP > 0 re-plans the case with
``PlannerConfig(max_yaw_rate=CAP)`` (rad/s).

    python training/probes/turn_heading.py POLICY CASE [CAP] [FROM]
"""

import sys

import numpy as np

from pacer_plus_core import evaluation as ev
from pacer_plus_core import rotations as rot
from pacer_plus_core.motion.skeleton import forward_kinematics
from pacer_plus_core.planner.planner import PlannerConfig
from pacer_plus_core.policy import Policy


def main():
    policy = Policy(sys.argv[1])
    name = sys.argv[2]
    cap = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
    first = int(sys.argv[4]) if len(sys.argv) > 4 else 0
    case = next(c for c in ev.load_suite("standard") if c.name == name)
    terrain, _, mask, result = ev.plan_case(case, PlannerConfig(max_yaw_rate=cap) if cap > 0 else None)
    ref = result.reference
    ref_pos, _ = forward_kinematics(ref.local_rot, ref.root_pos)
    ref_yaw = np.unwrap(rot.heading_angle(ref.local_rot[:, 0]))
    env, obs = ev.case_env(policy, terrain, mask, result, steps=ref.num_frames - 1, stops="falls")
    sim_yaw, sim_root = [], []
    for _ in range(ref.num_frames - 1):
        r = env.step(policy(obs))
        if r.reason[0] != 0:
            break
        obs = r.obs
        pos, quat = env.body_poses()
        sim_yaw.append(rot.heading_angle(quat[0, 0]))
        sim_root.append(pos[0, 0])
    sim_yaw = np.unwrap(np.array(sim_yaw))
    print("frame  ref_yaw  sim_yaw  root_lag  pelvis_z sim/ref")
    for k in range(max(first - 1, 0), len(sim_yaw), 3):
        f = k + 1  # the step's frame
        lag = np.linalg.norm(sim_root[k][:2] - ref_pos[f, 0, :2])
        print(f"{f:5d}  {np.degrees(ref_yaw[f]):7.1f}  {np.degrees(sim_yaw[k]):7.1f}  {lag:8.2f}  "
              f"{sim_root[k][2]:.2f} / {ref_pos[f, 0, 2]:.2f}")
    print(f"{'fell at frame ' + str(len(sim_yaw) + 1) if len(sim_yaw) < ref.num_frames - 1 else 'up to the end'}")


if __name__ == "__main__":
    main()
