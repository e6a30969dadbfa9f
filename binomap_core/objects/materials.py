"""Named materials: density and the contact coefficients PyBullet needs."""

from __future__ import annotations

from dataclasses import dataclass

from binomap_core.errors import UnknownPluginError


@dataclass(frozen=True)
class Material:
    """A material of an object.

    Fields:
        name: the material's name.
        density_kg_m3: mass density of the solid material [kg/m^3].
        lateral_friction: Coulomb friction coefficient [-].
        rolling_friction: rolling friction coefficient [m] (PyBullet's, a torque per normal force).
        spinning_friction: spinning (torsional) friction coefficient [m].
        restitution: coefficient of restitution [-], in [0, 1].
    """

    name: str
    density_kg_m3: float
    lateral_friction: float
    rolling_friction: float
    spinning_friction: float
    restitution: float

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("a material needs a name")
        if self.density_kg_m3 <= 0.0:
            raise ValueError(f"material {self.name}: density must be positive, got {self.density_kg_m3}")
        for field_name in ("lateral_friction", "rolling_friction", "spinning_friction"):
            if getattr(self, field_name) < 0.0:
                raise ValueError(f"material {self.name}: {field_name} must be non-negative")
        if not 0.0 <= self.restitution <= 1.0:
            raise ValueError(f"material {self.name}: restitution must be in [0, 1], got {self.restitution}")


CONTAINER_FRICTION = 0.8
"""Friction coefficient of the cup's polypropylene and the mug's stoneware (its unglazed foot ring
and rim) [-]. PyBullet multiplies the coefficients of the two bodies in contact, so against the
table (0.5) this is 0.4, within the 0.3-0.5 measured for polypropylene or unglazed stoneware on
wood; the generic ``plastic`` (0.45) and ``ceramic`` (0.55) give only 0.23 and 0.28 there, on
which a cup lifted at its mouth slides away instead of turning about its bottom edge."""

MATERIALS: dict[str, Material] = {
    m.name: m
    for m in (
        Material("plastic", 950.0, 0.45, 0.005, 0.002, 0.2),
        Material("ceramic", 2400.0, 0.55, 0.005, 0.002, 0.1),
        Material("polypropylene", 900.0, CONTAINER_FRICTION, 0.005, 0.002, 0.2),
        Material("stoneware", 2400.0, CONTAINER_FRICTION, 0.005, 0.002, 0.1),
        Material("paperboard", 700.0, 0.6, 0.002, 0.002, 0.05),
        Material("rubber", 1150.0, 0.9, 0.005, 0.003, 0.6),
    )
}
"""The built-in materials by name (``polypropylene`` and ``stoneware``: see
:data:`CONTAINER_FRICTION`). Round objects keep a rolling friction of about 0.005 [m] so that they
come to rest (DESIGN.md)."""


def get_material(name: str) -> Material:
    """The material called ``name``.

    Raises:
        UnknownPluginError: no such material (the message lists them).
    """
    try:
        return MATERIALS[name]
    except KeyError:
        raise UnknownPluginError("material", name, MATERIALS) from None
