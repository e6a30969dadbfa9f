"""Stage 3, run for a skill: a learned primitive adapted to a new placement and a new instance of its
object category, by the rules its skill and its hyperparameters name.

- **Instance level** (:func:`adapt_instance`): o_new is registered against o_base
  (:func:`~binomap_core.stages.adapt.placement.estimate_placement`) and the primitive moved by
  (dx, dy) and, when the skill says the object's yaw matters (:meth:`Skill.yaw_matters`), by the
  yaw about o_base's centroid.
- **Category level** (:func:`adapt_category`): δ_size of Eq. 5, measured along the skill's
  :meth:`Skill.measuring_direction`, is applied once through the registered size rule named by the
  primitive's ``size_rule``; the contact height and depth then follow the new object through the
  registered rules named by ``height_rule`` and ``depth_rule`` (never below ``min_height_m`` or the
  table top).
- :func:`adapt` does both, instance first, then category.

A single-arm primitive's idle arm stays parked through both (:func:`keep_idle_arm`). The new object
is given as a cloud (N,3) [m] in the primitive's task frame, or as an :class:`ObjectGeometry` (dx,
dy from its centroid, no yaw: a geometry has no orientation). What was applied is stored in
``provenance.stage_settings["adapt"]``; the adapted primitive's ``base_object`` / ``base_cloud``
describe the object it is now fit for, so that it can be adapted again.
"""

from __future__ import annotations

from typing import Literal

from binomap_core import plugins
from binomap_core.errors import InputError
from binomap_core.geometry.cloud import check_cloud, measure_geometry
from binomap_core.models import BimanualPrimitive, ObjectGeometry, SkillCategory, other_arm
from binomap_core.skill.base import Skill
from binomap_core.skill.rules import depth_rule, height_rule, size_rule
from binomap_core.stages.adapt.measure import measure_size
from binomap_core.stages.adapt.placement import estimate_placement, move_primitive
from binomap_core.stages.adapt.settings import AdaptSettings, ObjectInput

Level = Literal["instance", "category", "both"]
LEVELS: tuple[Level, ...] = ("instance", "category", "both")

ADAPT_KEY = "adapt"
"""Key of stage 3's record in ``provenance.stage_settings``."""


def resolve_skill(primitive: BimanualPrimitive, skill: Skill | str | None) -> Skill:
    """``skill`` itself, the registered skill of that name, or the primitive's own skill.

    Raises:
        UnknownPluginError: no such skill; the message lists the registered ones.
    """
    if skill is None or isinstance(skill, str):
        found: Skill = plugins.get("skill", skill or primitive.skill)
        return found
    return skill


def _record(primitive: BimanualPrimitive, values: dict[str, float | int | str | bool]) -> BimanualPrimitive:
    settings = dict(primitive.provenance.stage_settings)
    settings[ADAPT_KEY] = {**settings.get(ADAPT_KEY, {}), **values}
    return primitive.model_copy(
        update={"provenance": primitive.provenance.model_copy(update={"stage_settings": settings})}
    )


def keep_idle_arm(adapted: BimanualPrimitive, original: BimanualPrimitive) -> BimanualPrimitive:
    """``adapted`` with a single-arm primitive's idle arm as in ``original``: that arm is parked
    away from the object, so neither the object's placement nor its size moves it (turned with a
    yawed object, a parked hand can leave its arm's reach)."""
    if original.category is not SkillCategory.SINGLE_ARM or original.primary_arm is None:
        return adapted
    idle = other_arm(original.primary_arm)
    return adapted.model_copy(update={idle: original.arm(idle)})


def _yaw_symmetry(category: str | None) -> int:
    """The registered category's :attr:`~binomap_core.objects.ObjectCategory.yaw_symmetry` (1 when
    the category is unnamed)."""
    if category is None:
        return 1
    return int(plugins.get("object_category", category).yaw_symmetry)


def adapt_instance(
    primitive: BimanualPrimitive,
    o_new: ObjectInput,
    skill: Skill | str | None = None,
    settings: AdaptSettings | None = None,
    prescale: bool = False,
) -> BimanualPrimitive:
    """Instance level: the primitive moved by o_new's (dx, dy[, yaw]) relative to o_base (a
    single-arm primitive's idle arm stays parked: :func:`keep_idle_arm`).

    Args:
        primitive: the learned (or already adapted) primitive; its ``base_cloud`` is o_base.
        o_new: the object at its new placement, cloud (N,3) or geometry, task frame [m].
        skill: the skill, a skill name, or None for the primitive's own skill.
        settings: ICP settings (default: the skill's).
        prescale: o_new may be another instance: match o_base scaled by the height ratio.

    Raises:
        InputError: the yaw matters and a cloud is missing.
        PerceptionError: an empty or degenerate cloud, or no ICP alignment.
        UnknownPluginError: an unknown skill name.
    """
    rules = resolve_skill(primitive, skill)
    s = settings or rules.adapt_settings(primitive.hyperparameters)
    category = primitive.base_object.category
    with_yaw = rules.yaw_matters(category)
    est = estimate_placement(primitive, o_new, with_yaw, s, prescale, _yaw_symmetry(category))
    moved = keep_idle_arm(move_primitive(primitive, est.motion), primitive)
    return _record(
        moved,
        {
            "skill": rules.name,
            "placement": "translate_yaw" if with_yaw else "translate",
            "placement_method": est.method,
            "icp_fitness": est.fitness,
            "icp_prescale": est.prescale,
            "dx_m": est.motion.dx,
            "dy_m": est.motion.dy,
            "yaw_rad": est.motion.yaw,
            "centre_x_m": est.motion.centre_xy[0],
            "centre_y_m": est.motion.centre_xy[1],
        },
    )


def _verified(primitive: BimanualPrimitive) -> tuple[float, float]:
    """The verified d_k̂ [m] and s_k̂ [-] of stage 2 (NaN-free: 0 and 1 when there was no adjustment)."""
    ok = [st for st in primitive.provenance.contact_adjustment if st.success]
    return (ok[-1].distance_m, ok[-1].scale) if ok else (0.0, 1.0)


def adapt_category(
    primitive: BimanualPrimitive,
    o_new: ObjectInput,
    skill: Skill | str | None = None,
    settings: AdaptSettings | None = None,
) -> BimanualPrimitive:
    """Category level: δ_size of Eq. 5 applied once through the size rule, then the height and depth
    rules (the height rule only when the size rule does not follow the height itself); a single-arm
    primitive's idle arm stays parked (:func:`keep_idle_arm`).

    The result's ``base_object`` is o_new's geometry (measured on its slice) and its ``base_cloud``
    o_new (when a cloud), so that it can itself be adapted again.

    Raises:
        ConfigError: a rule name that is not registered (before anything is measured).
        PerceptionError: a cloud is empty, or a slice holds too few points.
        InputError: the skill's rule needs what the primitive lacks (a primary arm).
        UnknownPluginError: an unknown skill name.
    """
    rules = resolve_skill(primitive, skill)
    s = settings or rules.adapt_settings(primitive.hyperparameters)
    resize = size_rule(rules.rule_names(primitive.hyperparameters)["size_rule"])
    heights, depths = height_rule(s.height_rule), depth_rule(s.depth_rule)
    direction = rules.measuring_direction(primitive)
    size = measure_size(primitive, o_new, direction, s)
    resized = resize.resize(primitive, size.delta_size_m, direction, s, size)
    out = resized.primitive
    if not resized.follows_height:
        out = heights.follow(out, size, direction, s)
    out = keep_idle_arm(depths.follow(out, size, direction, s), primitive)
    geo = primitive.base_object
    if isinstance(o_new, ObjectGeometry):
        new_geo, new_cloud = o_new, None
    else:
        new_geo = measure_geometry(o_new, direction, size.new_slice_m, s.slice_thickness_m, 0.0, geo.category)
        new_cloud = check_cloud(o_new, "o_new")
    out = out.model_copy(update={"base_object": new_geo, "base_cloud": new_cloud})
    d_hat, s_hat = _verified(primitive)
    return _record(
        out,
        {
            "skill": rules.name,
            "size_rule": resized.rule,
            "delta_size_m": size.delta_size_m,
            "applied_delta_m": resized.applied_delta_m,
            "size_clamped": resized.clamped,
            "scale": resized.scale,
            "verified_distance_m": d_hat,
            "verified_scale": s_hat,
            "total_scale": s_hat * resized.scale,
            "base_dimension_m": size.base_dimension_m,
            "new_dimension_m": size.new_dimension_m,
            "base_slice_m": size.base_slice_m,
            "new_slice_m": size.new_slice_m,
            "height_ratio": s.clamp_ratio(size.height_ratio),
            "height_rule": resized.rule if resized.follows_height else heights.name,
            "depth_ratio": s.clamp_ratio(size.depth_ratio),
            "depth_rule": depths.name,
        },
    )


def adapt(
    primitive: BimanualPrimitive,
    o_new: ObjectInput,
    skill: Skill | str | None = None,
    settings: AdaptSettings | None = None,
    level: Level = "both",
) -> BimanualPrimitive:
    """Stage 3: :func:`adapt_instance`, then :func:`adapt_category` (``level="both"``), or one of them.

    Raises:
        InputError: an unknown level, or what the two levels raise.
    """
    if level not in LEVELS:
        raise InputError(f"unknown adaptation level '{level}' (levels: {', '.join(LEVELS)})")
    rules = resolve_skill(primitive, skill)
    s = settings or rules.adapt_settings(primitive.hyperparameters)
    stale = {k: v for k, v in primitive.provenance.stage_settings.items() if k != ADAPT_KEY}
    out = primitive.model_copy(
        update={"provenance": primitive.provenance.model_copy(update={"stage_settings": stale})}
    )
    if level in ("instance", "both"):
        out = adapt_instance(out, o_new, rules, s, prescale=level == "both")
    if level in ("category", "both"):
        out = adapt_category(out, o_new, rules, s)
    return _record(out, {"level": level})
