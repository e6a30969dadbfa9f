"""The grasp generator: antipodal grasps on perceived clouds of real category instances (the sim
backend's view of a robot-less scene), its checks, its bimanual mode and its plugin kind."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import ModuleType, SimpleNamespace

import numpy as np
import pytest

from binomap_adapters.robots.dual_panda import panda_arm
from binomap_core import plugins
from binomap_core.errors import ConfigError, InputError
from binomap_core.grasping import (
    GraspCandidate,
    GraspGenerator,
    GraspRequest,
    GraspSettings,
    GripperGeometry,
    get_generator,
)
from binomap_core.grasping.model import box_corners
from binomap_core.objects import get_category
from binomap_core.perception.scene import perceive_scene_object
from binomap_core.plugins import hookimpl
from binomap_core.runtime.cli.main import main
from binomap_core.scenes.model import PlacementRegion, SceneFile, SceneObject
from tests.test_committed_benchmarks import _bench as load_bench

GRIPPER = GripperGeometry.of_arm(panda_arm())
QUICK = GraspSettings(samples=100)


def _perceived(category: str, yaw_rad: float = 0.0) -> np.ndarray:
    """The sim backend's cloud of an upright base instance at the table's centre, turned
    ``yaw_rad`` [rad], in the task frame [m]."""
    scene = SceneFile(
        name="grasping",
        robot="dual_panda",
        objects=[
            SceneObject(
                name=category, category=category, position_xy_m=np.array([0.55, 0.0]), yaw_rad=yaw_rad
            )
        ],
        placement_region=PlacementRegion(x_min_m=0.48, x_max_m=0.62, y_min_m=-0.08, y_max_m=0.08),
    )
    return perceive_scene_object(scene).cloud


@pytest.fixture(scope="session")
def clouds() -> dict[str, np.ndarray]:
    """Perceived clouds of the bowl, the cup, the basket, the pitcher and the box (base instances, upright; the
    box turned so that the cameras, in front, see both of its thin sides: 40 mm along y, 140 mm
    along x)."""
    out = {name: _perceived(name) for name in ("bowl", "cup", "basket", "pitcher")}
    return {**out, "box": _perceived("box", math.pi / 2)}


def _tilt_deg(grasp: GraspCandidate) -> float:
    return math.degrees(math.acos(min(1.0, -float(grasp.approach[2]))))


def _radial(grasp: GraspCandidate) -> float:
    """|cos| of the angle between the closing axis and the horizontal radius through the contacts."""
    mid = grasp.contacts.mean(axis=0)[:2]
    return abs(float(grasp.closing[:2] @ mid / np.linalg.norm(mid)))


def _hand_points(grasp: GraspCandidate, points: np.ndarray, settings: GraspSettings) -> int:
    """Points of ``points`` inside the grasp's opened fingers or its palm, computed here from the
    geometry alone (not by the generator's code)."""
    local = (points - grasp.position) @ grasp.tcp_pose[:3, :3]
    boxes = [*GRIPPER.finger_boxes(grasp.width_m + settings.width_margin_m), GRIPPER.palm_box()]
    return sum(int(np.all((local >= b[0]) & (local <= b[1]), axis=1).sum()) for b in boxes)


def test_a_bowl_rim_is_pinched_from_above_across_the_wall(clouds: dict[str, np.ndarray]) -> None:
    grasps = get_generator().generate(GraspRequest(clouds["bowl"], GRIPPER, settings=QUICK))
    rim = [g for g in grasps if _tilt_deg(g) < 10.0 and _radial(g) > 0.95]
    assert len(rim) >= 5
    radius, wall = 0.080, 0.003
    for g in rim:
        inner, outer = np.sort(np.linalg.norm(g.contacts[:, :2], axis=1))
        assert inner < radius - wall < outer <= radius + 0.002  # one pad inside, one outside the wall
        assert wall - 0.001 <= g.width_m < 0.015  # the wall, slanting inwards below the rim
        assert g.contacts[:, 2].max() > 0.05  # near the rim (the bowl is 70 mm tall)
        assert 0.0 <= g.score <= 1.0 and set(g.terms) == {"friction", "verticality", "contact", "centre"}
    assert [g.score for g in grasps] == sorted((g.score for g in grasps), reverse=True)


def test_a_cup_wall_gives_its_thickness(clouds: dict[str, np.ndarray]) -> None:
    grasps = get_generator().generate(GraspRequest(clouds["cup"], GRIPPER, settings=QUICK))
    straight = [g for g in grasps if _tilt_deg(g) < 3.0 and _radial(g) > 0.98]
    assert len(straight) >= 5
    # 2.5 mm wall, plus the curved wall's sagitta over the 20 mm pad width (1.3 mm), plus noise
    assert all(0.0015 <= g.width_m <= 0.0055 for g in straight)


def test_side_grasps_hold_a_pitcher_round_its_body(clouds: dict[str, np.ndarray]) -> None:
    """With ``approach="side"`` every approach is horizontal and across the closing axis, and the
    62 mm pitcher is held round its body by some (the grasp a wrist turn pours from); from above,
    none approaches horizontally."""
    settings = GraspSettings(samples=200, approach="side")
    grasps = get_generator().generate(GraspRequest(clouds["pitcher"], GRIPPER, settings=settings))
    assert len(grasps) >= 5
    for g in grasps:
        assert abs(float(g.approach[2])) < 1e-9 and abs(float(g.approach @ g.closing)) < 1e-9
        assert g.width_m + settings.width_margin_m <= GRIPPER.max_opening_m + 1e-9
    assert any(0.055 < g.width_m < 0.068 for g in grasps)
    above = get_generator().generate(GraspRequest(clouds["pitcher"], GRIPPER, settings=QUICK))
    assert above and all(_tilt_deg(g) <= QUICK.max_tilt_deg + 1e-6 for g in above)


def test_no_grasp_closes_across_a_box_wider_than_the_opening(clouds: dict[str, np.ndarray]) -> None:
    cloud = clouds["box"]  # 140 mm wide along x, 40 mm thick along y
    assert np.ptp(cloud[:, 0]) > GRIPPER.max_opening_m + 0.05
    grasps = get_generator().generate(GraspRequest(cloud, GRIPPER, settings=QUICK))
    assert grasps, "the 40 mm thickness should be graspable"
    assert all(abs(g.closing[0]) < 0.9 for g in grasps)
    assert all(g.width_m + QUICK.width_margin_m <= GRIPPER.max_opening_m for g in grasps)
    spans = [float(np.linalg.norm(g.contacts[0] - g.contacts[1])) for g in grasps]
    assert max(spans) < GRIPPER.max_opening_m


def test_the_hand_keeps_clear_of_the_table(clouds: dict[str, np.ndarray]) -> None:
    low = clouds["box"][clouds["box"][:, 2] < 0.012]  # the bottom 12 mm of the box's walls
    assert GRIPPER.finger_depth_m / 2 > 0.012  # pads centred on any sample would reach below the table
    settings = GraspSettings(samples=100, table_clearance_m=0.005)
    grasps = get_generator().generate(GraspRequest(low, GRIPPER, settings=settings))
    assert grasps
    for g in grasps:
        boxes = [*GRIPPER.finger_boxes(g.width_m + settings.width_margin_m), GRIPPER.palm_box()]
        corners = np.concatenate([box_corners(b) for b in boxes]) @ g.tcp_pose[:3, :3].T + g.position
        assert corners[:, 2].min() >= settings.table_clearance_m - 1e-9
    # fingertips 15 mm above the table cannot reach walls 12 mm tall: every candidate is refused
    high = GraspSettings(samples=100, table_clearance_m=0.015)
    assert get_generator().generate(GraspRequest(low, GRIPPER, settings=high)) == []


def test_no_finger_or_palm_enters_an_obstacle(clouds: dict[str, np.ndarray]) -> None:
    cup = clouds["cup"]
    ys, zs = np.meshgrid(np.linspace(-0.06, 0.06, 61), np.linspace(0.0, 0.14, 71))
    plate = np.stack([np.full(ys.size, 0.05), ys.ravel(), zs.ravel()], axis=1)  # 10 mm beyond the wall at +x
    free = get_generator().generate(GraspRequest(cup, GRIPPER, settings=QUICK))
    blocked = [g for g in free if _hand_points(g, plate, QUICK) > 0]
    assert len(blocked) >= 10, "without the obstacle check these grasps would be returned"
    grasps = get_generator().generate(GraspRequest(cup, GRIPPER, obstacles=plate, settings=QUICK))
    assert grasps
    assert all(_hand_points(g, plate, QUICK) == 0 for g in grasps)
    assert all(_hand_points(g, cup, QUICK) == 0 for g in grasps)


def test_an_upright_basket_gives_pairs_on_opposite_walls(clouds: dict[str, np.ndarray]) -> None:
    cloud = clouds["basket"]
    pairs = get_generator().generate_pairs(GraspRequest(cloud, GRIPPER, settings=QUICK), limit=5)
    assert len(pairs) == 5
    centre, quarter = cloud.mean(axis=0), 0.25 * np.ptp(cloud[:, 1])
    for pair in pairs:
        assert pair.left.contacts.mean(axis=0)[1] >= centre[1] + quarter
        assert pair.right.contacts.mean(axis=0)[1] <= centre[1] - quarter
        assert abs(pair.left.closing[1]) > 0.85 and abs(pair.right.closing[1]) > 0.85
        assert 0.0 <= pair.score <= 1.0
    assert [p.score for p in pairs] == sorted((p.score for p in pairs), reverse=True)
    assert pairs[0].to_dict()["left"] == pairs[0].left.to_dict()
    assert pairs[0].left.to_dict()["tcp_pose"] == pairs[0].left.tcp_pose.tolist()


def test_the_same_seed_gives_the_same_grasps(clouds: dict[str, np.ndarray]) -> None:
    def poses(seed: int) -> list[np.ndarray]:
        request = GraspRequest(clouds["cup"], GRIPPER, settings=GraspSettings(samples=40, seed=seed))
        return [g.tcp_pose for g in get_generator().generate(request)]

    first, again, other = poses(3), poses(3), poses(4)
    assert (
        first
        and len(first) == len(again)
        and all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    )
    assert len(first) != len(other) or not all(
        np.array_equal(a, b) for a, b in zip(first, other, strict=True)
    )


def test_bad_clouds_and_settings_name_the_field() -> None:
    cloud = np.zeros((20, 3))
    cloud[4, 1] = np.nan
    with pytest.raises(InputError, match="cloud") as info:
        GraspRequest(cloud, GRIPPER)
    assert info.value.field == "cloud"
    with pytest.raises(InputError) as info:
        GraspRequest(np.zeros((20, 3)), GRIPPER, obstacles=np.full((2, 3), np.inf))
    assert info.value.field == "obstacles"
    with pytest.raises(InputError, match="empty") as info:
        GraspRequest(np.empty((0, 3)), GRIPPER)
    assert info.value.field == "cloud"
    with pytest.raises(ConfigError) as cfg:
        GraspSettings(friction=0.0)
    assert cfg.value.field == "friction"
    with pytest.raises(ConfigError):
        GraspSettings(max_tilt_deg=120.0)


def test_the_generator_is_a_listed_plugin(capsys: pytest.CaptureFixture[str]) -> None:
    assert plugins.get("grasp_generator", "antipodal") is get_generator()
    assert main(["plugins"]) == 0
    listing = capsys.readouterr().out
    assert any(line.split()[:2] == ["grasp_generator", "antipodal"] for line in listing.splitlines())


class _Centre(GraspGenerator):
    """A generator from a plugin: one top-down grasp over the cloud's centroid."""

    name = "centre"

    def generate(self, request: GraspRequest) -> list[GraspCandidate]:
        pose = np.eye(4)
        pose[:3, :3] = np.diag([1.0, -1.0, -1.0])
        pose[:3, 3] = request.cloud.mean(axis=0)
        return [GraspCandidate(pose, 0.0, np.stack([pose[:3, 3]] * 2), 1.0, {})]


def test_a_generator_registered_through_the_hook_is_found() -> None:
    def binomap_grasp_generators() -> list[GraspGenerator]:
        return [_Centre()]

    plugin = SimpleNamespace(binomap_grasp_generators=hookimpl(binomap_grasp_generators))
    pm = plugins.build_plugin_manager((plugin,), load_entry_points=False)
    registry = plugins.collect("grasp_generator", pm)
    assert registry.names() == ["antipodal", "centre"]
    found = registry.get("centre")
    assert found.generate(GraspRequest(np.ones((5, 3)), GRIPPER))[0].position.tolist() == [1.0, 1.0, 1.0]


ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "grasps"


def _bench() -> ModuleType:
    return load_bench("bench_grasps")


def test_the_committed_hold_table_is_what_its_records_give() -> None:
    bench = _bench()
    record = json.loads((RESULTS / "hold.json").read_text())
    assert (RESULTS / "hold.md").read_text() == bench.hold_table(record)
    rows = record["rows"]
    assert len(rows) == sum(len(get_category(c).instances) for c in ("cup", "mug", "bottle", "bowl"))
    for r in rows:  # a grasp held only if it closed on the object and kept it within 1 cm of 10 cm up
        assert not r["held"] or (r["grasped"] and r["rise_m"] >= bench.HOLD_MIN_RISE_M)
    assert record["summary"]["all"]["held"] == sum(r["held"] for r in rows)


def test_the_committed_speed_table_is_what_its_records_give() -> None:
    bench = _bench()
    results = RESULTS
    record = json.loads((results / "speed.json").read_text())
    assert (results / "speed.md").read_text() == bench.speed_table(record)
    rows = record["rows"]
    assert {r["category"] for r in rows} == {"cup", "mug", "bottle", "bowl"}
    assert len(rows) == record["arguments"]["repeats"] * sum(
        len(get_category(c).instances) for c in ("cup", "mug", "bottle", "bowl")
    )
