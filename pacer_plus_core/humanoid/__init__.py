"""The parametric pedestrian body (SMPL topology) and its MJCF / URDF exports."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import mujoco

from pacer_plus_core.humanoid.body import BodyParams, BodySpec, Sex, design_body
from pacer_plus_core.humanoid.mjcf import to_mjcf
from pacer_plus_core.humanoid.urdf import to_urdf

__all__ = ["BodyParams", "BodySpec", "Humanoid", "Sex", "build_humanoid", "design_body", "to_mjcf", "to_urdf"]


@dataclass(frozen=True)
class Humanoid:
    """A built body: the spec and its MJCF; the URDF and compiled model on demand.

    Attributes:
        spec: every number of the body.
        mjcf: MuJoCo XML (with a ground plane unless built with ``floor=False``).
    """

    spec: BodySpec
    mjcf: str

    @cached_property
    def model(self) -> mujoco.MjModel:
        """The compiled MuJoCo model."""
        return mujoco.MjModel.from_xml_string(self.mjcf)

    def urdf(self) -> str:
        """URDF text with the same link and joint names."""
        return to_urdf(self.spec)

    def summary(self) -> dict[str, object]:
        """Figures a user checks (the ``pacer-plus humanoid --json`` payload)."""
        m = self.model
        return {
            "height_m": self.spec.params.height,
            "mass_kg": self.spec.params.mass,
            "sex": self.spec.params.sex.value,
            "total_mass_kg": round(float(m.body_subtreemass[1]), 4),
            "stature_m": round(self.spec.stature, 4),
            "pelvis_height_m": round(self.spec.pelvis_height, 4),
            "scale": round(self.spec.scale, 4),
            "dof": int(m.nu),
            "bodies": int(m.nbody - 1),
            "nq": int(m.nq),
            "nv": int(m.nv),
            "timestep_s": float(m.opt.timestep),
            "segment_mass_kg": {link.name: round(link.mass, 3) for link in self.spec.links},
        }


def build_humanoid(
    height: float = 1.72,
    mass: float = 68.0,
    sex: Sex | str = Sex.MALE,
    *,
    floor: bool = True,
    fixed_base: bool = False,
) -> Humanoid:
    """Design a pedestrian body and write its MJCF.

    Args:
        height: stature (m), 1.2-2.2.
        mass: total mass (kg), 30-200.
        sex: ``"male"`` or ``"female"`` (de Leva mass distribution).
        floor: include a ground plane.
        fixed_base: weld the pelvis (no free joint).

    Returns:
        The built ``Humanoid``; ``.mjcf`` is the XML, ``.model`` compiles it.

    Raises:
        ValueError: for values out of range, naming the valid range.
    """
    spec = design_body(BodyParams(height, mass, Sex(sex) if sex in ("male", "female") else sex))
    return Humanoid(spec, to_mjcf(spec, floor=floor, fixed_base=fixed_base))
