"""Points on an object's surface, from its convex pieces: the cloud a perfect sensor that sees every
side would give. The dry-run stands it in for an object in a pose no scene can describe (one a
grasp has carried), and checks a grasp's fingers against the other objects' surfaces."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.objects.pieces import Piece

DEFAULT_SPACING_M = 0.004
"""Distance between neighbouring surface points [m]: about the sim cameras' density at 60 cm."""


def _grid(n_u: int, n_v: int) -> tuple[np.ndarray, np.ndarray]:
    u, v = np.meshgrid((np.arange(n_u) + 0.5) / n_u - 0.5, (np.arange(n_v) + 0.5) / n_v - 0.5)
    return u.ravel(), v.ravel()


def _box(dims: np.ndarray, spacing: float) -> np.ndarray:
    faces = []
    for axis in range(3):
        a, b = [i for i in range(3) if i != axis]
        u, v = _grid(max(1, round(dims[a] / spacing)), max(1, round(dims[b] / spacing)))
        for sign in (-0.5, 0.5):
            p = np.zeros((u.size, 3))
            p[:, a], p[:, b], p[:, axis] = u * dims[a], v * dims[b], sign * dims[axis]
            faces.append(p)
    return np.concatenate(faces)


def _cylinder(radius: float, length: float, spacing: float) -> np.ndarray:
    n_around = max(6, round(2 * np.pi * radius / spacing))
    n_along = max(1, round(length / spacing))
    angle, z = np.meshgrid(
        np.arange(n_around) * 2 * np.pi / n_around, (np.arange(n_along) + 0.5) / n_along - 0.5
    )
    side = np.column_stack(
        [radius * np.cos(angle.ravel()), radius * np.sin(angle.ravel()), length * z.ravel()]
    )
    rings = max(1, round(radius / spacing))
    caps = []
    for k in range(rings):
        r = radius * (k + 0.5) / rings
        n = max(3, round(2 * np.pi * r / spacing))
        t = np.arange(n) * 2 * np.pi / n
        for sign in (-0.5, 0.5):
            caps.append(np.column_stack([r * np.cos(t), r * np.sin(t), np.full(n, sign * length)]))
    return np.concatenate([side, *caps])


def _sphere(radius: float, spacing: float) -> np.ndarray:
    n = max(8, round(4 * np.pi * radius**2 / spacing**2))
    k = np.arange(n) + 0.5
    polar = np.arccos(1 - 2 * k / n)
    azimuth = np.pi * (1 + 5**0.5) * k
    return radius * np.column_stack(
        [np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)]
    )


def piece_surface(piece: Piece, spacing_m: float = DEFAULT_SPACING_M) -> np.ndarray:
    """(K,3) points on ``piece``'s surface in the body frame, about ``spacing_m`` apart [m]."""
    dims = np.asarray(piece.dims, dtype=np.float64)
    if piece.kind == "box":
        local = _box(dims, spacing_m)
    elif piece.kind == "cylinder":
        local = _cylinder(float(dims[0]), float(dims[1]), spacing_m)
    else:
        local = _sphere(float(dims[0]), spacing_m)
    rotated: np.ndarray = Rotation.from_quat(piece.quaternion).apply(local) + np.asarray(piece.position)
    return rotated


def surface_points(pieces: list[Piece], pose: np.ndarray, spacing_m: float = DEFAULT_SPACING_M) -> np.ndarray:
    """(N,3) points on the pieces' surfaces, the body at 4x4 ``pose`` [m] (where pieces overlap, the
    points inside another piece are kept)."""
    local = np.concatenate([piece_surface(p, spacing_m) for p in pieces])
    out: np.ndarray = local @ pose[:3, :3].T + pose[:3, 3]
    return out
