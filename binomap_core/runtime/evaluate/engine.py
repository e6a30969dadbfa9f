"""``binomap evaluate``: learn the primitives a suite needs, plan its trials, run those not yet in the
run directory on an executor, and tabulate every finished trial.

A rerun with the same arguments resumes: learned primitives and finished trials are kept, the
rest run, and the tables are rebuilt from all records (so a resumed run's tables equal an
uninterrupted run's, byte for byte).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from binomap_core.errors import BinomapError, InputError
from binomap_core.io import load_model, read_json, save_model, write_json
from binomap_core.models import BimanualPrimitive
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.benchmark.record import primitive_sha256
from binomap_core.runtime.evaluate.executors import Executor, LocalExecutor, make_executor
from binomap_core.runtime.evaluate.plan import (
    EVAL_HALF_XY_M,
    EvalTrial,
    Protocol,
    Sampler,
    evaluation_grid,
    evaluation_region,
    plan_row,
)
from binomap_core.runtime.evaluate.store import RunStore
from binomap_core.runtime.evaluate.suites import FULL, Row, Suite, Variant, get_suite
from binomap_core.runtime.evaluate.tables import RowResult, tally, write_tables
from binomap_core.runtime.evaluate.trial import (
    TrialOutcome,
    TrialTask,
    not_learned,
    run_trial_task,
    trial_key,
)
from binomap_core.stages.contact import Schedule
from binomap_core.tasks.model import get_task_pair

LEARN_ROBOT = "dual_panda"
"""Every primitive is learned (its contact adjustment verified) on this robot; the other robot's
rows run it unchanged."""

Progress = Callable[[Iterable[TrialOutcome], int], Iterable[TrialOutcome]]
Echo = Callable[[str], None]


def _stderr(text: str) -> None:
    sys.stderr.write(text + "\n")


@dataclass(frozen=True)
class EvalSettings:
    """What decides an evaluation's results: the ``suite``, the ``trials`` per row and size
    (``None``: each row's own count), the base ``seed`` (demonstration, sizes and placements derive
    from it), the placement ``protocol``, whether the ``baselines`` run, stage 3's ``perception``
    and the contact adjustment's ``schedule`` in learning (``monotone``, Eq. 4, or ``bracket``)."""

    suite: str
    trials: int | None = None
    seed: int = 0
    protocol: Protocol = Protocol.WORKSPACE
    baselines: bool = True
    perception: str = "sim"
    only: tuple[str, ...] = ()
    schedule: Schedule = "monotone"

    def arguments(self) -> dict[str, Any]:
        """The run directory's record of these settings (a rerun must match them); the schedule
        only when it is not Eq. 4's, so that the runs made before it was a setting resume."""
        schedule = {} if self.schedule == "monotone" else {"schedule": self.schedule}
        return {
            "suite": self.suite,
            "trials": self.trials,
            "seed": self.seed,
            "protocol": self.protocol.value,
            "baselines": self.baselines,
            "perception": self.perception,
            "only": list(self.only),
            **schedule,
        }


@dataclass(frozen=True)
class ExecutionSettings:
    """How the trials run (never what they give): the ``executor``, its ``workers`` and the Ray
    ``address``, and ``force`` to start a run directory over."""

    executor: str = "local"
    workers: int = 1
    address: str | None = None
    force: bool = False


@dataclass(frozen=True)
class LearnedPrimitive:
    """A primitive of the run: its file, the primitive, its content SHA-256 and whether Eq. 4
    verified it."""

    path: Path
    primitive: BimanualPrimitive
    sha256: str
    verified: bool


@dataclass
class EvalSummary:
    """A finished evaluation: the suite, every row's tally, the files written, the trials run now
    and found done, whether a torn line was dropped, and the wall time [s]."""

    suite: Suite
    results: dict[str, RowResult]
    files: list[Path]
    ran: int
    resumed: int
    dropped_torn_line: bool
    wall_s: float
    primitives: dict[str, LearnedPrimitive] = field(default_factory=dict)

    def text(self) -> str:
        """One line per row and a total."""
        lines = [
            f"{self.suite.name}: {self.ran} trial(s) run, {self.resumed} found done, {self.wall_s:.0f} s"
        ]
        for r in self.results.values():
            fails = ", ".join(f"{o} x{n}" for o, n in r.failures) or "none"
            lines.append(f"  {r.row.key:60s} {r.cell}  failures: {fails}")
        lines += [f"tables: {', '.join(str(p) for p in self.files)}"]
        return "\n".join(lines)


@dataclass(frozen=True)
class LearnTask:
    """One primitive to learn: the task pair, the learning variant, the base seed, the number of
    processes its verifier runs rollouts in and the contact adjustment's schedule."""

    pair: str
    variant: Variant
    seed: int
    workers: int
    schedule: Schedule = "monotone"


@dataclass(frozen=True)
class LearnResult:
    """A learning task's result: the primitive, or the error that refused the demonstration, and
    the wall time [s]."""

    task: LearnTask
    primitive: BimanualPrimitive | None
    error: str
    seconds: float


def learn_task(task: LearnTask) -> LearnResult:
    """Learn ``task``'s primitive on :data:`LEARN_ROBOT` from the synthetic demonstration of its seed
    (top level, so that executors can run it). A demonstration that stage 1 or 2 refuses (an
    ablation can leave no usable frame) is a result, not an exception: its rows fail as not learned."""
    from binomap_core.runtime.benchmark.learning import learn_for_bench

    pair = get_task_pair(task.pair)
    tic = time.perf_counter()
    try:
        primitive = learn_for_bench(
            pair.skill,
            pair.category,
            LEARN_ROBOT,
            task.seed,
            task.variant.ablate,
            task.workers,
            dict(task.variant.hyperparameters),
            schedule=task.schedule,
        )
    except BinomapError as exc:  # the error's own words: the demonstration's temporary path varies
        error = exc.message if isinstance(exc, InputError) else str(exc)
        return LearnResult(task, None, error, time.perf_counter() - tic)
    return LearnResult(task, primitive, "", time.perf_counter() - tic)


class PrimitiveCache:
    """The run's learned primitives, ``folder/<variant>/<pair>.json``: learned once from the
    synthetic demonstration of the base seed on :data:`LEARN_ROBOT`, written atomically, reused by
    every later row and rerun. A demonstration that learning refused leaves
    ``folder/<variant>/<pair>.not-learned.json`` with the error instead, so a rerun does not learn it
    again."""

    def __init__(
        self, folder: Path, seed: int, workers: int, echo: Echo = _stderr, schedule: Schedule = "monotone"
    ) -> None:
        self.folder = folder
        self.seed = seed
        self.workers = workers
        self.schedule = schedule
        self.echo = echo
        self._loaded: dict[str, LearnedPrimitive] = {}
        self._refused: dict[str, str] = {}

    def _path(self, variant: Variant, pair_name: str) -> Path:
        return self.folder / variant.name / f"{pair_name}.json"

    def _refusal_path(self, variant: Variant, pair_name: str) -> Path:
        return self.folder / variant.name / f"{pair_name}.not-learned.json"

    def _done(self, variant: Variant, pair_name: str) -> bool:
        return self._path(variant, pair_name).is_file() or self._refusal_path(variant, pair_name).is_file()

    def _keep(self, result: LearnResult) -> None:
        task = result.task
        if result.primitive is None:
            write_json(self._refusal_path(task.variant, task.pair), {"error": result.error}, force=True)
            self.echo(
                f"  {task.variant.name}/{task.pair} NOT learned ({result.seconds:.0f} s): {result.error}"
            )
            return
        path = self._path(task.variant, task.pair)
        save_model(result.primitive, path, force=True)
        self.echo(f"  {task.variant.name}/{task.pair} learned in {result.seconds:.0f} s -> {path}")

    def learn_missing(self, needed: Iterable[tuple[Variant, str]], executor: Executor) -> None:
        """Learn every primitive of ``needed`` (variant, pair) that is not on disk yet.

        One missing primitive is learned here, its verifier running ``workers`` rollouts at a time;
        several are learned side by side on ``executor``, one process each, which keeps every worker
        busy where a verifier's early exits leave its second process idle. A primitive is the same
        wherever and with however many verifier processes it was learned."""
        missing = {f"{v.name}/{p}": (v, p) for v, p in needed if not self._done(v, p)}
        if not missing:
            return
        side_by_side = len(missing) > 1 and self.workers > 1
        tasks = [
            LearnTask(p, v, self.seed, 1 if side_by_side else self.workers, self.schedule)
            for v, p in missing.values()
        ]
        self.echo(
            f"learning {len(missing)} primitive(s) from the seed-{self.seed} demonstration, "
            f"{min(self.workers, len(missing)) if side_by_side else 1} at a time: {', '.join(missing)} ..."
        )
        results = executor.map_unordered(learn_task, tasks) if side_by_side else map(learn_task, tasks)
        for result in results:
            self._keep(result)

    def refusal(self, variant: Variant, pair_name: str) -> str:
        """Why learning refused ``variant`` on ``pair_name``'s demonstration ("" if it did not)."""
        path = self._refusal_path(variant, pair_name)
        return str(read_json(path)["error"]) if path.is_file() else ""

    def get(self, variant: Variant, pair_name: str) -> LearnedPrimitive | None:
        """The primitive of ``variant`` on ``pair_name``, learned now if missing; ``None`` when
        learning refused the demonstration (:meth:`refusal` says why)."""
        key = f"{variant.name}/{pair_name}"
        if key in self._loaded:
            return self._loaded[key]
        self.learn_missing([(variant, pair_name)], LocalExecutor())
        error = self.refusal(variant, pair_name)
        if error:
            self._refused[key] = error
            return None
        primitive = load_model(BimanualPrimitive, self._path(variant, pair_name))
        verified = any(step.success for step in primitive.provenance.contact_adjustment)
        learned = LearnedPrimitive(
            self._path(variant, pair_name), primitive, primitive_sha256(primitive), verified
        )
        self._loaded[key] = learned
        return learned

    @property
    def refused(self) -> dict[str, str]:
        """The primitives that learning refused so far, by ``<variant>/<pair>``, with the error."""
        return dict(self._refused)

    @property
    def loaded(self) -> dict[str, LearnedPrimitive]:
        """The primitives used so far, by ``<variant>/<pair>``."""
        return dict(self._loaded)


def _sampler(
    settings: EvalSettings, row: Row, cache: PrimitiveCache, folder: Path, executor: Executor, echo: Echo
) -> tuple[Sampler, str]:
    """The placement sampler of ``row``'s group and a note on it for the tables. Under the
    ``workspace`` protocol: uniform over the part of the evaluation region that the robot reaches
    with the pair's full primitive (its workspace, computed once per primitive and robot, its cells
    spread over the executor); under ``legacy``, the pair's own range (unused: the plan draws it)."""
    pair = get_task_pair(row.pair)
    if settings.protocol is Protocol.LEGACY:
        r = pair.placements
        return pair.placements.sample, (
            f"{row.group}: binomap bench's range, x {100 * r.x_min_m:+.0f}..{100 * r.x_max_m:+.0f} cm, "
            f"y {100 * r.y_min_m:+.0f}..{100 * r.y_max_m:+.0f} cm, yaw {math.degrees(r.yaw_min_rad):+.0f}..{math.degrees(r.yaw_max_rad):+.0f} deg"
        )
    from binomap_core.runtime.workspace import workspace_for, workspace_path

    region = evaluation_region(row.pair)
    full = cache.get(FULL, row.pair)
    if full is None:
        return (
            region.sample,
            f"{row.group}: uniform over all of the region (the full primitive was not learned)",
        )
    if not workspace_path(folder / "workspaces", row.pair, row.robot).is_file():
        echo(f"workspace of {row.pair} on {row.robot}: checking the reach of every grid cell ...")
    workspace = workspace_for(
        full.primitive,
        row.pair,
        row.robot,
        folder / "workspaces",
        evaluation_grid(row.pair),
        map_cells=executor.map_unordered,
    )
    reach = workspace.reachable_fraction(region)
    refusals = ", ".join(f"{o.value} x{n}" for o, n in workspace.refusals()) or "none"
    note = (
        f"{row.group}: uniform over the reachable part ({100 * reach:.0f} %) of x, y +-{100 * EVAL_HALF_XY_M:g} cm, "
        f"yaw +-{math.degrees(region.yaw_max_rad):.0f} deg (its {len(workspace.cells)}-cell workspace refused: {refusals})"
    )
    if reach == 0.0:
        # nothing reachable: draw over the whole region, so that the table shows the refusals
        return region.sample, note.replace("the reachable part (0 %)", "all (no cell is reachable)")
    return (lambda seed: workspace.sample(seed, within=region)), note


def evaluate(
    settings: EvalSettings,
    out: Path,
    execution: ExecutionSettings | None = None,
    progress: Progress | None = None,
    echo: Echo = _stderr,
) -> EvalSummary:
    """Run (or resume) the evaluation ``settings`` into the run directory ``out``.

    Raises:
        InputError: ``out`` holds a run with other arguments (without ``force``).
        ConfigError: an unknown suite, executor or protocol, or bad counts.
    """
    tic = time.perf_counter()
    ex = execution or ExecutionSettings()
    suite = get_suite(settings.suite, settings.baselines, settings.only)
    store = RunStore(out, settings.arguments(), environment.describe(), ex.force)
    with make_executor(ex.executor, ex.workers, ex.address) as executor:  # bad arguments fail before learning
        cache = PrimitiveCache(out / "primitives", settings.seed, ex.workers, echo, settings.schedule)
        tasks: list[TrialTask] = []
        notes: dict[str, str] = {}
        samplers: dict[str, Sampler] = {}
        needed = [(row.variant, row.pair) for row in suite.rows]
        if settings.protocol is Protocol.WORKSPACE:  # the placements come from the full primitive's reach
            needed += [(FULL, row.pair) for row in suite.rows]
        cache.learn_missing(needed, executor)
        for row in suite.rows:
            learned = cache.get(row.variant, row.pair)
            if row.group not in samplers:
                samplers[row.group], notes[row.group] = _sampler(settings, row, cache, out, executor, echo)
            trials: list[EvalTrial] = plan_row(
                suite, row, settings.seed, settings.protocol, samplers[row.group], settings.trials
            )
            for t in trials:
                if trial_key(row, t.index) in store.records:
                    continue
                if learned is None:  # nothing to run: every trial fails as not learned
                    done = not_learned(row, t, cache.refused[f"{row.variant.name}/{row.pair}"])
                    store.add(done.key, done.record, done.wall_s)
                else:
                    tasks.append(TrialTask(row, t, learned.primitive, learned.sha256, settings.perception))
        resumed = len(store.records)
        stream: Iterable[TrialOutcome] = executor.map_unordered(run_trial_task, tasks)
        if progress is not None:
            stream = progress(stream, len(tasks))
        for outcome in stream:
            store.add(outcome.key, outcome.record, outcome.wall_s)
    results = tally(suite, store.records.values())
    write_json(out / "primitives.json", _primitive_index(cache), force=True)
    files = write_tables(out, suite, results, _notes(settings, notes, cache))
    return EvalSummary(
        suite,
        results,
        files,
        len(tasks),
        resumed,
        store.dropped_torn_line,
        time.perf_counter() - tic,
        cache.loaded,
    )


def _primitive_index(cache: PrimitiveCache) -> dict[str, Any]:
    return {
        key: {
            "path": str(p.path.relative_to(cache.folder.parent)),
            "sha256": p.sha256,
            "verified": p.verified,
        }
        for key, p in sorted(cache.loaded.items())
    }


def _notes(settings: EvalSettings, groups: Mapping[str, str], cache: PrimitiveCache) -> list[str]:
    notes = [f"protocol `{settings.protocol.value}`, base seed {settings.seed}"]
    notes += [groups[g] for g in sorted(groups)]
    unverified = sorted(
        k for k, p in cache.loaded.items() if not p.verified and not k.startswith(("raw/", "no-adjust"))
    )
    if unverified:
        notes.append(f"primitives whose contact adjustment did not verify: {', '.join(unverified)}")
    notes += [f"not learned, {key}: {error}" for key, error in sorted(cache.refused.items())]
    return notes
