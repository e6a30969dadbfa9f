"""Named materials: density and the contact coefficients PyBullet needs."""

from __future__ import annotations

from dataclasses import dataclass

from binomap_core.errors import ConfigError, UnknownPluginError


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
        contact_stiffness_n_m: stiffness of the object's contacts (its wall giving way) [N/m];
            ``None`` keeps PyBullet's rigid contact.
        contact_damping_n_s_m: damping of those contacts [N s/m]; set with the stiffness.
    """

    name: str
    density_kg_m3: float
    lateral_friction: float
    rolling_friction: float
    spinning_friction: float
    restitution: float
    contact_stiffness_n_m: float | None = None
    contact_damping_n_s_m: float | None = None

    def __post_init__(self) -> None:
        if not self.name:
            raise ConfigError("a material needs a name")
        if self.density_kg_m3 <= 0.0:
            raise ConfigError(f"material {self.name}: density must be positive, got {self.density_kg_m3}")
        for field_name in ("lateral_friction", "rolling_friction", "spinning_friction"):
            if getattr(self, field_name) < 0.0:
                raise ConfigError(f"material {self.name}: {field_name} must be non-negative")
        if not 0.0 <= self.restitution <= 1.0:
            raise ConfigError(f"material {self.name}: restitution must be in [0, 1], got {self.restitution}")
        k, d = self.contact_stiffness_n_m, self.contact_damping_n_s_m
        if (k is None) != (d is None) or (k is not None and d is not None and min(k, d) <= 0.0):
            raise ConfigError(
                f"material {self.name}: contact stiffness and damping go together and are positive"
            )


CONTAINER_FRICTION = 0.8
"""Friction coefficient of the cup's polypropylene and the mug's stoneware (its unglazed foot ring
and rim) [-]. PyBullet multiplies the coefficients of the two bodies in contact, so against the
table (0.5) this is 0.4, within the 0.3-0.5 measured for polypropylene or unglazed stoneware on
wood; the generic ``plastic`` (0.45) and ``ceramic`` (0.55) give only 0.23 and 0.28 there, on
which a cup lifted at its mouth slides away instead of turning about its bottom edge."""

PAPERBOARD_CONTACT = (3000.0, 30.0)
"""Contact stiffness [N/m] and damping [N s/m] of a paperboard box: its 1.5 mm walls give about 3 mm
under a 10 N fingertip (a rigid contact lets a position-controlled finger's press jump from nothing
to 60 N within a millimetre)."""

BOWL_CONTACT = (3000.0, 30.0)
"""Contact stiffness [N/m] and damping [N s/m] of a thin polypropylene bowl: near its free rim the
3 mm wall ovalises under a squeeze like a ring (about 1 N per mm across the diameter), so two
fingertips pressing its dome there sink in by millimetres instead of jumping from nothing to
100 N within a millimetre as on a rigid shell."""

WATER_CONTACT = (0.3, 0.01, 0.005, 0.0)
"""Lateral friction [-], rolling and spinning friction [m] and restitution [-] of the spheres that
stand for water. They do not bounce, and they slide rather than roll: against the containers'
polypropylene and stoneware (0.8) the friction is 0.24, so they slide down a floor tipped past
14 deg and pour out of a container tipped 30 deg below the horizontal, and the rolling friction
stops spilled spheres on the table (0.5) within tens of centimetres instead of rolling them off
it."""

MATERIALS: dict[str, Material] = {
    m.name: m
    for m in (
        Material("plastic", 950.0, 0.45, 0.005, 0.002, 0.2),
        Material("ceramic", 2400.0, 0.55, 0.005, 0.002, 0.1),
        Material("polypropylene", 900.0, CONTAINER_FRICTION, 0.005, 0.002, 0.2),
        Material("stoneware", 2400.0, CONTAINER_FRICTION, 0.005, 0.002, 0.1),
        Material("bowl_polypropylene", 900.0, CONTAINER_FRICTION, 0.005, 0.002, 0.2, *BOWL_CONTACT),
        Material("paperboard", 700.0, 0.6, 0.002, 0.002, 0.05, *PAPERBOARD_CONTACT),
        Material("rubber", 1150.0, 0.9, 0.005, 0.003, 0.6),
        Material("basket_plastic", 550.0, 0.45, 0.005, 0.002, 0.2, 1000.0, 60.0),
        Material("water", 1000.0, *WATER_CONTACT),
    )
}
"""The built-in materials by name (``polypropylene`` and ``stoneware``: see
:data:`CONTAINER_FRICTION`; ``bowl_polypropylene``: the same polypropylene with the compliance of
:data:`BOWL_CONTACT`). Round objects keep a rolling friction of about 0.005 [m] so that they
come to rest (DESIGN.md). ``basket_plastic`` models the thin, perforated polypropylene walls of a
storage basket: solid 4 mm walls at the effective density of a perforated sheet (0.46 kg for the base
basket instead of 0.80 kg) that yield under a squeeze, as a real basket wall flexes under a hand:
contact stiffness 1000 N/m per contact point (about 1 N per mm) and damping 60 N s/m (above critical
for the basket resting on the table)."""


def get_material(name: str) -> Material:
    """The material called ``name``.

    Raises:
        UnknownPluginError: no such material (the message lists them).
    """
    try:
        return MATERIALS[name]
    except KeyError:
        raise UnknownPluginError("material", name, MATERIALS) from None
