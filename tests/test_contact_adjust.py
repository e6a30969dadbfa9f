"""The contact adjustment loop (Eq. 4) against a fake verifier that judges geometry."""

from __future__ import annotations

import numpy as np
import pytest

from binomap_core.errors import ConfigError
from binomap_core.models import BimanualPrimitive, ObjectGeometry, PoseTrajectory
from binomap_core.models.outcome import Evidence, Outcome
from binomap_core.stages.contact import (
    ContactSettings,
    adjust_contact,
    inter_arm_unit,
    make_candidate,
    surface_gap,
)
from binomap_core.verifiers import ContactVerifier, Verdict, VerificationContext

RADIUS = 0.06


def _ball_cloud() -> np.ndarray:
    rng = np.random.default_rng(0)
    v = rng.normal(size=(4000, 3))
    return RADIUS * v / np.linalg.norm(v, axis=1, keepdims=True)


def _arm(y0: float, n: int = 30) -> PoseTrajectory:
    t = np.arange(n) / 30.0
    pos = np.stack([np.zeros(n), np.full(n, y0), np.linspace(0.0, 0.05, n)], axis=1)
    return PoseTrajectory(times=t, positions=pos, quaternions=np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)))


def _primitive(category: str = "primary_support", gap: float = 0.02) -> BimanualPrimitive:
    geometry = ObjectGeometry(
        centroid=[0.0, 0.0, 0.0],
        extents=[0.12, 0.12, 0.12],
        characteristic_dimension_m=0.12,
        direction=[0.0, 1.0, 0.0],
        slice_height_m=0.0,
    )
    return BimanualPrimitive(
        skill="pivoting",
        category=category,
        primary_arm=None if category == "cooperative" else "right",
        left=_arm(RADIUS + gap),
        right=_arm(-(RADIUS + gap)),
        base_object=geometry,
        base_cloud=_ball_cloud(),
    )


class GapVerifier(ContactVerifier):
    """Succeeds when every moved arm's initial contact surface is within ``limit`` of the ball."""

    name = "gap"

    def __init__(self, limit: float) -> None:
        self.limit = limit
        self.seen: list[float] = []

    def verify(self, candidate: BimanualPrimitive, context: VerificationContext) -> Verdict:
        gap = float(np.linalg.norm(candidate.right.positions[0]) - RADIUS)
        self.seen.append(gap)
        return Verdict(gap <= self.limit, f"gap {gap * 1000:.2f} mm")


def test_distance_schedule_and_history() -> None:
    verifier = GapVerifier(limit=0.0030)
    result = adjust_contact(_primitive(), verifier, task_pair="pivoting_bowl", robot="fake")
    assert result.success
    expected = [0.005 * 0.85**k for k in range(5)]  # 3.07 mm at k = 4 fails, 2.61 mm at k = 5 passes
    assert [s.distance_m for s in result.steps] == pytest.approx(expected)
    assert [s.success for s in result.steps] == [False, False, False, False, True]
    assert verifier.seen == pytest.approx(expected, abs=5e-4)  # the cloud is sampled, not exact
    assert result.primitive.provenance.contact_adjustment == result.steps
    assert result.primitive.provenance.stage_settings["contact"]["rule"] == "primary_support"


def test_a_press_sets_every_candidate_past_the_surface() -> None:
    verifier = GapVerifier(limit=-0.0015)
    settings = ContactSettings(press_m=0.004)
    result = adjust_contact(
        _primitive(), verifier, task_pair="pivoting_bowl", robot="fake", settings=settings
    )
    assert result.success
    expected = [0.005 * 0.85**k - 0.004 for k in range(len(result.steps))]
    assert verifier.seen == pytest.approx(expected, abs=5e-4)  # 1, 0.25, -0.39, -0.93, -1.39... mm
    assert verifier.seen[-1] <= -0.0015 < verifier.seen[-2]
    assert [s.distance_m for s in result.steps] == pytest.approx([d + 0.004 for d in expected])  # d_k
    assert result.primitive.provenance.stage_settings["contact"]["press_m"] == 0.004
    with pytest.raises(ValueError, match="press_m"):
        ContactSettings(press_m=-0.001)


def test_primary_support_is_eq4() -> None:
    prim = _primitive()
    settings = ContactSettings(correct_support=False)
    cand = make_candidate(prim, prim.base_cloud, 0.005, "primary_support", settings)  # type: ignore[arg-type]
    assert np.array_equal(cand.primitive.left.positions, prim.left.positions)  # support unchanged
    rel_old = prim.right.positions - prim.left.positions
    rel_new = cand.primitive.right.positions - prim.left.positions
    assert np.allclose(rel_new, cand.scale * rel_old)
    assert cand.scale == pytest.approx((2 * RADIUS + 0.02 + 0.005) / (2 * RADIUS + 0.04), abs=1e-3)


def test_primary_support_also_puts_the_support_at_d_k() -> None:
    prim = _primitive()
    cand = make_candidate(prim, prim.base_cloud, 0.005, "primary_support", ContactSettings())  # type: ignore[arg-type]
    shift = cand.primitive.left.positions - prim.left.positions
    assert np.allclose(shift, shift[0])  # the support is translated, its motion keeps its shape
    unit = inter_arm_unit(prim)
    assert np.allclose(shift[0], (shift[0] @ unit) * unit)  # along the inter-arm line
    gap = surface_gap(cand.primitive.left.positions[0], unit, prim.base_cloud, ContactSettings())  # type: ignore[arg-type]
    assert gap == pytest.approx(0.005, abs=1e-3)
    rel_old = prim.right.positions - cand.primitive.left.positions
    rel_new = cand.primitive.right.positions - cand.primitive.left.positions
    assert np.allclose(rel_new, cand.scale * rel_old)  # then Eq. 4 about the moved support


def test_symmetric_scales_both_about_the_midpoint() -> None:
    prim = _primitive("cooperative")
    cand = make_candidate(prim, prim.base_cloud, 0.004, "symmetric", ContactSettings())  # type: ignore[arg-type]
    for arm in (cand.primitive.left, cand.primitive.right):
        assert float(np.linalg.norm(arm.positions[0]) - RADIUS) == pytest.approx(0.004, abs=6e-4)
    mid_old = 0.5 * (prim.left.positions + prim.right.positions)
    mid_new = 0.5 * (cand.primitive.left.positions + cand.primitive.right.positions)
    assert np.allclose(mid_old, mid_new)


def test_symmetric_targets_the_mean_gap_of_off_centre_hands() -> None:
    prim = _primitive("cooperative")
    shift = np.array([0.0, 0.006, 0.0])  # the demonstrator's hands are 6 mm off the ball's centre
    prim = prim.model_copy(
        update={
            arm: PoseTrajectory(times=t.times, positions=t.positions + shift, quaternions=t.quaternions)
            for arm, t in (("left", prim.left), ("right", prim.right))
        }
    )
    cand = make_candidate(prim, prim.base_cloud, 0.004, "symmetric", ContactSettings())  # type: ignore[arg-type]
    gaps = [
        float(np.linalg.norm(a.positions[0]) - RADIUS) for a in (cand.primitive.left, cand.primitive.right)
    ]
    assert gaps[0] == pytest.approx(0.004 + 0.006, abs=6e-4)
    assert gaps[1] == pytest.approx(0.004 - 0.006, abs=6e-4)
    assert 0.5 * sum(gaps) == pytest.approx(0.004, abs=6e-4)


def test_single_arm_translates_along_the_approach() -> None:
    prim = _primitive("single_arm")
    cand = make_candidate(prim, prim.base_cloud, 0.005, "single_arm", ContactSettings())  # type: ignore[arg-type]
    shift = cand.primitive.right.positions - prim.right.positions
    assert np.allclose(shift, shift[0])  # a pure translation
    assert shift[0, 1] > 0.0  # towards the ball
    assert float(np.linalg.norm(cand.primitive.right.positions[0]) - RADIUS) == pytest.approx(0.005, abs=6e-4)


def test_gap_bound_stops_the_grippers_meeting() -> None:
    prim = _primitive(gap=0.03)
    settings = ContactSettings(min_gap_m=0.16)
    cand = make_candidate(prim, prim.base_cloud, 0.001, "primary_support", settings)  # type: ignore[arg-type]
    assert cand.clamped
    gaps = np.linalg.norm(cand.primitive.right.positions - cand.primitive.left.positions, axis=1)
    assert gaps.min() >= 0.16 - 1e-9


def test_failing_verifier_runs_k_max_times() -> None:
    result = adjust_contact(_primitive(), GapVerifier(limit=-1.0), task_pair="p", robot="fake")
    assert not result.success and len(result.steps) == 10
    assert result.steps[-1].distance_m == pytest.approx(0.005 * 0.85**9)


def test_surface_gap_along_the_line() -> None:
    cloud = _ball_cloud()
    gap = surface_gap(np.array([0.0, -0.1, 0.0]), np.array([0.0, 1.0, 0.0]), cloud, ContactSettings())
    assert gap == pytest.approx(0.04, abs=1e-3)
    offset = ContactSettings(surface_offset_m=0.01)
    assert surface_gap(np.array([0.0, -0.1, 0.0]), np.array([0.0, 1.0, 0.0]), cloud, offset) == pytest.approx(
        0.03, abs=1e-3
    )


def _pushing() -> BimanualPrimitive:
    """Both hands side by side in front of the ball (at -x), pushing it 5 cm along +x."""
    n = 20
    t = np.arange(n) / 30.0
    q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    push = np.linspace(0.0, 0.05, n)
    hands = {
        arm: PoseTrajectory(
            times=t,
            positions=np.stack([-(RADIUS + 0.02) + push, np.full(n, y), np.zeros(n)], axis=1),
            quaternions=q,
        )
        for arm, y in (("left", 0.01), ("right", -0.01))
    }
    return _primitive("cooperative").model_copy(update=hands)


def test_symmetric_translates_both_hands_towards_an_object_in_front_of_them() -> None:
    # Pushing: the inter-arm line misses the ball in front of both hands.
    prim = _pushing()
    cand = make_candidate(prim, prim.base_cloud, 0.004, "symmetric", ContactSettings())  # type: ignore[arg-type]
    assert cand.scale == 1.0
    shift = {arm: cand.primitive.arm(arm).positions - prim.arm(arm).positions for arm in ("left", "right")}
    assert np.allclose(shift["left"], shift["left"][0]) and np.allclose(shift["left"], shift["right"])
    assert shift["left"][0, 0] > 0.0  # towards the ball, the inter-arm distance kept
    starts = [cand.primitive.arm(a).positions[0] for a in ("left", "right")]
    gaps = [-np.sqrt(RADIUS**2 - p[1] ** 2) - p[0] for p in starts]  # along +x, to the ball's surface
    assert 0.5 * sum(gaps) == pytest.approx(0.004, abs=1e-3)


class PushVerifier(ContactVerifier):
    """The ball goes as far as the hands push it, plus ``slide_m`` that it slides on; the target is
    ``target_m``, within ``tolerance_m``."""

    name = "push"

    def __init__(self, slide_m: float, target_m: float = 0.05, tolerance_m: float = 0.004) -> None:
        self.slide_m, self.target_m, self.tolerance_m = slide_m, target_m, tolerance_m

    def verify(self, candidate: BimanualPrimitive, context: VerificationContext) -> Verdict:
        start = candidate.left.positions[0]
        gap = -np.sqrt(RADIUS**2 - start[1] ** 2) - start[0]
        travel = float(candidate.left.positions[-1, 0] - candidate.left.positions[0, 0]) - gap
        past = travel + self.slide_m - self.target_m
        if abs(past) <= self.tolerance_m:
            return Verdict(True, "success")
        evidence = Evidence(distance_m=abs(past), overshoot_m=past)
        return Verdict.failed(Outcome.OFF_TARGET, f"off target ({100 * abs(past):.1f} cm)", evidence)


def test_a_push_past_its_target_widens_the_gap_by_the_overshoot() -> None:
    # The ball slides 1.5 cm on after the push: every gap Eq. 4 tries pushes it further past. The
    # bracket reads the overshoot and widens the next gap by as much, so the second candidate lands.
    monotone = adjust_contact(_pushing(), PushVerifier(0.015), task_pair="p", robot="fake")
    assert not monotone.success and all("past the target" in s.reason for s in monotone.steps)
    settings = ContactSettings(schedule="bracket")
    result = adjust_contact(_pushing(), PushVerifier(0.015), task_pair="p", robot="fake", settings=settings)
    assert result.success and len(result.steps) == 2
    d = [s.distance_m for s in result.steps]
    assert d[1] - d[0] == pytest.approx(0.010, abs=1.5e-3)  # d_1 pushed it 1 cm past the target
    # A push that falls short is read as before: the gap narrows.
    short = adjust_contact(_pushing(), PushVerifier(-0.02), task_pair="p", robot="fake", settings=settings)
    assert [s.distance_m for s in short.steps[:3]] == pytest.approx([0.005, 0.00425, 0.0036125])


class WindowVerifier(ContactVerifier):
    """A candidate works inside a window of gaps: narrower over-compresses, wider misses the turn."""

    name = "window"

    def __init__(self, low: float, high: float) -> None:
        self.low, self.high = low, high
        self.seen: list[float] = []

    def verify(self, candidate: BimanualPrimitive, context: VerificationContext) -> Verdict:
        gap = float(np.linalg.norm(candidate.right.positions[0]) - RADIUS)
        self.seen.append(context.distance_m)
        if gap < self.low:
            return Verdict.failed(Outcome.OVER_COMPRESSION, "over-compression (300 N)")
        if gap > self.high:
            return Verdict.failed(Outcome.NOT_UPRIGHT, "not upright (180 deg)")
        return Verdict(True, "success")


def test_the_bracket_schedule_widens_after_an_over_compression_and_then_bisects() -> None:
    # The working window lies above d_1 = 5 mm: Eq. 4's schedule only narrows the gap, so it
    # over-compresses ten times; the bracket widens by 1/gamma until a candidate misses, then
    # bisects between the widest over-compression and the narrowest miss.
    window = (0.0062, 0.0068)
    monotone = adjust_contact(_primitive(), WindowVerifier(*window), task_pair="p", robot="fake")
    assert not monotone.success and all("over-compression" in s.reason for s in monotone.steps)
    verifier = WindowVerifier(*window)
    settings = ContactSettings(schedule="bracket")
    result = adjust_contact(_primitive(), verifier, task_pair="p", robot="fake", settings=settings)
    assert result.success
    d = [s.distance_m for s in result.steps]
    assert d[:3] == pytest.approx([0.005, 0.005 / 0.85, 0.005 / 0.85**2])  # 5.0, 5.9, 6.9 mm
    assert d[3] == pytest.approx(0.5 * (d[1] + d[2]))  # 5.9 over-compressed, 6.9 missed: 6.4 mm
    assert window[0] - 5e-4 <= d[-1] <= window[1] + 5e-4
    assert result.primitive.provenance.stage_settings["contact"]["schedule"] == "bracket"


class LyingVerifier(ContactVerifier):
    """A lying bottle: it stands up inside a window of gaps; any other gap leaves it lying (missed
    or shoved along its axis, the verdict cannot tell), and below ``crush`` it over-compresses."""

    name = "lying"

    def __init__(self, low: float, high: float, crush: float = 0.0) -> None:
        self.low, self.high, self.crush = low, high, crush

    def verify(self, candidate: BimanualPrimitive, context: VerificationContext) -> Verdict:
        gap = float(np.linalg.norm(candidate.right.positions[0]) - RADIUS)
        if gap < self.crush:
            return Verdict.failed(Outcome.OVER_COMPRESSION, "over-compression (300 N)")
        if not self.low <= gap <= self.high:
            return Verdict.failed(Outcome.NOT_UPRIGHT, "not upright (90 deg)", Evidence(angle_deg=90.0))
        return Verdict(True, "success")


def test_a_two_sided_bracket_finds_a_gap_wider_than_d1_where_failures_do_not_say_which_way() -> None:
    window = (0.0075, 0.0088)
    one_sided = adjust_contact(
        _primitive(),
        LyingVerifier(*window),
        task_pair="p",
        robot="fake",
        settings=ContactSettings(schedule="bracket"),
    )
    assert not one_sided.success and max(s.distance_m for s in one_sided.steps) == pytest.approx(0.005)
    settings = ContactSettings(schedule="bracket", two_sided=True)
    result = adjust_contact(
        _primitive(), LyingVerifier(*window), task_pair="p", robot="fake", settings=settings
    )
    assert result.success
    g = 0.85
    expected = [0.005, 0.005 * g, 0.005 / g, 0.005 * g**2, 0.005 / g**2, 0.005 * g**3, 0.005 / g**3]
    assert [s.distance_m for s in result.steps] == pytest.approx(expected)  # 8.1 mm stands it up
    # The monotone schedule ignores it: Eq. 4 as written.
    monotone = adjust_contact(
        _primitive(),
        LyingVerifier(*window),
        task_pair="p",
        robot="fake",
        settings=ContactSettings(two_sided=True),
    )
    assert [s.distance_m for s in monotone.steps] == pytest.approx([0.005 * g**k for k in range(10)])


def test_a_two_sided_bracket_tries_no_gap_at_or_below_one_that_over_compressed() -> None:
    settings = ContactSettings(schedule="bracket", two_sided=True, max_iterations=6)
    result = adjust_contact(
        _primitive(), LyingVerifier(0.02, 0.03, crush=0.0045), task_pair="p", robot="fake", settings=settings
    )
    d = [s.distance_m for s in result.steps]
    assert "over-compression" in result.steps[1].reason  # 4.25 mm
    assert all(x > d[1] for x in d[2:]), d  # 3.6 and 3.1 mm are skipped
    assert d[2:] == pytest.approx([0.005 / 0.85, 0.005 / 0.85**2, 0.005 / 0.85**3, 0.005 / 0.85**4])


def test_until_a_candidate_over_compresses_the_bracket_is_eq4_to_the_bit() -> None:
    runs = [
        adjust_contact(
            _primitive(),
            GapVerifier(limit=0.0030),
            task_pair="p",
            robot="fake",
            settings=ContactSettings(schedule=s),
        )
        for s in ("monotone", "bracket")
    ]
    assert [s.distance_m for s in runs[0].steps] == [s.distance_m for s in runs[1].steps]
    assert np.array_equal(runs[0].primitive.right.positions, runs[1].primitive.right.positions)
    assert "schedule" not in runs[0].primitive.provenance.stage_settings["contact"]


def test_an_unknown_schedule_is_refused() -> None:
    with pytest.raises(ConfigError, match="unknown contact schedule 'bisect'"):
        ContactSettings(schedule="bisect")  # type: ignore[arg-type]


class TableVerifier(ContactVerifier):
    """Refuses a candidate whose lowest hand sample is under ``floor`` [m] as an arm meeting the
    table, by how far it is under; any other candidate succeeds."""

    name = "table"

    def __init__(self, floor: float) -> None:
        self.floor = floor
        self.lows: list[float] = []

    def verify(self, candidate: BimanualPrimitive, context: VerificationContext) -> Verdict:
        low = min(float(candidate.arm(a).positions[:, 2].min()) for a in ("left", "right"))
        self.lows.append(low)
        if low < self.floor:
            evidence = Evidence(
                arms=("left",), check="arm_table_collision", value=low - self.floor, limit=0.0
            )
            return Verdict.failed(Outcome.UNSAFE_PLAN, "unsafe plan (arm_table_collision)", evidence)
        return Verdict(True, "success")


def test_an_arm_that_meets_the_table_is_lifted_and_the_same_distance_tried_again() -> None:
    verifier = TableVerifier(floor=0.0005)  # the hands start at z = 0: 0.5 mm into the "table"
    result = adjust_contact(_primitive(), verifier, task_pair="p", robot="fake")
    assert result.success and len(result.steps) == 2
    assert result.steps[0].distance_m == result.steps[1].distance_m == 0.005
    assert verifier.lows[1] == pytest.approx(0.0005 + 0.003)  # the penetration plus 3 mm
    assert "lifted 3.5 mm" in result.steps[1].reason
    assert result.primitive.provenance.stage_settings["contact"]["table_lift_m"] == pytest.approx(0.0035)
    # a refusal deeper than the largest lift is left refused: k_max tries, none lifted
    deep = adjust_contact(
        _primitive(),
        TableVerifier(floor=0.05),
        task_pair="p",
        robot="fake",
        settings=ContactSettings(max_iterations=3),
    )
    assert not deep.success and all("lifted" not in s.reason for s in deep.steps)
    assert "table_lift_m" not in deep.primitive.provenance.stage_settings["contact"]


class MarginVerifier(ContactVerifier):
    """Works at the estimate for gaps up to ``works``, and with the twins off by the size error only
    for gaps up to ``holds`` (``holds`` < ``works``); a failure only on a size says so."""

    name = "margin"

    def __init__(self, works: float, holds: float) -> None:
        self.works, self.holds = works, holds

    def verify(self, candidate: BimanualPrimitive, context: VerificationContext) -> Verdict:
        gap = float(np.linalg.norm(candidate.right.positions[0]) - RADIUS)
        if gap > self.works:
            return Verdict.failed(Outcome.NOT_UPRIGHT, "not upright (90 deg)")
        if gap > self.holds:
            return Verdict.failed(
                Outcome.NOT_UPRIGHT,
                "not upright (90 deg) with the twin 2.0 mm smaller",
                Evidence(angle_deg=90.0, size_error_m=-0.002),
            )
        return Verdict(True, "success at 3 placements and 2 sizes")


def test_a_candidate_that_fails_only_on_a_size_is_passed_over_then_kept_if_none_holds() -> None:
    # d_1 = 5 mm works at the estimate, but only 3.6 mm (k = 3) holds at both sizes: k = 3 is chosen.
    result = adjust_contact(_primitive(), MarginVerifier(0.0051, 0.0037), task_pair="p", robot="fake")
    assert result.success and [s.success for s in result.steps] == [False, False, True]
    assert "2.0 mm smaller" in result.steps[0].reason
    # No candidate of the ten holds at both sizes: the first that failed only on a size is kept.
    result = adjust_contact(_primitive(), MarginVerifier(0.0044, -1.0), task_pair="p", robot="fake")
    assert result.success and len(result.steps) == 10
    assert [s.success for s in result.steps] == [False, True] + [False] * 8
    assert result.steps[1].reason.endswith("kept: no candidate held at every size")
    kept = make_candidate(
        _primitive(),
        _primitive().base_cloud,
        result.steps[1].distance_m,
        "primary_support",
        ContactSettings(),
    )
    assert np.array_equal(result.primitive.right.positions, kept.primitive.right.positions)
    # Nothing works even at the estimate: a failure, as before.
    assert not adjust_contact(_primitive(), MarginVerifier(-1.0, -1.0), task_pair="p", robot="fake").success
