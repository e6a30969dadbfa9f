"""Seeded series of nominal-motion trials and their summary (the keys of ``binomap bench``)."""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from binomap_core.errors import ConfigError
from binomap_core.models.outcome import Outcome
from binomap_core.nominal.model import NominalMotion
from binomap_core.objects import ResolvedSize
from binomap_core.runtime.execution.results import TrialResult
from binomap_core.runtime.execution.runner import RolloutRunner, TrialSpec
from binomap_core.tasks.model import TaskPair


def trial_seeds(seed: int, trials: int) -> list[int]:
    """The per-trial seeds derived from the series ``seed`` (independent of how trials are run)."""
    if trials < 1:
        raise ConfigError("trials must be >= 1")
    out: list[int] = np.random.SeedSequence(seed).generate_state(trials).tolist()
    return out


@dataclass(frozen=True)
class SeriesResult:
    """A series of trials of one pair on one robot."""

    pair: TaskPair
    robot: str
    level: str
    results: tuple[TrialResult, ...]
    wall_s: float

    @property
    def successes(self) -> int:
        """Successful trials [-]."""
        return sum(r.success for r in self.results)

    @property
    def success_rate(self) -> float:
        """Successes over trials [-]."""
        return self.successes / len(self.results)

    def failure_tally(self) -> list[tuple[Outcome, int]]:
        """The failed trials' outcomes with their counts, most frequent first."""
        return Counter(r.outcome for r in self.results if not r.success).most_common()

    def failure_text(self) -> str:
        """The failure tally in one line: outcome names with their counts (``not_upright x3,
        unsafe_plan x1``), or ``none``."""
        return ", ".join(f"{outcome.value} x{n}" for outcome, n in self.failure_tally()) or "none"

    def to_dict(self) -> dict[str, Any]:
        """The result keys shared with ``binomap bench``."""
        return {
            "skill": self.pair.skill,
            "object": self.pair.category,
            "robot": self.robot,
            "level": self.level,
            "trials": len(self.results),
            "successes": self.successes,
            "success_rate": self.success_rate,
            "wall_s": self.wall_s,
            "per_trial": [r.to_dict() for r in self.results],
        }


def run_series(
    runner: RolloutRunner,
    pair: TaskPair,
    motion: NominalMotion,
    sizes: Sequence[ResolvedSize],
    seed: int,
    trials: int,
    video_dir: Path | None = None,
    progress: Callable[[Iterable[int], int], Iterable[int]] | None = None,
) -> SeriesResult:
    """Run ``trials`` seeded trials of ``motion``, cycling through ``sizes``; one MP4 per trial in
    ``video_dir`` if given. ``level`` is ``instance`` for the base size alone, else ``category``."""
    if not sizes:
        raise ValueError("at least one size is needed")
    seeds = trial_seeds(seed, trials)
    tic = time.perf_counter()
    results = []
    indices: Iterable[int] = range(trials) if progress is None else progress(range(trials), trials)
    for i in indices:
        size: Mapping[str, float] = sizes[i % len(sizes)].size
        placement = pair.placements.sample(seeds[i])
        spec = TrialSpec(pair, size, placement, motion.primitive(size, placement, runner.adapter), seeds[i])
        video = None if video_dir is None else video_dir / f"{pair.name}-{runner.adapter.name}-{i:03d}.mp4"
        results.append(runner.run(spec, video))
    level = "instance" if all(s.name == "base" for s in sizes) else "category"
    return SeriesResult(pair, runner.adapter.name, level, tuple(results), time.perf_counter() - tic)
