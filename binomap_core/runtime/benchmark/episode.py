"""One episode: perceive a scene's object, adapt a primitive to it (stage 3), run approach /
primitive / retreat in the scene's World and judge the settled state with the task pair's predicate.

The object is perceived in the scene's robot-less view (its table and objects settled, as its
cameras see them before the robot arrives); the trial runs in the World built from the same scene
on the robot's table. Everything crosses over in the task frame (the placement region's centre on
the table top, world axes): the perceived cloud, the adapted primitive and the objects'
placements, which the robot adapter maps into its own world.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from binomap_core.errors import InputError, PerceptionError
from binomap_core.models import BimanualPrimitive, Pose
from binomap_core.models.outcome import Evidence, Outcome
from binomap_core.nominal.model import TrialPlacement
from binomap_core.objects import ResolvedSize, get_category
from binomap_core.perception.scene import perceive_scene_object
from binomap_core.runtime.execution.results import ObjectPose, TrialResult
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.world import WorldLayout
from binomap_core.scenes.model import SceneFile, SceneObject, TableSpec
from binomap_core.skill.adapt import ADAPT_KEY, Level, adapt
from binomap_core.stages.embodiment import fit_to_fingers
from binomap_core.tasks.model import TaskPair, find_task_pair
from binomap_core.verifiers import Verdict
from binomap_planners.leads import with_lead


@dataclass(frozen=True)
class SceneTrial:
    """What a scene says about one of its objects: the task ``pair`` (the primitive's skill on the
    object's category), the object's ``name``, resolved ``size`` [m] and ``placement`` relative to the
    task-frame origin [m, rad]."""

    pair: TaskPair
    name: str
    size: ResolvedSize
    placement: TrialPlacement


def scene_trial(scene: SceneFile, skill: str, object_name: str | None = None) -> SceneTrial:
    """The trial a scene describes for ``skill`` on ``object_name`` (default: the first object).

    Raises:
        InputError: no such object, an invalid size, or an initial state other than the pair's.
        UnknownPluginError: no task pair of ``skill`` on the object's category.
    """
    names = [o.name for o in scene.objects]
    name = object_name or (names[0] if names else "")
    if name not in names:
        raise InputError(
            f"the scene has no object '{name}' (objects: {', '.join(names) or 'none'})", field="objects"
        )
    obj = scene.objects[names.index(name)]
    pair = find_task_pair(skill, obj.category)
    if obj.state != pair.initial_state:
        raise InputError(
            f"object '{name}' is '{obj.state}' but task pair {pair.name} starts '{pair.initial_state}'",
            field="objects",
        )
    offset = np.asarray(obj.position_xy_m) - scene.placement_region.centre_xy
    placement = TrialPlacement(float(offset[0]), float(offset[1]), float(obj.yaw_rad))
    return SceneTrial(pair, name, get_category(obj.category).resolve_size(obj.size), placement)


def trial_scene(pair: TaskPair, size: ResolvedSize, placement: TrialPlacement, robot: str) -> SceneFile:
    """A scene holding the pair's object of ``size`` at ``placement`` on the default table, with
    the pair's physics, the placement region being the pair's :attr:`~TaskPair.placements` moved
    from the task-frame origin to the table's centre (so that the task frames agree: the pair's
    regions are centred)."""
    table = TableSpec()
    cx, cy = (float(v) for v in table.centre_xy_m)
    region = pair.placements.shifted(cx, cy)
    obj = SceneObject(
        name=pair.category,
        category=pair.category,
        size=dict(size.size),
        state=pair.initial_state,
        position_xy_m=np.array([cx + placement.x, cy + placement.y]),
        yaw_rad=placement.yaw,
    )
    return SceneFile(
        name=pair.name, robot=robot, table=table, objects=[obj], placement_region=region, physics=pair.physics
    )


@dataclass(frozen=True)
class Episode:
    """An episode: the trial ``result`` (its ``wall_s`` covers perception and adaptation too), stage 3's
    record of what was applied (empty if perception or adaptation failed, which fails the trial) and
    the wall time of perception and adaptation alone [s]."""

    result: TrialResult
    adapt_record: dict[str, Any]
    perceive_adapt_s: float


def executed_motion(primitive: BimanualPrimitive) -> BimanualPrimitive:
    """What runs of a primitive between approach and retreat. A learned primitive (it has a contact
    adjustment history) spans the contact window and starts in contact: it gets the same lead-in
    from pre-contact and lead-out to release as the ``sim`` verifier gave it (:func:`with_lead`), so
    that what runs is what stage 2 verified. Any other primitive is taken to start at pre-contact."""
    return with_lead(primitive) if primitive.provenance.contact_adjustment else primitive


def _spawn_pose(trial: SceneTrial, runner: RolloutRunner) -> ObjectPose:
    """The object's link pose as it would be spawned (world of the runner's robot) [m, xyzw]."""
    category = get_category(trial.pair.category)
    T = runner.adapter.task_to_world(trial.placement.matrix())
    return ObjectPose.from_matrix(
        category.spawn_pose_matrix(trial.size.size, Pose.from_matrix(T), trial.pair.initial_state)
    )


def run_episode(
    runner: RolloutRunner,
    primitive: BimanualPrimitive,
    scene: SceneFile,
    object_name: str | None = None,
    perception: str = "sim",
    seed: int = 0,
    level: Level = "both",
    video: Path | None = None,
) -> Episode:
    """Perceive, adapt (stage 3 at ``level``, after fitting the primitive to the runner's fingers:
    :func:`~binomap_core.stages.embodiment.fit_to_fingers`), run and judge one episode of
    ``primitive`` in the World of ``scene`` (all its objects, its physics).

    The runner adds the approach and the retreat around :func:`executed_motion`.

    A perception or ICP failure fails the trial (:attr:`Outcome.PERCEPTION_FAILED`, the error's
    message in the evidence; both poses are then the spawn pose, no physics ran). Planning failures are failed trials too (see the runner).

    Raises:
        InputError: the scene does not fit the primitive (object, state) or the primitive lacks what
            its skill's adaptation needs.
        UnknownPluginError: no task pair, skill or perception backend of those names.
    """
    tic = time.perf_counter()
    trial = scene_trial(scene, primitive.skill, object_name)
    try:
        seen = perceive_scene_object(scene, trial.name, perception, seed)
        adapted = adapt(fit_to_fingers(primitive, runner.adapter.name), seen.cloud, level=level)
    except PerceptionError as exc:
        pose = _spawn_pose(trial, runner)
        failed = TrialResult(
            seed=seed,
            placement={"x": trial.placement.x, "y": trial.placement.y, "yaw": trial.placement.yaw},
            size=dict(trial.size.size),
            verdict=Verdict.failed(
                Outcome.PERCEPTION_FAILED, f"perception failed ({exc})", Evidence(message=str(exc))
            ),
            wall_s=time.perf_counter() - tic,
            initial_object_pose=pose,
            final_object_pose=pose,
        )
        return Episode(failed, {}, failed.wall_s)
    adapted_s = time.perf_counter() - tic
    world = runner.world(WorldLayout.from_scene(scene), seed)
    result = runner.run_in(world, trial.pair, trial.name, executed_motion(adapted), seed, video)
    record = dict(adapted.provenance.stage_settings[ADAPT_KEY])
    return Episode(replace(result, wall_s=time.perf_counter() - tic), record, adapted_s)
