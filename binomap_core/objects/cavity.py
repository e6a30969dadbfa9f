"""The open inner space of a container, in its body frame: what lies inside it, below its rim."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

CavityShape = Literal["round", "rectangular"]


@dataclass(frozen=True)
class Cavity:
    """The inner space of an open container in its body frame (up axis +z) [m].

    Fields:
        shape: ``round`` (a vertical cylinder about the up axis) or ``rectangular`` (a vertical box).
        half_x_m: the cylinder's radius, or the box's half length along x [m].
        half_y_m: the cylinder's radius, or the box's half width along y [m].
        floor_z_m: height of the inner floor's top [m].
        rim_z_m: height of the rim [m]; what lies above it is not inside.

    Raises:
        ValueError: non-positive half sizes, a round cavity with two radii, or a rim not above
            the floor.
    """

    shape: CavityShape
    half_x_m: float
    half_y_m: float
    floor_z_m: float
    rim_z_m: float

    def __post_init__(self) -> None:
        if min(self.half_x_m, self.half_y_m) <= 0.0 or self.rim_z_m <= self.floor_z_m:
            raise ValueError("a cavity needs positive half sizes and a rim above its floor")
        if self.shape == "round" and self.half_x_m != self.half_y_m:
            raise ValueError("a round cavity has one radius")

    @classmethod
    def cylinder(cls, radius_m: float, floor_z_m: float, rim_z_m: float) -> Cavity:
        """A round cavity of ``radius_m`` from ``floor_z_m`` to ``rim_z_m`` [m]."""
        return cls("round", radius_m, radius_m, floor_z_m, rim_z_m)

    def contains(self, points_m: np.ndarray) -> np.ndarray:
        """Which of the body-frame points (n, 3) [m] lie inside: between floor and rim and within
        the footprint; (n,) bool."""
        pts = np.atleast_2d(np.asarray(points_m, dtype=float))
        height = (pts[:, 2] >= self.floor_z_m) & (pts[:, 2] <= self.rim_z_m)
        if self.shape == "round":
            across = np.hypot(pts[:, 0], pts[:, 1]) <= self.half_x_m
        else:
            across = (np.abs(pts[:, 0]) <= self.half_x_m) & (np.abs(pts[:, 1]) <= self.half_y_m)
        return np.asarray(height & across)
