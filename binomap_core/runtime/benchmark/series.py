"""Running a benchmark series: every planned trial as one episode, in this process or in a pool of
spawned worker processes (each with its own physics backends and IK), results in plan order."""

from __future__ import annotations

import multiprocessing
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from binomap_core.errors import ConfigError
from binomap_core.models import BimanualPrimitive
from binomap_core.runtime.benchmark.episode import run_episode, trial_scene
from binomap_core.runtime.benchmark.levels import BenchLevel
from binomap_core.runtime.benchmark.plan import PlannedTrial
from binomap_core.runtime.execution.results import TrialResult
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.execution.trials import SeriesResult
from binomap_core.skill.adapt import Level
from binomap_core.tasks.model import TaskPair, get_task_pair

Progress = Callable[[Iterable[TrialResult], int], Iterable[TrialResult]]


@dataclass(frozen=True)
class SeriesJob:
    """What every trial of a series shares: the primitive, the task ``pair`` name, the ``robot``, the
    ``level`` (instance adapts the placement only; category adapts placement and size), the perception
    backend and the video directory (None: no videos)."""

    primitive: BimanualPrimitive
    pair: str
    robot: str
    level: BenchLevel
    perception: str = "sim"
    video_dir: Path | None = None

    def video_path(self, trial: PlannedTrial) -> Path | None:
        """The MP4 of ``trial`` in the video directory (None without one)."""
        if self.video_dir is None:
            return None
        return self.video_dir / f"{self.pair}-{self.robot}-{self.level}-{trial.index:03d}.mp4"


_RUNNERS: dict[str, RolloutRunner] = {}
"""The runner of each robot in this process (built on first use; one set per worker process)."""


def runner_for(robot: str) -> RolloutRunner:
    """This process's runner of ``robot`` (built on first use, then reused: its backends and IK)."""
    from binomap_core import plugins

    if robot not in _RUNNERS:
        _RUNNERS[robot] = RolloutRunner(plugins.get("robot", robot))
    return _RUNNERS[robot]


def run_trial(job: SeriesJob, trial: PlannedTrial) -> TrialResult:
    """One planned trial of ``job`` as an episode: perceive, adapt, run, judge."""
    pair = get_task_pair(job.pair)
    scene = trial_scene(pair, trial.size, trial.placement, job.robot)
    level: Level = "instance" if job.level == "instance" else "both"
    episode = run_episode(
        runner_for(job.robot),
        job.primitive,
        scene,
        None,
        job.perception,
        trial.seed,
        level,
        job.video_path(trial),
    )
    return episode.result


def _run_packed(packed: tuple[SeriesJob, PlannedTrial]) -> TrialResult:
    return run_trial(*packed)


def _results(job: SeriesJob, trials: Sequence[PlannedTrial], workers: int) -> Iterator[TrialResult]:
    if workers == 1:
        for t in trials:
            yield run_trial(job, t)
        return
    context = multiprocessing.get_context("spawn")
    with context.Pool(min(workers, len(trials))) as pool:
        yield from pool.imap(_run_packed, [(job, t) for t in trials])


def run_bench(
    job: SeriesJob, trials: Sequence[PlannedTrial], workers: int = 1, progress: Progress | None = None
) -> SeriesResult:
    """Run ``trials`` of ``job`` with ``workers`` processes (1: in this process); results keep the
    plan's order, and each trial depends only on its own seed, so any ``workers`` gives the same.

    Raises:
        ConfigError: ``workers`` < 1 or no trials.
    """
    if workers < 1 or not trials:
        raise ConfigError("need workers >= 1 and at least one trial")
    if job.video_dir is not None:
        job.video_dir.mkdir(parents=True, exist_ok=True)
    tic = time.perf_counter()
    stream: Iterable[TrialResult] = _results(job, trials, workers)
    if progress is not None:
        stream = progress(stream, len(trials))
    results = tuple(stream)
    pair: TaskPair = get_task_pair(job.pair)
    return SeriesResult(pair, job.robot, job.level, results, time.perf_counter() - tic)
