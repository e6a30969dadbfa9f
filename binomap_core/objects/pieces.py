"""Convex pieces (boxes, cylinders, spheres) that make up an object, and the shell builders.

A hollow object is a compound of many thin boxes, each a separate ``<collision>`` of one URDF link:
VHACD comes out millimetres too fat for a thin shell, and ``createCollisionShapeArray`` keeps only 16
children (DESIGN.md). All coordinates are in the object's body frame [m]; cylinders run along their
local z axis.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np
from scipy.spatial.transform import Rotation

PieceKind = Literal["box", "cylinder", "sphere"]

RIM_SIDES = 64
"""Sides of the polygon :meth:`Piece.radial_extent` draws round a cylinder's rim circle."""

_BOX_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
"""A box's eight corners in half side lengths."""

_RIM_ANGLES = np.arange(RIM_SIDES) * (2.0 * math.pi / RIM_SIDES)
_RIM_VERTICES = np.stack([np.cos(_RIM_ANGLES), np.sin(_RIM_ANGLES)], axis=1)
"""The :data:`RIM_SIDES` directions of a rim polygon's vertices, (RIM_SIDES, 2) unit vectors."""


@dataclass(frozen=True)
class Piece:
    """One convex piece.

    Fields:
        kind: ``box``, ``cylinder`` (along local z) or ``sphere``.
        dims: box: the three full side lengths; cylinder: (radius, length); sphere: (radius,) [m].
        position: (3,) centre in the body frame [m].
        quaternion: (4,) orientation in the body frame, xyzw.
        density_scale: fraction of the material's density the piece carries [-] (a closed thin-walled
            piece such as a bottle body is far lighter than a solid one).
    """

    kind: PieceKind
    dims: tuple[float, ...]
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    density_scale: float = 1.0

    def __post_init__(self) -> None:
        want = {"box": 3, "cylinder": 2, "sphere": 1}[self.kind]
        if len(self.dims) != want or any(d <= 0.0 or not math.isfinite(d) for d in self.dims):
            raise ValueError(f"a {self.kind} piece needs {want} positive dimensions, got {self.dims}")
        if self.density_scale <= 0.0:
            raise ValueError(f"density_scale must be positive, got {self.density_scale}")

    @property
    def rotation(self) -> np.ndarray:
        """(3,3) rotation of the piece in the body frame [-]."""
        return np.asarray(Rotation.from_quat(self.quaternion).as_matrix())

    @property
    def volume(self) -> float:
        """Volume [m^3]."""
        if self.kind == "box":
            return float(np.prod(self.dims))
        if self.kind == "cylinder":
            return math.pi * self.dims[0] ** 2 * self.dims[1]
        return 4.0 / 3.0 * math.pi * self.dims[0] ** 3

    def local_inertia(self, mass: float) -> np.ndarray:
        """(3,3) inertia tensor about the piece's centre in its own axes [kg m^2] for ``mass`` [kg]."""
        if self.kind == "box":
            a, b, c = self.dims
            return mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
        if self.kind == "cylinder":
            r, h = self.dims
            side = mass * (3.0 * r * r + h * h) / 12.0
            return np.diag([side, side, 0.5 * mass * r * r])
        return np.eye(3) * 0.4 * mass * self.dims[0] ** 2

    def support(self, direction: np.ndarray, rotation: np.ndarray, translation: np.ndarray) -> float:
        """max over the piece of ``x . direction`` after the body transform (rotation, translation) [m]."""
        R = rotation @ self.rotation
        centre = float(direction @ (rotation @ np.asarray(self.position) + translation))
        local = R.T @ direction
        if self.kind == "box":
            return centre + float(np.abs(local) @ (0.5 * np.asarray(self.dims)))
        if self.kind == "cylinder":
            r, h = self.dims
            axial = abs(float(local[2]))
            return centre + 0.5 * h * axial + r * math.sqrt(max(0.0, 1.0 - axial * axial))
        return centre + self.dims[0]

    def radial_extent(self, rotation: np.ndarray) -> float:
        """Largest distance of the piece from the z axis after ``rotation`` about the body origin [m].

        Exact for a box (its farthest corner) and a sphere. A cylinder's farthest point lies on one
        of its two rim circles; each is taken as the polygon of :data:`RIM_SIDES` sides drawn round
        it, which holds the circle, so the figure is never short and exceeds the truth by at most
        1 / cos(pi / RIM_SIDES) - 1 = 0.12 % of the rim's radius.
        """
        R = rotation @ self.rotation
        centre = rotation @ np.asarray(self.position, dtype=float)
        if self.kind == "sphere":
            return float(np.hypot(centre[0], centre[1])) + self.dims[0]
        if self.kind == "box":
            local = _BOX_CORNERS * (0.5 * np.asarray(self.dims))
        else:
            r, h = self.dims
            rim = (r / math.cos(math.pi / RIM_SIDES)) * _RIM_VERTICES
            local = np.vstack([np.column_stack([rim, np.full(RIM_SIDES, z)]) for z in (-0.5 * h, 0.5 * h)])
        points = centre + local @ R.T
        return float(np.max(np.hypot(points[:, 0], points[:, 1])))


def support(
    pieces: Iterable[Piece],
    direction: Sequence[float],
    rotation: np.ndarray | None = None,
    translation: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
) -> float:
    """max of ``x . direction`` over all pieces after the body transform [m]."""
    d = np.asarray(direction, dtype=float)
    R = np.eye(3) if rotation is None else rotation
    t = np.asarray(translation, dtype=float)
    return max(p.support(d, R, t) for p in pieces)


def radial_extent(pieces: Iterable[Piece], rotation: np.ndarray | None = None) -> float:
    """Radius of the smallest vertical cylinder about the frame's z axis that holds the pieces after
    ``rotation`` [m] (:meth:`Piece.radial_extent`).

    A round body (a bowl, a cup) gets its own radius; the corner of its bounding box lies sqrt(2)
    times further out.
    """
    R = np.eye(3) if rotation is None else rotation
    return max(p.radial_extent(R) for p in pieces)


def aabb(
    pieces: Sequence[Piece],
    rotation: np.ndarray | None = None,
    translation: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray]:
    """The exact axis-aligned bounds (lower (3,), upper (3,)) of the pieces after the transform [m]."""
    axes = np.eye(3)
    upper = np.array([support(pieces, a, rotation, translation) for a in axes])
    lower = -np.array([support(pieces, -a, rotation, translation) for a in axes])
    return lower, upper


@dataclass(frozen=True)
class MassProperties:
    """Mass [kg], centre of mass (3,) in the body frame [m] and inertia (3,3) about it [kg m^2]."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def mass_properties(pieces: Sequence[Piece], density_kg_m3: float) -> MassProperties:
    """Sum the pieces' masses and inertias (parallel-axis theorem) at ``density_kg_m3`` [kg/m^3]."""
    masses = np.array([p.volume * p.density_scale * density_kg_m3 for p in pieces])
    centres = np.array([p.position for p in pieces], dtype=float)
    total = float(masses.sum())
    com = (masses[:, None] * centres).sum(axis=0) / total
    inertia = np.zeros((3, 3))
    for piece, m, c in zip(pieces, masses, centres, strict=True):
        R = piece.rotation
        r = c - com
        inertia += R @ piece.local_inertia(float(m)) @ R.T + m * (float(r @ r) * np.eye(3) - np.outer(r, r))
    return MassProperties(total, com, inertia)


def _quat_from_axes(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> tuple[float, float, float, float]:
    q = Rotation.from_matrix(np.column_stack([x, y, z])).as_quat()
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def ring_wall(
    outer_radius: float,
    thickness: float,
    z_bottom: float,
    z_top: float,
    segments: int,
    density_scale: float = 1.0,
) -> list[Piece]:
    """A vertical cylindrical wall as ``segments`` boxes whose outer faces circumscribe the circle.

    Box k is centred at azimuth ``2 pi k / segments``; with ``segments`` a multiple of 4 the faces at
    +-x and +-y sit exactly at ``outer_radius`` [m].
    """
    if segments < 8 or segments % 4:
        raise ValueError(f"a ring wall needs a multiple of 4 segments, at least 8, got {segments}")
    if not 0.0 < thickness < outer_radius or z_top <= z_bottom:
        raise ValueError("a ring wall needs 0 < thickness < radius and z_top > z_bottom")
    width = 2.0 * outer_radius * math.tan(math.pi / segments)
    height = z_top - z_bottom
    z = 0.5 * (z_bottom + z_top)
    pieces = []
    for k in range(segments):
        a = 2.0 * math.pi * k / segments
        radial = np.array([math.cos(a), math.sin(a), 0.0])
        tangent = np.array([-math.sin(a), math.cos(a), 0.0])
        centre = radial * (outer_radius - 0.5 * thickness)
        pieces.append(
            Piece(
                "box",
                (thickness, width, height),
                (float(centre[0]), float(centre[1]), z),
                _quat_from_axes(radial, tangent, np.array([0.0, 0.0, 1.0])),
                density_scale,
            )
        )
    return pieces


@lru_cache(maxsize=64)
def spherical_shell(
    outer_radius: float,
    thickness: float,
    rings: int,
    z_centre: float,
    polar_start_rad: float,
    polar_end_rad: float,
) -> tuple[Piece, ...]:
    """A zone of a spherical shell open at the top (a bowl) as rings of boxes tangent to the sphere.

    The sphere's centre is at height ``z_centre``; the zone covers polar angles, measured from the
    bottom pole, from ``polar_start_rad`` to ``polar_end_rad`` <= pi/2 [rad]. Each box's outer face
    touches the sphere at its centre; its edges stand off by at most ``l^2 / (8 R)`` [m].

    The result is cached: a bowl's 500 pieces took 0.14 s to build, and a benchmark trial built
    them four times (twice for each of its two spawns, in the perception scene and the rollout).
    """
    if rings < 2 or not 0.0 <= polar_start_rad < polar_end_rad <= math.pi / 2:
        raise ValueError("a spherical shell needs at least 2 rings and 0 <= start < end <= pi/2")
    step = (polar_end_rad - polar_start_rad) / rings
    pieces = []
    for i in range(rings):
        psi = polar_start_rad + (i + 0.5) * step
        length = 2.0 * outer_radius * math.tan(0.5 * step) * 1.02
        n_seg = max(8, 4 * math.ceil(2.0 * math.pi * math.sin(psi) / step / 4))
        width = 2.0 * outer_radius * math.sin(psi + 0.5 * step) * math.tan(math.pi / n_seg) * 1.02
        for k in range(n_seg):
            a = 2.0 * math.pi * k / n_seg
            normal = np.array([math.sin(psi) * math.cos(a), math.sin(psi) * math.sin(a), -math.cos(psi)])
            azimuth = np.array([-math.sin(a), math.cos(a), 0.0])
            meridian = np.cross(normal, azimuth)
            centre = np.array([0.0, 0.0, z_centre]) + normal * (outer_radius - 0.5 * thickness)
            pieces.append(
                Piece(
                    "box",
                    (thickness, width, length),
                    (float(centre[0]), float(centre[1]), float(centre[2])),
                    _quat_from_axes(normal, azimuth, meridian),
                )
            )
    return tuple(pieces)


def box_walls(outer_x: float, outer_y: float, thickness: float, z_bottom: float, z_top: float) -> list[Piece]:
    """Four vertical walls of an open rectangular box with outer size ``outer_x`` x ``outer_y`` [m]."""
    if thickness <= 0.0 or 2.0 * thickness >= min(outer_x, outer_y) or z_top <= z_bottom:
        raise ValueError("box walls need 0 < 2 * thickness < the outer sizes and z_top > z_bottom")
    h = z_top - z_bottom
    z = 0.5 * (z_bottom + z_top)
    hx, hy = 0.5 * outer_x - 0.5 * thickness, 0.5 * outer_y - 0.5 * thickness
    return [
        Piece("box", (thickness, outer_y, h), (hx, 0.0, z)),
        Piece("box", (thickness, outer_y, h), (-hx, 0.0, z)),
        Piece("box", (outer_x - 2.0 * thickness, thickness, h), (0.0, hy, z)),
        Piece("box", (outer_x - 2.0 * thickness, thickness, h), (0.0, -hy, z)),
    ]
