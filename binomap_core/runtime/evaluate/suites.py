"""The evaluation suites, each in the layout of one of the paper's tables: which rows run, with which
method, learning variant, level, robot and number of trials.

A row is one series of trials of one method on one task pair. Rows of a suite that share a task pair,
a robot and a level share their trials' placements and sizes (a paired comparison of methods and
variants); no two such groups share placements (their seeds derive from the suite and the group,
:mod:`binomap_core.runtime.evaluate.plan`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from enum import StrEnum

from binomap_core.errors import ConfigError
from binomap_core.models.primitive import HyperValue
from binomap_core.runtime.benchmark.levels import BenchLevel


class Method(StrEnum):
    """What runs in a trial.

    ``binomap``: the learned primitive, adapted by stage 3 to the perceived object (the full method).
    ``raw_replay``: stage 1's trajectory with neither smoothing nor contact adjustment, replayed
    where the demonstration happened (not adapted). ``no_adaptation``: the learned primitive,
    replayed where the demonstration happened (stage 3 off).
    """

    BINOMAP = "binomap"
    RAW_REPLAY = "raw_replay"
    NO_ADAPTATION = "no_adaptation"

    @property
    def label(self) -> str:
        """The method's name in tables."""
        return {"binomap": "BiNoMaP", "raw_replay": "raw replay", "no_adaptation": "no adaptation"}[
            self.value
        ]


@dataclass(frozen=True)
class Variant:
    """How the primitive of a row is learned: ``ablate`` switches one component off (one of
    :data:`~binomap_core.runtime.benchmark.learning.ABLATIONS`), ``hyperparameters`` override the
    skill's and the pair's. ``name`` tags the primitive file and the table cell."""

    name: str = "full"
    ablate: str | None = None
    hyperparameters: Mapping[str, HyperValue] = field(default_factory=dict, hash=False)


FULL = Variant()
RAW = Variant("raw", ablate="adjust_contact", hyperparameters={"smooth_points": False, "smooth_pose": False})
"""Stage 1's trajectory as it is: no point or pose smoothing, no contact adjustment."""


@dataclass(frozen=True)
class Row:
    """One series: ``trials`` per size of ``method`` with the primitive of ``variant`` on ``pair``,
    on ``robot``, at ``level`` (instance: the base instance; category: held-out sizes)."""

    pair: str
    robot: str = "dual_panda"
    level: BenchLevel = "instance"
    method: Method = Method.BINOMAP
    variant: Variant = FULL
    trials: int = 30

    @property
    def group(self) -> str:
        """The rows that share placements and sizes: pair, robot and level."""
        return f"{self.pair}@{self.robot}@{self.level}"

    @property
    def key(self) -> str:
        """Unique within a suite: the group, the method and the variant."""
        return f"{self.group}@{self.method.value}@{self.variant.name}"


@dataclass(frozen=True)
class Suite:
    """A named set of rows, tabulated in one of the paper's layouts (``layout``)."""

    name: str
    title: str
    layout: str
    rows: tuple[Row, ...]
    held_out_sizes: int = 0
    """Held-out sizes per category at category level (0: the suite has no category rows)."""


TABLE_A_PAIRS = (
    "poking-cup",
    "poking-mug",
    "pivoting-bowl",
    "pivoting-box",
    "wrapping-ball",
    "wrapping-basket",
)
"""The paper's Table A: three skills on six objects."""
ALL_PAIRS = (
    "poking-cup", "poking-mug", "pivoting-bowl", "pivoting-box", "pivoting-bottle",
    "pushing-heavy_basket", "wrapping-ball", "wrapping-basket",
)  # fmt: skip
"""The paper's Table D: all four skills on eight objects."""
ABLATION_PAIRS = ("pivoting-bowl", "wrapping-basket")
"""Table B's pairs (the paper's caption says poking a bowl; its text, pivoting)."""
TRANSFERRED = ("pivoting-bowl", "wrapping-basket")
"""The pairs the paper transfers to its second robot."""
SECOND_ROBOT = "dual_xarm6"
BASELINES = (Method.RAW_REPLAY, Method.NO_ADAPTATION)
HELD_OUT_SIZES = 3
"""Held-out sizes per category in ``table-d`` (10 trials each)."""

ABLATION_VARIANTS = tuple(
    Variant(f"no-{component}", ablate=component)
    for component in ("map_points", "smooth_points", "smooth_pose", "adjust_contact")
)
SWEEPS: dict[str, tuple[HyperValue, ...]] = {
    "n_anchors": (1, 2, 3, 4, 5),
    "d1_m": (0.003, 0.004, 0.005, 0.006, 0.007),
    "gamma": (0.75, 0.80, 0.85, 0.90, 0.95),
}
"""Table C's sweeps on pivoting a bowl: top-n (stage 2's anchors), d_1 [m] and gamma, each with the
paper's monotone contact schedule d_k = d_1 gamma^(k-1)."""


def sweep_variant(name: str, value: HyperValue) -> Variant:
    """The learning variant of one sweep point."""
    return Variant(
        f"{name}={value:g}" if isinstance(value, float) else f"{name}={value}", hyperparameters={name: value}
    )


def _with_baselines(pairs: tuple[str, ...], level: BenchLevel, trials: int, baselines: bool) -> list[Row]:
    methods = (Method.BINOMAP, *BASELINES) if baselines else (Method.BINOMAP,)
    return [
        Row(p, level=level, method=m, variant=RAW if m is Method.RAW_REPLAY else FULL, trials=trials)
        for m in methods
        for p in pairs
    ]


def table_a(baselines: bool = True) -> Suite:
    """Table A: the six pairs at instance level, 30 trials each."""
    return Suite(
        "table-a",
        "Instance level, three skills (the paper's Table A)",
        "methods",
        tuple(_with_baselines(TABLE_A_PAIRS, "instance", 30, baselines)),
    )


def table_b(baselines: bool = True) -> Suite:
    """Table B: each component switched off, and the full method, 20 trials each."""
    rows = [Row(p, variant=v, trials=20) for v in (*ABLATION_VARIANTS, FULL) for p in ABLATION_PAIRS]
    return Suite(
        "table-b", "Ablations of the four components (the paper's Table B)", "ablations", tuple(rows)
    )


def table_c(baselines: bool = True) -> Suite:
    """Table C: hyperparameter sweeps on pivoting a bowl, 10 trials each."""
    rows = [
        Row("pivoting-bowl", variant=sweep_variant(k, v), trials=10) for k, vs in SWEEPS.items() for v in vs
    ]
    return Suite(
        "table-c", "Hyperparameter sweeps on pivoting a bowl (the paper's Table C)", "sweeps", tuple(rows)
    )


def table_d(baselines: bool = True) -> Suite:
    """Table D: all eight pairs at instance level (30 trials) and category level (10 per held-out size)."""
    rows = _with_baselines(ALL_PAIRS, "instance", 30, baselines) + _with_baselines(
        ALL_PAIRS, "category", 10, baselines
    )
    return Suite(
        "table-d",
        "Instance and category level, four skills (the paper's Table D)",
        "levels",
        tuple(rows),
        held_out_sizes=HELD_OUT_SIZES,
    )


def cross_embodiment(baselines: bool = True) -> Suite:
    """The transferred pairs on the second robot, 30 trials each, the primitive learned on dual_panda."""
    rows = [Row(p, robot=SECOND_ROBOT, trials=30) for p in TRANSFERRED]
    return Suite("cross-embodiment", f"The transferred pairs on {SECOND_ROBOT}", "robots", tuple(rows))


SUITES: dict[str, Callable[[bool], Suite]] = {
    "table-a": table_a,
    "table-b": table_b,
    "table-c": table_c,
    "table-d": table_d,
    "cross-embodiment": cross_embodiment,
}
"""Every suite by its name on the command line; the argument says whether baselines run."""


def get_suite(name: str, baselines: bool = True, only: Sequence[str] = ()) -> Suite:
    """The suite ``name``, with its baselines or not, restricted to the task pairs ``only`` if given.

    Raises:
        ConfigError: no such suite, or a pair in ``only`` that the suite does not hold (the
            messages list the valid names).
    """
    if name not in SUITES:
        raise ConfigError(f"unknown suite '{name}'", field="SUITE", choices=tuple(SUITES), value=name)
    suite = SUITES[name](baselines)
    pairs = tuple(dict.fromkeys(r.pair for r in suite.rows))
    for pair in only:
        if pair not in pairs:
            raise ConfigError(f"suite {name} has no pair '{pair}'", field="--only", choices=pairs, value=pair)
    if not only:
        return suite
    return replace(suite, rows=tuple(r for r in suite.rows if r.pair in only))
