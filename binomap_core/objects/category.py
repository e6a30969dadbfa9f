"""The object category base class: size parameters, instance sets, states and spawning in PyBullet."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar, Literal, get_args

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation

from binomap_core.errors import ConfigError, InputError, SimulationError
from binomap_core.models import Pose
from binomap_core.objects.cavity import Cavity
from binomap_core.objects.materials import Material, get_material
from binomap_core.objects.pieces import Piece, aabb, mass_properties, radial_extent, support
from binomap_core.objects.ranges import SizeRange, check_parameter_keys, check_size_ranges
from binomap_core.objects.urdf import cached_urdf, urdf_text

ObjectState = Literal["upright", "inverted", "lying", "toppled", "face_down"]
OBJECT_STATES: tuple[str, ...] = get_args(ObjectState)

UP_AXIS = np.array([0.0, 0.0, 1.0])
"""The canonical up axis of every category in its body frame [-]: upright means it points up."""

STATE_ROTATIONS: dict[str, Rotation] = {
    "upright": Rotation.identity(),
    "inverted": Rotation.from_euler("x", math.pi),
    "lying": Rotation.from_euler("x", math.pi / 2),
    "toppled": Rotation.from_euler("x", math.pi / 2),
    "face_down": Rotation.from_euler("y", math.pi / 2),
}
"""Body rotation of each initial state before the pose's own rotation. ``toppled`` is ``lying`` by
another name (a cup topples, a bottle lies); ``face_down`` puts the body's +x face on the table."""

SPAWN_CLEARANCE_M = 1e-4
"""Gap left between an object's lowest point and its support surface at spawn [m]."""

Size = dict[str, float]


@dataclass(frozen=True)
class SpawnedObject:
    """The bodies created for one object: its own ``body_id`` and any separate companion bodies
    (the load inside a heavy basket)."""

    body_id: int
    companion_ids: tuple[int, ...] = ()


@dataclass(frozen=True)
class ResolvedSize:
    """An instance name (or ``custom``) and its full size parameters [m]."""

    name: str
    size: Size


class ObjectCategory(ABC):
    """A procedurally generated object category.

    Subclasses set ``name``, ``material``, ``parameters`` (the size parameter names), ``instances``
    (name -> size [m], including ``base``), ``size_ranges`` (parameter -> the range it takes on real
    objects of the category), ``rgba``, ``yaw_defined``, ``yaw_symmetry`` and
    ``contact_height_fraction``, and implement :meth:`pieces` and :meth:`characteristic_dimension`.
    Defining a subclass checks that every parameter has a range and that every named instance lies
    inside the ranges (:func:`~binomap_core.objects.ranges.check_size_ranges`).
    Body frame: the canonical up axis is +z, the origin is the centre of the footprint on the support
    surface when upright.
    """

    name: str = ""
    description: str = ""
    material: str = "plastic"
    parameters: tuple[str, ...] = ()
    instances: ClassVar[Mapping[str, Size]] = {}
    size_ranges: ClassVar[Mapping[str, SizeRange]] = {}
    """Parameter -> the values it takes on real objects of the category [m]: held-out sizes
    (:func:`~binomap_core.objects.held_out.held_out_sizes`) are drawn from these."""
    rgba: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)
    yaw_defined: bool = False
    yaw_symmetry: int = 1
    """Order of the body's symmetry about its up axis: a yaw-defined object looks the same turned by
    2 pi / ``yaw_symmetry`` (2: a cuboid box or a rectangular basket; 1: a bottle's cap or a mug's
    handle sets one direction) [-]."""
    contact_height_fraction: float = 0.5
    companion_rgba: tuple[float, float, float, float] = (0.3, 0.3, 0.35, 1.0)
    """Colour of the companion bodies."""

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        check_size_ranges(cls.name or cls.__name__, cls.parameters, cls.size_ranges, cls.instances)

    # ------------------------------------------------------------------ sizes
    @property
    def base(self) -> Size:
        """The base instance's size parameters [m]."""
        return dict(self.instances["base"])

    def validate_size(self, size: Mapping[str, float]) -> Size:
        """Check that ``size`` has exactly the category's parameters, positive and finite [m].

        Raises:
            ConfigError: a parameter is missing, unknown, non-positive or inconsistent.
        """
        check_parameter_keys(
            f"{self.name}: size parameters are {', '.join(self.parameters)}", self.parameters, size, "size"
        )
        out = {k: float(size[k]) for k in self.parameters}
        bad = [k for k, v in out.items() if not (math.isfinite(v) and v > 0.0)]
        if bad:
            raise ConfigError(
                f"{self.name}: size parameters must be positive and finite: {', '.join(bad)}", field="size"
            )
        self._check_relations(out)
        return out

    def _check_relations(self, size: Size) -> None:  # noqa: B027 (optional hook, no check by default)
        """Raise :class:`~binomap_core.errors.ConfigError` (field ``size``) if the parameters are
        inconsistent (a wall thicker than the radius)."""

    def resolve_size(self, spec: str | Mapping[str, float]) -> ResolvedSize:
        """An instance name, or explicit parameters that override the base instance's.

        Raises:
            InputError: an unknown instance name or invalid parameters.
        """
        if isinstance(spec, str):
            if spec not in self.instances:
                names = ", ".join(self.instances)
                raise InputError(f"{self.name} has no instance '{spec}' (instances: {names})", field="size")
            return ResolvedSize(spec, self.validate_size(self.instances[spec]))
        return ResolvedSize("custom", self.validate_size({**self.base, **spec}))

    # ------------------------------------------------------------------ geometry
    @abstractmethod
    def pieces(self, size: Size) -> list[Piece]:
        """The convex pieces of an instance in the body frame [m]."""

    def companion_pieces(self, size: Size) -> list[list[Piece]]:
        """Pieces of separate companion bodies in the body frame [m] (none by default)."""
        return []

    def companion_material(self) -> Material:
        """Material of the companion bodies."""
        return get_material(self.material)

    def cavity(self, size: Size) -> Cavity | None:
        """The open inner space of an instance in its body frame, where other bodies can lie inside
        it [m]; None (the default) for a closed or solid object."""
        return None

    def height(self, size: Size) -> float:
        """Height of the upright instance [m]."""
        return float(aabb(self.pieces(size))[1][2])

    def centre(self, size: Size) -> np.ndarray:
        """The body's centre in its body frame, (3,) [m]: on the up axis at half the height (a ball's
        centre, a box's, the middle of a cup's axis; a mug's handle does not move it). Unlike the
        body origin, which lies on the support surface, it stays at the body's middle however the
        body rolls or turns, so the distance an object was moved is measured there."""
        return np.array([0.0, 0.0, 0.5 * self.height(size)])

    def default_contact_height(self, size: Size) -> float:
        """Height above the table of the default contact slice, upright [m]."""
        return self.contact_height_fraction * self.height(size)

    @abstractmethod
    def characteristic_dimension(self, size: Size) -> float:
        """True Eq. 5 extent along the body y axis on the default contact slice, upright [m]."""

    def footprint_radius(self, size: Size, state: str = "upright") -> float:
        """Radius of the smallest vertical cylinder about the body origin that holds the object and
        its companions in ``state`` [m]: a bowl's own radius, a box's half diagonal. Placements keep
        these circles apart, and a point within one is on the object's footprint."""
        return radial_extent(self._all_pieces(size), STATE_ROTATIONS[state].as_matrix())

    def view_radius(self, size: Size) -> float:
        """Half the diagonal of the upright object's bounding box, companions included [m]: what the
        default cameras back off by, so that the whole object stays in view."""
        lo, hi = aabb(self._all_pieces(size))
        return float(np.hypot(max(-lo[0], hi[0]), max(-lo[1], hi[1])))

    def _all_pieces(self, size: Size) -> list[Piece]:
        return self.pieces(size) + [q for c in self.companion_pieces(size) for q in c]

    # ------------------------------------------------------------------ spawning
    def spawn_pose_matrix(self, size: Size, pose: Pose, state: str = "upright") -> np.ndarray:
        """The 4x4 link pose that rests the object in ``state`` on the surface point ``pose.position``.

        The body is first turned into ``state``, then by ``pose.quaternion`` (usually a yaw) [m, xyzw].
        """
        if state not in STATE_ROTATIONS:
            raise InputError(f"unknown state '{state}' (states: {', '.join(OBJECT_STATES)})", field="state")
        R = Rotation.from_quat(pose.quaternion).as_matrix() @ STATE_ROTATIONS[state].as_matrix()
        lowest = -support(self.pieces(size), (0.0, 0.0, -1.0), R)
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = np.asarray(pose.position) + np.array([0.0, 0.0, SPAWN_CLEARANCE_M - lowest])
        return T

    def spawn_object(
        self, client_id: int, size: Size, pose: Pose, material: str | None = None, state: str = "upright"
    ) -> SpawnedObject:
        """Create the instance in PyBullet client ``client_id`` resting at ``pose`` in ``state``.

        Args:
            client_id: PyBullet physics client id.
            size: size parameters [m] (validated here).
            pose: surface point under the object [m] and extra rotation (xyzw).
            material: a material name overriding the category's own.
            state: one of :data:`OBJECT_STATES`.

        Raises:
            SimulationError: PyBullet failed to load the generated URDF.
        """
        size = self.validate_size(size)
        mat = get_material(material or self.material)
        T = self.spawn_pose_matrix(size, pose, state)
        body = _load(client_id, f"{self.name}", self.pieces(size), mat, self.rgba, T)
        companions = tuple(
            _load(
                client_id, f"{self.name}_load{i}", pieces, self.companion_material(), self.companion_rgba, T
            )
            for i, pieces in enumerate(self.companion_pieces(size))
        )
        return SpawnedObject(body, companions)

    def spawn(
        self, client_id: int, size: Size, pose: Pose, material: str | None = None, state: str = "upright"
    ) -> int:
        """Like :meth:`spawn_object` but returns only the object's body id."""
        return self.spawn_object(client_id, size, pose, material, state).body_id

    def world_bounds(self, size: Size, link_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact world AABB (lower (3,), upper (3,)) of the instance at 4x4 ``link_pose`` [m]."""
        return aabb(self.pieces(size), link_pose[:3, :3], link_pose[:3, 3])


def _load(
    client_id: int, name: str, pieces: Sequence[Piece], mat: Material, rgba: Sequence[float], T: np.ndarray
) -> int:
    path = cached_urdf(urdf_text(name, pieces, mass_properties(pieces, mat.density_kg_m3), rgba))
    quat = Rotation.from_matrix(T[:3, :3]).as_quat()
    try:
        body = p.loadURDF(
            str(path),
            T[:3, 3].tolist(),
            quat.tolist(),
            flags=p.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client_id,
        )
    except p.error as exc:
        raise SimulationError(f"cannot load the generated URDF of '{name}' ({path}): {exc}") from None
    p.changeDynamics(
        body,
        -1,
        lateralFriction=mat.lateral_friction,
        rollingFriction=mat.rolling_friction,
        spinningFriction=mat.spinning_friction,
        restitution=mat.restitution,
        physicsClientId=client_id,
    )
    if mat.contact_stiffness_n_m is not None:
        p.changeDynamics(
            body,
            -1,
            contactStiffness=mat.contact_stiffness_n_m,
            contactDamping=mat.contact_damping_n_s_m,
            physicsClientId=client_id,
        )
    return int(body)


def link_pose(client_id: int, body_id: int) -> np.ndarray:
    """The 4x4 pose of a body's link frame [m]. PyBullet reports the centre-of-mass frame; this undoes
    the local inertial offset so that objects with an off-centre COM (mug, heavy basket) are right."""
    pos, orn = p.getBasePositionAndOrientation(body_id, physicsClientId=client_id)
    info = p.getDynamicsInfo(body_id, -1, physicsClientId=client_id)
    T_com = np.eye(4)
    T_com[:3, :3] = Rotation.from_quat(orn).as_matrix()
    T_com[:3, 3] = pos
    T_local = np.eye(4)
    T_local[:3, :3] = Rotation.from_quat(info[4]).as_matrix()
    T_local[:3, 3] = info[3]
    return np.asarray(T_com @ np.linalg.inv(T_local))
