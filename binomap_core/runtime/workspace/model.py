"""The workspace file: on a grid of object placements, which ones a robot can reach with a learned
primitive, and why the others are refused.

A placement is an (x, y) offset [m] from the task-frame origin and a yaw [rad]. Each grid point
stands for the cell around it, half a step each way; a grid without yaw steps (an object whose yaw
does not change the motion) has cells that hold every yaw. Sampling and fractions treat the
reachable cells as a region: uniform over the part of them inside a :class:`PlacementRegion`.
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import numpy as np
from pydantic import Field, model_validator

from binomap_core.errors import BinomapError
from binomap_core.io import load_model
from binomap_core.models.base import FrozenModel, VersionedFile
from binomap_core.models.outcome import Outcome
from binomap_core.scenes.region import PlacementRegion, TrialPlacement

GRID_TOLERANCE = 1e-9
"""Rounding allowed where a half range must be a whole number of steps, and where a cell's stored
coordinates must match the grid's [m, rad]."""


class WorkspaceGrid(FrozenModel):
    """Grid points x in [-``half_x_m``, ``half_x_m``] and y in [-``half_y_m``, ``half_y_m``] every
    ``step_m`` [m] and ``yaw_steps`` yaws evenly over [-``half_yaw_rad``, ``half_yaw_rad``] [rad]
    (one step: yaw 0, a cell holding every yaw). Half ranges are whole numbers of steps."""

    half_x_m: float = Field(default=0.12, ge=0.0, le=1.0)
    half_y_m: float = Field(default=0.12, ge=0.0, le=1.0)
    step_m: float = Field(default=0.03, gt=0.0, le=0.5)
    half_yaw_rad: float = Field(default=0.0, ge=0.0, lt=math.pi)
    yaw_steps: int = Field(default=1, ge=1, le=37)

    @model_validator(mode="after")
    def _whole_steps(self) -> WorkspaceGrid:
        for name in ("half_x_m", "half_y_m"):
            n = getattr(self, name) / self.step_m
            if abs(n - round(n)) > GRID_TOLERANCE:
                raise ValueError(f"{name} must be a whole number of steps of {self.step_m} m")
        if (self.yaw_steps == 1) != (self.half_yaw_rad == 0.0):
            raise ValueError("a grid has one yaw step exactly when its yaw half range is 0")
        return self

    @classmethod
    def for_category(cls, yaw_defined: bool) -> WorkspaceGrid:
        """The default grid: +-12 cm every 3 cm, and for an object whose yaw matters
        (:attr:`~binomap_core.objects.category.ObjectCategory.yaw_defined`) yaws -30, 0 and +30 deg.

        Planning one cell costs about 1 s on one core, so this grid (81 cells, 243 with the yaws)
        takes about 1.5 min (4 min with the yaws); 2 cm steps (169 cells a yaw) would double that.
        """
        return cls(half_yaw_rad=math.radians(30.0), yaw_steps=3) if yaw_defined else cls()

    @property
    def xs(self) -> np.ndarray:
        """Grid x values, increasing [m]."""
        return _axis(self.half_x_m, self.step_m)

    @property
    def ys(self) -> np.ndarray:
        """Grid y values, increasing [m]."""
        return _axis(self.half_y_m, self.step_m)

    @property
    def yaws(self) -> np.ndarray:
        """Grid yaws, increasing [rad]."""
        return np.linspace(-self.half_yaw_rad, self.half_yaw_rad, self.yaw_steps)

    @property
    def shape(self) -> tuple[int, int, int]:
        """Number of x, y and yaw values."""
        return len(self.xs), len(self.ys), self.yaw_steps

    def placements(self) -> list[TrialPlacement]:
        """Every grid point, x slowest, then y, yaw fastest."""
        return [
            TrialPlacement(float(x), float(y), float(yaw))
            for x in self.xs
            for y in self.ys
            for yaw in self.yaws
        ]

    def cell_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners (x [m], y [m], yaw [rad]) of every cell, (N, 3) each, in the order
        of :meth:`placements`."""
        centres = np.array([(p.x, p.y, p.yaw) for p in self.placements()])
        if self.yaw_steps > 1:
            half_yaw = self.half_yaw_rad / (self.yaw_steps - 1)
            half = np.array([0.5 * self.step_m, 0.5 * self.step_m, half_yaw])
            return centres - half, centres + half
        half = np.array([0.5 * self.step_m, 0.5 * self.step_m, 0.0])
        lower, upper = centres - half, centres + half
        lower[:, 2], upper[:, 2] = -math.pi, math.pi
        return lower, upper

    @property
    def region(self) -> PlacementRegion:
        """The placements the cells cover."""
        lower, upper = self.cell_bounds()
        return PlacementRegion.from_bounds(lower.min(axis=0), upper.max(axis=0))


def _axis(half: float, step: float) -> np.ndarray:
    n = round(half / step)
    return np.linspace(-n * step, n * step, 2 * n + 1)


class WorkspaceCell(FrozenModel):
    """One grid point: the placement (x, y [m], yaw [rad]) and how planning for it ended
    (:attr:`Outcome.SUCCESS`: reachable), with the refusal's words."""

    x_m: float = Field(allow_inf_nan=False)
    y_m: float = Field(allow_inf_nan=False)
    yaw_rad: float = Field(allow_inf_nan=False)
    outcome: Outcome
    reason: str = ""

    @property
    def reachable(self) -> bool:
        """Whether the planner accepted the motion at this placement."""
        return self.outcome.success


class EnvironmentRecord(FrozenModel):
    """The interpreter, machine, CPU and versions of the packages that decide plans (see
    :func:`binomap_core.runtime.benchmark.environment.describe`)."""

    python: str
    machine: str
    cpu: str
    packages: dict[str, str | None]


class Workspace(VersionedFile):
    """A skill's workspace on one robot (file kind ``workspace``): per grid point, whether the
    trial's planner and the backend's safety layer accept the primitive moved there
    (:mod:`binomap_core.runtime.workspace.compute`).

    Fields:
        pair: the task pair's name.
        robot: the robot's name.
        primitive_sha256: :func:`~binomap_core.runtime.benchmark.record.primitive_sha256` of the primitive it was computed for.
        grid: the grid.
        cells: one per grid point, in the order of :meth:`WorkspaceGrid.placements`.
        seconds_per_cell: mean wall time of one cell's check [s].
        binomap_version: the binomap that computed it.
        environment: where it was computed.
    """

    KIND = "workspace"
    SCHEMA_VERSION = 1

    pair: str = Field(min_length=1)
    robot: str = Field(min_length=1)
    primitive_sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    grid: WorkspaceGrid
    cells: list[WorkspaceCell]
    seconds_per_cell: float = Field(ge=0.0, allow_inf_nan=False)
    binomap_version: str = ""
    environment: EnvironmentRecord

    @model_validator(mode="after")
    def _cells_on_grid(self) -> Workspace:
        expected = self.grid.placements()
        if len(self.cells) != len(expected):
            raise ValueError(f"the grid has {len(expected)} points but there are {len(self.cells)} cells")
        for i, (cell, p) in enumerate(zip(self.cells, expected, strict=True)):
            if max(abs(cell.x_m - p.x), abs(cell.y_m - p.y), abs(cell.yaw_rad - p.yaw)) > GRID_TOLERANCE:
                raise ValueError(f"cell {i} is not at grid point ({p.x}, {p.y}, {p.yaw})")
        return self

    @property
    def reachable(self) -> np.ndarray:
        """Per cell, whether it is reachable, (N,) bool."""
        return np.array([c.reachable for c in self.cells])

    @property
    def region(self) -> PlacementRegion:
        """The placements the grid covers (reachable or not)."""
        return self.grid.region

    def refusals(self) -> list[tuple[Outcome, int]]:
        """The unreachable cells' outcomes with their counts, most frequent first."""
        return Counter(c.outcome for c in self.cells if not c.reachable).most_common()

    def contains(self, placement: TrialPlacement) -> bool:
        """Whether ``placement`` lies in a reachable cell."""
        lower, upper = self.grid.cell_bounds()
        p = np.array([placement.x, placement.y, placement.yaw])
        inside = np.all((lower <= p) & (p <= upper), axis=1)
        return bool((inside & self.reachable).any())

    def _measures(self, within: PlacementRegion | None) -> np.ndarray:
        """Per cell, the measure of its part inside ``within`` (all of it without one): the product
        of the overlap lengths, where a coordinate that ``within`` fixes counts 1 if the cell holds
        it and 0 if not."""
        lower, upper = self.grid.cell_bounds()
        if within is None:
            within = self.region
        w_lo, w_hi = within.lower, within.upper
        overlap = np.clip(np.minimum(upper, w_hi) - np.maximum(lower, w_lo), 0.0, None)
        fixed = w_hi == w_lo
        held = ((lower <= w_lo) & (w_lo <= upper)).astype(float)
        return np.asarray(np.prod(np.where(fixed, held, overlap), axis=1))

    def reachable_fraction(self, within: PlacementRegion | None = None) -> float:
        """The share of ``within`` (its part on the grid; the whole grid without one) that the
        reachable cells cover [-].

        Raises:
            BinomapError: ``within`` does not overlap the grid.
        """
        measures = self._measures(within)
        total = float(measures.sum())
        if total <= 0.0:
            raise BinomapError(f"the region {within} does not overlap the workspace grid of {self.pair}")
        return float(measures[self.reachable].sum()) / total

    def sample(self, seed: int, within: PlacementRegion | None = None) -> TrialPlacement:
        """A placement drawn with ``seed`` uniformly from the reachable cells' part inside
        ``within`` (all reachable cells without one): a cell with probability proportional to that
        part, then uniformly inside it.

        Raises:
            BinomapError: no reachable cell lies in ``within``.
        """
        measures = np.where(self.reachable, self._measures(within), 0.0)
        total = float(measures.sum())
        if total <= 0.0:
            where = "" if within is None else f" inside {within}"
            raise BinomapError(
                f"the workspace of {self.pair} on {self.robot} has no reachable placement{where}"
            )
        rng = np.random.default_rng(seed)
        k = int(rng.choice(len(measures), p=measures / total))
        lower, upper = self.grid.cell_bounds()
        bounds = self.region if within is None else within
        part = PlacementRegion.from_bounds(
            np.maximum(lower[k], bounds.lower), np.minimum(upper[k], bounds.upper)
        )
        return part.sample(int(rng.integers(2**63 - 1)))


def load_workspace(path: str | Path) -> Workspace:
    """Load a workspace file.

    Raises:
        InputError: the file is missing, malformed or of another kind or version (naming the file
            and the field).
    """
    return load_model(Workspace, path)
