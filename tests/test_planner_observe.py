"""The scene as a planner sees it: each object judged from its settled physics pose with the
``sim`` backend, the state names of the task pairs, and objects found by text queries with another
backend, named ``<category>_<k>`` and matched to the scene objects a task names."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from binomap_core.errors import ConfigError, InputError, PerceptionError
from binomap_core.perception import PerceptionRequest, PerceptionResult
from binomap_core.perception.sim import SimBackend
from binomap_core.runtime.compose import Catalog
from binomap_core.runtime.instruct import SceneObservation
from binomap_core.runtime.instruct import observe as observe_module
from binomap_core.runtime.instruct.observe import judged_state, observe

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "tasks"
CATALOG = Catalog.build()


@pytest.fixture(scope="session")
def mug_and_pitcher() -> SceneObservation:
    """The one real observation: the error-recovery scene settled in PyBullet."""
    return observe(EXAMPLES / "mug_and_pitcher.yaml")


def test_the_sim_backend_judges_each_object_from_its_settled_pose(mug_and_pitcher: SceneObservation) -> None:
    seen = mug_and_pitcher
    assert (seen.robot, seen.backend) == ("dual_panda", "sim")
    mug, pitcher = seen.named("mug"), seen.named("pitcher")
    assert mug is not None and pitcher is not None
    assert (mug.state, mug.size, mug.colour, mug.task_name) == ("toppled", "base", "white", "mug")
    assert pitcher.state == "upright" and pitcher.category == "pitcher"
    assert np.allclose(pitcher.position_xy_m, (0.70, -0.13), atol=0.005)
    assert pitcher.extent_m[2] == pytest.approx(0.150, abs=0.002)  # its height, standing
    assert mug.extent_m[2] < mug.extent_m[0]  # lying on its side
    assert seen.image is not None and seen.image.dtype == np.uint8 and seen.image.shape[2] == 3


def _pose(rotation: Rotation) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rotation.as_matrix()
    return T


@pytest.mark.parametrize(
    ("category", "rotation", "declared", "state"),
    [
        ("bowl", Rotation.identity(), "inverted", "upright"),
        ("bowl", Rotation.from_euler("xz", [math.pi, 0.7]), "upright", "inverted"),
        ("cup", Rotation.from_euler("xz", [math.pi / 2, 1.2]), "upright", "toppled"),
        ("bottle", Rotation.from_euler("x", math.pi / 2), "upright", "lying"),
        ("box", Rotation.from_euler("y", math.pi / 2), "upright", "face_down"),
        ("ball", Rotation.from_euler("x", math.pi / 2), "toppled", "toppled"),
        ("ball", Rotation.from_euler("x", math.pi / 2), "upright", "lying"),
        ("bowl", Rotation.from_euler("x", math.radians(45)), "upright", "tilted"),
    ],
)
def test_a_pose_is_named_as_the_task_pairs_name_it(
    category: str, rotation: Rotation, declared: str, state: str
) -> None:
    assert judged_state(_pose(rotation), category, declared, CATALOG) == state


def test_unknown_robot_backend_and_scene_are_refused_before_anything_is_built(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="did you mean 'dual_panda'"):
        observe(EXAMPLES / "toppled_cup.yaml", robot="dual_pand")
    with pytest.raises(ConfigError, match="unknown perception backend 'vlmm'"):
        observe(EXAMPLES / "toppled_cup.yaml", backend="vlmm")
    with pytest.raises(InputError, match="no such file"):
        observe(tmp_path / "nope.yaml")


class _ByCategory(SimBackend):
    """A text backend for the test: the query ``cup`` finds the body labelled ``cup`` (the
    simulator's segmentation), other queries nothing."""

    name = "by_category"

    def perceive(self, request: PerceptionRequest) -> PerceptionResult:
        if request.query != "cup":
            raise PerceptionError(f"no {request.query}")
        found = super().perceive(
            PerceptionRequest(request.frames, "cup", request.labels, occluded=request.occluded)
        )
        return PerceptionResult(request.query, self.name, found.masks, found.cloud)


def test_another_backend_names_what_it_finds_and_matches_it_to_a_scene_object(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(observe_module, "get_backend", lambda name: _ByCategory())
    seen = observe(EXAMPLES / "toppled_cup.yaml", backend="geometric", image=False)
    assert [o.name for o in seen.objects] == ["cup_1"]  # asked again with it left out: nothing more
    (cup,) = seen.objects
    assert (cup.category, cup.task_name, cup.state, cup.size, cup.colour) == (
        "cup",
        "cup",
        "toppled",
        None,
        "blue",
    )
    assert np.allclose(cup.position_xy_m, (0.55, -0.0475), atol=0.01)  # the middle of what was seen:
    # the toppled cup's bottom stands at its placement (0.55, 0), its mouth 9.5 cm along -y
