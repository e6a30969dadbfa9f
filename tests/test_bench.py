"""The benchmark's mechanics: trial plans, scenes of trials, the series in one or several processes,
and ``binomap bench``'s inputs and result keys. No success rate is asserted."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from binomap_core import plugins
from binomap_core.errors import InputError
from binomap_core.io import load_model, save_model
from binomap_core.models import BimanualPrimitive
from binomap_core.models.outcome import Outcome
from binomap_core.models.primitive import ContactAdjustmentStep
from binomap_core.nominal.model import TrialPlacement
from binomap_core.objects import get_category
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.benchmark.episode import scene_trial, trial_scene
from binomap_core.runtime.benchmark.learning import ablations_of, learn_for_bench
from binomap_core.runtime.benchmark.plan import bench_sizes, plan_trials
from binomap_core.runtime.benchmark.record import PrimitiveRecord, learned_primitive_path, primitive_sha256
from binomap_core.runtime.benchmark.series import SeriesJob, run_bench
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.doctor import dist_version
from binomap_core.runtime.execution.trials import trial_seeds
from tests.conftest import RESULT_KEYS, TRIAL_KEYS
from tests.test_bench_support import FIXTURE_PAIR, fixture_primitive


def _one_ball_trial(primitive: Path) -> list[str]:
    """``binomap bench`` of one wrapping-ball trial with the given primitive file."""
    return [
        "bench",
        "--skill",
        "wrapping",
        "--object",
        "ball",
        "--trials",
        "1",
        "--primitive",
        str(primitive),
    ]


@pytest.fixture(scope="session")
def bench_primitive() -> BimanualPrimitive:
    return fixture_primitive()


@pytest.fixture(scope="session")
def primitive_file(bench_primitive: BimanualPrimitive, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("bench") / "primitive.json"
    save_model(bench_primitive, path)
    return path


def test_instance_level_uses_the_base_instance_only() -> None:
    pair = plugins.get("task_pair", "pivoting-bowl")
    assert [s.name for s in bench_sizes(pair, "instance")] == ["base"]
    with pytest.raises(InputError, match="category level only"):
        bench_sizes(pair, "instance", ["small"])


def test_category_level_never_uses_the_base_instance() -> None:
    pair = plugins.get("task_pair", "pivoting-bowl")
    names = [s.name for s in bench_sizes(pair, "category")]
    assert "base" not in names and set(names) == set(get_category("bowl").instances) - {"base"}
    with pytest.raises(InputError, match="never uses the base"):
        bench_sizes(pair, "category", ["small", "base"])
    custom = bench_sizes(pair, "category", [{"radius": 0.09, "height": 0.065}])
    assert custom[0].size == {"radius": 0.09, "height": 0.065, "wall": 0.003}


def test_plans_are_seeded_size_major_and_within_the_placement_range() -> None:
    pair = plugins.get("task_pair", "wrapping-basket")
    sizes = bench_sizes(pair, "category", ["small", "deep"])
    plan = plan_trials(pair, sizes, 3, seed=7)
    assert plan == plan_trials(pair, sizes, 3, seed=7)
    assert plan != plan_trials(pair, sizes, 3, seed=8)
    assert [t.seed for t in plan] == trial_seeds(7, 6)
    assert [t.size.name for t in plan] == ["small"] * 3 + ["deep"] * 3
    assert all(pair.placements.contains(t.placement) for t in plan)
    assert len({(t.placement.x, t.placement.y) for t in plan}) == 6
    with pytest.raises(InputError):
        plan_trials(pair, sizes, 0, seed=7)


def test_a_trial_scene_describes_its_trial() -> None:
    pair = plugins.get("task_pair", "pivoting-box")
    size = get_category("box").resolve_size("small")
    placement = TrialPlacement(0.012, -0.021, 0.2)
    trial = scene_trial(trial_scene(pair, size, placement, "dual_panda"), "pivoting")
    assert trial.pair.name == "pivoting-box"
    assert trial.size.size == size.size
    assert math.isclose(trial.placement.x, 0.012, abs_tol=1e-12)
    assert math.isclose(trial.placement.y, -0.021, abs_tol=1e-12)
    assert trial.placement.yaw == 0.2


def test_a_scene_whose_object_state_differs_from_the_pair_is_refused() -> None:
    pair = plugins.get("task_pair", "pivoting-bowl")
    scene = trial_scene(
        pair, get_category("bowl").resolve_size("base"), TrialPlacement(0, 0, 0), "dual_panda"
    )
    upright = scene.model_copy(update={"objects": [scene.objects[0].model_copy(update={"state": "upright"})]})
    with pytest.raises(InputError, match="starts 'inverted'"):
        scene_trial(upright, "pivoting")
    with pytest.raises(InputError, match="no object 'mug'"):
        scene_trial(scene, "pivoting", "mug")


def test_learn_for_bench_refuses_an_unknown_ablation() -> None:
    with pytest.raises(InputError, match="unknown ablation"):
        learn_for_bench("pivoting", "bowl", "dual_panda", 0, "everything")


def _pose_ok(pose: dict[str, list[float]]) -> bool:
    return len(pose["position"]) == 3 and math.isclose(
        float(np.linalg.norm(pose["quaternion"])), 1.0, abs_tol=1e-6
    )


def test_a_series_gives_the_same_trials_in_one_process_or_two(bench_primitive: BimanualPrimitive) -> None:
    pair = plugins.get("task_pair", FIXTURE_PAIR)
    plan = plan_trials(pair, bench_sizes(pair, "instance"), 2, seed=3)
    job = SeriesJob(bench_primitive, pair.name, "dual_panda", "instance")
    one = run_bench(job, plan, workers=1).to_dict()
    two = run_bench(job, plan, workers=2).to_dict()
    assert set(one) >= RESULT_KEYS and one["trials"] == 2 and one["level"] == "instance"
    for a, b in zip(one["per_trial"], two["per_trial"], strict=True):
        assert set(a) >= TRIAL_KEYS
        assert {k: v for k, v in a.items() if k != "wall_s"} == {k: v for k, v in b.items() if k != "wall_s"}
        assert _pose_ok(a["initial_object_pose"]) and _pose_ok(a["final_object_pose"])
        # The object was spawned at the planned placement (link frame, robot world = task frame + offset).
        origin = plugins.get("robot", "dual_panda").task_to_world()[:3, 3]
        xy = np.asarray(a["initial_object_pose"]["position"][:2]) - origin[:2]
        assert np.allclose(xy, [a["placement"]["x"], a["placement"]["y"]], atol=5e-3)
    assert one["successes"] == sum(t["success"] for t in one["per_trial"])


def test_bench_cli_runs_a_given_primitive_and_writes_the_result(primitive_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    code = main([*_one_ball_trial(primitive_file), "--seed", "5", "--out", str(out)])
    assert code == 0
    data = json.loads(out.read_text())
    assert set(data) >= RESULT_KEYS and data["trials"] == 1 and data["robot"] == "dual_panda"
    # the designed fixture motion records no learning: no ablation list, and no learning time
    assert data["primitive"] == {
        "sha256": primitive_sha256(load_model(BimanualPrimitive, primitive_file)),
        "path": str(primitive_file),
        "learned": False,
    }
    assert data["load_s"] >= 0.0 and "learn_s" not in data and "ablate" not in data
    assert not learned_primitive_path(out).exists()
    assert data["per_trial"][0]["seed"] == trial_seeds(5, 1)[0]
    assert data["success_rate"] == data["successes"] / data["trials"]
    packages = data["environment"]["packages"]
    assert packages["pybullet"] == "3.2.7" and packages["placo"] == "0.10.2"
    assert packages["numpy"] == np.__version__ and data["environment"]["cpu"]


def test_bench_cli_learns_from_a_synthetic_demo_then_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The adjust_contact ablation keeps learning fast (no Eq. 4 at all: the smoothed primitive runs as
    # it is, so it carries no adjustment history and is not verified); the rest of the path
    # (synthetic demo, stages 1-2, stage 3, execution, judging) is the benchmark's own.
    out = tmp_path / "bench.json"
    code = main(["bench", "--skill", "wrapping", "--object", "ball", "--trials", "1", "--ablate", "adjust_contact",
                 "--out", str(out)])  # fmt: skip
    assert code == 0
    data = json.loads(out.read_text())
    kept = tmp_path / "bench.primitive.json"
    assert data["primitive"] == {
        "sha256": primitive_sha256(load_model(BimanualPrimitive, kept)),
        "path": str(kept),
        "learned": True,
        "ablated": ["adjust_contact"],
    }
    assert data["learn_s"] > 0.0 and "load_s" not in data
    assert data["contact_adjustment"] == [] and not data["learn_verified"]
    assert set(data["per_trial"][0]) >= TRIAL_KEYS
    # a row that runs the kept primitive (--primitive) records the same hash and its ablation
    reread = PrimitiveRecord.of(load_model(BimanualPrimitive, kept), kept, learned=False)
    assert reread.to_dict() == {**data["primitive"], "learned": False}
    # the kept primitive is never overwritten without --force, and that is known before learning
    assert main(["bench", "--skill", "wrapping", "--object", "ball", "--trials", "1", "--out",
                 str(tmp_path / "bench.txt")]) == 2  # fmt: skip
    assert f"{kept}: exists already" in capsys.readouterr().err


def test_the_ablations_are_read_from_the_primitive(bench_primitive: BimanualPrimitive) -> None:
    assert ablations_of(bench_primitive) is None
    refine = {"smooth_points": True, "smooth_pose": True}

    def learned(**settings: dict[str, object]) -> BimanualPrimitive:
        provenance = bench_primitive.provenance.model_copy(update={"stage_settings": settings})
        return bench_primitive.model_copy(update={"provenance": provenance})

    full = learned(extract={"map_points": True}, refine=refine, contact={"d1_m": 0.005})
    assert ablations_of(full) == ()
    assert ablations_of(learned(extract={"map_points": True}, refine=refine)) == ("adjust_contact",)
    assert ablations_of(
        learned(extract={"map_points": False}, refine={**refine, "smooth_pose": False}, contact={})
    ) == ("map_points", "smooth_pose")


def test_the_primitive_hash_is_its_contents_whatever_the_file(
    bench_primitive: BimanualPrimitive, tmp_path: Path
) -> None:
    digest = primitive_sha256(bench_primitive)
    for sidecar in (False, True):
        path = tmp_path / f"p{sidecar}.json"
        save_model(bench_primitive, path, sidecar=sidecar)
        assert primitive_sha256(load_model(BimanualPrimitive, path)) == digest
    moved = bench_primitive.model_copy(
        update={"hyperparameters": {**bench_primitive.hyperparameters, "d1_m": 0.004}}
    )
    assert primitive_sha256(moved) != digest


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--size", "small"], "category level only"),
        (["--level", "category", "--size", "base"], "never uses the base"),
        (["--ablate", "adjust_contact"], "cannot be combined"),
        (["--workers", "0"], "--workers"),
    ],
)
def test_bench_cli_refuses_bad_input_with_exit_2(
    primitive_file: Path, extra: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main([*_one_ball_trial(primitive_file), *extra])
    assert code == 2
    assert message in capsys.readouterr().err


def test_bench_cli_refuses_an_unknown_pair(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--skill", "wrapping", "--object", "mug", "--trials", "1"]) == 2
    assert "wrapping-mug" in capsys.readouterr().err


def test_a_perception_failure_fails_the_trial_without_physics(
    bench_primitive: BimanualPrimitive, monkeypatch: pytest.MonkeyPatch
) -> None:
    import binomap_core.runtime.benchmark.episode as episode
    from binomap_core.errors import PerceptionError

    def blind(*args: object, **kwargs: object) -> None:
        raise PerceptionError("no object pixels")

    monkeypatch.setattr(episode, "perceive_scene_object", blind)
    pair = plugins.get("task_pair", FIXTURE_PAIR)
    placement = TrialPlacement(0.01, 0.0, 0.0)
    scene = trial_scene(pair, get_category("ball").resolve_size("base"), placement, "dual_panda")
    runner = episode.RolloutRunner(plugins.get("robot", "dual_panda"))
    out = episode.run_episode(runner, bench_primitive, scene, seed=4)
    assert not out.result.success and out.result.failure_reason.startswith("perception failed")
    assert out.result.outcome is Outcome.PERCEPTION_FAILED
    assert out.result.evidence.message == "no object pixels"
    assert out.adapt_record == {} and out.result.seed == 4
    assert out.result.initial_object_pose == out.result.final_object_pose
    origin = plugins.get("robot", "dual_panda").task_to_world()[:3, 3]
    assert abs(out.result.initial_object_pose.position[0] - origin[0] - 0.01) < 1e-9


def test_only_learned_primitives_get_the_verifiers_lead(bench_primitive: BimanualPrimitive) -> None:
    from binomap_core.models import ContactAdjustmentStep
    from binomap_core.runtime.benchmark.episode import executed_motion

    assert executed_motion(bench_primitive) is bench_primitive
    step = ContactAdjustmentStep(k=1, distance_m=0.005, scale=1.0, success=True, reason="")
    learned = bench_primitive.model_copy(
        update={"provenance": bench_primitive.provenance.model_copy(update={"contact_adjustment": [step]})}
    )
    from binomap_planners.leads import LeadSettings

    led = executed_motion(learned)
    n = LeadSettings().samples
    assert len(led.times) == len(learned.times) + 3 * n  # in; then out and up
    assert np.allclose(led.left.positions[n : -2 * n], learned.left.positions)


def test_the_environment_names_a_missing_package_as_none() -> None:
    assert dist_version("no-such-distribution-binomap") is None
    assert set(environment.describe()["packages"]) == set(environment.OUTCOME_PACKAGES)


def test_bench_refuses_an_unverified_primitive_unless_allowed(
    bench_primitive: BimanualPrimitive, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    failed = [
        ContactAdjustmentStep(
            k=k, distance_m=0.03 - 0.005 * k, scale=1.0, success=False, reason="over-compression (300 N)"
        )
        for k in (1, 2)
    ]
    unverified = bench_primitive.model_copy(
        update={"provenance": bench_primitive.provenance.model_copy(update={"contact_adjustment": failed})}
    )
    path = tmp_path / "unverified.json"
    save_model(unverified, path)
    argv = _one_ball_trial(path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "not verified" in err and "2 iteration(s)" in err and "over-compression (300 N)" in err
    assert str(path) in err and "--allow-unverified" in err and "Traceback" not in err
    out = tmp_path / "bench.json"
    assert main([*argv, "--allow-unverified", "--out", str(out)]) in (0, 1)
    data = json.loads(out.read_text())
    assert data["ran_unverified"] is True and data["learn_verified"] is False and data["trials"] == 1


def test_a_primitive_without_a_contact_adjustment_is_not_called_unverified(
    primitive_file: Path, tmp_path: Path
) -> None:
    out = tmp_path / "bench.json"
    assert main([*_one_ball_trial(primitive_file), "--out", str(out)]) in (0, 1)
    assert json.loads(out.read_text())["ran_unverified"] is False
