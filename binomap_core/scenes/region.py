"""Where objects are placed: one placement (:class:`TrialPlacement`) and a box of them
(:class:`PlacementRegion`), the one region type of scene files, task pairs and skill workspaces.

A region is a box in (x [m], y [m], yaw [rad]) in the frame of whoever holds it: a scene file's
``placement_region`` is on the table in the scene's world, a task pair's ``placements`` are offsets
from the task-frame origin (:meth:`PlacementRegion.shifted` moves one into the other). Yaws are
compared as given, not wrapped by a turn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field, model_validator
from scipy.spatial.transform import Rotation

from binomap_core.errors import ConfigError
from binomap_core.models.base import FrozenModel


@dataclass(frozen=True)
class TrialPlacement:
    """Where a trial puts the object: (x, y) [m] and yaw [rad] relative to the task-frame origin."""

    x: float
    y: float
    yaw: float

    def __post_init__(self) -> None:
        if not all(math.isfinite(v) for v in (self.x, self.y, self.yaw)):
            raise ValueError("a placement must be finite")

    def matrix(self) -> np.ndarray:
        """The 4x4 pose of the object's footprint centre on the table, task frame [m]."""
        T = np.eye(4)
        T[:3, :3] = Rotation.from_euler("z", self.yaw).as_matrix()
        T[:3, 3] = (self.x, self.y, 0.0)
        return T


class PlacementRegion(FrozenModel):
    """A box of placements: x and y bounds [m], yaw bounds [rad] and the clearance kept between
    objects' footprints when several are placed in it [m]. A bound pair may be equal (that
    coordinate is fixed)."""

    x_min_m: float = Field(allow_inf_nan=False)
    x_max_m: float = Field(allow_inf_nan=False)
    y_min_m: float = Field(allow_inf_nan=False)
    y_max_m: float = Field(allow_inf_nan=False)
    yaw_min_rad: float = Field(default=-math.pi, allow_inf_nan=False)
    yaw_max_rad: float = Field(default=math.pi, allow_inf_nan=False)
    clearance_m: float = Field(default=0.02, ge=0.0, allow_inf_nan=False)

    @model_validator(mode="after")
    def _ordered(self) -> PlacementRegion:
        if self.x_max_m < self.x_min_m or self.y_max_m < self.y_min_m or self.yaw_max_rad < self.yaw_min_rad:
            raise ValueError("placement region bounds must be ordered (min <= max)")
        return self

    @classmethod
    def centred(cls, half_x_m: float, half_y_m: float, half_yaw_rad: float = 0.0) -> PlacementRegion:
        """The region of x, y within +-``half_x_m``, +-``half_y_m`` of the origin [m] and yaw within
        +-``half_yaw_rad`` [rad].

        Raises:
            ConfigError: a negative or non-finite half range.
        """
        halves = (half_x_m, half_y_m, half_yaw_rad)
        if not all(math.isfinite(h) and h >= 0.0 for h in halves):
            raise ConfigError(f"placement half ranges must be finite and non-negative, got {halves}")
        return cls(
            x_min_m=-half_x_m,
            x_max_m=half_x_m,
            y_min_m=-half_y_m,
            y_max_m=half_y_m,
            yaw_min_rad=-half_yaw_rad,
            yaw_max_rad=half_yaw_rad,
        )

    @classmethod
    def from_bounds(cls, lower: np.ndarray, upper: np.ndarray, clearance_m: float = 0.02) -> PlacementRegion:
        """The region between corners ``lower`` and ``upper`` (x [m], y [m], yaw [rad]), (3,) each."""
        return cls(
            x_min_m=float(lower[0]),
            x_max_m=float(upper[0]),
            y_min_m=float(lower[1]),
            y_max_m=float(upper[1]),
            yaw_min_rad=float(lower[2]),
            yaw_max_rad=float(upper[2]),
            clearance_m=clearance_m,
        )

    @property
    def lower(self) -> np.ndarray:
        """The lower corner (x [m], y [m], yaw [rad]), (3,)."""
        return np.array([self.x_min_m, self.y_min_m, self.yaw_min_rad])

    @property
    def upper(self) -> np.ndarray:
        """The upper corner (x [m], y [m], yaw [rad]), (3,)."""
        return np.array([self.x_max_m, self.y_max_m, self.yaw_max_rad])

    @property
    def centre_xy(self) -> np.ndarray:
        """Middle of the rectangle (2,) [m]."""
        return np.array([0.5 * (self.x_min_m + self.x_max_m), 0.5 * (self.y_min_m + self.y_max_m)])

    def shifted(self, dx: float, dy: float) -> PlacementRegion:
        """The same region moved by (``dx``, ``dy``) [m] (yaw bounds and clearance kept)."""
        return self.model_copy(
            update={
                "x_min_m": self.x_min_m + dx,
                "x_max_m": self.x_max_m + dx,
                "y_min_m": self.y_min_m + dy,
                "y_max_m": self.y_max_m + dy,
            }
        )

    def contains(self, placement: TrialPlacement) -> bool:
        """Whether ``placement`` lies in the region, its bounds included."""
        p = (placement.x, placement.y, placement.yaw)
        return all(lo <= v <= hi for lo, v, hi in zip(self.lower, p, self.upper, strict=True))

    def intersection(self, other: PlacementRegion) -> PlacementRegion | None:
        """The placements in both regions (the larger clearance of the two), or ``None`` if they
        share none."""
        lo, hi = np.maximum(self.lower, other.lower), np.minimum(self.upper, other.upper)
        if (hi < lo).any():
            return None
        return PlacementRegion.from_bounds(lo, hi, max(self.clearance_m, other.clearance_m))

    def sample(self, seed: int) -> TrialPlacement:
        """A placement drawn uniformly from the region with ``seed``: three uniform numbers u in
        [-1, 1) give each coordinate as its middle plus u times its half range.

        A middle of exactly 0 is not added, so that a region centred on the origin gives exactly
        u times the half range (adding +0.0 would turn a -0.0 into +0.0).
        """
        u = np.random.default_rng(seed).uniform(-1.0, 1.0, 3)
        lo, hi = self.lower, self.upper
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        values = [
            float(u[i] * half[i] + mid[i]) if mid[i] != 0.0 else float(u[i] * half[i]) for i in range(3)
        ]
        return TrialPlacement(*values)
