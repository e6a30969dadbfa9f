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

from binomap_core.io import load_model, save_model, write_json
from binomap_core.models import BimanualPrimitive
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.benchmark.record import primitive_sha256
from binomap_core.runtime.evaluate.executors import Executor, make_executor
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
from binomap_core.runtime.evaluate.trial import TrialOutcome, TrialTask, run_trial_task, trial_key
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
    from it), the placement ``protocol``, whether the ``baselines`` run and stage 3's ``perception``."""

    suite: str
    trials: int | None = None
    seed: int = 0
    protocol: Protocol = Protocol.WORKSPACE
    baselines: bool = True
    perception: str = "sim"
    only: tuple[str, ...] = ()

    def arguments(self) -> dict[str, Any]:
        """The run directory's record of these settings (a rerun must match them)."""
        return {
            "suite": self.suite,
            "trials": self.trials,
            "seed": self.seed,
            "protocol": self.protocol.value,
            "baselines": self.baselines,
            "perception": self.perception,
            "only": list(self.only),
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


class PrimitiveCache:
    """The run's learned primitives, ``folder/<variant>/<pair>.json``: learned once from the
    synthetic demonstration of the base seed on :data:`LEARN_ROBOT`, written atomically, reused by
    every later row and rerun."""

    def __init__(self, folder: Path, seed: int, workers: int, echo: Echo = _stderr) -> None:
        self.folder = folder
        self.seed = seed
        self.workers = workers
        self.echo = echo
        self._loaded: dict[str, LearnedPrimitive] = {}

    def get(self, variant: Variant, pair_name: str) -> LearnedPrimitive:
        """The primitive of ``variant`` on ``pair_name``, learned now if missing."""
        path = self.folder / variant.name / f"{pair_name}.json"
        key = f"{variant.name}/{pair_name}"
        if key in self._loaded:
            return self._loaded[key]
        if path.is_file():
            primitive = load_model(BimanualPrimitive, path)
        else:
            from binomap_core.runtime.benchmark.learning import learn_for_bench

            pair = get_task_pair(pair_name)
            self.echo(f"learning {pair_name} ({variant.name}) from the seed-{self.seed} demonstration ...")
            tic = time.perf_counter()
            primitive = learn_for_bench(
                pair.skill,
                pair.category,
                LEARN_ROBOT,
                self.seed,
                variant.ablate,
                self.workers,
                dict(variant.hyperparameters),
            )
            save_model(primitive, path, force=True)
            self.echo(f"  learned in {time.perf_counter() - tic:.0f} s -> {path}")
        verified = any(step.success for step in primitive.provenance.contact_adjustment)
        learned = LearnedPrimitive(path, primitive, primitive_sha256(primitive), verified)
        self._loaded[key] = learned
        return learned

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
        cache = PrimitiveCache(out / "primitives", settings.seed, ex.workers, echo)
        tasks: list[TrialTask] = []
        notes: dict[str, str] = {}
        samplers: dict[str, Sampler] = {}
        for row in suite.rows:
            learned = cache.get(row.variant, row.pair)
            if row.group not in samplers:
                samplers[row.group], notes[row.group] = _sampler(settings, row, cache, out, executor, echo)
            trials: list[EvalTrial] = plan_row(
                suite, row, settings.seed, settings.protocol, samplers[row.group], settings.trials
            )
            for t in trials:
                if trial_key(row, t.index) not in store.records:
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
    return notes
