"""The pitcher and its water: geometry and instances, the spheres settled inside it in the
error-recovery scene, water poured out of a pitcher spawned tipped (by gravity alone), containers'
cavities and the composer's ``contains`` predicate."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from binomap_adapters.sim.backend import SimBackend
from binomap_core import plugins
from binomap_core.errors import ConfigError, InputError
from binomap_core.models import Pose
from binomap_core.models.outcome import Outcome
from binomap_core.objects import get_category, link_pose
from binomap_core.objects.pieces import aabb
from binomap_core.objects.pouring import WATER_RADIUS_M, WATER_SPHERES
from binomap_core.perception.measure import TableWorld
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.compose import PredicateArgs
from binomap_core.runtime.world import World, WorldLayout
from binomap_core.scenes.model import PhysicsSettings, load_scene
from binomap_core.scenes.state import BodyState, ObjectRecord, WorldState

SCENE = Path(__file__).resolve().parents[1] / "examples" / "tasks" / "mug_and_pitcher.yaml"
PHYSICS = PhysicsSettings(solver_iterations=150)
"""The scenes' physics: 240 Hz, 150 solver iterations."""
PITCHER = get_category("pitcher")


def test_the_pitcher_fits_open_jaws_and_holds_its_water_apart_on_its_floor() -> None:
    assert len(PITCHER.instances) >= 4 and "base" in PITCHER.instances
    jaws = min(
        plugins.get("robot", r).embodiment.arms["right"].gripper.max_opening_m
        for r in ("dual_panda", "dual_xarm6")
    )
    for name, size in PITCHER.instances.items():
        lo, hi = aabb(PITCHER.pieces(size))
        assert max(hi[0] - lo[0], hi[1] - lo[1]) <= jaws - 0.01, name
        cavity = PITCHER.cavity(size)
        assert (cavity.half_x_m, cavity.floor_z_m, cavity.rim_z_m) == pytest.approx(
            (size["radius"] - size["wall"], size["wall"], size["height"])
        )
        spheres = [piece for body in PITCHER.companion_pieces(size) for piece in body]
        assert len(spheres) == WATER_SPHERES >= 40
        assert {s.kind for s in spheres} == {"sphere"} and {s.dims for s in spheres} == {(WATER_RADIUS_M,)}
        c = np.array([s.position for s in spheres])
        gaps = np.linalg.norm(c[:, None] - c[None], axis=2) + np.eye(len(c))
        assert gaps.min() > 2 * WATER_RADIUS_M, name  # no two spheres overlap
        assert (np.hypot(c[:, 0], c[:, 1]) + WATER_RADIUS_M < cavity.half_x_m).all(), name
        assert (c[:, 2] - WATER_RADIUS_M > cavity.floor_z_m).all(), name
        assert c[:, 2].max() + WATER_RADIUS_M < 0.6 * size["height"], name
    with pytest.raises(ConfigError, match="spheres of water"):
        PITCHER.validate_size({"radius": 0.013, "height": 0.15, "wall": 0.003})


def test_open_containers_have_cavities_and_closed_objects_none() -> None:
    cup = get_category("cup")
    assert cup.cavity(cup.base) == get_category("mug").cavity({**cup.base, "handle_reach": 0.03})
    inside = cup.cavity(cup.base).contains(np.array([[0.0, 0.0, 0.05], [0.036, 0.0, 0.05], [0.0, 0.0, 0.1]]))
    assert inside.tolist() == [True, True, False]  # the last one is above the 9.5 cm rim
    basket = get_category("basket")
    box = basket.cavity(basket.base)
    assert box.contains(np.array([[0.14, 0.10, 0.05], [0.14, 0.11, 0.05]])).tolist() == [True, False]
    assert get_category("bowl").cavity(get_category("bowl").base).rim_z_m == pytest.approx(0.07)
    for closed in ("ball", "bottle", "box"):
        assert get_category(closed).cavity(get_category(closed).base) is None


@pytest.fixture(scope="session")
def scene_world() -> Iterator[World]:
    scene = load_scene(SCENE)
    backend = SimBackend(plugins.get("robot", "dual_panda"), scene.physics)
    world = World(backend, WorldLayout.from_scene(scene))
    yield world
    backend.close()


def test_the_scene_settles_with_all_the_water_in_the_upright_pitcher(scene_world: World) -> None:
    assert scene_world.layout.physics == PHYSICS
    settled = scene_world.settle(0.25, 2.0)
    assert settled.at_rest and settled.time_s < 1.0
    state = scene_world.state()
    water = scene_world.companions("pitcher")
    assert state.record("pitcher").companions == water and len(water) == WATER_SPHERES
    assert water[0] == "pitcher_load0" and state.record("mug").companions == ()
    contains = plugins.get("composer_predicate", "contains").judge
    full = contains(state, PredicateArgs("pitcher", "pitcher"))
    assert full.success and full.evidence.value == 1.0, full.reason
    # the mug lies toppled beside it, empty
    mug = contains(state, PredicateArgs("mug", "pitcher"))
    assert mug.outcome is Outcome.NOT_UPRIGHT and mug.evidence.value == 0.0
    assert f"0 of pitcher's {WATER_SPHERES}" in (mug.evidence.message or "")


def _lowest_floor_corner(pieces_T: np.ndarray) -> np.ndarray:
    """The lowest bottom corner of the pitcher's wall boxes at link pose ``pieces_T`` [m]."""
    corners = []
    for piece in PITCHER.pieces(PITCHER.base):
        if piece.kind != "box":
            continue
        for signs in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3):
            local = piece.rotation @ (0.5 * signs * np.array(piece.dims)) + np.array(piece.position)
            if local[2] < 1e-9:
                corners.append(pieces_T[:3, :3] @ local + pieces_T[:3, 3])
    pts = np.array(corners)
    return np.asarray(pts[np.argmin(pts[:, 2])])


def test_water_pours_out_of_a_tipped_pitcher_by_gravity_without_passing_its_wall() -> None:
    """The pitcher is spawned at rest, its mouth tipped 30 deg below the horizontal, its rim on
    the table and its floor's edge on a fixed block; nothing moves but by gravity."""
    size = PITCHER.base
    inner = size["radius"] - size["wall"]
    with TableWorld(physics=PHYSICS) as world:
        cid, top = world.client_id, world.table.top_height_m
        x, y = (float(v) for v in world.table.centre_xy_m)
        pose = Pose(position=[x, y, top], quaternion=Rotation.from_euler("x", math.radians(120.0)).as_quat())
        T = PITCHER.spawn_pose_matrix(size, pose)
        corner = _lowest_floor_corner(T)
        half = [0.05, 0.05, 0.5 * (corner[2] - top)]
        block = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        p.createMultiBody(
            0, block, basePosition=[x, corner[1] - 0.004 + half[1], top + half[2]], physicsClientId=cid
        )
        spawned = PITCHER.spawn_object(cid, size, pose)
        deepest = 0.0
        for _ in range(int(2.0 / PHYSICS.timestep_s)):
            p.stepSimulation(physicsClientId=cid)
            Tp = link_pose(cid, spawned.body_id)
            centres = np.array(
                [p.getBasePositionAndOrientation(b, physicsClientId=cid)[0] for b in spawned.companion_ids]
            )
            local = (centres - Tp[:3, 3]) @ Tp[:3, :3]
            along = (local[:, 2] > 0.0) & (local[:, 2] < size["height"] - WATER_RADIUS_M)
            radial = np.hypot(local[:, 0], local[:, 1])[along]
            deepest = max(deepest, float(radial.max(initial=0.0)) - (inner - WATER_RADIUS_M))
        assert np.linalg.norm(link_pose(cid, spawned.body_id)[:3, 3] - T[:3, 3]) < 5e-3  # it stayed put
        assert PITCHER.cavity(size).contains(local).sum() == 0  # all poured out
        assert deepest < 0.5 * WATER_RADIUS_M  # no sphere pressed half-way into the wall
        assert (centres[:, 2] > top).all() and (centres[:, 1] < y).all()  # on the table, past the mouth


def _sphere(label: str, centre: tuple[float, float, float], link_T: np.ndarray) -> BodyState:
    """A water sphere whose link frame is ``link_T`` (its pitcher's), its centre at ``centre`` [m]."""
    local = np.linalg.inv(link_T) @ np.array([*centre, 1.0])
    return BodyState(label, link_T, np.zeros(3), np.zeros(3), 0.0, (), local[:3])


def _cup_state(inside: int, total: int, tilt_deg: float = 0.0) -> WorldState:
    """A base cup at (0.4, 0.2) on a 0.75 m table turned 30 deg about z and tilted ``tilt_deg``
    about its own x, with ``inside`` of a pitcher's ``total`` spheres on the cup's axis, 5 cm above
    its floor, the others 2 cm outside its wall (all in the cup's frame)."""
    cup = get_category("cup")
    R = Rotation.from_euler("z", 30, degrees=True) * Rotation.from_euler("x", tilt_deg, degrees=True)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R.as_matrix(), (0.4, 0.2, 0.75)
    pitcher_T = np.eye(4)
    pitcher_T[:3, 3] = (0.4, -0.1, 0.75)
    bodies = {
        "cup": BodyState("cup", T, np.zeros(3), np.zeros(3), 0.75, ()),
        "pitcher": BodyState("pitcher", pitcher_T, np.zeros(3), np.zeros(3), 0.75, ()),
    }
    labels = tuple(f"pitcher_load{i}" for i in range(total))
    for i, label in enumerate(labels):
        local = (0.0, 0.0, 0.05) if i < inside else (0.06, 0.0, 0.05)
        bodies[label] = _sphere(label, tuple(T[:3, :3] @ local + T[:3, 3]), pitcher_T)
    records = {
        "cup": ObjectRecord("cup", cup.cavity(cup.base)),
        "pitcher": ObjectRecord("pitcher", PITCHER.cavity(PITCHER.base), labels),
    }
    return WorldState(bodies, 0.75, {}, records)


def test_contains_counts_the_others_water_inside_an_upright_container() -> None:
    contains = plugins.get("composer_predicate", "contains")
    assert contains.relation
    at_limit = contains.judge(_cup_state(7, 10), PredicateArgs("cup", "pitcher"))
    assert at_limit.success, at_limit.reason
    assert (at_limit.evidence.value, at_limit.evidence.limit) == pytest.approx((0.7, 0.7))
    short = contains.judge(_cup_state(6, 10), PredicateArgs("cup", "pitcher"))
    assert short.outcome is Outcome.NOT_CONTAINED and short.evidence.value == pytest.approx(0.6)
    assert short.evidence.message == "6 of pitcher's 10 inside cup"
    tipped = contains.judge(_cup_state(10, 10, tilt_deg=40.0), PredicateArgs("cup", "pitcher"))
    assert tipped.outcome is Outcome.NOT_UPRIGHT and tipped.evidence.value == 1.0
    assert tipped.evidence.angle_deg == pytest.approx(40.0)
    state = _cup_state(10, 10)
    # the cup has no water of its own, a state of bodies alone knows no objects, a ball no cavity
    with pytest.raises(InputError, match="no contents"):
        contains.judge(state, PredicateArgs("pitcher", "cup"))
    with pytest.raises(InputError, match="no object 'cup'"):
        contains.judge(WorldState(state.bodies, 0.75, {}), PredicateArgs("cup", "pitcher"))
    no_cavity = WorldState(state.bodies, 0.75, {}, {**state.objects, "cup": ObjectRecord("ball")})
    with pytest.raises(InputError, match="no open cavity"):
        contains.judge(no_cavity, PredicateArgs("cup", "pitcher"))
    with pytest.raises(ConfigError, match="needs the other"):
        contains.judge(state, PredicateArgs("cup"))


def test_binomap_objects_lists_the_pitcher(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["objects"]) == 0
    assert "pitcher" in capsys.readouterr().out
    assert main(["objects", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)["categories"]}
    assert rows["pitcher"]["size_ranges"]["radius"] == {"lo_m": 0.026, "hi_m": 0.033}
    assert set(rows["pitcher"]["instances"]) == set(PITCHER.instances)
