"""One evaluation trial, as a worker runs it: the method's motion in a fresh World of the trial's
object, judged by physics. Everything a trial needs travels in its :class:`TrialTask`, so that a
process pool or a Ray worker runs it alike and its result depends on nothing else."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from binomap_core.geometry.cloud import load_open3d
from binomap_core.models import BimanualPrimitive
from binomap_core.models.outcome import Evidence, Outcome
from binomap_core.runtime.benchmark.episode import run_episode, scene_trial, trial_scene
from binomap_core.runtime.benchmark.series import runner_for
from binomap_core.runtime.evaluate.plan import EvalTrial
from binomap_core.runtime.evaluate.suites import Method, Row
from binomap_core.runtime.execution.results import TrialResult
from binomap_core.runtime.world import WorldLayout
from binomap_core.skill.adapt import Level
from binomap_core.stages.embodiment import fit_to_fingers
from binomap_core.tasks.model import get_task_pair
from binomap_core.verifiers import Verdict
from binomap_planners.collision import collision_world
from binomap_planners.leads import with_lead


@dataclass(frozen=True)
class TrialTask:
    """A row, one of its trials, the primitive it runs (and that file's SHA-256) and the perception
    backend of stage 3."""

    row: Row
    trial: EvalTrial
    primitive: BimanualPrimitive
    primitive_sha256: str
    perception: str = "sim"

    @property
    def key(self) -> str:
        """The trial's unique key in its suite: the row's key and the trial's index."""
        return trial_key(self.row, self.trial.index)


def trial_key(row: Row, index: int) -> str:
    """``<row key>#<index>``, the key of a trial in the store."""
    return f"{row.key}#{index:03d}"


@dataclass(frozen=True)
class TrialOutcome:
    """What a worker returns: the trial's ``key``, its JSON ``record`` (no wall time, so that the
    record depends on nothing but the trial) and its wall time [s]."""

    key: str
    record: dict[str, Any]
    wall_s: float


def _replay(task: TrialTask) -> TrialResult:
    """Replay the primitive where the demonstration happened: no stage 3, the same lead-in and
    lead-out as a learned primitive gets, fitted to the robot's fingers."""
    pair = get_task_pair(task.row.pair)
    scene = trial_scene(pair, task.trial.size, task.trial.placement, task.row.robot)
    runner = runner_for(task.row.robot)
    world = runner.world(WorldLayout.from_scene(scene), task.trial.seed)
    motion = with_lead(fit_to_fingers(task.primitive, task.row.robot))
    return runner.run_in(world, pair, scene_trial(scene, pair.skill).name, motion, task.trial.seed)


def _labels(row: Row, trial: EvalTrial, primitive_sha256: str | None) -> dict[str, Any]:
    """The fields that place a trial's record in its suite."""
    return {
        "key": trial_key(row, trial.index),
        "row": row.key,
        "index": trial.index,
        "pair": row.pair,
        "robot": row.robot,
        "level": row.level,
        "method": row.method.value,
        "variant": row.variant.name,
        "size_name": trial.size.name,
        "primitive_sha256": primitive_sha256,
    }


def not_learned(row: Row, trial: EvalTrial, message: str) -> TrialOutcome:
    """The record of a trial whose row has no primitive, because learning refused the demonstration
    (:attr:`~binomap_core.models.outcome.Outcome.NOT_LEARNED`): its seed, placement and size as
    planned, no motion and no poses."""
    verdict = Verdict.failed(Outcome.NOT_LEARNED, f"not learned ({message})", Evidence(message=message))
    record = {
        "seed": trial.seed,
        "placement": {"x": trial.placement.x, "y": trial.placement.y, "yaw": trial.placement.yaw},
        "size": dict(trial.size.size),
        "success": False,
        "outcome": verdict.outcome.value,
        "evidence": verdict.evidence.to_dict(),
        "failure_reason": verdict.reason,
        "initial_object_pose": None,
        "final_object_pose": None,
        "peak_force_n": 0.0,
    }
    record.update(_labels(row, trial, None))
    return TrialOutcome(trial_key(row, trial.index), record, 0.0)


def prepare_worker(robot: str, pair: str) -> None:
    """Set this process up for trials of ``pair`` on ``robot``: its runner (placo and the collision
    model), the PyBullet backend of the pair's physics and open3d, each built or loaded once per
    process (about 1.5 s together on the first call, nothing after). :func:`run_trial_task` calls it
    before its clock starts, so a trial's wall time is that trial's own work wherever it runs."""
    runner = runner_for(robot)
    runner.backend(get_task_pair(pair).physics)
    collision_world(runner.adapter)
    load_open3d()


def run_trial_task(task: TrialTask) -> TrialOutcome:
    """Run one trial (a top-level function, so that process pools and Ray can ship it). Its wall
    time starts after :func:`prepare_worker`."""
    prepare_worker(task.row.robot, task.row.pair)
    tic = time.perf_counter()
    if task.row.method is Method.BINOMAP:
        pair = get_task_pair(task.row.pair)
        scene = trial_scene(pair, task.trial.size, task.trial.placement, task.row.robot)
        level: Level = "instance" if task.row.level == "instance" else "both"
        result = run_episode(
            runner_for(task.row.robot), task.primitive, scene, None, task.perception, task.trial.seed, level
        ).result
    else:
        result = _replay(task)
    record = {k: v for k, v in result.to_dict().items() if k != "wall_s"}
    record.update(_labels(task.row, task.trial, task.primitive_sha256))
    return TrialOutcome(task.key, record, time.perf_counter() - tic)
