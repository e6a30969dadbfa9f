"""Geometry-aware iterative contact adjustment (paper Sec. III-C-2, Eq. 4).

In iteration k the target distance is d_k = d_1 * gamma^(k-1) (k <= k_max), measured from the
gripper's contact surface to o_base along the inter-arm line: the paper's monotone schedule, which
reads every failure as "too far". The ``bracket`` schedule reads each failed candidate's outcome
instead: an over-compression means the gap was too small, so the next one is wider (d / gamma, or
halfway to the smallest gap that failed otherwise); any other failure (a slip, a missed turn)
narrows it as the paper does (d * gamma, or halfway to the widest gap that over-compressed). A
candidate whose arms were translated towards the object (pushing; a single arm's approach) and that
moved it past its target was too close as well: a gap wider by some distance shortens the object's travel by as
much, so the next gap is wider by the measured overshoot (or the bisection, when that reaches a gap
that fell short). Until a candidate is too close the two schedules try the same distances. Where
a failure does not say which way to go (``two_sided``: a lying bottle left lying may have been
missed by a hand too far or shoved along its axis by one too close), the bracket tries gaps
alternately narrower and wider than d_1 instead (d_1 gamma, d_1 / gamma, d_1 gamma^2, ...), never
narrower than a gap that over-compressed. A rule turns d_k into a candidate:

- ``primary_support`` (Eq. 4): the primary arm's initial contact moves along the line to d_k;
  s_k = |p'_P - p_S| / |p_P - p_S| scales the whole primary trajectory relative to the support arm.
  Beyond the paper, and by default (``correct_support``), the support's initial contact is first
  put at d_k too, by translating its whole trajectory along the line: a human's support hand is a
  centimetre or so off where a gripper must hold, like the primary's. With ``correct_support``
  false the support is unchanged, as Eq. 4 is written.
- ``symmetric``: when the object lies between the hands (wrapping), both arms are scaled about
  their midpoint until their mean gap along the inter-arm line is d_k. When it lies in front of
  both (pushing: the inter-arm line misses it), both arms are translated together towards it
  until their mean gap is d_k, and the inter-arm distance is kept.
- ``single_arm``: the one arm's trajectory is translated along its approach direction (towards
  the nearest point of o_base) until it is at d_k.

The inter-arm gap is bounded below, so that scaling cannot drive the grippers into each other or
through the object. A candidate that the safety layer refuses because an arm meets the table is
repaired where the fix is geometric: both arms are lifted by the penetration plus
``table_clearance_m``, and the same d_k is tried again (each try is an iteration). A human hand
that grazes the table is not a gripper's clearance; the lift stays for every later candidate.
Each candidate is judged by a :class:`~binomap_core.verifiers.ContactVerifier` and the history of
(k, d_k, s_k, verdict) is stored in the primitive's provenance.

A verifier may also check a candidate on twins a little larger and smaller than the estimated
object (the ``sim`` verifier does), and say that a candidate failed only there by the verdict's
``evidence.size_error_m``. Such a candidate works at the estimate but without the margin perception's
error needs, so the search goes on for one that holds at every size. When none does by k_max, the
first candidate that failed only on a size is kept: its step is marked a success, its reason
ending "kept: no candidate held at every size".
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.spatial import cKDTree

from binomap_core.errors import ConfigError, InputError
from binomap_core.models import (
    ARMS,
    Arm,
    BimanualPrimitive,
    ContactAdjustmentStep,
    PoseTrajectory,
    SkillCategory,
    other_arm,
)
from binomap_core.models.outcome import Outcome
from binomap_core.verifiers import ContactVerifier, Verdict, VerificationContext

Schedule = Literal["monotone", "bracket"]
SCHEDULES: tuple[Schedule, ...] = ("monotone", "bracket")

Rule = Literal["primary_support", "symmetric", "single_arm"]
RULES: tuple[Rule, ...] = ("primary_support", "symmetric", "single_arm")

DEFAULT_RULE: dict[SkillCategory, Rule] = {
    SkillCategory.SINGLE_ARM: "single_arm",
    SkillCategory.PRIMARY_SUPPORT: "primary_support",
    SkillCategory.COOPERATIVE: "symmetric",
}


@dataclass(frozen=True)
class ContactSettings:
    """Settings of the contact adjustment.

    Fields:
        d1_m: initial target distance d_1 [m].
        gamma: decay factor [-], 0 < gamma < 1.
        max_iterations: k_max [-].
        surface_offset_m: distance from the TCP to the gripper's contact surface, towards the
            object [m].
        ray_radius_m: cloud points within this distance of the inter-arm line count as on it [m].
        min_gap_m: smallest inter-arm distance any candidate may reach at any time [m].
        max_scale_change: |s_k - 1| is clamped to this [-].
        correct_support: the ``primary_support`` rule also puts the support arm's initial contact
            at d_k, by translation along the inter-arm line (false: Eq. 4 as written, the support
            as demonstrated).
        press_m: how far past o_base's surface every candidate's contact is set: its target gap is
            d_k - press_m [m]. Zero is Eq. 4 as written, where d_k > 0 always leaves a gap. A
            contact that must carry the object by friction (the bottle's cap end, lifted round its
            base) needs a normal force, which the simulator's soft contacts give only when
            pressed; a task pair declares its press through its hyperparameters.
        schedule: how d_k follows from the earlier candidates (module docstring): ``monotone``
            (Eq. 4 as written) or ``bracket``.
        table_clearance_m: clearance above the table beyond a refused candidate's arm-table
            penetration by which both arms are lifted [m].
        max_table_lift_m: largest total lift; a candidate refused beyond it is left refused [m].
        two_sided: under the ``bracket`` schedule, a failure other than an over-compression does
            not mean the gap was too wide: the next gaps alternate about d_1
            (:meth:`two_sided_distance`), skipping those at or below a gap that over-compressed.
            The monotone schedule ignores it.
    """

    d1_m: float = 0.005
    gamma: float = 0.85
    max_iterations: int = 10
    surface_offset_m: float = 0.0
    ray_radius_m: float = 0.01
    min_gap_m: float = 0.03
    max_scale_change: float = 0.5
    correct_support: bool = True
    press_m: float = 0.0
    schedule: Schedule = "monotone"
    table_clearance_m: float = 0.003
    max_table_lift_m: float = 0.02
    two_sided: bool = False

    def __post_init__(self) -> None:
        if self.d1_m <= 0.0 or not 0.0 < self.gamma < 1.0 or self.max_iterations < 1:
            raise ConfigError("need d1_m > 0, 0 < gamma < 1 and max_iterations >= 1")
        if self.surface_offset_m < 0.0 or self.ray_radius_m <= 0.0 or self.min_gap_m < 0.0:
            raise ConfigError("surface_offset_m >= 0, ray_radius_m > 0 and min_gap_m >= 0 are required")
        if self.press_m < 0.0 or self.table_clearance_m < 0.0 or self.max_table_lift_m < 0.0:
            raise ConfigError("press_m, table_clearance_m and max_table_lift_m must be non-negative")
        if not 0.0 < self.max_scale_change < 1.0:
            raise ConfigError("max_scale_change must be in (0, 1)")
        if self.schedule not in SCHEDULES:
            raise ConfigError(
                f"unknown contact schedule '{self.schedule}'", field="schedule", choices=SCHEDULES
            )

    def distance(self, k: int) -> float:
        """d_k = d_1 * gamma^(k-1) [m]."""
        return self.d1_m * self.gamma ** (k - 1)

    def two_sided_distance(self, j: int) -> float:
        """The j-th gap (j >= 1) of the two-sided search [m]: d_1, then d_1 gamma^m (j = 2m) and
        d_1 / gamma^m (j = 2m + 1)."""
        m = j // 2
        return self.d1_m * self.gamma**m if j % 2 == 0 else self.d1_m / self.gamma**m

    def next_distance(
        self, k: int, too_close: float | None, too_far: float | None, widen_m: float | None = None
    ) -> float:
        """d_(k+1) after candidate k failed, under :attr:`schedule` [m].

        Args:
            k: the failed candidate's iteration [-].
            too_close: the widest d that was too close so far, candidate k's included [m].
            too_far: the smallest d that failed otherwise so far, candidate k's included [m].
            widen_m: candidate k was translated and moved its object this far past the target [m]:
                the next d is ``too_close + widen_m`` unless that reaches ``too_far``.

        Until a candidate is too close both schedules give Eq. 4's d_(k+1), computed the same
        way, to the bit.
        """
        if self.schedule == "monotone" or too_close is None:
            return self.distance(k + 1)
        if widen_m is not None and (too_far is None or too_close + widen_m < too_far):
            return too_close + widen_m
        if too_far is not None and too_close < too_far:
            return 0.5 * (too_close + too_far)
        return too_close / self.gamma


@dataclass(frozen=True)
class Candidate:
    """One candidate of iteration k: the primitive, the scale s_k [-], whether a bound clamped it,
    and whether its arms were translated towards the object rather than scaled (then a gap wider by
    some distance shortens the object's travel by as much)."""

    primitive: BimanualPrimitive
    scale: float
    clamped: bool
    translated: bool = False


@dataclass(frozen=True)
class AdjustmentResult:
    """The adjustment's outcome: the last candidate (the successful one if ``success``) and the history."""

    primitive: BimanualPrimitive
    success: bool
    steps: list[ContactAdjustmentStep]


def ray_hit(point: np.ndarray, toward: np.ndarray, cloud: np.ndarray, s: ContactSettings) -> float | None:
    """Distance [m] from ``point`` along unit ``toward`` to the first cloud point within
    ``ray_radius_m`` of the ray, or None when the ray misses the cloud."""
    rel = cloud - point
    along = rel @ toward
    off = np.linalg.norm(rel - np.outer(along, toward), axis=1)
    on_ray = (off <= s.ray_radius_m) & (along > -s.ray_radius_m)
    return float(along[on_ray].min()) if on_ray.any() else None


def surface_gap(point: np.ndarray, toward: np.ndarray, cloud: np.ndarray, s: ContactSettings) -> float:
    """Distance from the contact surface at ``point`` [m] to o_base along unit ``toward`` [m].

    The first cloud point within ``ray_radius_m`` of the ray counts; if none is on the ray, the
    nearest cloud point's distance is used. Negative means the surface is inside the object.
    """
    hit = ray_hit(point, toward, cloud, s)
    return (float(cKDTree(cloud).query(point)[0]) if hit is None else hit) - s.surface_offset_m


def towards_nearest(point: np.ndarray, cloud: np.ndarray) -> np.ndarray:
    """Unit direction from ``point`` (3,) [m] to the nearest point of ``cloud`` (N,3) [m]."""
    d = cloud[int(cKDTree(cloud).query(point)[1])] - point
    out: np.ndarray = d / max(float(np.linalg.norm(d)), 1e-12)
    return out


def _bounded_scale(scale: float, gaps: np.ndarray, factor: float, s: ContactSettings) -> tuple[float, bool]:
    """Clamp s so that |s - 1| <= max_scale_change and min_t(factor(s) * gap_t) >= min_gap."""
    lo, hi = 1.0 - s.max_scale_change, 1.0 + s.max_scale_change
    smallest = float(gaps.min())
    if smallest > 0.0:
        lo = max(lo, s.min_gap_m / (smallest * factor))
    bounded = min(max(scale, lo), hi)
    return bounded, bounded != scale


def scale_about(base: np.ndarray, moving: np.ndarray, scale: float) -> np.ndarray:
    """Eq. 4: ``base + scale * (moving - base)`` for (T,3) positions [m] and a scale s [-].

    With ``base`` the support arm this is the paper's update of the primary arm; with ``base`` the
    arms' midpoint it is the symmetric rule. ``scale == 1`` returns ``moving`` unchanged.
    """
    out: np.ndarray = base + scale * (moving - base)
    return out


def inter_arm_unit(primitive: BimanualPrimitive) -> np.ndarray:
    """Unit direction from the left arm's initial contact to the right arm's [-].

    Raises:
        InputError: the arms start at the same point.
    """
    line = primitive.right.positions[0] - primitive.left.positions[0]
    span = float(np.linalg.norm(line))
    if span < 1e-9:
        raise InputError("the two arms start at the same point: the inter-arm line is undefined")
    out: np.ndarray = line / span
    return out


def between_the_hands(primitive: BimanualPrimitive, cloud: np.ndarray, s: ContactSettings) -> bool:
    """Whether o_base lies on the inter-arm line seen from both initial contacts (wrapping), rather
    than in front of both hands (pushing)."""
    unit = inter_arm_unit(primitive)
    return (
        ray_hit(primitive.left.positions[0], unit, cloud, s) is not None
        and ray_hit(primitive.right.positions[0], -unit, cloud, s) is not None
    )


def measuring_directions(
    primitive: BimanualPrimitive, cloud: np.ndarray, rule: Rule, s: ContactSettings
) -> dict[Arm, np.ndarray]:
    """Per arm that ``rule`` moves, the unit direction (task frame) along which its gap to o_base is
    measured: along the inter-arm line towards the other arm (``primary_support``: the primary, and
    the support with ``correct_support``; ``symmetric`` with the object between the hands), or
    towards the object (``single_arm``: to its nearest point; ``symmetric`` with the object in front
    of both hands: their mean such direction).

    Raises:
        InputError: ``primary_support`` without a primary arm, or the arms start at the same point.
    """
    if rule == "single_arm":
        arm: Arm = primitive.primary_arm or "right"
        return {arm: towards_nearest(primitive.arm(arm).positions[0], cloud)}
    unit = inter_arm_unit(primitive)
    if rule == "primary_support":
        if primitive.primary_arm is None:
            raise InputError("the primary_support rule needs primitive.primary_arm")
        towards: dict[Arm, np.ndarray] = {"left": unit, "right": -unit}
        arms: list[Arm] = [primitive.primary_arm]
        if s.correct_support:
            arms.append(other_arm(primitive.primary_arm))
        return {a: towards[a] for a in arms}
    if between_the_hands(primitive, cloud, s):
        return {"left": unit, "right": -unit}
    mean = np.sum([towards_nearest(primitive.arm(a).positions[0], cloud) for a in ARMS], axis=0)
    common = mean / max(float(np.linalg.norm(mean)), 1e-12)
    return {a: common for a in ARMS}


def _translated(
    primitive: BimanualPrimitive,
    directions: dict[Arm, np.ndarray],
    cloud: np.ndarray,
    distance_m: float,
    s: ContactSettings,
) -> Candidate:
    """The arms of ``directions`` translated along their (common) direction until their mean surface
    gap along it is ``distance_m`` [m]; the inter-arm distance is kept (s = 1)."""
    gaps = [surface_gap(primitive.arm(a).positions[0], d, cloud, s) for a, d in directions.items()]
    shift = float(np.mean(gaps)) - distance_m
    update: dict[str, PoseTrajectory] = {
        a: primitive.arm(a).with_positions(primitive.arm(a).positions + shift * d)
        for a, d in directions.items()
    }
    return Candidate(primitive.model_copy(update=update), 1.0, False, translated=True)


def _primary_support(
    primitive: BimanualPrimitive,
    directions: dict[Arm, np.ndarray],
    cloud: np.ndarray,
    distance_m: float,
    s: ContactSettings,
) -> Candidate:
    """Eq. 4: the support translated to ``distance_m`` [m] when ``directions`` holds it, then the
    primary's initial contact moved to ``distance_m`` along its direction and its whole trajectory
    scaled by s_k relative to the support's."""
    primary: Arm = primitive.primary_arm or "right"
    support = other_arm(primary)
    if support in directions:
        primitive = _translated(primitive, {support: directions[support]}, cloud, distance_m, s).primitive
    toward = directions[primary]
    p_primary, p_support = primitive.arm(primary).positions, primitive.arm(support).positions
    moved = p_primary[0] + (surface_gap(p_primary[0], toward, cloud, s) - distance_m) * toward
    span = float(np.linalg.norm(p_primary[0] - p_support[0]))
    gaps = np.linalg.norm(p_primary - p_support, axis=1)
    scale, clamped = _bounded_scale(float(np.linalg.norm(moved - p_support[0])) / span, gaps, 1.0, s)
    traj = primitive.arm(primary).with_positions(scale_about(p_support, p_primary, scale))
    return Candidate(primitive.model_copy(update={primary: traj}), scale, clamped)


def make_candidate(
    primitive: BimanualPrimitive, cloud: np.ndarray, distance_m: float, rule: Rule, s: ContactSettings
) -> Candidate:
    """The candidate of Eq. 4 (or the ``symmetric`` / ``single_arm`` rule) for target ``distance_m`` [m].

    Raises:
        InputError: the rule needs a primary arm and the primitive has none, or the arms coincide.
    """
    directions = measuring_directions(primitive, cloud, rule, s)
    # single_arm, and symmetric with the object in front of both hands (one common direction)
    common = rule == "symmetric" and np.array_equal(directions["left"], directions["right"])
    if rule == "single_arm" or common:
        return _translated(primitive, directions, cloud, distance_m, s)
    if rule == "primary_support":
        return _primary_support(primitive, directions, cloud, distance_m, s)
    left, right = primitive.left.positions, primitive.right.positions
    span = float(np.linalg.norm(right[0] - left[0]))
    gaps = np.linalg.norm(right - left, axis=1)
    # The symmetric scale sets the sum of the two gaps, so its target is their mean: a demonstration
    # whose hands are off-centre would otherwise leave the far hand d + twice the offset away.
    gap = 0.5 * sum(surface_gap(primitive.arm(a).positions[0], d, cloud, s) for a, d in directions.items())
    scale, clamped = _bounded_scale((span - 2.0 * (gap - distance_m)) / span, gaps, 1.0, s)
    mid = 0.5 * (left + right)
    return Candidate(
        primitive.model_copy(
            update={
                "left": primitive.left.with_positions(scale_about(mid, left, scale)),
                "right": primitive.right.with_positions(scale_about(mid, right, scale)),
            }
        ),
        scale,
        clamped,
    )


def lifted(primitive: BimanualPrimitive, height_m: float) -> BimanualPrimitive:
    """Both arms' trajectories raised by ``height_m`` [m] (the primitive itself at zero)."""
    if height_m == 0.0:
        return primitive
    up = np.array([0.0, 0.0, height_m])
    return primitive.model_copy(
        update={a: primitive.arm(a).with_positions(primitive.arm(a).positions + up) for a in ARMS}
    )


def table_lift(verdict: Verdict, lift_m: float, s: ContactSettings) -> float | None:
    """The total lift [m] after a refused candidate at lift ``lift_m`` [m], when the refusal is an
    arm meeting the table and the new lift stays within ``max_table_lift_m``; else None."""
    e = verdict.evidence
    if verdict.outcome is not Outcome.UNSAFE_PLAN or e.check != "arm_table_collision":
        return None
    if e.value is None or e.limit is None:
        return None
    new = lift_m + max(e.limit - e.value, 0.0) + s.table_clearance_m
    return new if new <= s.max_table_lift_m else None


def overshoot(verdict: Verdict, candidate: Candidate) -> float | None:
    """How far a translated candidate moved its object past the target [m], when it did; else None
    (a scaled candidate's gap does not set how far the object goes)."""
    past = verdict.evidence.overshoot_m
    if verdict.outcome is not Outcome.OFF_TARGET or not candidate.translated or past is None:
        return None
    return past if past > 0.0 else None


def adjust_contact(
    primitive: BimanualPrimitive,
    verifier: ContactVerifier,
    *,
    task_pair: str,
    robot: str,
    rule: Rule | None = None,
    settings: ContactSettings | None = None,
    cloud: np.ndarray | None = None,
    seed: int = 0,
) -> AdjustmentResult:
    """Iterate Eq. 4: try d_1, d_2, ... until the verifier accepts a candidate or k_max is reached.

    Args:
        primitive: the smoothed primitive (P after stage 2's smoothing).
        verifier: judges each candidate.
        task_pair: the task pair whose success predicate the verifier applies.
        robot: the robot embodiment name.
        rule: the skill's rule (default: from the primitive's category).
        settings: d_1, gamma, k_max and the bounds.
        cloud: o_base (N,3) [m] (default: ``primitive.base_cloud``).
        seed: seed passed to the verifier.

    Raises:
        InputError: no object cloud, or an unknown rule.
    """
    s = settings or ContactSettings()
    rule = rule or DEFAULT_RULE[primitive.category]
    if rule not in RULES:
        raise InputError(f"unknown contact rule '{rule}' (available: {', '.join(RULES)})")
    points = primitive.base_cloud if cloud is None else np.asarray(cloud, dtype=np.float64)
    if points is None or len(points) == 0:
        raise InputError("contact adjustment needs the object cloud o_base (primitive.base_cloud is empty)")
    steps: list[ContactAdjustmentStep] = []
    candidate = primitive
    success = False
    d_k = s.distance(1)
    too_close: float | None = None
    too_far: float | None = None
    lift = 0.0
    kept: tuple[BimanualPrimitive, int, float] | None = None  # candidate, its step, its table lift [m]
    two_sided = s.schedule == "bracket" and s.two_sided
    tried = 1  # the two-sided search's index of d_k
    for k in range(1, s.max_iterations + 1):
        made = make_candidate(lifted(primitive, lift), points, d_k - s.press_m, rule, s)
        verdict = verifier.verify(made.primitive, VerificationContext(task_pair, robot, k, d_k, seed))
        past = overshoot(verdict, made)
        reason = verdict.reason + (" (scale clamped by the gap bounds)" if made.clamped else "")
        if past is not None:
            reason += f" ({past * 100:.1f} cm past the target)"
        if lift:
            reason += f" (both arms lifted {lift * 1000:.1f} mm off the table)"
        steps.append(
            ContactAdjustmentStep(
                k=k, distance_m=d_k, scale=made.scale, success=verdict.success, reason=reason
            )
        )
        candidate = made.primitive
        if verdict.success:
            success = True
            break
        if kept is None and verdict.evidence.size_error_m is not None:
            kept = (made.primitive, len(steps) - 1, lift)
        raised = table_lift(verdict, lift, s)
        if raised is not None:
            lift = raised
            continue
        if verdict.outcome is Outcome.OVER_COMPRESSION or past is not None:
            too_close = d_k if too_close is None else max(too_close, d_k)
        else:
            too_far = d_k if too_far is None else min(too_far, d_k)
        if two_sided:
            tried += 1
            while too_close is not None and s.two_sided_distance(tried) <= too_close:
                tried += 1
            d_k = s.two_sided_distance(tried)
        else:
            d_k = s.next_distance(k, too_close, too_far, past)
    if not success and kept is not None:
        candidate, index, lift = kept
        step = steps[index]
        steps[index] = step.model_copy(
            update={"success": True, "reason": f"{step.reason}; kept: no candidate held at every size"}
        )
        success = True
    provenance = candidate.provenance.model_copy(
        update={
            "contact_adjustment": steps,
            "stage_settings": {
                **candidate.provenance.stage_settings,
                "contact": {
                    "rule": rule,
                    "robot": robot,
                    "d1_m": s.d1_m,
                    "gamma": s.gamma,
                    "max_iterations": s.max_iterations,
                    "surface_offset_m": s.surface_offset_m,
                    "press_m": s.press_m,
                    **({} if s.schedule == "monotone" else {"schedule": s.schedule}),
                    **({"table_lift_m": lift} if lift else {}),
                },
            },
        }
    )
    return AdjustmentResult(candidate.model_copy(update={"provenance": provenance}), success, steps)
