"""The open pouring container (a pitcher) and the water it holds: small spheres, each a separate
body, resting on its floor."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import ClassVar

from binomap_core.errors import ConfigError
from binomap_core.objects.category import Size
from binomap_core.objects.containers import Cup
from binomap_core.objects.materials import Material, get_material
from binomap_core.objects.pieces import Piece
from binomap_core.objects.ranges import SizeRange

WATER_SPHERES = 40
"""Spheres of water in a pitcher [-]."""
WATER_RADIUS_M = 0.0055
"""Radius of a water sphere [m]: 40 of them hold 28 ml, a quarter to a third of a pitcher."""
WATER_GAP_M = 0.0005
"""Gap left at spawn between neighbouring spheres, and between a sphere and the wall or floor [m]."""
WATER_MAX_FILL = 0.6
"""Largest share of a pitcher's inner height the spheres' layers may fill at spawn [-]."""


def water_layer(limit_m: float, pitch_m: float) -> list[tuple[float, float]]:
    """Sphere centres (x, y) of one layer [m]: concentric rings of radius ``limit_m``,
    ``limit_m - pitch_m``, ... about the axis, each holding as many centres as fit ``pitch_m``
    apart along its chord, and one centre on the axis if the innermost ring is under half a pitch
    from it. Centres come innermost first, so that a layer filled in part fills its middle."""
    rings: list[list[tuple[float, float]]] = []
    radius = limit_m
    while radius >= 0.5 * pitch_m:
        n = math.floor(math.pi / math.asin(min(1.0, pitch_m / (2.0 * radius))))
        rings.append(
            [
                (radius * math.cos(2 * math.pi * k / n), radius * math.sin(2 * math.pi * k / n))
                for k in range(n)
            ]
        )
        radius -= pitch_m
    if radius >= 0.0:
        rings.append([(0.0, 0.0)])
    return [c for ring in reversed(rings) for c in ring]


class Pitcher(Cup):
    """An open polypropylene pouring container: a cup's cylindrical wall of boxes on a floor disc,
    taller and slimmer, holding :data:`WATER_SPHERES` spheres of water as separate companion bodies.

    Size ranges: slim jugs, shakers and carafes 5.2 to 6.6 cm across, 12 to 17 cm tall, with 3-4
    mm walls. The outer diameter stays at least 1.4 cm under a Panda's 8 cm jaw opening (and the
    xArm's 8.5 cm), so that a hand grasps it around its body.
    """

    name = "pitcher"
    description = f"open pouring container (cylindrical shell) holding {WATER_SPHERES} water spheres"
    material = "polypropylene"
    parameters: tuple[str, ...] = ("radius", "height", "wall")
    instances: ClassVar[Mapping[str, Size]] = {
        "base": {"radius": 0.031, "height": 0.150, "wall": 0.0035},
        "slim": {"radius": 0.027, "height": 0.140, "wall": 0.003},
        "short": {"radius": 0.030, "height": 0.125, "wall": 0.0035},
        "tall": {"radius": 0.029, "height": 0.165, "wall": 0.003},
        "wide": {"radius": 0.033, "height": 0.135, "wall": 0.004},
    }
    size_ranges: ClassVar[Mapping[str, SizeRange]] = {
        "radius": SizeRange(0.026, 0.033),
        "height": SizeRange(0.120, 0.170),
        "wall": SizeRange(0.003, 0.004),
    }
    rgba = (0.75, 0.85, 0.8, 1.0)
    companion_rgba = (0.2, 0.45, 0.95, 1.0)
    contact_height_fraction = 0.5

    def _water_centres(self, size: Size) -> list[tuple[float, float, float]]:
        pitch = 2.0 * WATER_RADIUS_M + WATER_GAP_M
        limit = size["radius"] - size["wall"] - WATER_RADIUS_M - WATER_GAP_M
        layer = water_layer(limit, pitch) if limit >= 0.0 else []
        z0 = size["wall"] + WATER_GAP_M + WATER_RADIUS_M
        return [
            (*layer[k % len(layer)], z0 + (k // len(layer)) * pitch) for k in range(WATER_SPHERES) if layer
        ]

    def _check_relations(self, size: Size) -> None:
        super()._check_relations(size)
        centres = self._water_centres(size)
        inner = size["height"] - size["wall"]
        if not centres or centres[-1][2] + WATER_RADIUS_M - size["wall"] > WATER_MAX_FILL * inner:
            raise ConfigError(
                f"{self.name}: {WATER_SPHERES} spheres of water must fill at most "
                f"{WATER_MAX_FILL:.0%} of the inner height: widen or heighten it",
                field="size",
            )

    def companion_pieces(self, size: Size) -> list[list[Piece]]:
        """One sphere per body, in layers on the floor [m] (:func:`water_layer`)."""
        return [[Piece("sphere", (WATER_RADIUS_M,), c)] for c in self._water_centres(size)]

    def companion_material(self) -> Material:
        """The spheres are water."""
        return get_material("water")
