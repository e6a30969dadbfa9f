"""The motions of the grasping steps, planned on a World's robot without stepping its physics.

A grasp comes from a grasp generator (a plugin kind): its ranked candidates are tried best first,
and the first whose approach can be planned (IK, timing, the collision checks and the backend's
safety layer) is chosen. Its motion is a joint-space transit to a pose above the pre-grasp pose
(:data:`PRE_GRASP_M` back along the approach axis, raised to that much above the object's top, so
that the transit passes over the object and its neighbours), a straight line down to the
pre-grasp pose, then a straight line in to the grasp. A lift,
a place's carry and descent, a release's retreat and a pour's tilt are straight TCP lines (or
turns) from where the holding arms are; an arm that holds nothing keeps still.

Who holds what is a :class:`Hold`: the arms, and each TCP's pose in the object's link frame at the
grasp, so that a held object's pose follows its TCP.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from binomap_core.errors import UnreachablePose, UnsafeTrajectory
from binomap_core.grasping import (
    GraspCandidate,
    GraspPair,
    GraspRequest,
    GraspSettings,
    GripperGeometry,
    get_generator,
)
from binomap_core.models import ARMS, Arm, JointTrajectory
from binomap_core.models.outcome import Evidence, Outcome
from binomap_core.runtime.compose.motions import JointState, MotionPlan
from binomap_core.runtime.compose.steps.handling import Grasp
from binomap_core.runtime.compose.task import Step
from binomap_core.runtime.execution.refusals import refusal_verdict
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.world import World
from binomap_core.verifiers import Verdict
from binomap_planners.collision import check_collisions
from binomap_planners.timing import TimingError, time_joint_path

PRE_GRASP_M = 0.08
"""How far back along the approach axis the pre-grasp pose is [m]."""
LINE_SPEED_M_S = 0.08
"""TCP speed of the straight lines: approach, lift, carry, descent, retreat [m/s]."""
TURN_SPEED_RAD_S = 0.6
"""TCP turn rate of a pour's tilt [rad/s]."""
LINE_STEP_M = 0.01
"""Distance between the waypoints of a straight line [m]."""
TURN_STEP_RAD = 0.05
"""Angle between the waypoints of a turn [rad]."""
TRANSIT_SPEED_SHARE = 0.5
"""Share of the joints' velocity limits a transit's waypoint times assume [-]."""
BODY_SHARE = 0.5
"""A side grasp holds a container round its body: candidates spanning less than this share of the
jaws' widest opening (a pinch of its wall, which a turn of the wrist would twist out) come after
the others [-]."""
MAX_TRIED = 40
"""Most grasp candidates (or pairs) planned before a grasp is refused [-]."""


@dataclass(frozen=True, eq=False)
class Hold:
    """Who holds an object and how.

    Fields:
        object: the held object's name.
        arms: the arms holding it.
        grip: arm -> 4x4 pose of that arm's TCP in the object's link frame at the grasp [m].
    """

    object: str
    arms: tuple[Arm, ...]
    grip: Mapping[Arm, np.ndarray] = field(hash=False)

    def object_pose(self, tcp: Mapping[Arm, np.ndarray]) -> np.ndarray:
        """The object's 4x4 task-frame pose [m] when the first holding arm's TCP is at ``tcp[arm]``."""
        arm = self.arms[0]
        pose: np.ndarray = tcp[arm] @ np.linalg.inv(self.grip[arm])
        return pose


@dataclass(frozen=True)
class Leg:
    """One part of a handling motion: where the moving arms' TCPs go (task frame [m]) and how:
    ``transit`` (a joint-space move to the pose), ``line`` (a straight TCP line, turning the
    orientation by SLERP), ``turn`` (the named arms' last joint turned by ``turn_rad`` [rad], the
    wrist's roll about the approach axis, no IK), ``hold`` (keep still at the targets for
    ``duration_s`` [s]) or ``retrace`` (back through the joint waypoints of the motion so far, in
    reverse and at the same pace, to where leg ``back_to`` started; ``targets`` are that pose)."""

    targets: Mapping[Arm, np.ndarray]
    kind: Literal["transit", "line", "turn", "hold", "retrace"] = "line"
    duration_s: float = 0.0
    back_to: int = 0
    turn_rad: float = 0.0


Lookahead = Callable[[JointState, Hold], str]
"""Checks a grasp by what follows it: given the arms' joints at the grasp [rad] and the hold it
makes, why the held object's next motions cannot be planned from there ("" when they can)."""


@dataclass(frozen=True)
class GraspChoice:
    """The grasp a ``grasp`` step chose: the arms' candidates, how many the generator gave and how
    many were planned before one was feasible."""

    candidates: Mapping[Arm, GraspCandidate]
    offered: int
    tried: int

    def evidence(self) -> Evidence:
        """The record's evidence: the chosen grasps in words, the best score in ``value``."""
        parts = []
        for arm, c in self.candidates.items():
            p = c.tcp_pose[:3, 3]
            parts.append(
                f"{arm} at ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, width {1000 * c.width_m:.1f} mm, score {c.score:.2f}"
            )
        message = "; ".join(parts) + f" (candidate {self.tried} of {self.offered})"
        return Evidence(value=min(c.score for c in self.candidates.values()), message=message)


def translated(T: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """``T`` moved by ``offset`` (3,) in the frame it is expressed in [m]."""
    out = np.array(T, dtype=np.float64)
    out[:3, 3] += offset
    return out


def along_approach(T: np.ndarray, distance_m: float) -> np.ndarray:
    """TCP pose ``T`` moved ``distance_m`` along its own approach (z) axis [m] (negative: back)."""
    return translated(T, distance_m * T[:3, 2])


def _raised_to(T: np.ndarray, z: float) -> np.ndarray:
    """TCP pose ``T`` raised straight up to height ``z`` [m] if it is lower."""
    return translated(T, np.array([0.0, 0.0, max(z - T[2, 3], 0.0)]))


def _line(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """Poses (K,4,4) from ``a`` to ``b`` (``a`` excluded) and the line's duration [s]."""
    distance = float(np.linalg.norm(b[:3, 3] - a[:3, 3]))
    turn = float(Rotation.from_matrix(a[:3, :3].T @ b[:3, :3]).magnitude())
    k = max(1, int(np.ceil(max(distance / LINE_STEP_M, turn / TURN_STEP_RAD))))
    s = np.arange(1, k + 1) / k
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([a[:3, :3], b[:3, :3]])))
    out = np.tile(np.eye(4), (k, 1, 1))
    out[:, :3, :3] = slerp(s).as_matrix()
    out[:, :3, 3] = a[:3, 3] + s[:, None] * (b[:3, 3] - a[:3, 3])
    return out, max(distance / LINE_SPEED_M_S, turn / TURN_SPEED_RAD_S, 0.05)


def _facing(candidate: GraspCandidate, facing_xy: np.ndarray | None) -> float:
    """How far ``candidate``'s approach is from perpendicular to the way from it to ``facing_xy``
    [-]: |cos| of their angle in the horizontal plane (0 without a point to face)."""
    if facing_xy is None:
        return 0.0
    towards = np.asarray(facing_xy) - candidate.tcp_pose[:2, 3]
    approach = candidate.tcp_pose[:2, 2]
    size = float(np.linalg.norm(towards) * np.linalg.norm(approach))
    return 0.0 if size < 1e-9 else abs(float(towards @ approach)) / size


class HandlingPlanner:
    """Plans the grasping steps' motions with ``runner``'s IK and checks on ``world``'s robot."""

    def __init__(self, world: World, runner: RolloutRunner) -> None:
        self.world = world
        self.runner = runner
        self.adapter = world.adapter
        self._T_world_task = self.adapter.task_to_world()
        self._T_task_world = np.linalg.inv(self._T_world_task)

    def gripper(self, arm: Arm) -> GripperGeometry:
        """``arm``'s jaw geometry, as grasp generators check it."""
        return GripperGeometry.of_arm(self.adapter.embodiment.arms[arm])

    def tcp(self, arm: Arm, q: np.ndarray) -> np.ndarray:
        """4x4 task-frame TCP pose of ``arm`` at joints ``q`` [m]."""
        pose: np.ndarray = self._T_task_world @ self.runner.ik.arms[arm].fk(np.asarray(q))
        return pose

    def tcps(self, q: JointState) -> dict[Arm, np.ndarray]:
        """Both arms' task-frame TCP poses at ``q`` [m]."""
        return {a: self.tcp(a, q[a]) for a in ARMS}

    def path(self, start: JointState, legs: Sequence[Leg]) -> JointTrajectory:
        """The timed, checked joint trajectory of ``legs`` from ``start`` [rad]; arms a leg does not
        name keep their joints.

        Raises:
            UnreachablePose, TimingError, UnsafeTrajectory: the motion cannot be planned.
        """
        arms = self.adapter.embodiment.arms
        q = {a: [np.asarray(start[a], dtype=np.float64)] for a in ARMS}
        times = [0.0]
        tcp = self.tcps(start)
        starts: list[int] = []
        for leg in legs:
            starts.append(len(times))
            if leg.kind == "retrace":
                first = starts[leg.back_to] - 1
                for a in ARMS:
                    q[a].extend(q[a][first:-1][::-1])
                gaps = np.diff(times[first:])[::-1]
                times.extend(times[-1] + np.cumsum(gaps))
            elif leg.kind == "transit":
                for a in ARMS:
                    goal = leg.targets.get(a)
                    q_next = q[a][-1] if goal is None else self._solve(a, goal[None], q[a][-1])[-1]
                    q[a].append(q_next)
                step = max(
                    float(np.max(np.abs(q[a][-1] - q[a][-2]) / (TRANSIT_SPEED_SHARE * arms[a].max_velocity)))
                    for a in ARMS
                )
                times.append(times[-1] + max(step, 0.1))
            elif leg.kind == "turn":
                k = max(1, int(np.ceil(abs(leg.turn_rad) / TURN_STEP_RAD)))
                for a in ARMS:
                    last = q[a][-1]
                    for i in range(1, k + 1):
                        qi = np.array(last)
                        if a in leg.targets:
                            qi[-1] += leg.turn_rad * i / k
                        q[a].append(qi)
                duration = abs(leg.turn_rad) / POUR_TURN_SPEED_RAD_S
                times.extend(times[-1] + duration * np.arange(1, k + 1) / k)
            elif leg.kind == "hold":
                for a in ARMS:
                    q[a].append(q[a][-1])
                times.append(times[-1] + max(leg.duration_s, 0.05))
            else:
                lines = {a: _line(tcp[a], T) for a, T in leg.targets.items()}
                k = max(len(p) for p, _ in lines.values())
                duration = max(d for _, d in lines.values())
                for a in ARMS:
                    if a in lines:
                        poses, _ = lines[a]
                        poses = np.concatenate([np.repeat(poses[:1], k - len(poses), axis=0), poses])
                        q[a].extend(self._solve(a, poses, q[a][-1]))
                    else:
                        q[a].extend([q[a][-1]] * k)
                times.extend(times[-1] + duration * np.arange(1, k + 1) / k)
            tcp.update(leg.targets)
        timed = time_joint_path(self.adapter, {a: np.stack(q[a]) for a in ARMS}, np.asarray(times))
        check_collisions(self.adapter, timed.trajectory, self.runner.settings.collision)
        self.world.backend.check(timed.trajectory)
        return timed.trajectory

    def _solve(self, arm: Arm, poses: np.ndarray, seed: np.ndarray) -> list[np.ndarray]:
        result = self.runner.ik.arms[arm].solve_path(self._T_world_task @ poses, seed)
        return list(result.q)

    def planned(self, step: Step, action: str, start: JointState, legs: Sequence[Leg]) -> MotionPlan:
        """The motion of ``legs`` from ``start`` as a :class:`MotionPlan` (refused, with the typed
        reason, when it cannot be planned)."""
        try:
            return MotionPlan.planned(step, action, self.path(start, legs))
        except (UnreachablePose, UnsafeTrajectory, TimingError) as exc:
            return MotionPlan.refused(step, action, refusal_verdict(exc))

    def wrist_room(self, arm: Arm, q: JointState) -> tuple[float, float]:
        """How far ``arm``'s last joint may turn up and down from ``q`` within its limits [rad]."""
        spec = self.adapter.embodiment.arms[arm]
        last = float(np.asarray(q[arm])[-1])
        return float(spec.upper[-1]) - last, last - float(spec.lower[-1])

    def no_room(self, angle_rad: float, arm: Arm) -> Verdict:
        """The verdict of a pour whose wrist cannot turn ``angle_rad`` [rad] either way."""
        why = f"the {arm} wrist cannot turn {np.degrees(angle_rad):.0f} deg either way within its limits"
        return Verdict.failed(Outcome.UNREACHABLE, why, Evidence(arms=(arm,), message=why))

    # ------------------------------------------------------------------ grasp
    def grasp(
        self,
        step: Step,
        grasp: Grasp,
        name: str,
        cloud: np.ndarray,
        obstacles: np.ndarray,
        object_pose: np.ndarray,
        start: JointState,
        facing_xy: np.ndarray | None = None,
        accept: Lookahead | None = None,
    ) -> tuple[MotionPlan, Hold | None, GraspChoice | None]:
        """Plan ``grasp`` of object ``name`` seen as ``cloud`` (N,3) among ``obstacles`` (M,3) (task
        frame [m]), at 4x4 ``object_pose``, from ``start`` [rad]: the generator's candidates best
        first, the first feasible chosen. With ``facing_xy`` (2,) [m], the candidates whose approach
        is most nearly perpendicular to the way from the object to that point come first: a
        container held so pours towards it by a turn of the wrist (:func:`pour_direction`).
        With ``accept``, a feasible candidate is taken only if ``accept`` finds nothing wrong with
        what follows it (the held object's next motions, planned from the grasp's end).
        Returns the motion (refused with :attr:`Outcome.NO_GRASP` when no candidate can be
        planned), the hold it makes and the choice."""
        action = f"grasp {name}"
        generator = get_generator(grasp.generator)
        settings = GraspSettings(approach=grasp.approach)
        arms = grasp.arms or ("right", "left")
        options: list[dict[Arm, GraspCandidate]] = []
        if grasp.bimanual:
            request = GraspRequest(
                cloud=cloud, gripper=self.gripper("left"), obstacles=obstacles, settings=settings
            )
            pairs: list[GraspPair] = generator.generate_pairs(request)
            options = [{"left": p.left, "right": p.right} for p in pairs]
        else:
            ranked: list[tuple[float, int, dict[Arm, GraspCandidate]]] = []
            for order, arm in enumerate(arms):
                request = GraspRequest(
                    cloud=cloud, gripper=self.gripper(arm), obstacles=obstacles, settings=settings
                )
                for c in generator.generate(request):
                    # The arm on the candidate's side of the robot's middle plane first.
                    side = 0 if (c.tcp_pose[1, 3] >= 0.0) == (arm == "left") else 1
                    pinch = (
                        1.0
                        if grasp.approach == "side" and c.width_m < BODY_SHARE * request.gripper.max_opening_m
                        else 0.0
                    )
                    ranked.append((side + pinch + _facing(c, facing_xy) - c.score, order, {arm: c}))
            ranked.sort(key=lambda r: (r[0], r[1]))
            options = [r[2] for r in ranked]
        last = Verdict.failed(
            Outcome.NO_GRASP,
            f"the grasp generator '{grasp.generator}' found no grasp of {name}",
            Evidence(message=f"{len(options)} candidates"),
        )
        top = float(np.max(cloud[:, 2]))
        for tried, option in enumerate(options[:MAX_TRIED], start=1):
            pre = {a: along_approach(c.tcp_pose, -PRE_GRASP_M) for a, c in option.items()}
            above = {a: _raised_to(T, top + PRE_GRASP_M) for a, T in pre.items()}
            legs = [Leg(above, "transit"), Leg(pre), Leg({a: c.tcp_pose for a, c in option.items()})]
            motion = self.planned(step, action, start, legs)
            if motion.feasible:
                grip = {a: np.linalg.inv(object_pose) @ c.tcp_pose for a, c in option.items()}
                hold = Hold(name, tuple(a for a in ARMS if a in option), grip)
                after = "" if accept is None else accept(motion.end(start), hold)
                if not after:
                    choice = GraspChoice(option, len(options), tried)
                    verdict = Verdict(True, "feasible", evidence=choice.evidence())
                    chosen = MotionPlan(
                        motion.step,
                        motion.location,
                        action,
                        motion.arms,
                        motion.duration_s,
                        verdict,
                        motion.trajectory,
                    )
                    return chosen, hold, choice
                why = f"from it, {after}"
            else:
                why = motion.verdict.reason
            last = Verdict.failed(
                Outcome.NO_GRASP,
                f"none of the {min(len(options), MAX_TRIED)} best of {len(options)} grasps of {name} can be "
                f"planned (the last: {why})",
                motion.verdict.evidence,
            )
        return MotionPlan.refused(step, action, last), None, None


# ---------------------------------------------------------------------- the held object's motions
TOP_BAND_M = 0.01
"""Depth below a cloud's top of the points that give its centre [m]."""

RIM_SECTORS = 36
"""Azimuth sectors (10 deg each) in which :meth:`Footprint.of_cloud` finds a tilted rim."""


@dataclass(frozen=True)
class Footprint:
    """Where an object is, as placing and pouring need it (task frame [m]): the centre of its
    bounding box in x, y, its top and its bottom, and its half width (the largest half side of
    the box in x and y)."""

    centre_xy: np.ndarray
    top_z: float
    bottom_z: float
    half_width: float

    @classmethod
    def of_bounds(cls, lower: np.ndarray, upper: np.ndarray) -> Footprint:
        """The footprint of an axis-aligned box ``lower``..``upper`` (3,) [m]."""
        lo, hi = np.asarray(lower, dtype=np.float64), np.asarray(upper, dtype=np.float64)
        return cls(0.5 * (lo[:2] + hi[:2]), float(hi[2]), float(lo[2]), float(0.5 * np.max(hi[:2] - lo[:2])))

    @classmethod
    def of_cloud(cls, cloud: np.ndarray) -> Footprint:
        """The footprint of a perceived cloud (N,3) [m]. Its centre is that of its rim: the points
        within :data:`TOP_BAND_M` of its top, the rim of an open container, which the cameras see
        all round, where the whole cloud's box leans towards the cameras and takes in a handle.

        A tilted rim (a bowl nested askew in another) drops out of that band on its low side, and the
        band's centre slides towards the high side: 3-4 cm for a 16 cm bowl tilted 10 deg, enough
        for a bowl set down there to land on the high rim. So the rim is also taken as the highest
        point in each of :data:`RIM_SECTORS` azimuth sectors about the band's centre; where those
        points span more than the band in height, the centre is theirs. A level rim keeps the band's
        centre to the bit.
        """
        lower, upper = np.min(cloud, axis=0), np.max(cloud, axis=0)
        top = cloud[cloud[:, 2] >= upper[2] - TOP_BAND_M]
        box = cls.of_bounds(lower, upper)
        centre = 0.5 * (np.min(top[:, :2], axis=0) + np.max(top[:, :2], axis=0))
        rim = _sector_tops(cloud, centre)
        if float(np.ptp(rim[:, 2])) > TOP_BAND_M:
            centre = 0.5 * (np.min(rim[:, :2], axis=0) + np.max(rim[:, :2], axis=0))
        return cls(centre, box.top_z, box.bottom_z, box.half_width)


def _sector_tops(cloud: np.ndarray, centre_xy: np.ndarray) -> np.ndarray:
    """The highest point of ``cloud`` (N,3) in each occupied azimuth sector about ``centre_xy``
    (:data:`RIM_SECTORS` of them), (K,3) [m]."""
    d = cloud[:, :2] - centre_xy
    sector = np.floor((np.arctan2(d[:, 1], d[:, 0]) + np.pi) * (RIM_SECTORS / (2.0 * np.pi))).astype(int)
    sector = np.minimum(sector, RIM_SECTORS - 1)
    order = np.lexsort((cloud[:, 2], sector))  # by sector, then height
    last = np.r_[sector[order][1:] != sector[order][:-1], True]  # the highest of each sector
    return cloud[order[last]]


def _moved(tcp: Mapping[Arm, np.ndarray], hold: Hold, offset: np.ndarray) -> dict[Arm, np.ndarray]:
    return {a: translated(tcp[a], offset) for a in hold.arms}


def lift_legs(tcp: Mapping[Arm, np.ndarray], hold: Hold, height_m: float, hold_s: float) -> list[Leg]:
    """The holding arms' TCPs straight up by ``height_m`` [m], then still for ``hold_s`` [s]."""
    up = _moved(tcp, hold, np.array([0.0, 0.0, height_m]))
    return [Leg(up), Leg(up, "hold", hold_s)] if hold_s > 0.0 else [Leg(up)]


def release_legs(tcp: Mapping[Arm, np.ndarray], hold: Hold, retreat_m: float) -> list[Leg]:
    """The holding arms' TCPs back along their approach axes by ``retreat_m`` [m]."""
    return [Leg({a: along_approach(tcp[a], -retreat_m) for a in hold.arms})]


def place_legs(
    tcp: Mapping[Arm, np.ndarray],
    hold: Hold,
    held: Footprint,
    target_xy: np.ndarray,
    carry_z: float,
    floor_z: float,
) -> list[Leg]:
    """Carry the held object (now at ``held``) up until its bottom is at ``carry_z``, across until
    its centre is over ``target_xy``, then down until its bottom is at ``floor_z`` (task frame
    [m]); the descent is the lowest it may go, and its execution stops at the first contact."""
    up = np.array([0.0, 0.0, max(carry_z - held.bottom_z, 0.0)])
    across = np.array([*(np.asarray(target_xy) - held.centre_xy), 0.0])
    down = np.array([0.0, 0.0, floor_z - max(carry_z, held.bottom_z)])
    raised = _moved(tcp, hold, up)
    over = {a: translated(raised[a], across) for a in hold.arms}
    return [Leg(raised), Leg(over), Leg({a: translated(over[a], down) for a in hold.arms})]


POUR_TURN_SPEED_RAD_S = 0.3
"""Wrist turn rate of a pour [rad/s]: slower than other turns, so that the stream starts gently."""
