"""The trials of an evaluation: their seeds, sizes and placements, fixed up front from the base seed,
the suite and the row group, so that no two groups share placements by accident and no result
depends on how, where or in how many processes the trials run.

Two protocols:

``workspace`` (the default): placements are drawn uniformly over the part of the evaluation region
that the robot can reach with the pair's learned primitive (its workspace,
:mod:`binomap_core.runtime.workspace`); the region is +-8 cm by +-8 cm about the demonstration's
spot, with +-30 deg of yaw for categories whose yaw matters. Category level draws held-out sizes
from the category's declared ranges, away from its named instances (the tuning set).

``legacy``: the protocol of ``binomap bench``: the pair's own placement range (+-3 cm, +-15 deg
for yawed pairs), trial seeds from the base seed alone, and the named instances at category level.
It is kept to report the honest figures beside it.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from binomap_core.objects import ResolvedSize, get_category
from binomap_core.runtime.benchmark.plan import bench_sizes
from binomap_core.runtime.evaluate.suites import Row, Suite
from binomap_core.runtime.execution.trials import trial_seeds
from binomap_core.runtime.workspace import WorkspaceGrid
from binomap_core.scenes.region import PlacementRegion, TrialPlacement
from binomap_core.tasks.model import get_task_pair


class Protocol(StrEnum):
    """How placements and sizes are drawn (see the module)."""

    WORKSPACE = "workspace"
    LEGACY = "legacy"


EVAL_HALF_XY_M = 0.08
"""Half side of the evaluation region about the demonstration's spot [m]."""
EVAL_HALF_YAW_RAD = math.radians(30.0)
"""Half range of yaw for categories whose yaw matters [rad]."""


def evaluation_region(pair_name: str) -> PlacementRegion:
    """The region the ``workspace`` protocol draws placements from, before the workspace restricts
    it to what the robot reaches: +-8 cm by +-8 cm, with +-30 deg of yaw for yaw-defined categories."""
    pair = get_task_pair(pair_name)
    yaw = EVAL_HALF_YAW_RAD if get_category(pair.category).yaw_defined else 0.0
    return PlacementRegion.centred(EVAL_HALF_XY_M, EVAL_HALF_XY_M, yaw)


GRID_STEP_M = 0.04
"""Spacing of the workspace grid an evaluation checks [m]: 5 x 5 cells over the region (x 3 yaws),
each planned like a trial (about 1 s), where the default 3 cm grid over +-12 cm costs 3-4 times as
much."""


def evaluation_grid(pair_name: str) -> WorkspaceGrid:
    """The workspace grid covering :func:`evaluation_region`: cells every 4 cm out to +-8 cm (their
    bounds reach +-10 cm) and, for yaw-defined categories, yaws -30, 0 and +30 deg."""
    region = evaluation_region(pair_name)
    yaw = region.yaw_max_rad
    return WorkspaceGrid(
        half_x_m=EVAL_HALF_XY_M,
        half_y_m=EVAL_HALF_XY_M,
        step_m=GRID_STEP_M,
        half_yaw_rad=yaw,
        yaw_steps=3 if yaw else 1,
    )


def _words(text: str) -> list[int]:
    """Four 32-bit words of the SHA-256 of ``text`` (a stable seed component)."""
    digest = hashlib.sha256(text.encode()).digest()
    return [int.from_bytes(digest[i : i + 4], "little") for i in range(0, 16, 4)]


def derived_seeds(base_seed: int, n: int, *parts: str) -> list[int]:
    """``n`` seeds derived from ``base_seed`` and the names ``parts`` (a suite, a row group...)."""
    words = [w for part in parts for w in _words(part)]
    out: list[int] = np.random.SeedSequence([base_seed, *words]).generate_state(n).tolist()
    return out


@dataclass(frozen=True)
class EvalTrial:
    """One trial of a row: its ``index``, ``seed``, object ``size`` [m] and ``placement`` [m, rad]."""

    index: int
    seed: int
    size: ResolvedSize
    placement: TrialPlacement


Sampler = Callable[[int], TrialPlacement]
"""A placement drawn from a trial's seed."""


def group_sizes(suite: Suite, row: Row, base_seed: int, protocol: Protocol) -> list[ResolvedSize]:
    """The sizes of a row: the base instance at instance level; at category level the held-out
    sizes (``workspace``) or the named instances other than the base (``legacy``)."""
    pair = get_task_pair(row.pair)
    if row.level == "instance" or protocol is Protocol.LEGACY:
        return bench_sizes(pair, row.level)
    from binomap_core.objects import held_out_sizes

    seed = derived_seeds(base_seed, 1, "held-out", pair.category)[0]
    return held_out_sizes(pair.category, max(suite.held_out_sizes, 1), seed)


def plan_row(
    suite: Suite, row: Row, base_seed: int, protocol: Protocol, sampler: Sampler, trials: int | None = None
) -> list[EvalTrial]:
    """The trials of ``row``: ``trials`` (default the row's) per size, size-major. Under ``workspace``,
    seeds derive from the base seed, the suite and the row's group; under ``legacy``, from the base
    seed alone, as ``binomap bench`` draws them."""
    sizes = group_sizes(suite, row, base_seed, protocol)
    per_size = trials or row.trials
    n = per_size * len(sizes)
    if protocol is Protocol.LEGACY:
        seeds = trial_seeds(base_seed, n)
        pair = get_task_pair(row.pair)
        return [EvalTrial(i, s, sizes[i // per_size], pair.placements.sample(s)) for i, s in enumerate(seeds)]
    seeds = derived_seeds(base_seed, n, suite.name, row.group)
    return [EvalTrial(i, s, sizes[i // per_size], sampler(s)) for i, s in enumerate(seeds)]
