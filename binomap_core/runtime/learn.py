"""``binomap learn``: a demo folder -> stage 1 -> stage 2 smoothing -> contact adjustment -> primitive.

The skill's settings come from the registered skill (its contact rule and settings); the object
category and size from the demo (``object_category`` / ``object_size``) unless given; the object
cloud o_base (task frame) is stored in the primitive as ``base_cloud`` for stage 3. When the demo
holds a synthetic ground truth, the report measures the raw (stage 1) and refined (stage 2
smoothing, before the contact adjustment) trajectories against it, for measurement only.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from binomap_core import plugins
from binomap_core.demo.ground_truth import DemoGroundTruth, trajectory_errors
from binomap_core.demo.loader import DEMO_FILE, load_demo
from binomap_core.demo.models import ObjectPlacement
from binomap_core.errors import InputError
from binomap_core.geometry.cloud import measure_geometry, voxel_downsample
from binomap_core.io import load_model
from binomap_core.models import ARMS, Arm, BimanualPrimitive, Pose, Provenance, SkillCategory, other_arm
from binomap_core.models.arrays import as_float_array
from binomap_core.models.primitive import HyperValue
from binomap_core.objects import get_category
from binomap_core.perception.measure import TableWorld
from binomap_core.stages.contact import (
    AdjustmentResult,
    adjust_contact,
)
from binomap_core.stages.embodiment import surface_offset
from binomap_core.stages.extract import ExtractSettings, extract
from binomap_core.stages.refine import RefineResult, RefineSettings, refine
from binomap_core.stages.trajectories import CoarseTrajectory
from binomap_core.tasks.model import find_task_pair
from binomap_core.verifiers import ContactVerifier

IDLE_LATERAL_M = 0.28
"""An absent arm (single-arm skill) is parked above its own side of the table: this far from the
object's centre along task y, on the +y side for the left arm [m]."""
IDLE_HEIGHT_M = 0.30
"""... and this high above the table, the hand pointing down [m]. A pose mirrored from the active
hand's would copy its reach: a low hand pointing away from its base is out of a Panda's reach."""
IDLE_HAND_FRAME = np.column_stack([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""Algorithm 1's hand frame [v_x v_y v_x x v_y] of the parked hand: approach (v_y) straight down,
jaws closing along task x [-]."""


BASE_CLOUD_VOXEL_M = 0.003
"""Voxel size o_base is thinned to before it is stored in the primitive [m]."""


@dataclass(frozen=True)
class LearnSettings:
    """Settings of ``learn``.

    Fields:
        extract: stage 1.
        hyperparameters: overrides of the skill's and the task pair's hyperparameters: stage 2's smoothing
            (``n_anchors``, ``smooth_pose``... of
            :class:`~binomap_core.stages.refine.RefineSettings`) and contact adjustment
            (``max_iterations``, ``d1_m``...).
        seed: seed passed to the verifier.
        perceive_base: when the demo records the object's placement, take o_base from the robot's
            own two fused cameras there (as the paper does at deployment) rather than from the
            demo's single view, which sees one side of the object and misplaces its far surfaces.
    """

    extract: ExtractSettings = field(default_factory=ExtractSettings)
    hyperparameters: Mapping[str, HyperValue] = field(default_factory=dict)
    seed: int = 0
    perceive_base: bool = True


@dataclass(frozen=True)
class LearnResult:
    """What ``learn`` produced: the primitive, the intermediate trajectories and the report.

    ``smoothed`` is the primitive after stage 2's smoothing and before the contact adjustment
    (what the ``adjust_contact`` ablation executes).
    """

    primitive: BimanualPrimitive
    smoothed: BimanualPrimitive
    coarse: CoarseTrajectory
    refined: RefineResult
    adjustment: AdjustmentResult
    report: dict[str, Any]


def _idle_pose(idle_arm: Arm, centre: np.ndarray) -> Pose:
    """Where the absent arm of a single-arm skill waits (task frame), above its side of the table."""
    from scipy.spatial.transform import Rotation

    side = 1.0 if idle_arm == "left" else -1.0
    p = np.array([float(centre[0]), side * IDLE_LATERAL_M, IDLE_HEIGHT_M])
    return Pose(position=p, quaternion=Rotation.from_matrix(IDLE_HAND_FRAME).as_quat())


def _slice_height(cloud: np.ndarray, contacts: list[np.ndarray]) -> float:
    z = float(np.mean([c[2] for c in contacts]))
    lo, hi = float(cloud[:, 2].min()) + 0.005, float(cloud[:, 2].max()) - 0.005
    return min(max(z, lo), hi) if lo < hi else float(np.median(cloud[:, 2]))


def learn(
    demo_folder: str | Path,
    verifier: ContactVerifier,
    *,
    robot: str = "dual_panda",
    category: str | None = None,
    size: str | Mapping[str, float] | None = None,
    settings: LearnSettings | None = None,
) -> LearnResult:
    """Run stages 1 and 2 and the contact adjustment on a demo folder.

    Args:
        demo_folder: the demo (holding ``demo.json``).
        verifier: judges each contact-adjustment candidate.
        robot: the robot embodiment the verifier runs.
        category: the object category (default: the demo's ``object_category``).
        size: the object's instance name or size parameters [m] (default: the demo's
            ``object_size``, else the base instance).
        settings: stage settings, hyperparameter overrides and seed.

    Raises:
        InputError: the demo names no object category and none is given, or has no object cloud.
        ConfigError: a hyperparameter override names no hyperparameter of the skill, or has the
            wrong type or range.
        UnknownPluginError: the skill, category or task pair is not registered.
    """
    s = settings or LearnSettings()
    timings: dict[str, float] = {}
    tic = time.perf_counter()
    demo = load_demo(demo_folder)
    meta = demo.meta
    timings["load"] = time.perf_counter() - tic
    skill = plugins.get("skill", meta.skill)
    category = category or meta.object_category
    if category is None:
        raise InputError(
            "the demo names no object category: give one (binomap learn --object CATEGORY)",
            path=demo.folder / DEMO_FILE,
            field="object_category",
        )
    resolved = get_category(category).resolve_size(size or meta.object_size or "base").size
    pair = find_task_pair(skill.name, category)
    hyper = skill.hyperparameter_values({**pair.hyperparameter_overrides(), **s.hyperparameters})
    smoothing = skill.refine_settings(hyper)
    rule, contact = skill.contact_rule(hyper), skill.contact_settings(hyper)
    tic = time.perf_counter()
    coarse = extract(demo, s.extract)
    timings["stage1_extract"] = time.perf_counter() - tic
    if coarse.object_cloud is None:
        raise InputError(
            "the demo has no object cloud (no masks)", path=demo.folder / DEMO_FILE, field="has_masks"
        )
    tic = time.perf_counter()
    refined = refine(coarse, smoothing)
    timings["stage2_smooth"] = time.perf_counter() - tic
    cloud = coarse.object_cloud
    placement = meta.object_placement
    if s.perceive_base and placement is not None:
        cloud = perceive_base_cloud(category, resolved, placement, pair.initial_state, s.seed)
    arms = refined.refined.arms()
    starts = {a: refined.refined.arm(a).positions[0] for a in arms}  # type: ignore[union-attr]
    if len(arms) == 2:
        direction = starts["left"] - starts["right"]
    else:
        direction = np.asarray(cloud.mean(axis=0) - starts[arms[0]])
    geometry = measure_geometry(
        cloud, direction, _slice_height(cloud, list(starts.values())), category=category, size=resolved
    )
    idle = None
    if len(arms) == 1:
        idle = _idle_pose(other_arm(arms[0]), geometry.centroid)
    primary: Arm | None = skill.primary_arm
    if skill.category is SkillCategory.SINGLE_ARM and len(arms) == 1:
        primary = arms[0]
    base = refined.refined.to_primitive(
        skill=skill.name,
        category=skill.category,
        base_object=geometry,
        primary_arm=primary,
        idle_pose=idle,
        provenance=Provenance(
            demo=str(demo.folder),
            stage_settings={
                "extract": {
                    k: v for k, v in vars(s.extract).items() if isinstance(v, bool | int | float | str)
                },
                "refine": smoothing.as_hyperparameters(),
                "base_placement": placement.model_dump()
                if placement is not None
                else {"x": float(geometry.centroid[0]), "y": float(geometry.centroid[1]), "yaw": 0.0},
            },
        ),
    ).model_copy(update={"hyperparameters": hyper, "base_cloud": as_float_array(cloud)})
    tic = time.perf_counter()
    contact = replace(contact, surface_offset_m=surface_offset(base, rule, robot, cloud, contact))
    adjustment = adjust_contact(
        base,
        verifier,
        task_pair=pair.name,
        robot=robot,
        rule=rule,
        settings=contact,
        cloud=cloud,
        seed=s.seed,
    )
    timings["stage2_contact"] = time.perf_counter() - tic
    timings["total"] = sum(timings.values())
    report: dict[str, Any] = {
        "demo": str(demo.folder),
        "skill": skill.name,
        "task_pair": pair.name,
        "robot": robot,
        "verifier": verifier.name,
        "success": adjustment.success,
        "contact_adjustment": [step.model_dump() for step in adjustment.steps],
        "coarse": {
            "rejections": coarse.rejections,
            "relabelled": coarse.relabelled,
            "t_s": coarse.t_s,
            "t_e": coarse.t_e,
        },
        "refine": {arm: rep.as_dict() for arm, rep in refined.reports.items()},
        "timings_s": timings,
    }
    truth = _ground_truth(demo.folder, meta.ground_truth_file)
    if truth is not None:
        report["ground_truth"] = {
            "raw": trajectory_errors(truth, {a: coarse.arm(a) for a in ARMS}).as_dict(),
            "refined": trajectory_errors(truth, {a: refined.refined.arm(a) for a in ARMS}).as_dict(),
        }
    return LearnResult(adjustment.primitive, base, coarse, refined, adjustment, report)


def perceive_base_cloud(
    category: str, size: Mapping[str, float], placement: ObjectPlacement, state: str, seed: int = 0
) -> np.ndarray:
    """o_base as the robot's two fused default cameras see it (sim perception), task frame [m].

    The instance is placed in its ``state`` (the task pair's initial state) at the demo's ``placement`` (``x``, ``y`` [m], ``yaw`` [rad];
    table top at z = 0), settled, rendered by both cameras and segmented. The demo's single view
    sees one side of the object only, which misplaces the far surfaces that Eq. 4 measures to.
    """
    cat = get_category(category)
    with TableWorld() as world:
        centre = np.asarray(world.table.centre_xy_m, dtype=np.float64)
        at = (float(centre[0] + placement.x), float(centre[1] + placement.y))
        spawned = world.spawn(cat, size, at, yaw_rad=placement.yaw, state=state)
        world.settle(spawned)
        cloud = world.object_cloud(spawned.body_id, world.cameras_for(cat, size, at), seed=seed)
        origin = np.array([centre[0], centre[1], world.table.top_height_m])
    return voxel_downsample(cloud - origin, BASE_CLOUD_VOXEL_M)


def _ground_truth(folder: Path, name: str | None) -> DemoGroundTruth | None:
    """The synthetic demo's ground truth, for the report only (``None`` when absent)."""
    if name is None or not (folder / name).is_file():
        return None
    return load_model(DemoGroundTruth, folder / name)


def skill_settings(skill: str | None, category: str | None = None) -> RefineSettings:
    """The smoothing settings ``learn`` uses for a demonstration of the registered skill ``skill``:
    the skill's hyperparameters, overridden by those of its task pair on object ``category`` when
    given (the face-down basket's ``n_anchors``); the defaults when ``skill`` is ``None``.

    Raises:
        UnknownPluginError: no such skill or task pair is registered.
        ConfigError: the task pair's hyperparameters do not fit its skill.
    """
    if skill is None:
        return RefineSettings()
    overrides = {} if category is None else find_task_pair(skill, category).hyperparameter_overrides()
    settings: RefineSettings = plugins.get("skill", skill).refine_settings(overrides)
    return settings
