"""The physics state of a world's bodies, read from PyBullet, and what it says about an object at
any moment of a task: which arms touch it, what it rests on, whether the hands carry it, whether it
lies released on the table.

A state is a snapshot of the last physics step (contacts are the ones that step solved); reading it
steps nothing, so it can be taken mid-task without changing what happens next.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from binomap_core.errors import InputError
from binomap_core.models import ARMS, Arm
from binomap_core.objects.category import link_pose
from binomap_core.objects.cavity import Cavity
from binomap_core.scenes.predicates import REST_ANGULAR_RAD_S, REST_LINEAR_M_S

TABLE_LABEL = "table"
"""Label of the table in a world's contact records."""
SUPPORT_NORMAL_Z = 0.5
"""A contact supports a body from below when its unit normal on the body has at least this upward
component (within 60 deg of vertical) [-]."""
LIFT_CLEARANCE_M = 0.005
"""Height of an object's bounding-box bottom above the table top from which it counts as lifted
[m] (the box reads about 2 mm low, so the object itself is about 7 mm up)."""


def arm_label(arm: Arm) -> str:
    """The contact label of ``arm``'s robot body (``left_arm``, ``right_arm``)."""
    return f"{arm}_arm"


@dataclass(frozen=True)
class Contact:
    """A body's contact with another one in the last step.

    Fields:
        other: the other body's label (``table``, ``left_arm``, an object's name, ...).
        normal_force_n: summed normal force over the contact points [N].
        supports: the other body pushes this one up (a point's normal within 60 deg of vertical).
    """

    other: str
    normal_force_n: float
    supports: bool


@dataclass(frozen=True, eq=False)
class BodyState:
    """One body now.

    Fields:
        label: its label.
        pose: 4x4 link-frame pose in the world [m] (not PyBullet's centre-of-mass frame).
        linear_velocity_m_s: (3,) velocity of the centre of mass [m/s].
        angular_velocity_rad_s: (3,) angular velocity [rad/s].
        bottom_z_m: height of the bottom of Bullet's bounding box of its shapes [m]; the box
            includes the collision margin, so a body resting on a surface reads up to about 2 mm
            below it.
        contacts: one record per body it touches, ordered by label.
        com_local_m: (3,) centre of mass in the link frame [m] (a companion's link frame is its
            object's, so a water sphere's centre lies away from its link origin).
    """

    label: str
    pose: np.ndarray
    linear_velocity_m_s: np.ndarray
    angular_velocity_rad_s: np.ndarray
    bottom_z_m: float
    contacts: tuple[Contact, ...]
    com_local_m: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def centre_of_mass_m(self) -> np.ndarray:
        """(3,) centre of mass in the world [m]."""
        return np.asarray(self.pose[:3, :3] @ self.com_local_m + self.pose[:3, 3])

    @property
    def moving(self) -> bool:
        """Faster than the rest thresholds of :func:`~binomap_core.scenes.predicates.settle`."""
        return bool(
            np.linalg.norm(self.linear_velocity_m_s) > REST_LINEAR_M_S
            or np.linalg.norm(self.angular_velocity_rad_s) > REST_ANGULAR_RAD_S
        )

    @property
    def supported_by(self) -> frozenset[str]:
        """Labels of the bodies it rests on."""
        return frozenset(c.other for c in self.contacts if c.supports)

    @property
    def touching_arms(self) -> tuple[Arm, ...]:
        """The arms touching it, left first."""
        touching = {c.other for c in self.contacts}
        return tuple(a for a in ARMS if arm_label(a) in touching)

    def touches(self, label: str) -> bool:
        """Whether it touches the body labelled ``label``."""
        return any(c.other == label for c in self.contacts)


def read_body(client_id: int, body_id: int, labels: Mapping[int, str]) -> BodyState:
    """The state of body ``body_id`` in client ``client_id``; other bodies are named by ``labels``
    (an unlabelled one as ``body_<id>``)."""
    forces: dict[str, float] = {}
    supports: dict[str, bool] = {}
    for c in p.getContactPoints(bodyA=body_id, physicsClientId=client_id):
        other = labels.get(int(c[2])) or f"body_{c[2]}"
        forces[other] = forces.get(other, 0.0) + float(c[9])
        supports[other] = supports.get(other, False) or float(c[7][2]) > SUPPORT_NORMAL_Z
    lin, ang = p.getBaseVelocity(body_id, physicsClientId=client_id)
    links = range(-1, p.getNumJoints(body_id, physicsClientId=client_id))
    bottom = min(p.getAABB(body_id, j, physicsClientId=client_id)[0][2] for j in links)
    com_local = p.getDynamicsInfo(body_id, -1, physicsClientId=client_id)[3]
    return BodyState(
        label=labels.get(body_id) or f"body_{body_id}",
        pose=link_pose(client_id, body_id),
        linear_velocity_m_s=np.array(lin),
        angular_velocity_rad_s=np.array(ang),
        bottom_z_m=float(bottom),
        contacts=tuple(Contact(o, forces[o], supports[o]) for o in sorted(forces)),
        com_local_m=np.array(com_local),
    )


@dataclass(frozen=True)
class ObjectStatus:
    """What a world says about one object now, mid-task or after release.

    Fields:
        name: the object.
        touching_arms: the arms touching it, left first.
        supported_by: labels of the bodies it rests on (the table, another object, an arm).
        height_m: the bottom of its bounding box above the table top [m] (about -2 mm when it rests
            on the table: the box includes Bullet's collision margin).
        moving: faster than the rest thresholds.
    """

    name: str
    touching_arms: tuple[Arm, ...]
    supported_by: frozenset[str]
    height_m: float
    moving: bool

    @property
    def held(self) -> bool:
        """The hands carry it: an arm touches it and nothing but the arms holds it up."""
        return bool(self.touching_arms) and self.supported_by <= {arm_label(a) for a in ARMS}

    @property
    def lifted(self) -> bool:
        """Held, and :attr:`height_m` at least :data:`LIFT_CLEARANCE_M` above the table top."""
        return self.held and self.height_m >= LIFT_CLEARANCE_M

    @property
    def on_table(self) -> bool:
        """Held up by the table and by nothing else (an arm may still touch it from the side)."""
        return self.supported_by == {TABLE_LABEL}

    @property
    def released_on_table(self) -> bool:
        """On the table and no arm touching it (it may still move)."""
        return self.on_table and not self.touching_arms

    def resting_on(self, support: str) -> bool:
        """Still, and held up by ``support`` (the table or another object's name)."""
        return not self.moving and support in self.supported_by


@dataclass(frozen=True)
class ObjectRecord:
    """What a world knows of one of its objects besides its bodies' physics.

    Fields:
        category: the object's category name.
        cavity: its open inner space in its body frame (:meth:`ObjectCategory.cavity
            <binomap_core.objects.category.ObjectCategory.cavity>`), None if it has none.
        companions: labels of its companion bodies (a basket's load, a pitcher's water), in order.
    """

    category: str
    cavity: Cavity | None = None
    companions: tuple[str, ...] = ()


@dataclass(frozen=True)
class WorldState:
    """Every labelled body of a world now, the table top's height [m], each arm's jaw gap [m] and
    a record of each object (by name; a state built from bodies alone has none)."""

    bodies: Mapping[str, BodyState]
    table_top_m: float
    gripper_widths_m: Mapping[Arm, float]
    objects: Mapping[str, ObjectRecord] = field(default_factory=dict)

    def body(self, name: str) -> BodyState:
        """The state of ``name``.

        Raises:
            InputError: no body of that name (the message lists them).
        """
        if name not in self.bodies:
            raise InputError(
                f"the world has no body '{name}' (bodies: {', '.join(self.bodies)})", field="name"
            )
        return self.bodies[name]

    def record(self, name: str) -> ObjectRecord:
        """The record of object ``name``.

        Raises:
            InputError: no object of that name (the message lists them).
        """
        if name not in self.objects:
            raise InputError(
                f"the world has no object '{name}' (objects: {', '.join(self.objects) or 'none'})",
                field="name",
            )
        return self.objects[name]

    def status(self, name: str) -> ObjectStatus:
        """:class:`ObjectStatus` of ``name``.

        Raises:
            InputError: no body of that name.
        """
        b = self.body(name)
        return ObjectStatus(name, b.touching_arms, b.supported_by, b.bottom_z_m - self.table_top_m, b.moving)
