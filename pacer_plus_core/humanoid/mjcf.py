"""Write a ``BodySpec`` as a MuJoCo MJCF model.

Control: one gear-1 ``position`` actuator per hinge with the group's kp and a torque limit, and kd
as *joint damping*, which MuJoCo integrates implicitly; actuator ``kv`` combined with
``forcerange`` loses its implicit treatment when the force clamps and explodes at these rates
(``shared/reference/perf-probe.md``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

from pacer_plus_core import conventions as cv
from pacer_plus_core.humanoid.body import ARMATURE, BodySpec, Geom, GeomKind, Link

FRICTION = (1.0, 0.005, 0.0001)
"""Sliding, torsional, rolling friction of body and ground geoms (PACER+ terrain friction 1.0)."""

GROUND_HALF_SIZE = 50.0

MUJOCO_CONTACT_TIMECONST = 0.02
"""MuJoCo's default ``solref`` time constant (s): the contacts of every policy file before 2026-12-18."""


SOLVERS = {"newton": "Newton", "pgs": "PGS", "cg": "CG"}
"""Solver names of ``PhysicsConfig.solver`` and their MJCF spelling."""

LEGACY_SOLVER = "newton"
"""The solver of every policy file and run that predates ``PhysicsConfig.solver``."""


@dataclass(frozen=True)
class PhysicsConfig:
    """How a body is simulated: the physics rate and the stiffness of its contacts.

    Attributes:
        substeps: MuJoCo steps per control step (``conventions.CONTROL_HZ`` × substeps Hz).
        contact_timeconst: every geom's ``solref`` time constant (s; damping ratio 1). A soft
            contact sinks under load: about 5 mm under a walking foot at MuJoCo's default 0.02 s.
        refsafe: MuJoCo's guard that raises a time constant below two physics steps to two steps;
            off, a stiffer contact than ``2 · dt`` is simulated as given.
        solver: MuJoCo's constraint solver, one of ``SOLVERS`` (``conventions.PHYSICS_SOLVER``).
    """

    substeps: int = cv.PHYSICS_SUBSTEPS
    contact_timeconst: float = cv.CONTACT_TIMECONST
    refsafe: bool = cv.CONTACT_REFSAFE
    solver: str = cv.PHYSICS_SOLVER

    def __post_init__(self) -> None:
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"physics substeps must be a positive integer, got {self.substeps!r}")
        if not self.contact_timeconst > 0.0:
            raise ValueError(f"contact time constant must be > 0 s, got {self.contact_timeconst!r}")
        if self.solver not in SOLVERS:
            raise ValueError(f"physics solver must be one of {', '.join(SOLVERS)}, got {self.solver!r}")

    @property
    def dt(self) -> float:
        """Physics step (s)."""
        return cv.CONTROL_DT / self.substeps

    @property
    def hz(self) -> float:
        """Physics rate (Hz)."""
        return cv.CONTROL_HZ * self.substeps

    @classmethod
    def legacy(cls, hz: float) -> PhysicsConfig:
        """The physics of a policy file that recorded only its rate (MuJoCo's default contacts)."""
        substeps = max(1, round(hz / cv.CONTROL_HZ))
        return cls(substeps=substeps, contact_timeconst=MUJOCO_CONTACT_TIMECONST, refsafe=True, solver=LEGACY_SOLVER)


def format_numbers(values) -> str:
    """Space-separated numbers with 6 significant digits, as MJCF and URDF attributes take them."""
    return " ".join(f"{float(v):.6g}" for v in values)


def _geom_element(parent: ET.Element, link: Link) -> None:
    g: Geom = link.geom
    attrs = {"name": f"{link.name}_geom", "type": g.kind.value, "rgba": _color(link.name)}
    if g.kind is GeomKind.CAPSULE:
        p0, p1 = g.endpoints()
        attrs.update(fromto=format_numbers([*p0, *p1]), size=format_numbers(g.size[:1]))
    else:
        attrs.update(pos=format_numbers(g.pos), size=format_numbers(g.size))
    ET.SubElement(parent, "geom", attrs)


def _color(name: str) -> str:
    if name.startswith("L_"):
        return "0.35 0.55 0.85 1"
    if name.startswith("R_"):
        return "0.85 0.45 0.35 1"
    return "0.8 0.75 0.65 1"


def _body_element(parent: ET.Element, spec: BodySpec, link: Link, fixed_base: bool) -> ET.Element:
    attrs = {"name": link.name, "pos": format_numbers(link.offset)}
    if link.parent is None:
        attrs["pos"] = format_numbers((0.0, 0.0, spec.pelvis_height))
    body = ET.SubElement(parent, "body", attrs)
    if link.parent is None and not fixed_base:
        ET.SubElement(body, "freejoint", {"name": "root"})
    for axis_name, axis, (lo, hi) in zip(cv.HINGE_AXES, ("1 0 0", "0 1 0", "0 0 1"), link.ranges, strict=False):
        assert link.gains is not None
        ET.SubElement(
            body,
            "joint",
            {
                "name": f"{link.name}_{axis_name}",
                "type": "hinge",
                "axis": axis,
                "range": format_numbers((lo, hi)),
                "damping": f"{link.gains.kd:.6g}",
                "armature": f"{ARMATURE:.6g}",
            },
        )
    ET.SubElement(
        body,
        "inertial",
        {"pos": format_numbers(link.com), "mass": f"{link.mass:.6g}", "diaginertia": format_numbers(link.inertia)},
    )
    _geom_element(body, link)
    return body


def to_mjcf(spec: BodySpec, *, floor: bool = True, fixed_base: bool = False, model_name: str = "pedestrian",
            physics: PhysicsConfig | None = None) -> str:  # fmt: skip
    """MJCF text of the body.

    Args:
        spec: a designed body.
        physics: the physics rate and contact stiffness (default ``PhysicsConfig()``).
        floor: add a ground plane at z = 0 (the environment replaces it with terrain).
        fixed_base: weld the pelvis in place (no free joint), for actuator tests.
        model_name: the ``<mujoco model=…>`` attribute.

    Returns:
        The XML string. qpos is ``[root pos (3), root quat w-first (4)] + 69 hinges`` in
        ``conventions.JOINT_NAMES`` order (without the first 7 when ``fixed_base``).
    """
    physics = physics or PhysicsConfig()
    root = ET.Element("mujoco", {"model": model_name})
    ET.SubElement(root, "compiler", {"angle": "radian", "autolimits": "true"})
    option = ET.SubElement(
        root,
        "option",
        {
            "timestep": f"{physics.dt:.10g}",
            "integrator": "implicitfast",
            "solver": SOLVERS[physics.solver],
            "cone": "pyramidal",
            "gravity": format_numbers(cv.GRAVITY),
        },
    )
    if not physics.refsafe:
        ET.SubElement(option, "flag", {"refsafe": "disable"})
    ET.SubElement(root, "size", {"memory": "4M"})
    default = ET.SubElement(root, "default")
    ET.SubElement(
        default,
        "geom",
        {"contype": "1", "conaffinity": "1", "condim": "3", "friction": format_numbers(FRICTION), "margin": "0.001",
         "solref": f"{physics.contact_timeconst:.6g} 1"},
    )
    ET.SubElement(default, "joint", {"limited": "true"})
    ET.SubElement(default, "position", {"ctrllimited": "true", "forcelimited": "true", "gear": "1"})

    world = ET.SubElement(root, "worldbody")
    if floor:
        ET.SubElement(world, "light", {"name": "sun", "pos": "0 0 4", "dir": "0 0 -1", "directional": "true"})
        ET.SubElement(
            world,
            "geom",
            {
                "name": "floor",
                "type": "plane",
                "size": format_numbers((GROUND_HALF_SIZE, GROUND_HALF_SIZE, 0.1)),
                "rgba": "0.55 0.58 0.6 1",
            },
        )
    elements: dict[str, ET.Element] = {}
    for link in spec.links:
        parent_el = world if link.parent is None else elements[link.parent]
        elements[link.name] = _body_element(parent_el, spec, link, fixed_base)

    contact = ET.SubElement(root, "contact")
    for a, b in spec.exclude_pairs:
        ET.SubElement(contact, "exclude", {"body1": a, "body2": b})

    actuator = ET.SubElement(root, "actuator")
    for link in spec.links[1:]:
        assert link.gains is not None
        for axis_name, (lo, hi) in zip(cv.HINGE_AXES, link.ranges, strict=True):
            name = f"{link.name}_{axis_name}"
            ET.SubElement(
                actuator,
                "position",
                {
                    "name": name,
                    "joint": name,
                    "kp": f"{link.gains.kp:.6g}",
                    "ctrlrange": format_numbers((lo, hi)),
                    "forcerange": format_numbers((-link.gains.force_limit, link.gains.force_limit)),
                },
            )
    ET.indent(root)
    return ET.tostring(root, encoding="unicode")
