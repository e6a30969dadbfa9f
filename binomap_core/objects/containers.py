"""Hollow categories: handleless cup, mug with handle, hemispherical bowl, basket (and its heavy variant)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import ClassVar

from scipy.optimize import brentq

from binomap_core.errors import ConfigError
from binomap_core.objects.category import ObjectCategory, Size
from binomap_core.objects.cavity import Cavity
from binomap_core.objects.materials import Material, get_material
from binomap_core.objects.pieces import Piece, box_walls, ring_wall, spherical_shell
from binomap_core.objects.ranges import SizeRange

WALL_SEGMENTS = 32
"""Boxes around a cylindrical wall: the polygon circumscribes the circle within 0.5 % [-]."""


def _cup_pieces(radius: float, height: float, wall: float) -> list[Piece]:
    floor = Piece("cylinder", (radius - 0.5 * wall, wall), (0.0, 0.0, 0.5 * wall))
    return [*ring_wall(radius, wall, 0.0, height, WALL_SEGMENTS), floor]


class Cup(ObjectCategory):
    """A handleless plastic (polypropylene) cup: a cylindrical wall of boxes on a floor disc.

    Size ranges: espresso cups (5.6 cm across, 5.5 cm tall) to tumblers, large takeaway cups and
    pint glasses (10 cm across, 15 cm tall), with 1.5-4 mm walls.
    """

    name = "cup"
    description = "handleless plastic cup (cylindrical shell)"
    material = "polypropylene"
    parameters: tuple[str, ...] = ("radius", "height", "wall")
    instances: ClassVar[Mapping[str, Size]] = {
        "base": {"radius": 0.040, "height": 0.095, "wall": 0.0025},
        "espresso": {"radius": 0.030, "height": 0.060, "wall": 0.0025},
        "short": {"radius": 0.036, "height": 0.075, "wall": 0.0025},
        "tall": {"radius": 0.038, "height": 0.120, "wall": 0.0025},
        "wide": {"radius": 0.046, "height": 0.090, "wall": 0.003},
        "large": {"radius": 0.045, "height": 0.115, "wall": 0.003},
        "pint": {"radius": 0.042, "height": 0.140, "wall": 0.003},
    }
    size_ranges: ClassVar[Mapping[str, SizeRange]] = {
        "radius": SizeRange(0.028, 0.050),
        "height": SizeRange(0.055, 0.150),
        "wall": SizeRange(0.0015, 0.004),
    }
    rgba = (0.2, 0.55, 0.9, 1.0)
    contact_height_fraction = 0.7

    def _check_relations(self, size: Size) -> None:
        if not size["wall"] < 0.3 * size["radius"]:
            raise ConfigError(f"{self.name}: wall must be under 0.3 x radius", field="size")

    def pieces(self, size: Size) -> list[Piece]:
        """Wall and floor [m]."""
        return _cup_pieces(size["radius"], size["height"], size["wall"])

    def characteristic_dimension(self, size: Size) -> float:
        """The outer diameter [m]."""
        return 2.0 * size["radius"]

    def cavity(self, size: Size) -> Cavity:
        """Inside the wall, from the floor's top to the rim [m] (a mug's handle is outside it)."""
        return Cavity.cylinder(size["radius"] - size["wall"], size["wall"], size["height"])


class Mug(Cup):
    """A ceramic (stoneware) mug: a cup with a C-shaped handle on +x, which shifts the centre of mass
    to +x.

    Size ranges: small coffee mugs (6.6 cm across, 7.5 cm tall) to jumbo and soup mugs (10.4 cm
    across, 12.5 cm tall), 4-7 mm stoneware walls, handles reaching 2-4 cm out.
    """

    name = "mug"
    description = "ceramic mug with a handle on +x (off-centre mass)"
    material = "stoneware"
    parameters = ("radius", "height", "wall", "handle_reach")
    instances: ClassVar[Mapping[str, Size]] = {
        "base": {"radius": 0.041, "height": 0.095, "wall": 0.005, "handle_reach": 0.030},
        "small": {"radius": 0.035, "height": 0.080, "wall": 0.005, "handle_reach": 0.025},
        "tall": {"radius": 0.040, "height": 0.115, "wall": 0.005, "handle_reach": 0.032},
        "wide": {"radius": 0.047, "height": 0.090, "wall": 0.006, "handle_reach": 0.030},
        "large": {"radius": 0.046, "height": 0.110, "wall": 0.006, "handle_reach": 0.035},
        "slim": {"radius": 0.036, "height": 0.105, "wall": 0.005, "handle_reach": 0.028},
        "jumbo": {"radius": 0.050, "height": 0.120, "wall": 0.006, "handle_reach": 0.038},
    }
    size_ranges: ClassVar[Mapping[str, SizeRange]] = {
        "radius": SizeRange(0.033, 0.052),
        "height": SizeRange(0.075, 0.125),
        "wall": SizeRange(0.004, 0.007),
        "handle_reach": SizeRange(0.020, 0.040),
    }
    rgba = (0.92, 0.9, 0.84, 1.0)
    yaw_defined = True
    contact_height_fraction = 0.6

    def _check_relations(self, size: Size) -> None:
        super()._check_relations(size)
        if size["handle_reach"] < 0.015:
            raise ConfigError(f"{self.name}: handle_reach must be at least 0.015 m", field="size")

    def pieces(self, size: Size) -> list[Piece]:
        """Cup, then a handle of three bars (top, outer, bottom) [m]."""
        r, h, reach = size["radius"], size["height"], size["handle_reach"]
        bar, width = 0.009, 0.012
        z_top, z_bottom = 0.85 * h, 0.25 * h
        x0 = r - 0.5 * size["wall"]
        span = reach + 0.5 * size["wall"]
        handle = [
            Piece("box", (span, width, bar), (x0 + 0.5 * span, 0.0, z_top - 0.5 * bar)),
            Piece("box", (span, width, bar), (x0 + 0.5 * span, 0.0, z_bottom + 0.5 * bar)),
            Piece(
                "box", (bar, width, z_top - z_bottom), (r + reach - 0.5 * bar, 0.0, 0.5 * (z_top + z_bottom))
            ),
        ]
        return [*super().pieces(size), *handle]


FOOT_HEIGHT_M = 0.006
"""Height of a bowl's foot ring [m]."""


class Bowl(ObjectCategory):
    """A polypropylene bowl: a spherical cap shell (a hemisphere when height = radius) on a foot ring.

    ``radius`` is the rim's outer radius and ``height`` the total height, foot included [m].

    Size ranges: dessert and rice bowls (11 cm across) to cereal, soup and salad bowls (24 cm
    across), 4 to 9.5 cm tall (at most a hemisphere: the height check cuts the deep small ones),
    with 2.5-4.5 mm walls.
    """

    name = "bowl"
    description = "polypropylene bowl (spherical shell of boxes on a foot ring)"
    material = "bowl_polypropylene"
    parameters = ("radius", "height", "wall")
    instances: ClassVar[Mapping[str, Size]] = {
        "base": {"radius": 0.080, "height": 0.070, "wall": 0.003},
        "small": {"radius": 0.060, "height": 0.050, "wall": 0.003},
        "cereal": {"radius": 0.070, "height": 0.060, "wall": 0.003},
        "deep": {"radius": 0.078, "height": 0.075, "wall": 0.003},
        "shallow": {"radius": 0.085, "height": 0.050, "wall": 0.003},
        "large": {"radius": 0.095, "height": 0.080, "wall": 0.0035},
        "salad": {"radius": 0.110, "height": 0.090, "wall": 0.004},
        "soup": {"radius": 0.090, "height": 0.065, "wall": 0.0035},
    }
    size_ranges: ClassVar[Mapping[str, SizeRange]] = {
        "radius": SizeRange(0.055, 0.120),
        "height": SizeRange(0.040, 0.095),
        "wall": SizeRange(0.0025, 0.0045),
    }
    rgba = (0.95, 0.55, 0.15, 1.0)
    contact_height_fraction = 0.6

    @staticmethod
    def foot_radius(size: Size) -> float:
        """Outer radius of the foot ring [m]."""
        return 0.4 * size["radius"]

    def sphere_radius(self, size: Size) -> float:
        """Radius of the outer sphere of the cap [m]."""
        r, rf, depth = size["radius"], self.foot_radius(size), size["height"] - FOOT_HEIGHT_M
        return float(
            brentq(
                lambda rho: math.sqrt(rho * rho - rf * rf) - math.sqrt(rho * rho - r * r) - depth, r, 1e3 * r
            )
        )

    def _check_relations(self, size: Size) -> None:
        r, rf = size["radius"], self.foot_radius(size)
        if size["height"] - FOOT_HEIGHT_M > math.sqrt(r * r - rf * rf) - 1e-4 or size["height"] < 0.02:
            raise ConfigError(
                f"{self.name}: height must be in [0.02, {math.sqrt(r * r - rf * rf) + FOOT_HEIGHT_M:.4f}]"
                " m: the bowl is at most a hemisphere",
                field="size",
            )
        if not size["wall"] < 0.1 * r:
            raise ConfigError(f"{self.name}: wall must be under 0.1 x radius", field="size")

    def sphere_centre_height(self, size: Size) -> float:
        """Height of the outer sphere's centre above the support surface [m]."""
        rho, rf = self.sphere_radius(size), self.foot_radius(size)
        return FOOT_HEIGHT_M + math.sqrt(rho * rho - rf * rf)

    def pieces(self, size: Size) -> list[Piece]:
        """Foot ring, floor disc and the cap's rings of boxes [m]."""
        rho, rf, wall = self.sphere_radius(size), self.foot_radius(size), size["wall"]
        psi0, psi1 = math.asin(rf / rho), math.asin(size["radius"] / rho)
        shell = spherical_shell(
            rho,
            wall,
            rings=10,
            z_centre=self.sphere_centre_height(size),
            polar_start_rad=psi0,
            polar_end_rad=psi1,
        )
        foot = ring_wall(rf, wall, 0.0, FOOT_HEIGHT_M + wall, 16)
        floor = Piece("cylinder", (rf - 0.5 * wall, wall), (0.0, 0.0, FOOT_HEIGHT_M + 0.5 * wall))
        return [*shell, *foot, floor]

    def characteristic_dimension(self, size: Size) -> float:
        """Outer diameter of the cap on the contact slice [m]."""
        rho = self.sphere_radius(size)
        dz = self.sphere_centre_height(size) - self.default_contact_height(size)
        return 2.0 * math.sqrt(rho * rho - dz * dz)

    def height(self, size: Size) -> float:
        """Total height [m]."""
        return size["height"]

    def cavity(self, size: Size) -> Cavity:
        """The cylinder inside the rim, from the floor disc's top to the rim [m]. The dome narrows
        below the rim, so the cylinder also takes in the space under its overhang, outside the
        bowl: of a body lying on the table there, only points higher than the foot ring and floor
        (9 mm for a 3 mm wall) count as inside."""
        return Cavity.cylinder(size["radius"] - size["wall"], FOOT_HEIGHT_M + size["wall"], size["height"])


RIM_WIDTH_M = 0.008
RIM_HEIGHT_M = 0.012


class Basket(ObjectCategory):
    """A plastic basket: an open box (floor and four walls) with an outward rim along the top.

    ``length`` runs along x, ``width`` along y (the inter-arm direction); the walls' outer size
    excludes the rim [m].

    Size ranges: small shelf and bread baskets (22 x 15 cm, 8 cm deep) to shopping and storage
    baskets (40 x 28 cm, 18 cm deep), with 3-6 mm walls.
    """

    name = "basket"
    description = "plastic basket (open box with a rim)"
    material = "basket_plastic"
    parameters = ("length", "width", "height", "wall")
    instances: ClassVar[Mapping[str, Size]] = {
        "base": {"length": 0.30, "width": 0.22, "height": 0.12, "wall": 0.004},
        "small": {"length": 0.24, "width": 0.17, "height": 0.09, "wall": 0.004},
        "deep": {"length": 0.28, "width": 0.20, "height": 0.16, "wall": 0.004},
        "wide": {"length": 0.34, "width": 0.26, "height": 0.12, "wall": 0.005},
        "long": {"length": 0.38, "width": 0.22, "height": 0.11, "wall": 0.005},
        "square": {"length": 0.25, "width": 0.25, "height": 0.13, "wall": 0.004},
    }
    size_ranges: ClassVar[Mapping[str, SizeRange]] = {
        "length": SizeRange(0.22, 0.40),
        "width": SizeRange(0.15, 0.28),
        "height": SizeRange(0.08, 0.18),
        "wall": SizeRange(0.003, 0.006),
    }
    rgba = (0.3, 0.7, 0.35, 1.0)
    yaw_defined = True
    yaw_symmetry = 2
    contact_height_fraction = 0.5

    def _check_relations(self, size: Size) -> None:
        if not size["wall"] < 0.1 * min(size["length"], size["width"]) or size["height"] < 2 * RIM_HEIGHT_M:
            raise ConfigError(
                f"{self.name}: wall must be under 0.1 x the footprint, height above {2 * RIM_HEIGHT_M} m",
                field="size",
            )

    def pieces(self, size: Size) -> list[Piece]:
        """Floor, walls and rim [m]."""
        L, W, H, t = size["length"], size["width"], size["height"], size["wall"]
        floor = Piece("box", (L - 2 * t, W - 2 * t, t), (0.0, 0.0, 0.5 * t))
        walls = box_walls(L, W, t, 0.0, H - RIM_HEIGHT_M)
        rim = box_walls(L + 2 * RIM_WIDTH_M, W + 2 * RIM_WIDTH_M, t + RIM_WIDTH_M, H - RIM_HEIGHT_M, H)
        return [floor, *walls, *rim]

    def characteristic_dimension(self, size: Size) -> float:
        """Outer width of the walls below the rim [m]."""
        return size["width"]

    def cavity(self, size: Size) -> Cavity:
        """The box inside the walls, from the floor's top to the rim's top [m]."""
        t = size["wall"]
        return Cavity("rectangular", 0.5 * size["length"] - t, 0.5 * size["width"] - t, t, size["height"])

    def height(self, size: Size) -> float:
        """Total height [m]."""
        return size["height"]


HEAVY_LOAD_KG = 1.5
"""Mass of the separate load inside a heavy basket [kg]."""


class HeavyBasket(Basket):
    """A basket with a separate loose load body on its floor (the paper's heavy basket)."""

    name = "heavy_basket"
    description = f"basket with a loose {HEAVY_LOAD_KG} kg load inside (a separate body)"
    material = "plastic"

    def companion_pieces(self, size: Size) -> list[list[Piece]]:
        """One load box filling half the inner footprint and 40 % of the height [m]."""
        L, W, H, t = size["length"], size["width"], size["height"], size["wall"]
        dims = (0.5 * (L - 2 * t), 0.5 * (W - 2 * t), 0.4 * H)
        volume = dims[0] * dims[1] * dims[2]
        scale = HEAVY_LOAD_KG / (volume * self.companion_material().density_kg_m3)
        return [[Piece("box", dims, (0.0, 0.0, t + 0.5 * dims[2] + 1e-3), density_scale=scale)]]

    def companion_material(self) -> Material:
        """The load is ceramic (its density scaled to the load mass)."""
        return get_material("ceramic")
