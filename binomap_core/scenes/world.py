"""The physics settings of a PyBullet client, a scene's robot-less view (its table and objects, as
its cameras see them before a robot arrives) and placement sampling. The robot's world is the
runtime's ``World``."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation

from binomap_core.errors import BinomapError, InputError
from binomap_core.models import Pose
from binomap_core.objects import SpawnedObject, get_category
from binomap_core.scenes.model import PhysicsSettings, PlacementRegion, SceneFile, SceneObject, TableSpec


def apply_physics(client_id: int, physics: PhysicsSettings, deterministic_pairs: bool = False) -> None:
    """Set gravity [m/s^2], timestep [s] and solver iterations on client ``client_id``; with
    ``deterministic_pairs``, Bullet's ``deterministicOverlappingPairs`` too.

    That flag sorts the broad phase's body pairs, so that contacts are solved in an order that does
    not depend on how the bodies were created. The robot's world (the execution backend) sets it;
    the robot-less scene views (:func:`build_scene`, perception, measurement) do not, and setting it
    there changes the settled pose of a basket with its load, and so the cloud perceived of it.
    """
    p.setGravity(0.0, 0.0, physics.gravity_m_s2, physicsClientId=client_id)
    p.setPhysicsEngineParameter(
        fixedTimeStep=physics.timestep_s,
        numSolverIterations=physics.solver_iterations,
        deterministicOverlappingPairs=int(deterministic_pairs),
        physicsClientId=client_id,
    )


def spawn_table(client_id: int, table: TableSpec) -> int:
    """Create the static table box; returns its body id."""
    half = (0.5 * np.asarray(table.size_m)).tolist()
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client_id)
    vis = p.createVisualShape(
        p.GEOM_BOX, halfExtents=half, rgbaColor=[0.55, 0.5, 0.45, 1.0], physicsClientId=client_id
    )
    centre = [float(table.centre_xy_m[0]), float(table.centre_xy_m[1]), table.top_height_m - half[2]]
    body = p.createMultiBody(0.0, col, vis, centre, physicsClientId=client_id)
    p.changeDynamics(body, -1, lateralFriction=table.lateral_friction, physicsClientId=client_id)
    return int(body)


@dataclass(frozen=True)
class Placement:
    """Where one object goes: table position (x, y) [m] and yaw [rad]."""

    name: str
    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class SceneBodies:
    """The bodies of a built scene: the table and each object by name."""

    table_id: int
    objects: dict[str, SpawnedObject]


def _pose(table: TableSpec, x: float, y: float, yaw: float) -> Pose:
    return Pose(position=[x, y, table.top_height_m], quaternion=Rotation.from_euler("z", yaw).as_quat())


def spawn_objects(
    client_id: int, scene: SceneFile, placements: Sequence[Placement] | None = None
) -> dict[str, SpawnedObject]:
    """Spawn the scene's objects at their own poses, or at ``placements`` (matched by name).

    Raises:
        InputError: an unknown category or invalid size, naming the object's field.
    """
    where = {pl.name: pl for pl in placements or ()}
    out: dict[str, SpawnedObject] = {}
    for i, obj in enumerate(scene.objects):
        pl = where.get(
            obj.name,
            Placement(obj.name, float(obj.position_xy_m[0]), float(obj.position_xy_m[1]), obj.yaw_rad),
        )
        try:
            category = get_category(obj.category)
            size = category.resolve_size(obj.size).size
        except BinomapError as exc:
            raise InputError(str(exc), field=f"objects.{i}", index=i) from None
        pose = _pose(scene.table, pl.x, pl.y, pl.yaw)
        out[obj.name] = category.spawn_object(client_id, size, pose, obj.material, obj.state)
    return out


def build_scene(
    client_id: int, scene: SceneFile, placements: Sequence[Placement] | None = None
) -> SceneBodies:
    """Physics settings, the table and the objects (no robot) in client ``client_id``."""
    apply_physics(client_id, scene.physics)
    table = spawn_table(client_id, scene.table)
    return SceneBodies(table, spawn_objects(client_id, scene, placements))


def footprint_radius(obj: SceneObject) -> float:
    """Radius of the circle that holds ``obj``'s footprint in its initial state [m]."""
    category = get_category(obj.category)
    return category.footprint_radius(category.resolve_size(obj.size).size, obj.state)


def sample_placements(
    objects: Sequence[SceneObject], region: PlacementRegion, seed: int, max_attempts: int = 2000
) -> list[Placement]:
    """Seeded, collision-free placements of ``objects`` inside ``region``.

    Footprints are circles (:func:`footprint_radius`) kept ``region.clearance_m`` apart [m]; each
    object's centre is drawn uniformly from the rectangle and its yaw from the yaw range [rad], of
    the object's own ``placement_region`` where it has one, else of ``region``. Objects are placed
    in their order, each clear of those before it.

    Raises:
        BinomapError: no free spot for an object within ``max_attempts`` draws.
    """
    rng = np.random.default_rng(seed)
    placed: list[tuple[Placement, float]] = []
    for obj in objects:
        r = footprint_radius(obj)
        own = obj.placement_region or region
        for _ in range(max_attempts):
            x = float(rng.uniform(own.x_min_m, own.x_max_m))
            y = float(rng.uniform(own.y_min_m, own.y_max_m))
            yaw = float(rng.uniform(own.yaw_min_rad, own.yaw_max_rad))
            if all(math.hypot(x - q.x, y - q.y) >= r + rq + region.clearance_m for q, rq in placed):
                placed.append((Placement(obj.name, x, y, yaw), r))
                break
        else:
            raise BinomapError(
                f"no collision-free placement for '{obj.name}' (footprint radius {r:.3f} m) in the region "
                f"after {max_attempts} draws (seed {seed})"
            )
    return [pl for pl, _ in placed]
