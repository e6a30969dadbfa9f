"""Computing a skill's workspace: every grid placement planned as a trial there would plan it.

At each placement the primitive, fitted to the robot's fingers
(:func:`~binomap_core.stages.embodiment.fit_to_fingers`), is moved there from its base placement by
stage 3's placement-only adaptation (:func:`~binomap_core.stages.adapt.placement.move_primitive`:
turned about the base object's centre, then shifted), given its lead-in and lead-out
(:func:`~binomap_core.runtime.benchmark.episode.executed_motion`) and planned with the trial's
planner from the robot's home configuration (:meth:`RolloutRunner.plan`: approach inside the
safety boxes, IK, timing, the collision check and the support hand's turns away from the primary),
then checked by the backend's safety layer (:meth:`ExecutionBackend.check`, which a trial runs
before anything moves). A cell is reachable when both accept; a refusal keeps its
:class:`~binomap_core.models.outcome.Outcome` and words
(:func:`~binomap_core.runtime.execution.refusals.refusal_verdict`). No physics runs: what the object
does is the trials' business.

The full plan costs about 1 s per cell on one core. Checking IK alone is not cheaper in a way that
helps: IK from home needs the approach's via configurations, which are most of the plan's cost,
and it misses the collisions that refuse whole rows (a cup poked with the arm folded onto itself).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from binomap_core import __version__, plugins
from binomap_core.errors import InputError, UnreachablePose, UnsafeTrajectory
from binomap_core.geometry.cloud import footprint
from binomap_core.io import save_model
from binomap_core.models import ARMS, BimanualPrimitive
from binomap_core.objects import get_category
from binomap_core.robot.description import RobotAdapter
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.benchmark.episode import executed_motion
from binomap_core.runtime.benchmark.record import primitive_sha256
from binomap_core.runtime.execution.refusals import refusal_verdict
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.sim_verifier import base_placement
from binomap_core.runtime.workspace.model import (
    EnvironmentRecord,
    Workspace,
    WorkspaceCell,
    WorkspaceGrid,
    load_workspace,
)
from binomap_core.scenes.region import TrialPlacement
from binomap_core.stages.adapt.placement import PlanarMotion, least_equivalent_yaw, move_primitive
from binomap_core.stages.embodiment import fit_to_fingers
from binomap_core.tasks.model import TaskPair, get_task_pair
from binomap_core.verifiers import Verdict
from binomap_planners.timing import TimingError

Progress = Callable[[Iterable[tuple[int, Verdict]], int], Iterable[tuple[int, Verdict]]]
"""Wraps the cells' verdicts (index, verdict) as they come and their count, e.g. in a progress bar."""
CellMap = Callable[
    [Callable[["CellTask"], tuple[int, Verdict]], Sequence["CellTask"]], Iterable[tuple[int, Verdict]]
]
"""Runs a function over the cells, in any order (``map``, or an executor's ``map_unordered``)."""


def nearest_equivalent_base(primitive: BimanualPrimitive, yaw: float) -> TrialPlacement:
    """The base placement (:func:`~binomap_core.runtime.sim_verifier.base_placement`) as the pose of
    the same body, turned by a whole period of its category's yaw symmetry about the body's middle
    (the centre of o_base's footprint), whose yaw lies nearest ``yaw`` [rad].

    A symmetric body's fit may come out turned: the box's learned twin stands at yaw pi, its body
    origin on the far side of its middle. Moving the primitive from that pose to a trial's turns the
    motion by about pi and has the arms swap sides, where a trial's stage 3 sees the body itself
    (ICP on its clouds) and turns the motion by the small yaw between them."""
    base = base_placement(primitive)
    category = primitive.base_object.category
    symmetry = get_category(category).yaw_symmetry if category else 1
    turn = yaw - base.yaw
    extra = least_equivalent_yaw(turn, symmetry) - turn  # a multiple of 2 pi / symmetry
    if abs(extra) < 1e-9 or primitive.base_cloud is None:
        return base
    middle = footprint(primitive.base_cloud).centre_xy
    c, s = math.cos(-extra), math.sin(-extra)
    dx, dy = base.x - middle[0], base.y - middle[1]
    return TrialPlacement(
        float(middle[0] + c * dx - s * dy), float(middle[1] + s * dx + c * dy), base.yaw - extra
    )


def placed_motion(fitted: BimanualPrimitive, placement: TrialPlacement) -> BimanualPrimitive:
    """What a trial at ``placement`` runs between approach and retreat: ``fitted`` moved from its
    base placement, taken as the pose of the same body nearest in yaw
    (:func:`nearest_equivalent_base`), to ``placement``, with its lead-in and lead-out."""
    base = nearest_equivalent_base(fitted, placement.yaw)
    motion = PlanarMotion(
        placement.x - base.x, placement.y - base.y, placement.yaw - base.yaw, (base.x, base.y)
    )
    return executed_motion(move_primitive(fitted, motion))


class ReachCheck:
    """The trial's planner and the backend's safety layer for one robot and physics setting."""

    def __init__(self, adapter: RobotAdapter, pair: TaskPair) -> None:
        self.runner = RolloutRunner(adapter)
        self.backend = self.runner.backend(pair.physics)
        self.home = {a: np.array(adapter.embodiment.arms[a].home, dtype=np.float64) for a in ARMS}

    def verdict(self, motion: BimanualPrimitive) -> Verdict:
        """Success if ``motion`` plans from home and passes the safety layer, else the refusal."""
        try:
            planned = self.runner.plan(self.home, motion, self.backend.safety)
            self.backend.check(planned.trajectory)
        except (UnreachablePose, UnsafeTrajectory, TimingError) as exc:
            return refusal_verdict(exc)
        return Verdict(True)

    def close(self) -> None:
        """Disconnect the backend."""
        self.runner.close()


_CHECKS: dict[tuple[str, str], ReachCheck] = {}
"""This process's reach check per robot and task pair (built on first use; one set per worker)."""


@dataclass(frozen=True)
class CellTask:
    """One grid cell to check: its ``index`` in the grid, the placed ``motion``, the pair and robot."""

    index: int
    motion: BimanualPrimitive
    pair: str
    robot: str


def check_cell(task: CellTask) -> tuple[int, Verdict]:
    """The verdict of one cell, with this process's :class:`ReachCheck` (a top-level function, so
    that a process pool or Ray can run it)."""
    key = (task.robot, task.pair)
    if key not in _CHECKS:
        _CHECKS[key] = ReachCheck(plugins.get("robot", task.robot), get_task_pair(task.pair))
    return task.index, _CHECKS[key].verdict(task.motion)


def _in_order(tasks: Sequence[CellTask], results: Iterable[tuple[int, Verdict]]) -> list[Verdict]:
    verdicts: list[Verdict | None] = [None] * len(tasks)
    for index, verdict in results:
        verdicts[index] = verdict
    return [v for v in verdicts if v is not None]


def _checked_pair(primitive: BimanualPrimitive, pair_name: str) -> TaskPair:
    pair = get_task_pair(pair_name)
    if primitive.skill != pair.skill:
        raise InputError(
            f"the primitive is a '{primitive.skill}' primitive, task pair '{pair.name}' is '{pair.skill}'"
        )
    category = primitive.base_object.category
    if category and category != pair.category:
        raise InputError(
            f"the primitive's base object is a {category}, task pair '{pair.name}' needs a {pair.category}",
            field="base_object.category",
        )
    return pair


def default_grid(pair_name: str) -> WorkspaceGrid:
    """:meth:`WorkspaceGrid.for_category` of the pair's object category.

    Raises:
        UnknownPluginError: no such task pair or category.
    """
    return WorkspaceGrid.for_category(get_category(get_task_pair(pair_name).category).yaw_defined)


def compute_workspace(
    primitive: BimanualPrimitive,
    pair_name: str,
    robot: str,
    grid: WorkspaceGrid | None = None,
    progress: Progress | None = None,
    map_cells: CellMap | None = None,
) -> Workspace:
    """The workspace of ``primitive`` for task pair ``pair_name`` on ``robot``, on ``grid``
    (default :func:`default_grid`); ``progress`` wraps the iteration over the cells' verdicts as
    they come. ``map_cells`` runs :func:`check_cell` over the cells, in any order (an executor's
    ``map_unordered``, to spread them over processes); by default they run here, one by one. Each
    cell's verdict depends on that cell alone, so the workspace is the same either way.

    Raises:
        InputError: the primitive is of another skill or object category than the pair.
        UnknownPluginError: no such task pair, robot or category.
    """
    pair = _checked_pair(primitive, pair_name)
    plugins.get("robot", robot)  # an unknown robot fails before any cell
    grid = grid or default_grid(pair_name)
    fitted = fit_to_fingers(primitive, robot)
    placements = grid.placements()
    tasks = [CellTask(i, placed_motion(fitted, p), pair.name, robot) for i, p in enumerate(placements)]
    tic = time.perf_counter()
    results: Iterable[tuple[int, Verdict]] = (map_cells or map)(check_cell, tasks)
    if progress is not None:
        results = progress(results, len(tasks))
    verdicts = _in_order(tasks, results)
    if map_cells is None:
        _CHECKS.pop((robot, pair.name)).close()
    cells = [
        WorkspaceCell(x_m=p.x, y_m=p.y, yaw_rad=p.yaw, outcome=v.outcome, reason=v.reason)
        for p, v in zip(placements, verdicts, strict=True)
    ]
    return Workspace(
        pair=pair.name,
        robot=robot,
        primitive_sha256=primitive_sha256(primitive),
        grid=grid,
        cells=cells,
        seconds_per_cell=(time.perf_counter() - tic) / len(placements),
        binomap_version=__version__,
        environment=EnvironmentRecord(**environment.describe()),
    )


def workspace_path(cache_dir: str | Path, pair_name: str, robot: str) -> Path:
    """Where :func:`workspace_for` keeps the workspace of ``pair_name`` on ``robot``."""
    return Path(cache_dir) / f"workspace-{robot}-{pair_name}.json"


def workspace_for(
    primitive: BimanualPrimitive,
    pair_name: str,
    robot: str,
    cache_dir: str | Path,
    grid: WorkspaceGrid | None = None,
    progress: Progress | None = None,
    map_cells: CellMap | None = None,
) -> Workspace:
    """The workspace of ``primitive`` for ``pair_name`` on ``robot`` (on ``grid``, default
    :func:`default_grid`): the file at :func:`workspace_path` if it was computed for this very
    primitive (same :func:`primitive_sha256`) on the same grid, else computed
    (:func:`compute_workspace`) and written there, atomically, over any older one.

    Raises:
        InputError: the cached file is not a readable workspace file; what
            :func:`compute_workspace` raises.
    """
    path = workspace_path(cache_dir, pair_name, robot)
    grid = grid or default_grid(pair_name)
    if path.exists():
        cached = load_workspace(path)
        same_pair = (cached.pair, cached.robot) == (pair_name, robot)
        if same_pair and cached.primitive_sha256 == primitive_sha256(primitive) and cached.grid == grid:
            return cached
    workspace = compute_workspace(primitive, pair_name, robot, grid, progress, map_cells)
    save_model(workspace, path, force=True)
    return workspace
