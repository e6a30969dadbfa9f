"""Every task pair end to end, as the benchmark runs it: a synthetic demonstration, learning with
simulated verification, stage 3 on the perceived object and a physics rollout judged by the pair's
predicate. One trial at the centre of the placement region per pair, and one unseen instance per
skill. Success rates are measured by ``benchmarks/bench_skills.py``, never here."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from binomap_core import plugins
from binomap_core.benchmark.episode import run_episode, trial_scene
from binomap_core.benchmark.learning import learn_for_bench
from binomap_core.execution import RolloutRunner
from binomap_core.nominal import TrialPlacement
from binomap_core.objects import get_category
from binomap_core.tasks import get_task_pair

PAIRS = (
    "poking-cup",
    "poking-mug",
    "pivoting-bowl",
    "pivoting-box",
    "pivoting-bottle",
    "pushing-heavy_basket",
    "wrapping-ball",
    "wrapping-basket",
)
UNSEEN = {
    "poking-mug": "wide",
    "pivoting-bottle": "litre",
    "pushing-heavy_basket": "wide",
    "wrapping-ball": "small",
}
"""One unseen instance per skill (poking, pivoting, pushing, wrapping), run after that pair's base."""


@pytest.fixture(scope="module")
def runner() -> Iterator[RolloutRunner]:
    r = RolloutRunner(plugins.get("robot", "dual_panda"))
    yield r
    r.close()


def test_the_pairs_cover_every_task_pair_and_skill() -> None:
    assert set(PAIRS) == set(plugins.registry("task_pair").names())
    assert {get_task_pair(p).skill for p in UNSEEN} == {get_task_pair(p).skill for p in PAIRS}


@pytest.mark.parametrize("name", PAIRS)
def test_a_learned_primitive_succeeds_on_its_pair(name: str, runner: RolloutRunner) -> None:
    pair = get_task_pair(name)
    primitive = learn_for_bench(pair.skill, pair.category, "dual_panda", 0)
    assert any(step.success for step in primitive.provenance.contact_adjustment), "stage 2 verified nothing"
    category = get_category(pair.category)
    sizes = [("base", "instance")] + ([(UNSEEN[name], "both")] if name in UNSEEN else [])
    for size, level in sizes:
        scene = trial_scene(pair, category.resolve_size(size), TrialPlacement(0.0, 0.0, 0.0), "dual_panda")
        result = run_episode(runner, primitive, scene, None, "sim", 0, level).result
        assert result.success, f"{name} on the {size} instance: {result.failure_reason}"
