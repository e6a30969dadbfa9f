"""The ``sim`` contact verifier: run a candidate in PyBullet on the base object and judge it by physics.

The candidate is a primitive over the contact window ``[t_s, t_e]``: it starts in contact. The
verifier leads each working arm in from a pre-contact pose ``clearance_m`` outwards (horizontally,
away from the base object's centroid) and, at the end, out the same way and then up (a hand that
held the object from the side lets go before it rises), then runs
the trial through :class:`~binomap_core.runtime.execution.runner.RolloutRunner`, in a
:class:`~binomap_core.runtime.world.World` holding the task pair's object in its initial state (with
the pair's physics), judged by the pair's success predicate. The object is a digital twin of the
demonstrated one, built from what learning estimated, never from a synthetic demo's truth: its
size from ``base_object.size`` (the category's base instance when empty) and its placement from
the primitive's provenance (``stage_settings["base_placement"]``: x, y [m], yaw [rad]) or, without
it, from the base object's centroid at yaw 0.

With ``workers`` > 1 the placements' rollouts run in a pool of spawned processes, ``workers`` at a
time, each process with its own runner. Every rollout depends only on its own trial, so the verdict
is the same as with one worker; a candidate that fails at one placement costs the others of its
batch too.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Iterator, Mapping
from multiprocessing.pool import Pool
from typing import TYPE_CHECKING

from binomap_core import plugins
from binomap_core.errors import ConfigError, InputError
from binomap_core.models import BimanualPrimitive
from binomap_core.nominal.model import TrialPlacement
from binomap_core.stages.adapt.placement import PlanarMotion, move_primitive
from binomap_core.verifiers import ContactVerifier, Verdict, VerificationContext
from binomap_planners.leads import LeadSettings, with_lead

if TYPE_CHECKING:
    from binomap_core.runtime.execution.results import TrialResult
    from binomap_core.runtime.execution.runner import RolloutRunner

PLACEMENT_OFFSETS_M: tuple[tuple[float, float], ...] = ((0.0, 0.0), (0.015, -0.01), (-0.015, 0.01))
"""Offsets (dx, dy) [m] of the base placement at which a candidate must succeed, the object and the
primitive moved together. One rollout accepts a candidate that only just works (the first
d_k that works at all, by chance of the physics); three keep the margin that other placements need."""

SIZE_ERRORS_M: tuple[float, ...] = (0.002, -0.002)
"""Errors [m] of the twin's characteristic dimension at which a candidate must succeed too, each
at the base placement, every dimension of the estimate scaled alike. Perception measures a base
instance's characteristic dimension within 2 mm (its target; 1.3 mm measured with depth noise), so
a deployed object differs from the twin by about that much. A candidate that works only at the
twin's exact size, such as a contact that just touches, is not accepted."""


def base_placement(primitive: BimanualPrimitive) -> TrialPlacement:
    """Where the base object stood in the primitive's task frame (x, y [m], yaw [rad])."""
    stored = primitive.provenance.stage_settings.get("base_placement")
    if stored is not None:
        return TrialPlacement(float(stored["x"]), float(stored["y"]), float(stored["yaw"]))
    c = primitive.base_object.centroid
    return TrialPlacement(float(c[0]), float(c[1]), 0.0)


def twin_sizes(
    candidate: BimanualPrimitive, category: str, errors_m: tuple[float, ...]
) -> list[Mapping[str, float]]:
    """The twin's size [m]: the estimate (``candidate.base_object.size``, the category's base
    instance where it names nothing), then one size per error [m] in ``errors_m``, every dimension
    scaled alike so that the characteristic dimension is off the estimate by that error.

    Raises:
        InputError: the estimate or a scaled size is not a valid instance of the category.
        UnknownPluginError: no such category.
    """
    from binomap_core.objects import get_category

    cat = get_category(category)
    estimate = dict(cat.resolve_size(dict(candidate.base_object.size)).size)
    char = float(candidate.base_object.characteristic_dimension_m)
    sizes: list[Mapping[str, float]] = [estimate]
    for error in errors_m:
        factor = 1.0 + error / char if char > 0.0 else 1.0
        sizes.append(cat.resolve_size({k: v * factor for k, v in estimate.items()}).size)
    return sizes


Rollout = tuple[str, str, Mapping[str, float], TrialPlacement, BimanualPrimitive, int]
"""One verification rollout: robot, task pair name, object size [m], placement, motion and seed."""


class SimVerifier(ContactVerifier):
    """Judges a candidate by PyBullet rollouts with the task pair's success predicate: at the base
    placement and at each of ``placement_offsets_m``, then at the base placement with the twin's
    characteristic dimension off the estimate by each of ``size_errors_m`` (all must succeed; it
    stops at the first failure, or at the end of the batch of ``workers`` rollouts that holds it).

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
        size_errors_m: tuple[float, ...] = SIZE_ERRORS_M,
    ) -> None:
        if not placement_offsets_m:
            raise ConfigError("the sim verifier needs at least one placement")
        if workers < 1:
            raise ConfigError("the sim verifier needs workers >= 1")
        if any(abs(e) >= 0.02 for e in size_errors_m):
            raise ConfigError("the sim verifier's size errors must be under 2 cm", field="size_errors_m")
        self.lead = lead or LeadSettings()
        self.placement_offsets_m = placement_offsets_m
        self.workers = workers
        self.size_errors_m = size_errors_m
        self._runners: dict[str, RolloutRunner] = {}
        self._pool: Pool | None = None

    def with_workers(self, workers: int) -> SimVerifier:
        """A new verifier with this one's lead, placements and size errors, its rollouts in ``workers`` processes
        (this one, possibly the registered plugin, is left as it is)."""
        return SimVerifier(self.lead, self.placement_offsets_m, workers, self.size_errors_m)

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
        from binomap_core.tasks.model import get_task_pair

        pair = get_task_pair(context.task_pair)
        category = candidate.base_object.category or pair.category
        if category != pair.category:
            raise InputError(
                f"the primitive's base object is a {category}, task pair '{pair.name}' needs a {pair.category}",
                field="base_object.category",
            )
        sizes = twin_sizes(candidate, category, self.size_errors_m)
        base = base_placement(candidate)
        led = with_lead(candidate, self.lead)
        jobs: list[Rollout] = [
            (
                context.robot,
                pair.name,
                sizes[0],
                TrialPlacement(base.x + dx, base.y + dy, base.yaw),
                move_primitive(led, PlanarMotion(dx, dy, 0.0)),
                context.seed + i,
            )
            for i, (dx, dy) in enumerate(self.placement_offsets_m)
        ]
        n = len(jobs)
        jobs += [
            (context.robot, pair.name, size, base, led, context.seed + n + j)
            for j, size in enumerate(sizes[1:])
        ]
        peaks = []
        for i, result in enumerate(self._results(jobs)):
            if not result.success:
                return self._failed(i, result)
            peaks.append(result.peak_force_n)
        sized = f" and {len(jobs) - n} sizes" if len(jobs) > n else ""
        return Verdict(True, f"success at {n} placements{sized} (peak force {max(peaks):.0f} N)")

    def _failed(self, index: int, result: TrialResult) -> Verdict:
        """The verdict of a candidate whose rollout ``index`` (placements first, then sizes) failed,
        naming that rollout's offset or size error."""
        n = len(self.placement_offsets_m)
        if index < n:
            dx, dy = self.placement_offsets_m[index]
            where = f" at offset ({dx * 100:+.1f}, {dy * 100:+.1f}) cm" if index else ""
            evidence = result.evidence.model_copy(update={"offset_m": (dx, dy)})
        else:
            error = self.size_errors_m[index - n]
            larger = "larger" if error > 0.0 else "smaller"
            where = f" with the twin {abs(error) * 1000:.1f} mm {larger}"
            evidence = result.evidence.model_copy(update={"size_error_m": error})
        return Verdict.failed(result.outcome, result.failure_reason + where, evidence)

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
