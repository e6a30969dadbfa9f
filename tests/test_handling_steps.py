"""The grasping steps: their order checked at load, the dry-run's plan and its refusal of an object
no grasp reaches, a real friction grasp, lift, placing and release in physics, and the geometry of
a pour."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from binomap_core import plugins
from binomap_core.errors import InputError
from binomap_core.grasping import GraspCandidate, GraspRequest, GripperGeometry
from binomap_core.grasping.antipodal import AntipodalGenerator
from binomap_core.io import save_model
from binomap_core.models import Pose
from binomap_core.models.outcome import Outcome
from binomap_core.objects import get_category
from binomap_core.objects.surface import surface_points
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.compose import closed_loop, handling, load_task
from binomap_core.runtime.compose.closed_loop import run
from binomap_core.runtime.compose.handling import TOP_BAND_M, Footprint, Hold
from binomap_core.runtime.compose.planning import plan
from binomap_core.runtime.compose.pouring import hand_points, pour_direction, pour_legs, rim_overlap_m
from binomap_core.runtime.compose.record import Record
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.world import WorldLayout
from binomap_core.scenes.state import ObjectStatus
from tests.test_bench_support import fixture_primitive

SCENE = """kind: scene
schema_version: 1
name: handling
robot: dual_panda
objects:
  - {name: small, category: bowl, size: small, state: upright, position_xy_m: [0.45, -0.05]}
  - {name: large, category: bowl, size: large, state: upright, position_xy_m: [0.62, -0.06]}
  - {name: cup, category: cup, size: base, state: upright, position_xy_m: [0.40, 0.28]}
placement_region: {x_min_m: 0.5, x_max_m: 0.6, y_min_m: -0.05, y_max_m: 0.05}
physics: {solver_iterations: 150}
"""
HEAD = "kind: task\nschema_version: 1\nname: handling\nscene: scene.yaml\nsteps:\n"


def _task(folder: Path, steps: str, name: str = "task.yaml") -> Path:
    (folder / "scene.yaml").write_text(SCENE)
    path = folder / name
    path.write_text(HEAD + steps)
    return path


def _run(folder: Path, steps: str, recovery: bool = False) -> tuple[Record, ObjectStatus]:
    """The task of ``steps`` on the handling scene run closed loop (without recovery unless told):
    its record and the small bowl's status at the end."""
    task = load_task(_task(folder, steps))
    runner = RolloutRunner(plugins.get("robot", "dual_panda"))
    try:
        world = runner.world(WorldLayout.from_scene(task.scene))
        return run(task, world, runner, recovery=recovery), world.status("small")
    finally:
        runner.close()


def _refused(capsys: pytest.CaptureFixture[str], path: Path, line: int, *words: str) -> None:
    """Loading ``path`` raises one error at ``line`` holding ``words``; ``binomap validate`` prints it
    in one line and exits 2."""
    with pytest.raises(InputError) as info:
        load_task(path)
    text = str(info.value)
    assert f"{path}:{line}:" in text, text
    for word in words:
        assert word in text, text
    assert main(["validate", str(path)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in lines[0] and words[0] in lines[0]


def test_a_pour_without_a_held_container_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _task(tmp_path, "  - move: home\n  - pour: small\n    into: large\n")
    _refused(capsys, path, 7, "needs a held container", "steps[1]")


def test_lifting_what_was_released_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _task(tmp_path, "  - grasp: small\n  - release: small\n  - lift: small\n")
    _refused(capsys, path, 8, "'lift' needs a held object", "no grasp step before it holds 'small'")


def test_an_occupied_place_target_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    on_object = "  - grasp: small\n  - place: small\n    onto: large\n  - release: small\n"
    path = _task(tmp_path, on_object + "  - grasp: cup\n  - place: cup\n    onto: large\n")
    _refused(capsys, path, 11, "the place target 'large' is occupied: 'small' was placed on it")
    path = _task(tmp_path, "  - grasp: small\n  - place: small\n    at_xy_m: [0.62, -0.06]\n")
    _refused(capsys, path, 7, "is occupied by 'large'")
    ok = _task(tmp_path, "  - grasp: small\n  - place: small\n    at_xy_m: [0.45, 0.15]\n", "ok.yaml")
    assert load_task(ok).steps[1].type == "place"


def test_a_place_names_one_target_and_a_grasp_a_known_generator(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _task(tmp_path, "  - grasp: small\n  - place: small\n")
    _refused(capsys, path, 7, "exactly one of 'onto'")
    path = _task(tmp_path, "  - grasp: small\n    generator: antipodel\n")
    _refused(capsys, path, 7, "antipodal")


def test_the_dry_run_plans_a_grasp_and_refuses_an_unreachable_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _task(
        tmp_path, "  - grasp: small\n  - lift: small\n  - place: small\n    onto: large\n  - release: small\n"
    )
    task = load_task(path)
    runner = RolloutRunner(plugins.get("robot", "dual_panda"))
    try:
        task_plan = plan(task, runner.world(WorldLayout.from_scene(task.scene)), runner)
    finally:
        runner.close()
    assert [m.action for m in task_plan.motions] == [
        "grasp small",
        "lift small",
        "place small",
        "release small",
    ]
    assert task_plan.feasible, task_plan.table()
    assert "candidate" in (task_plan.motions[0].verdict.evidence.message or "")
    far = SCENE.replace("[0.45, -0.05]", "[0.93, -0.58]")
    (tmp_path / "far").mkdir()
    far_task = _task(tmp_path / "far", "  - grasp: small\n")
    (tmp_path / "far" / "scene.yaml").write_text(far)
    assert main(["run", str(far_task), "--dry-run"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "steps[0]" in lines[0] and "no grasp can reach it" in lines[0], lines


@pytest.mark.slow
def test_a_real_grasp_lifts_places_and_releases_a_bowl(tmp_path: Path) -> None:
    """Friction alone carries the small bowl: it is held clear of the table after the lift, rests in
    the large bowl after the placing, and no jaw touches it after the release."""
    steps = (
        "  - grasp: small\n  - lift: small\n    post:\n      - {predicate: lifted, object: small}\n"
        "  - place: small\n    onto: large\n"
        "  - release: small\n    post:\n      - {predicate: on_top, object: small, other: large}\n"
    )
    record, status = _run(tmp_path, steps)
    assert record.success, [(s.step, s.verdict.reason) for s in record.steps]
    assert [s.verdict.success for s in record.steps] == [True] * 4
    assert record.steps[2].verdict.reason == "done"  # seen whole before the carry: no correction
    assert status.touching_arms == () and "large" in status.supported_by


@pytest.mark.slow
def test_a_carried_bowl_seen_off_its_target_is_recentred_over_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The held bowl's cloud before the carry is 4 cm off (as the cameras' cut view at the table's
    near end puts it), so the carry ends 4 cm off the large bowl's middle. Over it the bowl is seen
    again, the place corrects its course, and the bowl is set down in the middle."""
    seen, place = closed_loop._Executor.seen, closed_loop._Executor.place
    first_look: list[bool] = []

    def placing(self: closed_loop._Executor, *args: object) -> object:
        first_look.append(True)
        return place(self, *args)  # type: ignore[arg-type]

    def looking(self: closed_loop._Executor, name: str) -> np.ndarray:
        cloud = seen(self, name)
        if name == "small" and first_look and first_look[-1]:
            first_look[-1] = False
            return cloud + np.array([0.04, 0.0, 0.0])
        return cloud

    monkeypatch.setattr(closed_loop._Executor, "place", placing)
    monkeypatch.setattr(closed_loop._Executor, "seen", looking)
    steps = "  - grasp: small\n  - lift: small\n  - place: small\n    onto: large\n  - release: small\n"
    record, status = _run(tmp_path, steps)
    assert record.success, [(s.step, s.verdict.reason) for s in record.steps]
    placed = record.steps[2].verdict
    assert "recentred" in placed.reason and placed.evidence is not None, placed.reason
    assert placed.evidence.distance_m is not None and abs(placed.evidence.distance_m - 0.04) < 0.01
    ends = record.steps[-1].poses
    assert np.linalg.norm(np.subtract(ends["small"].position[:2], ends["large"].position[:2])) < 0.01
    assert "large" in status.supported_by


class _OffUntilLetGo(AntipodalGenerator):
    """The antipodal generator, its candidates 5 cm too high (as a perception error would put them:
    the jaws close above the rim, on nothing) until the hands have let go once."""

    def __init__(self) -> None:
        self.off = True

    def generate(self, request: GraspRequest) -> list[GraspCandidate]:
        found = super().generate(request)
        if not self.off:
            return found
        moved = []
        for c in found:
            shift = np.array([0.0, 0.0, 0.05])
            pose = c.tcp_pose.copy()
            pose[:3, 3] += shift
            moved.append(GraspCandidate(pose, c.width_m, c.contacts + shift, c.score, c.terms))
        return moved


@pytest.mark.slow
def test_a_missed_grasp_is_tried_again_from_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A grasp whose jaws close on nothing leaves the opened hands over the object (or a finger
    against it): before the retry the hands let go and the arms go home, so the object is perceived
    at rest and in the open, and the retried grasp holds it through a lift."""
    generator = _OffUntilLetGo()
    monkeypatch.setattr(handling, "get_generator", lambda name: generator)
    let_go = closed_loop._Executor.let_go
    freed: list[str] = []

    def spy(self: closed_loop._Executor, step: object, name: str) -> None:
        let_go(self, step, name)  # type: ignore[arg-type]
        freed.append(name)
        generator.off = False

    monkeypatch.setattr(closed_loop._Executor, "let_go", spy)
    steps = "  - grasp: small\n    retry: 1\n  - lift: small\n    post:\n      - {predicate: lifted, object: small}\n"
    record, status = _run(tmp_path, steps, recovery=True)
    grasp = record.steps[0]
    assert [a.rung for a in grasp.attempts] == ["first", "retry"]
    assert grasp.attempts[0].verdict.outcome is Outcome.NO_GRASP, grasp.attempts[0].verdict.reason
    assert freed == ["small"]
    assert record.success, [(s.step, s.verdict.reason) for s in record.steps]
    assert status.held


def test_surface_points_cover_an_object() -> None:
    bowl = get_category("bowl")
    size = dict(bowl.resolve_size("base").size)
    pose = bowl.spawn_pose_matrix(size, Pose.from_matrix(np.eye(4)), "upright")
    cloud = surface_points(bowl.pieces(size), pose)
    lower, upper = bowl.world_bounds(size, pose)
    assert cloud.shape[1] == 3 and len(cloud) > 1000
    assert np.all(cloud >= lower - 1e-9) and np.all(cloud <= upper + 1e-9)
    assert np.allclose(cloud.min(axis=0), lower, atol=0.004) and np.allclose(
        cloud.max(axis=0), upper, atol=0.004
    )


HAND = GripperGeometry(0.08, 0.04, 0.02, 0.01, np.array([0.04, 0.105, 0.056]))
"""A Panda-like hand: 8 cm opening, 4 cm fingers, the palm box of ``GripperGeometry.of_arm``."""
POINT_HAND = GripperGeometry(0.001, 0.001, 0.001, 0.001, np.array([0.001, 0.001, 0.001]))
"""A hand too small to meet a rim: the pour's height is the lip's alone."""


def _side_grasp(approach: tuple[float, float]) -> np.ndarray:
    z = np.array([*approach, 0.0]) / np.linalg.norm(approach)
    y = np.cross([0.0, 0.0, 1.0], z)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    T[:3, 3] = (0.0, 0.0, 0.12)
    return T


def test_a_pour_turns_the_wrist_the_way_it_has_room_for() -> None:
    """A container held from the side tips across its approach axis towards the receiving one, by
    a turn of the last joint; without room that way it tips the other way, from the other side."""
    container = Footprint(np.zeros(2), 0.15, 0.0, 0.03)
    into = Footprint(np.array([0.0, 0.2]), 0.1, 0.0, 0.04)
    tcp = {"right": _side_grasp((1.0, 0.0)), "left": np.eye(4)}
    assert np.allclose(pour_direction(tcp["right"], container, into), [0.0, 1.0, 0.0])
    hold = Hold("pitcher", ("right",), {"right": np.eye(4)})
    angle = np.radians(115.0)
    legs = pour_legs(tcp, hold, container, into, angle, 2.0, 0.02, (3.0, 3.0), HAND)
    assert legs is not None
    turns = [leg for leg in legs if leg.kind == "turn"]
    total = sum(leg.turn_rad for leg in turns)
    assert abs(abs(total) - angle) < 1e-12 and abs(turns[0].turn_rad) < abs(total)  # tipped part way first
    tipped = turns[-1].targets["right"]
    up = tipped[:3, :3] @ tcp["right"][:3, :3].T @ np.array([0.0, 0.0, 1.0])
    assert up[1] > 0.9  # the container's up axis now points at the receiving container
    room = (0.5, 3.0) if total > 0 else (3.0, 0.5)
    other = pour_legs(tcp, hold, container, into, angle, 2.0, 0.02, room, HAND)
    assert other is not None and sum(leg.turn_rad for leg in other if leg.kind == "turn") == -total
    assert pour_legs(tcp, hold, container, into, angle, 2.0, 0.02, (0.5, 0.5), HAND) is None


def test_a_pour_lifts_the_hand_clear_of_the_receiving_rim() -> None:
    """Tipping a container held near its rim swings the hand down towards the receiving
    container's rim: the pour then goes higher than its lip alone would need, until the hand
    clears the rim at every angle of the turn. Held far below its rim, the lip decides alone."""
    into = Footprint(np.array([0.0, 0.2]), 0.1, 0.0, 0.04)
    hold = Hold("pitcher", ("right",), {"right": np.eye(4)})
    tcp = {"right": _side_grasp((1.0, 0.0)), "left": np.eye(4)}
    hand = hand_points(HAND)
    heights = {}
    for top in (0.13, 0.25):  # the TCP at 0.12 m: held 1 cm and 13 cm below the rim
        container = Footprint(np.zeros(2), top, top - 0.15, 0.03)
        for name, gripper in (("no hand", POINT_HAND), ("hand", HAND)):
            legs = pour_legs(tcp, hold, container, into, np.radians(115.0), 2.0, 0.02, (3.0, 3.0), gripper)
            assert legs is not None
            heights[top, name] = legs[3].targets["right"][2, 3]
        tipped, rest = legs[4].targets["right"], legs[4].turn_rad
        for share in np.linspace(0.0, 1.0, 12):  # from the full tilt back to the part-way one
            turn = Rotation.from_rotvec(-tcp["right"][:3, 2] * share * rest).as_matrix()
            pose = np.array(tipped)
            pose[:3, :3] = turn @ tipped[:3, :3]
            assert rim_overlap_m(pose, hand, into) < 1e-3  # checked at the turn's waypoints
    assert heights[0.13, "hand"] > heights[0.13, "no hand"] + 0.03
    assert heights[0.25, "hand"] == heights[0.25, "no hand"]


@pytest.mark.slow
def test_a_skill_lets_go_of_what_the_hands_still_carry(tmp_path: Path) -> None:
    """An object the hands carry (here lifted by a grasp; after a failed flip, a bowl wedged between
    the hands) cannot be measured for the skill's re-adaptation: the jaws open, the arms go home, it
    drops onto the table, and the skill perceives it there."""
    save_model(fixture_primitive("pivoting-bowl"), tmp_path / "pivoting-bowl.json")
    steps = (
        "  - grasp: small\n  - lift: small\n"
        "  - skill: pivoting\n    object: small\n    primitive: pivoting-bowl.json\n"
    )
    record, status = _run(tmp_path, steps)
    assert [s.verdict.success for s in record.steps[:2]] == [True, True]
    flip = record.steps[2].attempts[0]
    assert flip.verdict.outcome is not Outcome.PERCEPTION_FAILED, flip.verdict.reason
    assert not status.held


def _bowl_shell(tilt_deg: float, radius: float = 0.08, n: int = 4000) -> np.ndarray:
    """Points on a hemispherical shell of ``radius`` [m], opening up, its rim centre at (0.3, 0.1),
    tilted by ``tilt_deg`` about the y axis."""
    rng = np.random.default_rng(0)
    az = rng.uniform(0.0, 2.0 * np.pi, n)
    polar = np.arccos(rng.uniform(0.0, 1.0, n))  # from the bottom (0) to the rim (pi / 2)
    local = radius * np.column_stack(
        [np.sin(polar) * np.cos(az), np.sin(polar) * np.sin(az), 1.0 - np.cos(polar)]
    )
    turned = Rotation.from_euler("y", tilt_deg, degrees=True).apply(local - [0.0, 0.0, radius])
    return turned + np.array([0.3, 0.1, radius])


def test_a_tilted_rim_is_centred_all_round_and_a_level_one_as_before():
    """A bowl nested askew: the band below its top holds only the rim's high side, whose centre
    lies centimetres off; the highest point of each azimuth sector finds the whole rim."""
    tilted = _bowl_shell(10.0)
    band = tilted[tilted[:, 2] >= tilted[:, 2].max() - TOP_BAND_M]
    band_centre = 0.5 * (band[:, :2].min(axis=0) + band[:, :2].max(axis=0))
    assert np.linalg.norm(band_centre - [0.3, 0.1]) > 0.02
    assert np.linalg.norm(Footprint.of_cloud(tilted).centre_xy - [0.3, 0.1]) < 0.005
    level = _bowl_shell(0.0)
    band = level[level[:, 2] >= level[:, 2].max() - TOP_BAND_M]
    assert np.array_equal(
        Footprint.of_cloud(level).centre_xy, 0.5 * (band[:, :2].min(axis=0) + band[:, :2].max(axis=0))
    )
