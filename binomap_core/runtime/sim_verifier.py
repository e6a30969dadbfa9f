"""The ``sim`` contact verifier: run a candidate in PyBullet on the base object and judge it by physics.

The candidate is a primitive over the contact window ``[t_s, t_e]``: it starts in contact. The
verifier leads each working arm in from a pre-contact pose ``clearance_m`` outwards (horizontally,
away from the base object's centroid) and, at the end, out the same way and then up (a hand that
held the object from the side lets go before it rises), then runs
the trial through :class:`~binomap_core.runtime.execution.runner.RolloutRunner`, in a
:class:`~binomap_core.runtime.world.World` holding the task pair's object in its initial state (with
the pair's physics), judged by the pair's success predicate. The object's size comes from
``base_object.size`` (the category's base instance when empty) and its placement from the
primitive's provenance (``stage_settings["base_placement"]``: x, y [m], yaw [rad]) or, without
it, from the base object's centroid at yaw 0.

With ``workers`` > 1 the placements' rollouts run in a pool of spawned processes, ``workers`` at a
time, each process with its own runner. Every rollout depends only on its own trial, so the verdict
is the same as with one worker; a candidate that fails at one placement costs the others of its
batch too.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from multiprocessing.pool import Pool
from typing import TYPE_CHECKING

import numpy as np

from binomap_core import plugins
from binomap_core.errors import ConfigError, InputError
from binomap_core.geometry.keyframes import minimum_jerk
from binomap_core.models import ARMS, BimanualPrimitive, PoseTrajectory, other_arm
from binomap_core.nominal.model import TrialPlacement
from binomap_core.stages.adapt.placement import PlanarMotion, move_primitive
from binomap_core.verifiers import ContactVerifier, Verdict, VerificationContext

if TYPE_CHECKING:
    from binomap_core.runtime.execution.results import TrialResult
    from binomap_core.runtime.execution.runner import RolloutRunner

IDLE_TRAVEL_M = 0.01
"""An arm that travels less than this over the primitive is idle and gets no lead [m]."""
PLACEMENT_OFFSETS_M: tuple[tuple[float, float], ...] = ((0.0, 0.0), (0.015, -0.01), (-0.015, 0.01))
"""Offsets (dx, dy) [m] of the base placement at which a candidate must succeed, the object and the
primitive moved together. One rollout accepts a candidate that only just works (the first
d_k that works at all, by chance of the physics); three keep the margin that other placements need."""


@dataclass(frozen=True)
class LeadSettings:
    """The lead-in and lead-out added around a candidate.

    Fields:
        clearance_m: horizontal distance of the pre-contact and release poses from contact [m].
        rise_m: rise of the release pose [m].
        lead_in_s, lead_out_s: durations [s]; the lead-out spends half its time going out, half rising.
        samples: samples per lead segment (the lead-out has two) [-].
    """

    clearance_m: float = 0.03
    rise_m: float = 0.03
    lead_in_s: float = 0.8
    lead_out_s: float = 0.6
    samples: int = 8

    def __post_init__(self) -> None:
        if min(self.clearance_m, self.rise_m) < 0.0 or min(self.lead_in_s, self.lead_out_s) <= 0.0:
            raise ConfigError("clearances must be non-negative and lead durations positive")
        if self.samples < 1:
            raise ConfigError("samples must be >= 1")


def _outwards(point: np.ndarray, centre: np.ndarray) -> np.ndarray:
    d = np.asarray(point - centre, dtype=np.float64)
    d[2] = 0.0
    n = float(np.linalg.norm(d))
    return d / n if n > 1e-9 else np.zeros(3)


def _leaving(point: np.ndarray, centre: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Unit horizontal direction in which a hand at ``point`` (3,) [m] lets go: away from the object's
    ``centre`` (3,) [m], unless that heads towards the other hand at ``other`` (3,) [m] (a pivot's
    primary ends past the centre, over the support's side), when it rises straight away (zero)."""
    out = _outwards(point, centre)
    return np.zeros(3) if float(out @ (other - point)) > 0.0 else out


def with_lead(primitive: BimanualPrimitive, settings: LeadSettings | None = None) -> BimanualPrimitive:
    """``primitive`` with a lead-in from pre-contact and a lead-out to release, on one timeline.

    Idle arms hold their first / last pose during the leads.
    """
    s = settings or LeadSettings()
    centre = primitive.base_object.centroid
    times = primitive.times - primitive.times[0]
    u = np.linspace(0.0, 1.0, s.samples + 1)[:-1]
    w_in = 1.0 - minimum_jerk(u)  # weight of the clearance offset, 1 -> 0
    v = np.linspace(0.0, 2.0, 2 * s.samples + 1)[1:]  # the lead-out: out (0..1), then up (1..2)
    w_out, w_up = minimum_jerk(np.clip(v, 0.0, 1.0)), minimum_jerk(np.clip(v - 1.0, 0.0, 1.0))
    t_in = u * s.lead_in_s
    t_out = s.lead_in_s + times[-1] + 0.5 * v * s.lead_out_s
    new_times = np.concatenate([t_in, s.lead_in_s + times, t_out])
    arms: dict[str, PoseTrajectory] = {}
    for arm in ARMS:
        traj = primitive.arm(arm)
        travel = float(np.linalg.norm(np.diff(traj.positions, axis=0), axis=1).sum())
        first, last = traj.positions[0], traj.positions[-1]
        idle = travel < IDLE_TRAVEL_M
        lead = np.zeros(3) if idle else s.clearance_m * _outwards(first, centre)
        leave = (
            np.zeros(3)
            if idle
            else s.clearance_m * _leaving(last, centre, primitive.arm(other_arm(arm)).positions[-1])
        )
        rise = np.zeros(3) if idle else np.array([0.0, 0.0, s.rise_m])
        positions = np.concatenate(
            [
                first + np.outer(w_in, lead),
                traj.positions,
                last + np.outer(w_out, leave) + np.outer(w_up, rise),
            ]
        )
        quats = np.concatenate(
            [
                np.tile(traj.quaternions[0], (len(t_in), 1)),
                traj.quaternions,
                np.tile(traj.quaternions[-1], (len(t_out), 1)),
            ]
        )
        arms[arm] = PoseTrajectory(times=new_times, positions=positions, quaternions=quats)
    return primitive.model_copy(update=arms)


def base_placement(primitive: BimanualPrimitive) -> TrialPlacement:
    """Where the base object stood in the primitive's task frame (x, y [m], yaw [rad])."""
    stored = primitive.provenance.stage_settings.get("base_placement")
    if stored is not None:
        return TrialPlacement(float(stored["x"]), float(stored["y"]), float(stored["yaw"]))
    c = primitive.base_object.centroid
    return TrialPlacement(float(c[0]), float(c[1]), 0.0)


Rollout = tuple[str, str, Mapping[str, float], TrialPlacement, BimanualPrimitive, int]
"""One verification rollout: robot, task pair name, object size [m], placement, motion and seed."""


class SimVerifier(ContactVerifier):
    """Judges a candidate by PyBullet rollouts with the task pair's success predicate: at the base
    placement and at each of ``placement_offsets_m`` (all must succeed; it stops at the first failure,
    or at the end of the batch of ``workers`` rollouts that holds it).

    Runners (robot, backends, IK) are built once per robot and reused, and the worker pool once;
    call :meth:`close` to free them.

    Raises:
        ConfigError: no placement, or ``workers`` < 1.
    """

    name = "sim"

    def __init__(
        self,
        lead: LeadSettings | None = None,
        placement_offsets_m: tuple[tuple[float, float], ...] = PLACEMENT_OFFSETS_M,
        workers: int = 1,
    ) -> None:
        if not placement_offsets_m:
            raise ConfigError("the sim verifier needs at least one placement")
        if workers < 1:
            raise ConfigError("the sim verifier needs workers >= 1")
        self.lead = lead or LeadSettings()
        self.placement_offsets_m = placement_offsets_m
        self.workers = workers
        self._runners: dict[str, RolloutRunner] = {}
        self._pool: Pool | None = None

    def with_workers(self, workers: int) -> SimVerifier:
        """A new verifier with this one's lead and placements, its rollouts in ``workers`` processes
        (this one, possibly the registered plugin, is left as it is)."""
        return SimVerifier(self.lead, self.placement_offsets_m, workers)

    def _runner(self, robot: str) -> RolloutRunner:
        from binomap_core.runtime.execution.runner import RolloutRunner

        if robot not in self._runners:
            self._runners[robot] = RolloutRunner(plugins.get("robot", robot))
        return self._runners[robot]

    def rollout(self, job: Rollout) -> TrialResult:
        """Run one verification rollout in this process."""
        from binomap_core.runtime.execution.runner import TrialSpec
        from binomap_core.tasks.model import get_task_pair

        robot, pair, size, placement, motion, seed = job
        return self._runner(robot).run(TrialSpec(get_task_pair(pair), size, placement, motion, seed))

    def _results(self, jobs: list[Rollout]) -> Iterator[TrialResult]:
        """The rollouts' results in order: one at a time in this process, or ``workers`` at a time
        in the pool (a batch is run whole before its results are given)."""
        if self.workers == 1:
            yield from map(self.rollout, jobs)
            return
        if self._pool is None:
            self._pool = multiprocessing.get_context("spawn").Pool(self.workers)
        for start in range(0, len(jobs), self.workers):
            yield from self._pool.map(_worker_rollout, jobs[start : start + self.workers])

    def verify(self, candidate: BimanualPrimitive, context: VerificationContext) -> Verdict:
        """Run ``with_lead(candidate)`` on ``context.robot`` with ``context.task_pair``'s predicate.

        Raises:
            InputError: the primitive's base object names no category.
            UnknownPluginError: no such task pair, robot or object category.
        """
        from binomap_core.objects import get_category
        from binomap_core.tasks.model import get_task_pair

        pair = get_task_pair(context.task_pair)
        category = candidate.base_object.category or pair.category
        if category != pair.category:
            raise InputError(
                f"the primitive's base object is a {category}, task pair '{pair.name}' needs a {pair.category}",
                field="base_object.category",
            )
        size = get_category(category).resolve_size(dict(candidate.base_object.size)).size
        base = base_placement(candidate)
        led = with_lead(candidate, self.lead)
        jobs: list[Rollout] = [
            (
                context.robot,
                pair.name,
                size,
                TrialPlacement(base.x + dx, base.y + dy, base.yaw),
                move_primitive(led, PlanarMotion(dx, dy, 0.0)),
                context.seed + i,
            )
            for i, (dx, dy) in enumerate(self.placement_offsets_m)
        ]
        peaks = []
        for i, result in enumerate(self._results(jobs)):
            if not result.success:
                dx, dy = self.placement_offsets_m[i]
                where = f" at offset ({dx * 100:+.1f}, {dy * 100:+.1f}) cm" if i else ""
                evidence = result.evidence.model_copy(update={"offset_m": (dx, dy)})
                return Verdict.failed(result.outcome, result.failure_reason + where, evidence)
            peaks.append(result.peak_force_n)
        return Verdict(True, f"success at {len(peaks)} placements (peak force {max(peaks):.0f} N)")

    def close(self) -> None:
        """Stop the worker pool and disconnect the physics backends of every runner."""
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None
        for runner in self._runners.values():
            runner.close()
        self._runners.clear()


_WORKER_VERIFIER = SimVerifier()
"""A worker process's own verifier, whose runners its rollouts reuse."""


def _worker_rollout(job: Rollout) -> TrialResult:
    return _WORKER_VERIFIER.rollout(job)
