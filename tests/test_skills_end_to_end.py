"""Every task pair end to end, as the benchmark runs it: a synthetic demonstration, learning with
simulated verification, stage 3 on the perceived object and a physics rollout judged by the pair's
predicate. Per pair, the benchmark's first seeded placements until one succeeds (at most 3), and
likewise on one unseen instance per skill. Success rates are measured by
``binomap evaluate``, never here. A refactor proves that it keeps results with
``benchmarks/guard_poses.py`` (final poses before and after, bit for bit)."""

from __future__ import annotations

from pathlib import Path

import pytest

from binomap_core.io import save_model
from binomap_core.models import BimanualPrimitive
from binomap_core.runtime.benchmark.episode import run_episode, trial_scene
from binomap_core.runtime.benchmark.learning import learn_for_bench, synth_command
from binomap_core.runtime.benchmark.plan import bench_sizes, plan_trials
from binomap_core.runtime.execution import RolloutRunner
from binomap_core.runtime.execution.results import TrialResult
from binomap_core.runtime.instruct.base import PRIMITIVES_DIR
from binomap_core.tasks import TaskPair, get_task_pair
from tests.test_tasks_pairs import EXPECTED

PAIRS = (
    "pivoting-bowl",
    "wrapping-basket",
    "pivoting-box",
    "pivoting-bottle",
    "poking-mug",
    "pushing-heavy_basket",
    "poking-cup",
    "wrapping-ball",
)
"""Every pair, the longest first (bowl 155 s ... ball 16 s on a slow machine): these tests are marked
``slow`` and run first, handed out one at a time to ``make test``'s two workers (see ``conftest.py``)."""
UNSEEN = {
    "poking-mug": "wide",
    "pivoting-bottle": "litre",
    "pushing-heavy_basket": "wide",
    "wrapping-ball": "small",
}
"""One unseen instance per skill (poking, pivoting, pushing, wrapping), run after that pair's base."""
LEARNED = Path(__file__).resolve().parents[1] / PRIMITIVES_DIR / "dual_panda"
"""Where ``binomap run`` and ``binomap plan`` learn a missing primitive on first use (the examples'
``out/primitives/{robot}/PAIR.json``): each learned primitive is left there, written atomically, for
the slow planner tests that run after these."""


def test_every_pair_is_run() -> None:
    assert sorted(PAIRS) == sorted(EXPECTED)


def test_the_unseen_instances_cover_every_skill() -> None:
    assert {get_task_pair(p).skill for p in UNSEEN} == {get_task_pair(p).skill for p in PAIRS}


TRIALS = 3
"""Seeded trials tried per size before a pair fails [-]."""


def trials_until_a_success(
    runner: RolloutRunner, primitive: BimanualPrimitive, pair: TaskPair, size: str
) -> list[TrialResult]:
    """The benchmark's first trials of ``size`` (seed 0) up to and including the first success; all
    :data:`TRIALS` of them if none succeeds."""
    base = size == "base"
    sizes = bench_sizes(pair, "instance") if base else bench_sizes(pair, "category", [size])
    results = []
    for trial in plan_trials(pair, sizes, TRIALS, 0):
        scene = trial_scene(pair, trial.size, trial.placement, "dual_panda")
        result = run_episode(
            runner, primitive, scene, None, "sim", trial.seed, "instance" if base else "both"
        )
        results.append(result.result)
        if result.result.success:
            break
    return results


@pytest.mark.slow
@pytest.mark.parametrize("name", PAIRS)
def test_a_learned_primitive_succeeds_on_its_pair(name: str, runner: RolloutRunner) -> None:
    pair = get_task_pair(name)
    primitive = learn_for_bench(pair.skill, pair.category, "dual_panda", 0)
    assert any(step.success for step in primitive.provenance.contact_adjustment), "stage 2 verified nothing"
    assert primitive.provenance.demo == synth_command(
        pair.skill, pair.category, 0, "dual_panda"
    )  # not the deleted temp folder
    shared = LEARNED / f"{name}.json"  # what a task's first run would learn: the same call, seed 0
    if not shared.exists():
        shared.parent.mkdir(parents=True, exist_ok=True)
        save_model(primitive, shared)
    for size in ["base"] + ([UNSEEN[name]] if name in UNSEEN else []):
        results = trials_until_a_success(runner, primitive, pair, size)
        assert results[-1].success, f"{name} on the {size} instance: {[r.failure_reason for r in results]}"
