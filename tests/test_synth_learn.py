"""The synthetic demonstrator, the ``sim`` verifier and ``binomap learn`` (one physics run in the suite)."""

from __future__ import annotations

import builtins
import io
import json
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from binomap_core import plugins
from binomap_core.demo.ground_truth import MASKS_DIR, trajectory_errors
from binomap_core.demo.loader import load_demo
from binomap_core.io import load_model
from binomap_core.models import BimanualPrimitive, PoseTrajectory
from binomap_core.models.outcome import Outcome
from binomap_core.nominal.model import NominalMotion, TrialPlacement, get_nominal_motion
from binomap_core.objects import get_category
from binomap_core.runtime.benchmark.learning import UnverifiedContact
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.demo_synth import SynthResult, synthesize
from binomap_core.runtime.execution.results import ObjectPose, TrialResult
from binomap_core.runtime.learn import learn, skill_settings
from binomap_core.runtime.learn_truth import ground_truth_report
from binomap_core.runtime.sim_verifier import SimVerifier, base_placement, twin_sizes
from binomap_core.stages.extract import extract
from binomap_core.stages.refine import refine
from binomap_core.verifiers import Verdict
from binomap_planners.leads import with_lead

PAIRS = ("wrapping-ball", "pivoting-box", "wrapping-basket")


@pytest.fixture(scope="session")
def synth_demos(tmp_path_factory: pytest.TempPathFactory) -> dict[str, SynthResult]:
    root = tmp_path_factory.mktemp("synth")
    return {pair: synthesize(pair, root / pair, seed=1) for pair in PAIRS}


@pytest.mark.parametrize("pair", PAIRS)
def test_synth_extract_refine_meets_the_accuracy_targets(
    synth_demos: dict[str, SynthResult], pair: str
) -> None:
    synth = synth_demos[pair]
    coarse = extract(load_demo(synth.folder))
    task = plugins.get("task_pair", pair)
    refined = refine(coarse, skill_settings(task.skill, task.category)).smoothed
    raw = trajectory_errors(synth.truth, {a: coarse.arm(a) for a in ("left", "right")})
    ref = trajectory_errors(synth.truth, {a: refined.arm(a) for a in ("left", "right")})
    assert ref.position_rmse_m <= 0.003 and ref.orientation_rmse_deg <= 5.0, (raw, ref)
    assert ref.position_rmse_m < raw.position_rmse_m and ref.orientation_rmse_deg < raw.orientation_rmse_deg
    assert 0.003 <= raw.position_rmse_m <= 0.015 and 5.0 <= raw.orientation_rmse_deg <= 15.0, raw
    assert coarse.relabelled > 0  # the mislabels were undone by continuity


def test_synth_writes_the_gap_and_noise_it_claims(synth_demos: dict[str, SynthResult]) -> None:
    synth = synth_demos["wrapping-ball"]
    demo = load_demo(synth.folder)
    assert demo.meta.object_category == "ball"
    written = json.loads((synth.folder / "demo.json").read_text())
    assert not {"object_size", "object_placement", "has_masks"} & set(written)  # a recording's fields only
    assert synth.truth.size == {"radius": 0.09} and synth.truth.placement.x == 0.0
    assert synth.truth.mask(synth.folder, demo.meta.t_s).sum() > 1000
    assert not (synth.folder / "frames" / "mask_0000.png").exists()
    assert demo.meta.t_s == synth.truth.t_s and 0 < synth.truth.t_s < synth.truth.t_e < demo.meta.n_frames - 1
    for gap in synth.truth.gaps.values():
        assert 0.006 <= abs(gap.along_line_m) <= 0.015
    # the human contact is off the robot's by the gap at first contact
    nominal_start = synth.nominal.left.positions
    truth = synth.truth.left
    assert truth is not None
    offset = np.linalg.norm(truth.positions - nominal_start[0], axis=1).min()
    assert offset > 0.004
    # tracker 3D is non-metric: the hand spans more than a real hand
    hand = demo.hands.frames[0][0].joints_3d
    assert np.ptp(hand, axis=0).max() > 0.25


def test_synth_is_deterministic(synth_demos: dict[str, SynthResult], tmp_path: Path) -> None:
    again = synthesize("wrapping-ball", tmp_path / "again", seed=1)
    assert again.truth == synth_demos["wrapping-ball"].truth
    assert (again.folder / "hands.json").read_bytes() == (
        synth_demos["wrapping-ball"].folder / "hands.json"
    ).read_bytes()


def _poking_motion() -> NominalMotion:
    """A stand-in single-arm motion (the right hand pushes at the box, the left rests)."""
    box = get_nominal_motion("pivoting-box")

    def build(size: Mapping[str, float], placement: TrialPlacement) -> BimanualPrimitive:
        prim = box.build(get_category("box").base, placement)
        left = prim.left
        n = len(left.times)
        still = PoseTrajectory(
            times=left.times,
            positions=np.tile(left.positions[0] + [0.0, 0.1, 0.0], (n, 1)),
            quaternions=np.tile(left.quaternions[0], (n, 1)),
        )
        return prim.model_copy(
            update={"left": still, "skill": "poking", "primary_arm": "right", "category": "single_arm"}
        )

    return NominalMotion("poking-cup", build)


def test_idle_hand_of_a_single_arm_skill(tmp_path: Path) -> None:
    synth = synthesize("poking-cup", tmp_path / "poke", seed=2, motion=_poking_motion())
    demo = load_demo(synth.folder)
    assert demo.meta.active_hands == ["right"]
    assert synth.truth.gaps["left"].idle and synth.truth.left is None
    assert max(len(f) for f in demo.hands.frames) == 2  # the idle hand is seen
    coarse = extract(demo)
    assert coarse.left is None and coarse.right is not None
    refined = refine(coarse).refined
    err = trajectory_errors(synth.truth, {"right": refined.right})
    assert err.position_rmse_m <= 0.003 and err.orientation_rmse_deg <= 5.0


def test_learn_never_opens_the_ground_truth(
    synth_demos: dict[str, SynthResult], monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = synth_demos["wrapping-ball"].folder.resolve()
    truth = (folder / "ground_truth.json", folder / MASKS_DIR)
    opened: list[Path] = []

    def spy(real: Callable[..., Any]) -> Callable[..., Any]:
        def wrapped(file: Any, *args: Any, **kwargs: Any) -> Any:
            if isinstance(file, str | bytes | os.PathLike):
                opened.append(Path(os.fsdecode(file)).resolve())
            return real(file, *args, **kwargs)

        return wrapped

    real_path_open = Path.open

    def path_open(self: Path, *args: Any, **kwargs: Any) -> Any:
        opened.append(self.resolve())
        return real_path_open(self, *args, **kwargs)

    for module, name in ((builtins, "open"), (io, "open"), (os, "open"), (cv2, "imread"), (np, "load")):
        monkeypatch.setattr(module, name, spy(getattr(module, name)))
    monkeypatch.setattr(Path, "open", path_open)

    def read_truth() -> list[Path]:
        return [p for p in opened if any(p == t or t in p.parents for t in truth)]

    result = learn(folder, UnverifiedContact())
    assert any(p.name == "demo.json" for p in opened) and any(p.name.startswith("depth_") for p in opened)
    assert read_truth() == [], "learn opened the ground truth"
    assert ground_truth_report(folder, result) is not None
    assert read_truth(), "the spies see the ground truth opened"


def test_lead_in_and_out_wrap_the_candidate(synth_demos: dict[str, SynthResult]) -> None:
    prim = synth_demos["wrapping-ball"].nominal
    led = with_lead(prim)
    n = len(led.times) - len(prim.times)
    assert n > 0 and np.all(np.diff(led.times) > 0)
    start = led.left.positions[0] - prim.left.positions[0]
    assert np.linalg.norm(start) == pytest.approx(0.03, abs=1e-6) and start[1] > 0  # outwards (+y)
    # the lead-out lets go sideways before it rises: no lift while the hand may still touch
    samples = n // 3  # lead-in, lead-out sideways, lead-out up
    out_end = led.left.positions[samples + len(prim.times) + samples - 1]
    last = prim.left.positions[-1]
    assert out_end[2] == pytest.approx(last[2], abs=1e-9) and out_end[1] - last[1] == pytest.approx(
        0.03, abs=1e-6
    )
    assert led.left.positions[-1] - last == pytest.approx([0.0, 0.03, 0.03], abs=1e-6)
    assert base_placement(prim).x == pytest.approx(0.0)
    assert isinstance(plugins.get("contact_verifier", "sim"), SimVerifier)


def test_learn_writes_primitive_report_and_plot(synth_demos: dict[str, SynthResult], tmp_path: Path) -> None:
    out = tmp_path / "prim.json"
    code = main(
        ["learn", str(synth_demos["wrapping-ball"].folder), "--out", str(out), "--max-iterations", "2"]
    )
    assert code in (0, 1)  # 1: the adjustment ran but no candidate succeeded
    prim = load_model(BimanualPrimitive, out)
    assert prim.base_cloud is not None and len(prim.base_cloud) > 100
    assert 1 <= len(prim.provenance.contact_adjustment) <= 2
    report = json.loads(out.with_suffix(".report.json").read_text())
    assert set(report["timings_s"]) >= {"stage1_extract", "stage2_smooth", "stage2_contact"}
    assert report["ground_truth"]["refined"]["position_rmse_m"] <= 0.003
    place = report["ground_truth"]["object"]["placement_error"]
    assert abs(place["x_m"]) < 0.005 and abs(place["y_m"]) < 0.005  # estimated from the demo's view
    assert abs(report["ground_truth"]["object"]["size_error_m"]["radius"]) < 0.006
    assert prim.base_object.size == report["object"]["size"]  # the verifier's twin is the estimate
    assert base_placement(prim).x == pytest.approx(report["object"]["placement"]["x"])
    assert (
        report["ground_truth"]["raw"]["position_rmse_m"]
        > report["ground_truth"]["refined"]["position_rmse_m"]
    )
    assert [s["k"] for s in report["contact_adjustment"]] == list(
        range(1, len(report["contact_adjustment"]) + 1)
    )
    assert out.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["learn", str(synth_demos["wrapping-ball"].folder), "--out", str(out)]) == 2  # no --force


def test_the_verifier_checks_twins_larger_and_smaller_than_the_estimate(
    synth_demos: dict[str, SynthResult],
) -> None:
    box = synth_demos["pivoting-box"].nominal
    char = box.base_object.characteristic_dimension_m
    estimate, larger, smaller = twin_sizes(box, "box", (0.002, -0.002))
    assert dict(estimate) == dict(get_category("box").resolve_size(dict(box.base_object.size)).size)
    for name, value in estimate.items():  # every dimension scaled alike, the characteristic one by 2 mm
        assert larger[name] == pytest.approx(value * (1.0 + 0.002 / char), rel=1e-12)
        assert smaller[name] == pytest.approx(value * (1.0 - 0.002 / char), rel=1e-12)
    verifier = SimVerifier(workers=2)
    assert verifier.size_errors_m == (0.002, -0.002) and verifier.with_workers(1).size_errors_m == (
        0.002,
        -0.002,
    )
    pose = ObjectPose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    lying = Verdict.failed(Outcome.NOT_UPRIGHT, "not upright (90 deg)")
    result = TrialResult(0, {}, dict(smaller), lying, 0.0, pose, pose)
    verdict = verifier._failed(4, result)  # the 5th rollout: the second size, after 3 placements
    assert verdict.reason == "not upright (90 deg) with the twin 2.0 mm smaller"
    assert verdict.evidence.size_error_m == -0.002 and verdict.outcome is Outcome.NOT_UPRIGHT
    assert verifier._failed(1, result).evidence.offset_m == (0.015, -0.01)
    with pytest.raises(ValueError, match="size errors"):
        SimVerifier(size_errors_m=(0.03,))


def test_learning_with_a_worker_pool_gives_the_same_primitive(
    synth_demos: dict[str, SynthResult], tmp_path: Path
) -> None:
    demo = str(synth_demos["wrapping-ball"].folder)
    prims = []
    for workers in ("1", "2"):
        out = tmp_path / f"prim-{workers}.json"
        assert main(["learn", demo, "--out", str(out), "--max-iterations", "2", "--workers", workers]) in (
            0,
            1,
        )
        prims.append(load_model(BimanualPrimitive, out))
    alone, pooled = prims
    for arm in ("left", "right"):
        assert np.array_equal(alone.arm(arm).positions, pooled.arm(arm).positions)
    assert alone.provenance.contact_adjustment == pooled.provenance.contact_adjustment
    assert plugins.get("contact_verifier", "sim").workers == 1, "the registered verifier is left alone"
    out = str(tmp_path / "refused.json")
    assert main(["learn", demo, "--out", out, "--workers", "0"]) == 2
    assert main(["learn", demo, "--out", out, "--verifier", "manual", "--workers", "2"]) == 2
    with pytest.raises(ValueError, match="workers"):
        SimVerifier(workers=0)


def test_learn_hyper_overrides_are_checked_before_any_work(
    synth_demos: dict[str, SynthResult], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    demo, out = str(synth_demos["wrapping-ball"].folder), str(tmp_path / "p.json")
    for flag, words in (
        ("nonsense=1", "unknown hyperparameter"),
        ("face_grip=maybe", "valid boolean"),
        ("face_grip", "expected KEY=VALUE"),
    ):
        assert main(["learn", demo, "--out", out, "--hyper", flag]) == 2
        err = capsys.readouterr().err
        assert words in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not Path(out).exists()


def test_the_absent_arm_of_a_single_arm_skill_waits_above_its_own_side() -> None:
    from binomap_core.runtime.learn import IDLE_HEIGHT_M, _idle_pose

    pose = _idle_pose("left", np.array([0.02, -0.01, 0.05]))
    assert pose.position == pytest.approx([0.02, 0.28, IDLE_HEIGHT_M])
    approach = pose.matrix()[:3, 1]  # Algorithm 1's v_y
    assert approach == pytest.approx([0.0, 0.0, -1.0])  # pointing down, clear of the table
    assert _idle_pose("right", np.zeros(3)).position[1] < 0.0


def test_learn_refuses_a_perception_backend_a_demo_cannot_use(
    synth_demos: dict[str, SynthResult], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    demo = str(synth_demos["wrapping-ball"].folder)
    out = str(tmp_path / "p.json")
    assert main(["learn", demo, "--out", out, "--perception", "sim"]) == 2
    assert "use geometric or vlm" in capsys.readouterr().err
    assert main(["learn", demo, "--out", out, "--perception", "nosuch"]) == 2
