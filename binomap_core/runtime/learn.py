"""``binomap learn``: a demo folder -> stage 1 -> stage 2 smoothing -> contact adjustment -> primitive.

Only what a demonstration holds is read (:mod:`binomap_core.runtime.demo_object`): the frames, the
camera, the hands, the skill, the object category (the demo's ``object_category`` unless given)
and the annotated window. The object is segmented at t_s, its size and placement are estimated
from that view (a given size replaces the estimate), and o_base (task frame) is stored in the
primitive as ``base_cloud`` for stage 3; the estimates are its ``base_object.size`` and
``provenance.stage_settings["base_placement"]``, from which the ``sim`` verifier recreates the
object: a digital twin, never the truth. A synthetic demo's ground truth is not opened here; the
CLI measures against it afterwards (:mod:`binomap_core.runtime.learn_truth`).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from binomap_core import plugins
from binomap_core.demo.loader import DEMO_FILE, load_demo
from binomap_core.errors import ConfigError, InputError
from binomap_core.geometry.cloud import measure_geometry
from binomap_core.models import Arm, BimanualPrimitive, Pose, Provenance, SkillCategory, other_arm
from binomap_core.models.arrays import as_float_array
from binomap_core.models.primitive import HyperValue
from binomap_core.objects import get_category
from binomap_core.perception.instance_fit import FitSettings, InstanceEstimate
from binomap_core.runtime.demo_object import (
    BASE_CLOUDS,
    BaseCloud,
    estimate_instance,
    extract_demo,
    object_views,
    twin_cloud,
)
from binomap_core.stages.contact import (
    AdjustmentResult,
    Schedule,
    adjust_contact,
)
from binomap_core.stages.embodiment import surface_offset
from binomap_core.stages.extract import ExtractSettings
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
        perception: the perception backend that segments the object at t_s.
        base_cloud: o_base: ``completed`` (the fitted instance at the estimated placement as the
            robot's two cameras see it) or ``segmented`` (the demo's single view, one side of the
            object only); see :mod:`binomap_core.runtime.demo_object`.
        fit: the size and placement fit.
        first_frame: fit the object's view in frame 0 as well as at t_s (it stands still until the
            hands reach it, and there they cover none of it).
        contact_schedule: the contact adjustment's schedule, ``monotone`` (Eq. 4, the default) or
            ``bracket`` (each failed candidate's outcome sets the direction of the next; see
            :mod:`binomap_core.stages.contact`).
    """

    extract: ExtractSettings = field(default_factory=ExtractSettings)
    hyperparameters: Mapping[str, HyperValue] = field(default_factory=dict)
    seed: int = 0
    perception: str = "geometric"
    base_cloud: BaseCloud = "completed"
    fit: FitSettings = field(default_factory=FitSettings)
    first_frame: bool = False
    contact_schedule: Schedule = "monotone"

    def __post_init__(self) -> None:
        if self.base_cloud not in BASE_CLOUDS:
            raise ConfigError(
                f"unknown base cloud '{self.base_cloud}'", field="base_cloud", choices=BASE_CLOUDS
            )


@dataclass(frozen=True)
class LearnResult:
    """What ``learn`` produced: the primitive, the intermediate trajectories, the object's estimate
    and the report.

    ``smoothed`` is the primitive after stage 2's smoothing and before the contact adjustment
    (what the ``adjust_contact`` ablation executes).
    """

    primitive: BimanualPrimitive
    smoothed: BimanualPrimitive
    coarse: CoarseTrajectory
    refined: RefineResult
    adjustment: AdjustmentResult
    estimate: InstanceEstimate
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
        size: the object's instance name or size parameters [m], when known (default: estimated
            from the demo's view of it).
        settings: stage settings, hyperparameter overrides, perception and seed.

    Raises:
        InputError: the demo names no object category and none is given, or the perception
            backend is ``sim``.
        PerceptionError: the object is not found in the frame at t_s, or too little of it.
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
    given = None if size is None else get_category(category).resolve_size(size).size
    pair = find_task_pair(skill.name, category)
    hyper = skill.hyperparameter_values({**pair.hyperparameter_overrides(), **s.hyperparameters})
    smoothing = skill.refine_settings(hyper)
    rule, contact = skill.contact_rule(hyper), skill.contact_settings(hyper)
    tic = time.perf_counter()
    coarse, seen = extract_demo(demo, s.extract, s.perception)
    timings["stage1_extract"] = time.perf_counter() - tic
    tic = time.perf_counter()
    views = object_views(demo, seen, s.perception, s.first_frame)
    estimate = estimate_instance(views, category, pair.initial_state, s.fit)
    resolved = given or estimate.size
    placement = estimate.placement
    cloud = (
        twin_cloud(category, resolved, placement, pair.initial_state)
        if s.base_cloud == "completed"
        else seen.cloud
    )
    timings["object_estimate"] = time.perf_counter() - tic
    tic = time.perf_counter()
    refined = refine(coarse, smoothing)
    timings["stage2_smooth"] = time.perf_counter() - tic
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
                "perception": {
                    "backend": s.perception,
                    "frame": seen.view.index,
                    "fitted_frames": ",".join(str(v.view.index) for v in views),
                    "base_cloud": s.base_cloud,
                    "size": "given" if given else "estimated",
                    "fit_score": estimate.score,
                    "fit_depth_rms_m": estimate.depth_rms_m,
                },
                "base_placement": placement.model_dump(),
            },
        ),
    ).model_copy(update={"hyperparameters": hyper, "base_cloud": as_float_array(cloud)})
    tic = time.perf_counter()
    contact = replace(
        contact,
        surface_offset_m=surface_offset(base, rule, robot, cloud, contact),
        schedule=s.contact_schedule,
    )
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
        "object": {
            "category": category,
            "perception": s.perception,
            "segmented_frame": seen.view.index,
            "fitted_frames": [v.view.index for v in views],
            "segmented_points": len(seen.cloud),
            "base_cloud": s.base_cloud,
            "estimated_size": estimate.size,
            "size": resolved,
            "placement": placement.model_dump(),
            "fit_score": estimate.score,
            "fit_depth_rms_m": estimate.depth_rms_m,
        },
        "refine": {arm: rep.as_dict() for arm, rep in refined.reports.items()},
        "timings_s": timings,
    }
    return LearnResult(adjustment.primitive, base, coarse, refined, adjustment, estimate, report)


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
