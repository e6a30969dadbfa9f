"""Approach and retreat around a primitive, all on one timeline for both arms (TCP poses).

Approach: from the current configuration to the via pose above the pre-contact pose along a
joint-space line (the via configuration is solved by IK with restarts, so a pre-contact pose that
needs another wrist branch than home is still reached without a wrist flip half-way), expressed as
the TCP poses of that line, both arms at once (or one after the other) at the transit speed; then
descend to the pre-contact pose at the slower approach speed. Retreat: back off along the approach
axis, then rise.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.errors import ConfigError, UnreachablePose
from binomap_core.geometry.keyframes import PEAK_SPEED_RATIO, HandKey, KeyTimeline, minimum_jerk
from binomap_core.models import ARMS, Arm, BimanualPrimitive, PoseTrajectory
from binomap_core.robot.description import RobotAdapter, WorkspaceBox
from binomap_planners.ik import ArmIK, BimanualIK
from binomap_planners.pipeline import HALF_TURN_ABOUT_APPROACH, WorldMotion


@dataclass(frozen=True)
class ApproachSettings:
    """Approach and retreat geometry and speed.

    Fields:
        above_m: height of the via pose above the pre-contact pose [m].
        back_off_m: retreat distance along the approach axis, away from the object [m].
        rise_m: retreat rise after backing off [m].
        speed_m_s: TCP speed of the descent and the retreat, near the object [m/s].
        turn_rad_s: TCP turn rate of the descent and the retreat [rad/s].
        transit_speed_m_s: fastest TCP speed of the joint-space move to the via pose, above the
            object [m/s].
        transit_turn_rad_s: fastest TCP turn rate of that move [rad/s].
        min_segment_s: shortest segment [s].
        joint_step_rad: largest joint change between samples of the joint-space approach [rad].
        branch_candidates: random IK seeds tried for the via configuration besides the start [-].
        fallback_candidates: further random seeds tried when none of those follows the motion [-].
        one_arm_at_a_time: the joint-space move to the via poses moves one arm after the other
            (the one with the shorter move first), so that two swinging arms cannot meet; when
            off, both move at once (the rollout runner falls back to one at a time when that plan
            brings the arms too close).
        limit_margin_rad: joint-limit margin along the motion that a via configuration should keep [rad].
        box_margin_m: how far inside the arm's box (``keep_in`` of :func:`plan_entry`) a via
            configuration's joint line should keep the TCP, for the timed path between its samples [m].
        seed: seed of those IK seeds.
    """

    above_m: float = 0.12
    back_off_m: float = 0.04
    rise_m: float = 0.10
    speed_m_s: float = 0.15
    turn_rad_s: float = 1.0
    transit_speed_m_s: float = 0.3
    transit_turn_rad_s: float = 2.0
    min_segment_s: float = 0.25
    joint_step_rad: float = 0.06
    branch_candidates: int = 12
    fallback_candidates: int = 28
    one_arm_at_a_time: bool = False
    limit_margin_rad: float = 0.15
    box_margin_m: float = 0.02
    seed: int = 0

    def __post_init__(self) -> None:
        if min(self.above_m, self.back_off_m, self.rise_m) < 0.0:
            raise ConfigError("approach distances must be non-negative")
        speeds = (self.speed_m_s, self.turn_rad_s, self.transit_speed_m_s, self.transit_turn_rad_s)
        if min(*speeds, self.min_segment_s) <= 0.0:
            raise ConfigError("approach speeds and min_segment_s must be positive")


def _key(T: np.ndarray) -> HandKey:
    return HandKey(T[:3, 3], Rotation.from_matrix(T[:3, :3]))


def _step_duration(
    a: dict[Arm, HandKey], b: dict[Arm, HandKey], speed_m_s: float, turn_rad_s: float
) -> float:
    """Time [s] for both arms to go from keys ``a`` to ``b`` at ``speed_m_s`` [m/s] and
    ``turn_rad_s`` [rad/s]."""
    longest = 1e-3
    for arm in ARMS:
        dist = float(np.linalg.norm(b[arm].position - a[arm].position)) / speed_m_s
        turn = float((a[arm].rotation.inv() * b[arm].rotation).magnitude()) / turn_rad_s
        longest = max(longest, dist, turn)
    return longest


def _duration(a: dict[Arm, HandKey], b: dict[Arm, HandKey], s: ApproachSettings) -> float:
    return max(s.min_segment_s, _step_duration(a, b, s.speed_m_s, s.turn_rad_s))


def _go(line: KeyTimeline, keys: dict[Arm, HandKey], s: ApproachSettings) -> None:
    line.to(_duration(line.last, keys, s), keys["left"], keys["right"])


@dataclass(frozen=True, eq=False)
class Entry:
    """What :func:`plan_entry` solves by IK once, whichever way the arms then move to their via poses
    (:func:`assemble` puts it on one timeline).

    Fields:
        start_q: arm -> (n,) the start configuration [rad].
        goal: arm -> (n,) the via configuration above the pre-contact pose [rad].
        descent_t: (K,) times of the descent [s]; descent: arm -> (K,4,4) its world TCP poses [m].
        primitive_t: (T,) times of the primitive [s]; primitive: arm -> (T,4,4) its poses [m].
        tail_t: (R,) times of the retreat [s]; tail: arm -> (R,4,4) its poses [m].
        flips: arm -> (4,4) the flip its arm enters with (see :func:`_best_entry`); every pose is
            turned by it.
    """

    start_q: dict[Arm, np.ndarray]
    goal: dict[Arm, np.ndarray]
    descent_t: np.ndarray
    descent: dict[Arm, np.ndarray]
    primitive_t: np.ndarray
    primitive: dict[Arm, np.ndarray]
    tail_t: np.ndarray
    tail: dict[Arm, np.ndarray]
    flips: dict[Arm, np.ndarray]


def plan_entry(
    adapter: RobotAdapter,
    ik: BimanualIK,
    start_q: dict[Arm, np.ndarray],
    primitive: BimanualPrimitive,
    settings: ApproachSettings | None = None,
    keep_in: Mapping[Arm, WorkspaceBox] | None = None,
    avoid: Mapping[Arm, Sequence[np.ndarray]] | None = None,
    found: Entry | None = None,
    search: Sequence[Arm] = ARMS,
) -> Entry:
    """The descent, the primitive and the retreat in the world, and each arm's via configuration.

    ``keep_in`` (arm -> task-frame box [m], e.g. the safety layer's) steers the choice of via
    configuration towards one whose joint-space line keeps the TCP inside the arm's box; when every
    line leaves it, the best of them is taken all the same (and the safety layer will refuse it).
    ``avoid`` (arm -> via configurations (n,) [rad]) rules those out, and any IK solution within
    0.01 rad of them: the arm enters on another branch (for a plan whose branch was refused).
    Only the arms in ``search`` are searched; the others keep their flip and via configuration in
    ``found``, an entry planned from the same start with the same motion for them (the search is
    most of the cost, and its result would be the same).

    Raises:
        UnreachablePose: no IK branch reaches the via pose above the pre-contact pose and follows the
            motion from there (none other than those avoided).
    """
    s = settings or ApproachSettings()
    frame = adapter.embodiment.task_frame
    T_world_task = frame.task_to_world()
    to_tcp = np.eye(4)
    to_tcp[:3, :3] = frame.R_hand_tcp
    prim = {a: T_world_task @ primitive.arm(a).matrices() @ to_tcp for a in ARMS}
    up = T_world_task[:3, 2]
    via = {a: prim[a][0].copy() for a in ARMS}
    for a in ARMS:
        via[a][:3, 3] += s.above_m * up
    descent = KeyTimeline(_key(via["left"]), _key(via["right"]))
    _go(descent, {a: _key(prim[a][0]) for a in ARMS}, s)
    t_descent, m_descent = descent.dense()
    last = {a: _key(prim[a][-1]) for a in ARMS}
    back = {a: last[a].moved(-s.back_off_m * last[a].rotation.as_matrix()[:, 2]) for a in ARMS}
    tail = KeyTimeline(last["left"], last["right"])
    _go(tail, back, s)
    _go(tail, {a: back[a].moved(s.rise_m * up) for a in ARMS}, s)
    t_tail, m_tail = tail.dense()
    goal: dict[Arm, np.ndarray] = {}
    flips: dict[Arm, np.ndarray] = {}
    T_task_world = np.linalg.inv(T_world_task)
    for a in ARMS:
        if found is not None and a not in search:
            flips[a], goal[a] = found.flips[a], found.goal[a]
        else:
            whole = np.concatenate([m_descent[a], prim[a][1:], m_tail[a][1:]])
            box = keep_in.get(a) if keep_in is not None else None
            inside = None if box is None else _inside_check(box, T_task_world, s.box_margin_m)
            avoided = list(avoid.get(a, ())) if avoid is not None else []
            flips[a], goal[a] = _best_entry(ik.arms[a], start_q[a], whole, s, inside, avoided)
        flip = flips[a]
        m_descent[a] = m_descent[a] @ flip
        prim[a] = prim[a] @ flip
        m_tail[a] = m_tail[a] @ flip
    t_prim = primitive.times - primitive.times[0]
    return Entry(dict(start_q), goal, t_descent, m_descent, t_prim, prim, t_tail, m_tail, flips)


def assemble(ik: BimanualIK, entry: Entry, settings: ApproachSettings | None = None) -> WorldMotion:
    """``entry``'s motion on one timeline: the joint-space line to the via poses (both arms at once,
    or one after the other with ``settings.one_arm_at_a_time``), the descent, the primitive and the
    retreat."""
    s = settings or ApproachSettings()
    line = _joint_line(ik, entry.start_q, entry.goal, s)
    times = _line_times(line, s)
    _append(line, times, entry.descent_t, entry.descent)
    _append(line, times, entry.primitive_t, entry.primitive)
    _append(line, times, entry.tail_t, entry.tail)
    t = np.array(times)
    arms = {a: PoseTrajectory.from_matrices(t, np.stack(line[a])) for a in ARMS}
    return WorldMotion(arms["left"], arms["right"])


def _append(
    line: dict[Arm, list[np.ndarray]], times: list[float], t_new: np.ndarray, poses: dict[Arm, np.ndarray]
) -> None:
    """Append ``poses`` (arm -> (K,4,4)) after their first sample (the current end), with their steps
    of ``t_new`` (K,) [s]."""
    for k in range(1, len(t_new)):
        times.append(times[-1] + float(t_new[k] - t_new[k - 1]))
        for a in ARMS:
            line[a].append(poses[a][k])


InsideCheck = Callable[[np.ndarray], bool]
"""Whether all of some world TCP poses (K,4,4) [m] lie inside an arm's box."""


def _inside_check(box: WorkspaceBox, T_task_world: np.ndarray, margin_m: float) -> InsideCheck:
    shrunk = WorkspaceBox(box.lower + margin_m, box.upper - margin_m)

    def inside(poses: np.ndarray) -> bool:
        points = poses[:, :3, 3] @ T_task_world[:3, :3].T + T_task_world[:3, 3]
        return bool(np.all(shrunk.contains(points)))

    return inside


@dataclass(frozen=True, eq=False)
class ViaCandidate:
    """A via configuration that the IK follows through the joint-space line and the whole motion.

    Fields:
        q: the configuration (n,) [rad].
        margin_rad: its smallest joint-limit margin along the line and the motion [rad].
        swing_rad: its largest joint change from the start configuration [rad].
        inside: whether its line keeps the TCP inside the arm's box (true without a box).
    """

    q: np.ndarray
    margin_rad: float
    swing_rad: float
    inside: bool


def _best_entry(
    arm: ArmIK,
    start_q: np.ndarray,
    path: np.ndarray,
    s: ApproachSettings,
    inside: InsideCheck | None,
    avoid: Sequence[np.ndarray] = (),
) -> tuple[np.ndarray, np.ndarray]:
    """The TCP flip (identity, or a half turn about the approach axis when the arm's jaws are
    symmetric; 4x4, applied on the right of every pose) and the via configuration (n,) [rad] along
    ``path`` (K,4,4) [m]: of the two flips' :func:`via_configuration` (none near one in ``avoid``),
    one whose line stays inside the box before one that leaves it, then the one with the larger
    joint-limit margin.

    Raises:
        UnreachablePose: neither flip can follow the path.
    """
    flips = [np.eye(4), HALF_TURN_ABOUT_APPROACH] if arm.spec.symmetric_jaws else [np.eye(4)]
    best: tuple[ViaCandidate, np.ndarray] | None = None
    error: UnreachablePose | None = None
    for flip in flips:
        try:
            via = via_configuration(arm, start_q, path @ flip, s, inside, avoid)
        except UnreachablePose as exc:
            error = error or exc
            continue
        if best is None or (via.inside, via.margin_rad) > (best[0].inside, best[0].margin_rad):
            best = (via, flip)
    if best is None:
        assert error is not None
        raise error
    return best[1], best[0].q


def _least_swing(candidates: list[ViaCandidate], s: ApproachSettings) -> ViaCandidate:
    """The candidate with the least swing among those with at least ``limit_margin_rad`` of margin,
    else the one with the most margin."""
    roomy = [c for c in candidates if c.margin_rad >= s.limit_margin_rad]
    return min(roomy, key=lambda c: c.swing_rad) if roomy else max(candidates, key=lambda c: c.margin_rad)


def via_configuration(
    arm: ArmIK,
    start_q: np.ndarray,
    path: np.ndarray,
    s: ApproachSettings,
    inside: InsideCheck | None = None,
    avoid: Sequence[np.ndarray] = (),
) -> ViaCandidate:
    """The configuration at the first of the world TCP poses ``path`` (K,4,4) [m] from which the IK
    follows the joint-space line from ``start_q`` (n,) [rad] and then the whole path, among IK
    solutions seeded from ``start_q`` and ``branch_candidates`` random seeds; of those whose margin
    is at least ``limit_margin_rad``, the one nearest ``start_q`` (the least swing). A pose that is
    reachable on several wrist branches is so entered on one that reaches the rest of the motion.
    When none of them follows the path, ``fallback_candidates`` further random seeds are tried (a
    path near the arm's limits is followed from only a few branches). With ``inside``, candidates
    whose joint-space line keeps the TCP inside the arm's box come first (the further seeds are
    tried when only others follow the path). Solutions within 0.01 rad of one in ``avoid`` are no
    candidates.

    Raises:
        UnreachablePose: no candidate follows the path (the error of the first that failed).
    """
    rng = np.random.default_rng(s.seed)
    spec = arm.spec
    error: UnreachablePose | None = None
    tried: list[np.ndarray] = list(avoid)
    leaving: list[ViaCandidate] = []
    for first, count in ((True, s.branch_candidates), (False, s.fallback_candidates)):
        seeds = [start_q] if first else []
        seeds += [rng.uniform(spec.lower, spec.upper) for _ in range(count)]
        followed, error = _followed(arm, start_q, path, seeds, tried, s, inside, error)
        leaving += [c for c in followed if not c.inside]
        within = [c for c in followed if c.inside]
        if within:
            return _least_swing(within, s)
    if leaving:
        return _least_swing(leaving, s)
    assert error is not None
    raise error


def _followed(
    arm: ArmIK,
    start_q: np.ndarray,
    path: np.ndarray,
    seeds: list[np.ndarray],
    tried: list[np.ndarray],
    s: ApproachSettings,
    inside: InsideCheck | None,
    error: UnreachablePose | None,
) -> tuple[list[ViaCandidate], UnreachablePose | None]:
    """The IK solutions at ``path[0]`` from ``seeds`` (other than those in ``tried``, which they are
    added to) that follow the joint line from ``start_q`` and the path, in seed order, and the first
    error met (in seed order too).

    Following the whole path is most of a plan's IK, so the solutions are followed in order of
    their swing, and the first that follows, stays inside and keeps ``limit_margin_rad`` ends the
    search: it is the one :func:`_least_swing` would choose among them all. When none does, every
    solution has been followed, and the result is that of following them all.
    """
    candidates: list[np.ndarray] = []
    for seed in seeds:
        try:
            q = arm.solve_path(path[:1], seed_q=seed).q[0]
        except UnreachablePose as exc:
            error = error or exc
            continue
        if not any(np.allclose(q, c, atol=1e-2) for c in [*tried, *candidates]):
            candidates.append(q)
    tried.extend(candidates)
    swings = [float(np.max(np.abs(q - start_q))) for q in candidates]
    followed: dict[int, ViaCandidate] = {}
    errors: dict[int, UnreachablePose] = {}
    for i in sorted(range(len(candidates)), key=lambda i: swings[i]):
        entry = np.stack([arm.fk(p) for p in _line_configurations(start_q, candidates[i], s)])
        try:
            qs = arm.solve_path(np.concatenate([entry, path[1:]]), seed_q=start_q).q
        except UnreachablePose as exc:
            errors[i] = exc
            continue
        margin = float(np.min(np.minimum(qs - arm.spec.lower, arm.spec.upper - qs)))
        within = inside is None or inside(entry)
        followed[i] = ViaCandidate(candidates[i], margin, swings[i], within)
        if within and margin >= s.limit_margin_rad:
            break
    if error is None and errors:
        error = errors[min(errors)]
    return [followed[i] for i in sorted(followed)], error


def _joint_line(
    ik: BimanualIK, start_q: dict[Arm, np.ndarray], goal: dict[Arm, np.ndarray], s: ApproachSettings
) -> dict[Arm, list[np.ndarray]]:
    """TCP poses (world, 4x4) along the joint-space line from ``start_q`` to ``goal`` [rad], sampled
    finely enough for the IK to follow it."""
    lines = {a: _line_configurations(start_q[a], goal[a], s) for a in ARMS}
    if s.one_arm_at_a_time:
        first, second = sorted(ARMS, key=lambda a: len(lines[a]))
        lines = {
            first: lines[first] + [goal[first]] * len(lines[second]),
            second: [start_q[second]] * len(lines[first]) + lines[second],
        }
    else:
        n = max(len(v) for v in lines.values())
        lines = {a: _line_configurations(start_q[a], goal[a], s, n - 1) for a in ARMS}
    return {a: [ik.arms[a].fk(q) for q in lines[a]] for a in ARMS}


def _line_configurations(
    start: np.ndarray, goal: np.ndarray, s: ApproachSettings, steps: int | None = None
) -> list[np.ndarray]:
    """Configurations [rad] along the joint-space line from ``start`` to ``goal`` (one arm), in
    ``steps`` steps (by default as many as :attr:`ApproachSettings.joint_step_rad` needs)."""
    if steps is None:
        steps = max(
            2, int(np.ceil(PEAK_SPEED_RATIO * float(np.max(np.abs(goal - start))) / s.joint_step_rad))
        )
    return [start + v * (goal - start) for v in minimum_jerk(np.linspace(0.0, 1.0, steps + 1))]


def _line_times(line: dict[Arm, list[np.ndarray]], s: ApproachSettings) -> list[float]:
    """Times [s] of the poses of ``line``, evenly spaced (its samples follow the minimum-jerk law), the
    fastest step at the transit speed and turn rate."""
    n = len(line["left"]) - 1
    fastest = max(
        _step_duration(
            {a: _key(line[a][k - 1]) for a in ARMS},
            {a: _key(line[a][k]) for a in ARMS},
            s.transit_speed_m_s,
            s.transit_turn_rad_s,
        )
        for k in range(1, n + 1)
    )
    return [k * fastest for k in range(n + 1)]
