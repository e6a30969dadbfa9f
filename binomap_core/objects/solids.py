"""Closed categories: thin cuboid box (a closed paperboard shell), bottle, smooth ball."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

from binomap_core.errors import ConfigError
from binomap_core.objects.category import ObjectCategory, Size
from binomap_core.objects.pieces import Piece
from binomap_core.objects.ranges import SizeRange

BOX_WALL_M = 0.0015
"""Paperboard thickness of a box [m]."""


class Box(ObjectCategory):
    """A thin cuboid paperboard box: a closed shell of six plates.

    Body axes: x the thin ``thickness``, y the ``width``, z the ``height``; upright it stands on its
    thickness x width face, ``face_down`` lies on its large +x face [m].

    Size ranges: tea, medicine and phone boxes (2 cm thick, 7 cm wide, 10 cm tall) to books,
    cereal and shoe boxes (10 cm thick, 22 cm wide, 32 cm tall). The thickness is the smallest side:
    a box thicker than it is wide is a box of other sizes turned.
    """

    name = "box"
    description = "thin cuboid paperboard box (closed shell)"
    material = "paperboard"
    parameters = ("thickness", "width", "height")
    instances: ClassVar[Mapping[str, Size]] = {
        "base": {"thickness": 0.040, "width": 0.140, "height": 0.200},
        "tea": {"thickness": 0.060, "width": 0.080, "height": 0.140},
        "book": {"thickness": 0.030, "width": 0.150, "height": 0.230},
        "cereal": {"thickness": 0.060, "width": 0.190, "height": 0.280},
        "slim": {"thickness": 0.025, "width": 0.110, "height": 0.160},
        "flat": {"thickness": 0.030, "width": 0.200, "height": 0.200},
        "small": {"thickness": 0.035, "width": 0.090, "height": 0.120},
        "shoe": {"thickness": 0.100, "width": 0.180, "height": 0.300},
    }
    size_ranges: ClassVar[Mapping[str, SizeRange]] = {
        "thickness": SizeRange(0.020, 0.100),
        "width": SizeRange(0.070, 0.220),
        "height": SizeRange(0.100, 0.320),
    }
    rgba = (0.78, 0.62, 0.42, 1.0)
    yaw_defined = True
    yaw_symmetry = 2
    contact_height_fraction = 0.5

    def _check_relations(self, size: Size) -> None:
        if min(size.values()) < 6 * BOX_WALL_M:
            raise ConfigError(f"{self.name}: every side must be at least {6 * BOX_WALL_M} m", field="size")
        if size["thickness"] > min(size["width"], size["height"]):
            raise ConfigError(f"{self.name}: the thickness must be the smallest side", field="size")

    def pieces(self, size: Size) -> list[Piece]:
        """The six plates [m]."""
        X, Y, Z, t = size["thickness"], size["width"], size["height"], BOX_WALL_M
        return [
            Piece("box", (t, Y, Z), (0.5 * (X - t), 0.0, 0.5 * Z)),
            Piece("box", (t, Y, Z), (-0.5 * (X - t), 0.0, 0.5 * Z)),
            Piece("box", (X - 2 * t, t, Z), (0.0, 0.5 * (Y - t), 0.5 * Z)),
            Piece("box", (X - 2 * t, t, Z), (0.0, -0.5 * (Y - t), 0.5 * Z)),
            Piece("box", (X - 2 * t, Y - 2 * t, t), (0.0, 0.0, 0.5 * t)),
            Piece("box", (X - 2 * t, Y - 2 * t, t), (0.0, 0.0, Z - 0.5 * t)),
        ]

    def characteristic_dimension(self, size: Size) -> float:
        """The width [m]."""
        return size["width"]


BOTTLE_WALL_M = 0.0006
"""PET wall thickness of a bottle: its pieces carry the mass of a thin shell, not a solid [m]."""


def _thin_cylinder(radius: float, length: float, z_bottom: float) -> Piece:
    scale = min(1.0, BOTTLE_WALL_M * (2.0 / radius + 2.0 / length))
    return Piece("cylinder", (radius, length), (0.0, 0.0, z_bottom + 0.5 * length), density_scale=scale)


class Bottle(ObjectCategory):
    """An empty plastic bottle: a body cylinder, a shoulder step and a neck with its cap.

    ``height`` is the total height; the neck (cap included) is ``neck_height`` tall [m].

    Size ranges: small juice and water bottles (4.4 cm across, 11 cm tall) to 1.5 litre bottles
    (9 cm across, 32 cm tall), with necks of 1.8 to 3.6 cm across (a sports cap) and 2 to 5.5 cm
    tall.
    """

    name = "bottle"
    description = "empty plastic bottle (cylinder with a shoulder and a neck)"
    material = "plastic"
    parameters = ("radius", "height", "neck_radius", "neck_height")
    instances: ClassVar[Mapping[str, Size]] = {
        "base": {"radius": 0.033, "height": 0.210, "neck_radius": 0.013, "neck_height": 0.040},
        "small": {"radius": 0.028, "height": 0.160, "neck_radius": 0.012, "neck_height": 0.030},
        "slim": {"radius": 0.026, "height": 0.220, "neck_radius": 0.012, "neck_height": 0.040},
        "litre": {"radius": 0.040, "height": 0.270, "neck_radius": 0.014, "neck_height": 0.045},
        "sport": {"radius": 0.036, "height": 0.230, "neck_radius": 0.016, "neck_height": 0.035},
        "squat": {"radius": 0.042, "height": 0.170, "neck_radius": 0.015, "neck_height": 0.035},
        "tall": {"radius": 0.034, "height": 0.300, "neck_radius": 0.013, "neck_height": 0.050},
        "mini": {"radius": 0.024, "height": 0.120, "neck_radius": 0.010, "neck_height": 0.025},
    }
    size_ranges: ClassVar[Mapping[str, SizeRange]] = {
        "radius": SizeRange(0.022, 0.045),
        "height": SizeRange(0.110, 0.320),
        "neck_radius": SizeRange(0.009, 0.018),
        "neck_height": SizeRange(0.020, 0.055),
    }
    rgba = (0.55, 0.8, 0.95, 1.0)
    yaw_defined = True
    contact_height_fraction = 0.4

    def _shoulder(self, size: Size) -> tuple[float, float]:
        body = size["height"] - size["neck_height"]
        return 0.8 * body, 0.5 * (size["radius"] + size["neck_radius"])

    def _check_relations(self, size: Size) -> None:
        if not size["neck_radius"] < 0.8 * size["radius"] or not size["neck_height"] < 0.5 * size["height"]:
            raise ConfigError(
                f"{self.name}: neck_radius must be under 0.8 x radius, neck_height under half the height",
                field="size",
            )

    def pieces(self, size: Size) -> list[Piece]:
        """Body, shoulder step and neck [m]."""
        body_top, shoulder_r = self._shoulder(size)
        neck_bottom = size["height"] - size["neck_height"]
        return [
            _thin_cylinder(size["radius"], body_top, 0.0),
            _thin_cylinder(shoulder_r, neck_bottom - body_top, body_top),
            _thin_cylinder(size["neck_radius"], size["neck_height"], neck_bottom),
        ]

    def default_contact_height(self, size: Size) -> float:
        """A fraction of the body height, below the shoulder [m]."""
        return self.contact_height_fraction * self._shoulder(size)[0]

    def characteristic_dimension(self, size: Size) -> float:
        """The body diameter [m]."""
        return 2.0 * size["radius"]


BALL_WALL_M = 0.003
"""Rubber wall of a hollow ball: its mass is a thin shell's [m]."""


class Ball(ObjectCategory):
    """A smooth hollow rubber ball (a sphere with the mass of a thin shell).

    Size range: toy balls 11 cm across to playground balls, footballs, volleyballs and size-7
    basketballs (25 cm across).
    """

    name = "ball"
    description = "smooth rubber ball"
    material = "rubber"
    parameters = ("radius",)
    instances: ClassVar[Mapping[str, Size]] = {
        "base": {"radius": 0.090},
        "small": {"radius": 0.075},
        "large": {"radius": 0.105},
    }
    size_ranges: ClassVar[Mapping[str, SizeRange]] = {
        "radius": SizeRange(0.055, 0.125),
    }
    rgba = (0.85, 0.2, 0.25, 1.0)
    contact_height_fraction = 0.5

    def _check_relations(self, size: Size) -> None:
        if size["radius"] < 2 * BALL_WALL_M:
            raise ConfigError(f"{self.name}: radius must be at least {2 * BALL_WALL_M} m", field="size")

    def pieces(self, size: Size) -> list[Piece]:
        """One sphere [m]."""
        r = size["radius"]
        return [Piece("sphere", (r,), (0.0, 0.0, r), density_scale=min(1.0, 3.0 * BALL_WALL_M / r))]

    def characteristic_dimension(self, size: Size) -> float:
        """The diameter [m]."""
        return 2.0 * size["radius"]
