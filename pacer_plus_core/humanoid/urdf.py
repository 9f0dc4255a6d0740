"""Write a ``BodySpec`` as URDF for ``robot_state_publisher``, RViz and Foxglove.

Names match the MJCF: one link per body (``Pelvis`` … ``R_Hand``) and the hinges
``<Body>_x/_y/_z``. URDF joints have one axis each, so every body is reached through two
massless intermediate links ``<Body>_x_link`` and ``<Body>_y_link``; the chain x → y → z composes
``Rx @ Ry @ Rz`` exactly as MuJoCo's three hinges in one body. URDF has no capsule primitive in
every consumer, so capsules are written as cylinders of the same radius and segment length.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
from scipy.spatial.transform import Rotation

from pacer_plus_core import conventions as cv
from pacer_plus_core.humanoid.body import BodySpec, GeomKind, Link
from pacer_plus_core.humanoid.mjcf import format_numbers as _fmt

JOINT_VELOCITY_LIMIT = 20.0  # rad/s, informational for URDF consumers


def _shape(parent: ET.Element, link: Link) -> None:
    g = link.geom
    if g.kind is GeomKind.CAPSULE:
        assert g.axis is not None
        rot, _ = Rotation.align_vectors([g.axis], [[0.0, 0.0, 1.0]])
        rpy = rot.as_euler("xyz")  # extrinsic x-y-z = URDF roll-pitch-yaw
        ET.SubElement(parent, "origin", {"xyz": _fmt(g.pos), "rpy": _fmt(rpy)})
        geometry = ET.SubElement(parent, "geometry")
        ET.SubElement(geometry, "cylinder", {"radius": f"{g.size[0]:.6g}", "length": f"{2 * g.size[1]:.6g}"})
    else:
        ET.SubElement(parent, "origin", {"xyz": _fmt(g.pos), "rpy": "0 0 0"})
        geometry = ET.SubElement(parent, "geometry")
        if g.kind is GeomKind.SPHERE:
            ET.SubElement(geometry, "sphere", {"radius": f"{g.size[0]:.6g}"})
        else:
            ET.SubElement(geometry, "box", {"size": _fmt(2.0 * np.array(g.size))})


def _link(robot: ET.Element, link: Link) -> None:
    el = ET.SubElement(robot, "link", {"name": link.name})
    inertial = ET.SubElement(el, "inertial")
    ET.SubElement(inertial, "origin", {"xyz": _fmt(link.com), "rpy": "0 0 0"})
    ET.SubElement(inertial, "mass", {"value": f"{link.mass:.6g}"})
    ixx, iyy, izz = link.inertia
    ET.SubElement(
        inertial,
        "inertia",
        {"ixx": f"{ixx:.6g}", "iyy": f"{iyy:.6g}", "izz": f"{izz:.6g}", "ixy": "0", "ixz": "0", "iyz": "0"},
    )
    visual = ET.SubElement(el, "visual")
    _shape(visual, link)
    collision = ET.SubElement(el, "collision")
    _shape(collision, link)


def _joints(robot: ET.Element, link: Link) -> None:
    assert link.parent is not None and link.gains is not None
    parent = link.parent
    axes = ("1 0 0", "0 1 0", "0 0 1")
    for i, (axis_name, (lo, hi)) in enumerate(zip(cv.HINGE_AXES, link.ranges, strict=True)):
        child = link.name if i == 2 else f"{link.name}_{axis_name}_link"
        if i < 2:
            ET.SubElement(robot, "link", {"name": child})
        joint = ET.SubElement(robot, "joint", {"name": f"{link.name}_{axis_name}", "type": "revolute"})
        ET.SubElement(joint, "parent", {"link": parent})
        ET.SubElement(joint, "child", {"link": child})
        ET.SubElement(joint, "origin", {"xyz": _fmt(link.offset if i == 0 else (0, 0, 0)), "rpy": "0 0 0"})
        ET.SubElement(joint, "axis", {"xyz": axes[i]})
        ET.SubElement(
            joint,
            "limit",
            {
                "lower": f"{lo:.6g}",
                "upper": f"{hi:.6g}",
                "effort": f"{link.gains.force_limit:.6g}",
                "velocity": f"{JOINT_VELOCITY_LIMIT:.6g}",
            },
        )
        ET.SubElement(joint, "dynamics", {"damping": f"{link.gains.kd:.6g}"})
        parent = child


def to_urdf(spec: BodySpec, robot_name: str = "pedestrian") -> str:
    """URDF text of the body; ``Pelvis`` is the root link (its pose comes from TF)."""
    robot = ET.Element("robot", {"name": robot_name})
    for link in spec.links:
        _link(robot, link)
        if link.parent is not None:
            _joints(robot, link)
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode")
