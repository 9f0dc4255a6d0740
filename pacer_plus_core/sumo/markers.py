"""SUMO-owned agents as ROS markers (``/sumo/markers``) and as render shapes."""

from __future__ import annotations

import numpy as np

from pacer_plus_core import rotations as rot
from pacer_plus_core.env.scene import VEHICLE_CLEARANCE
from pacer_plus_core.recording.bag import T, marker, serialize, stamp


def agent_shapes(bridge, around: np.ndarray, radius: float = 40.0) -> np.ndarray:
    """SUMO agents within ``radius`` of ``around`` as ``rendering`` shapes: cars as boxes, people as capsules."""
    import mujoco

    rows = []
    for kind, xy, yaw, (length, width, height) in bridge.agents_at().values():
        if np.linalg.norm(xy - around) > radius:
            continue
        ground = float(bridge.sim.terrain.height_at(np.asarray(xy)[None])[0])
        if kind == "vehicle":
            rows.append([mujoco.mjtGeom.mjGEOM_BOX, *xy, ground + VEHICLE_CLEARANCE + height / 2, yaw,
                         length / 2, width / 2, height / 2, 0.2, 0.35, 0.8, 1.0])  # fmt: skip
        else:
            rows.append([mujoco.mjtGeom.mjGEOM_CAPSULE, *xy, ground + 0.85, yaw, 0.2, 0.2, 0.65, 0.6, 0.6, 0.6, 1.0])
    return np.array(rows, dtype=np.float64).reshape(-1, 12)


def agent_markers_cdr(bridge, t: float, frame_id: str = "map") -> bytes:
    """``/sumo/markers`` (``visualization_msgs/msg/MarkerArray``) as CDR bytes, for the bag and ROS."""
    return serialize(_agent_markers(bridge, t, frame_id), "visualization_msgs/msg/MarkerArray")


def _agent_markers(bridge, t: float, frame_id: str = "map"):
    """SUMO-owned agents as markers: cars as boxes, SUMO pedestrians as cylinders."""
    st = stamp(t)
    markers = []
    for i, (aid, (kind, xy, yaw, (length, width, height))) in enumerate(sorted(bridge.agents_at().items())):
        q = rot.quat_from_heading(np.array(yaw))
        if kind == "vehicle":
            markers.append(marker(st, frame_id, "sumo_vehicles", i, 1, (xy[0], xy[1], height / 2), q,
                                  (length, width, height), (0.2, 0.4, 0.9, 1.0), text=aid))  # fmt: skip
        else:
            markers.append(marker(st, frame_id, "sumo_persons", i, 3, (xy[0], xy[1], 0.85), q, (0.5, 0.5, 1.7),
                                  (0.6, 0.6, 0.6, 1.0), text=aid))  # fmt: skip
    return T["visualization_msgs/msg/MarkerArray"](markers=markers)
