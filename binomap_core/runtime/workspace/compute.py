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

import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from binomap_core import __version__, plugins
from binomap_core.errors import InputError, UnreachablePose, UnsafeTrajectory
from binomap_core.io import save_model
from binomap_core.models import ARMS, BimanualPrimitive
from binomap_core.objects import get_category
from binomap_core.robot.description import RobotAdapter
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.benchmark.episode import executed_motion
from binomap_core.runtime.execution.refusals import refusal_verdict
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.sim_verifier import base_placement
from binomap_core.runtime.workspace.model import (
    EnvironmentRecord,
    Workspace,
    WorkspaceCell,
    WorkspaceGrid,
    load_workspace,
    primitive_sha256,
)
from binomap_core.scenes.region import TrialPlacement
from binomap_core.stages.adapt.placement import PlanarMotion, move_primitive
from binomap_core.stages.embodiment import fit_to_fingers
from binomap_core.tasks.model import TaskPair, get_task_pair
from binomap_core.verifiers import Verdict
from binomap_planners.timing import TimingError

Progress = Callable[[Iterable[TrialPlacement], int], Iterable[TrialPlacement]]
"""Wraps the grid's placements and their count, e.g. in a progress bar."""


def placed_motion(fitted: BimanualPrimitive, placement: TrialPlacement) -> BimanualPrimitive:
    """What a trial at ``placement`` runs between approach and retreat: ``fitted`` moved from its
    base placement (:func:`~binomap_core.runtime.sim_verifier.base_placement`) to ``placement``,
    with its lead-in and lead-out."""
    base = base_placement(fitted)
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
) -> Workspace:
    """The workspace of ``primitive`` for task pair ``pair_name`` on ``robot``, on ``grid``
    (default :func:`default_grid`); ``progress`` wraps the iteration over the grid's placements.

    Raises:
        InputError: the primitive is of another skill or object category than the pair.
        UnknownPluginError: no such task pair, robot or category.
    """
    pair = _checked_pair(primitive, pair_name)
    adapter: RobotAdapter = plugins.get("robot", robot)
    grid = grid or default_grid(pair_name)
    fitted = fit_to_fingers(primitive, robot)
    placements = grid.placements()
    cells = []
    check = ReachCheck(adapter, pair)
    tic = time.perf_counter()
    try:
        items: Iterable[TrialPlacement] = (
            placements if progress is None else progress(placements, len(placements))
        )
        for p in items:
            verdict = check.verdict(placed_motion(fitted, p))
            cells.append(
                WorkspaceCell(x_m=p.x, y_m=p.y, yaw_rad=p.yaw, outcome=verdict.outcome, reason=verdict.reason)
            )
    finally:
        check.close()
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
    workspace = compute_workspace(primitive, pair_name, robot, grid, progress)
    save_model(workspace, path, force=True)
    return workspace
