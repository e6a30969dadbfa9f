"""Test-only primitives for the execute / bench tests, and the test of that support.

Learning from a synthetic demonstration is the benchmark's own path; these tests exercise the
execution and benchmark mechanics with a primitive built from a task pair's nominal motion (its
base instance at the task-frame origin) and the perceived o_base, which is legitimate as a TEST
fixture only: skills at run time use learned and adapted primitives.
"""

from __future__ import annotations

from pathlib import Path

from binomap_core import plugins
from binomap_core.io import save_model
from binomap_core.models import BimanualPrimitive
from binomap_core.nominal.model import TrialPlacement, get_nominal_motion
from binomap_core.objects import get_category
from binomap_core.perception.scene import perceive_scene_object
from binomap_core.runtime.benchmark.episode import trial_scene
from binomap_core.scenes.model import SceneFile

ORIGIN = TrialPlacement(0.0, 0.0, 0.0)
FIXTURE_PAIR = "wrapping-ball"
"""The pair of the fixture primitive."""


def fixture_primitive(pair_name: str = FIXTURE_PAIR) -> BimanualPrimitive:
    """The nominal motion of ``pair_name`` on the base instance at the origin, with o_base attached."""
    pair = plugins.get("task_pair", pair_name)
    base = get_category(pair.category).resolve_size("base")
    primitive = get_nominal_motion(pair.name).build(base.size, ORIGIN)
    seen = perceive_scene_object(trial_scene(pair, base, ORIGIN, "dual_panda"), None, "sim", 0)
    return primitive.model_copy(update={"base_cloud": seen.cloud})


def scene_file(
    tmp: Path, placement: TrialPlacement, size: str = "base", pair_name: str = FIXTURE_PAIR
) -> Path:
    """A scene file holding the pair's object of instance ``size`` at ``placement``."""
    pair = plugins.get("task_pair", pair_name)
    scene: SceneFile = trial_scene(
        pair, get_category(pair.category).resolve_size(size), placement, "dual_panda"
    )
    path = tmp / f"scene-{size}-{placement.x:+.3f}-{placement.y:+.3f}.json"
    save_model(scene, path, force=True)
    return path


def test_fixture_primitive_carries_o_base_centred_on_the_origin() -> None:
    prim = fixture_primitive()
    assert prim.skill == "wrapping"
    assert prim.base_cloud is not None and len(prim.base_cloud) > 1000
    centre = 0.5 * (prim.base_cloud.min(axis=0) + prim.base_cloud.max(axis=0))
    assert abs(centre[0]) < 0.01 and abs(centre[1]) < 0.01
