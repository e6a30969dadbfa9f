"""The trials of a benchmark series: their seeds, object sizes and placements, fixed up front from
the series seed so that the outcome does not depend on how (or in how many processes) they run."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from binomap_core.errors import InputError
from binomap_core.nominal.model import TrialPlacement
from binomap_core.objects import ResolvedSize, get_category
from binomap_core.runtime.benchmark.levels import BENCH_LEVELS, BenchLevel
from binomap_core.runtime.execution.trials import trial_seeds
from binomap_core.tasks.model import TaskPair


@dataclass(frozen=True)
class PlannedTrial:
    """One trial: its ``index`` in the series, ``seed``, object ``size`` [m] and ``placement`` [m, rad]."""

    index: int
    seed: int
    size: ResolvedSize
    placement: TrialPlacement


def bench_sizes(
    pair: TaskPair, level: BenchLevel, specs: Sequence[str | Mapping[str, float]] = ()
) -> list[ResolvedSize]:
    """The object sizes of a series: the base instance at instance level; at category level the
    ``specs`` (instance names or explicit parameters [m]), by default every instance but the base.

    Raises:
        InputError: sizes given at instance level, the base instance asked for at category level,
            an unknown level, instance or invalid parameters.
    """
    category = get_category(pair.category)
    if level == "instance":
        if specs:
            raise InputError("--size applies to category level only (instance level uses the base instance)")
        return [category.resolve_size("base")]
    if level != "category":
        raise InputError(f"unknown level '{level}' (levels: {', '.join(BENCH_LEVELS)})")
    resolved = [category.resolve_size(s) for s in specs] or [
        category.resolve_size(name) for name in category.instances if name != "base"
    ]
    base = category.base
    if any(r.size == base for r in resolved):
        raise InputError(f"category level never uses the base instance of {pair.category}", field="--size")
    return resolved


def plan_trials(
    pair: TaskPair, sizes: Sequence[ResolvedSize], trials_per_size: int, seed: int
) -> list[PlannedTrial]:
    """``trials_per_size`` trials of every size in ``sizes``, size-major, each at a seeded placement
    in the pair's range; seeds derive from the series ``seed``.

    Raises:
        InputError: fewer than one trial or no size.
    """
    if trials_per_size < 1 or not sizes:
        raise InputError("a series needs at least one trial and one size", field="--trials")
    seeds = trial_seeds(seed, trials_per_size * len(sizes))
    return [
        PlannedTrial(i, s, sizes[i // trials_per_size], pair.placements.sample(s))
        for i, s in enumerate(seeds)
    ]
