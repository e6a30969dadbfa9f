"""Points on the surface of a category instance's convex pieces, with their outward normals."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from binomap_core.objects.pieces import Piece


def _grid(n_a: int, n_b: int) -> tuple[np.ndarray, np.ndarray]:
    """Cell centres of an n_a x n_b grid over [-0.5, 0.5]^2 [-]."""
    a = (np.arange(n_a) + 0.5) / n_a - 0.5
    b = (np.arange(n_b) + 0.5) / n_b - 0.5
    ga, gb = np.meshgrid(a, b, indexing="ij")
    return ga.ravel(), gb.ravel()


def _count(length: float, spacing: float) -> int:
    return max(1, math.ceil(length / spacing))


def _box(dims: Sequence[float], spacing: float) -> tuple[np.ndarray, np.ndarray]:
    points, normals = [], []
    for axis in range(3):
        i, j = (axis + 1) % 3, (axis + 2) % 3
        ga, gb = _grid(_count(dims[i], spacing), _count(dims[j], spacing))
        for sign in (-1.0, 1.0):
            face = np.zeros((ga.size, 3))
            face[:, axis] = 0.5 * sign * dims[axis]
            face[:, i] = ga * dims[i]
            face[:, j] = gb * dims[j]
            normal = np.zeros((ga.size, 3))
            normal[:, axis] = sign
            points.append(face)
            normals.append(normal)
    return np.vstack(points), np.vstack(normals)


def _cylinder(radius: float, length: float, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    ga, gb = _grid(max(8, _count(2.0 * math.pi * radius, spacing)), _count(length, spacing))
    angle = 2.0 * math.pi * (ga + 0.5)
    radial = np.column_stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)])
    points, normals = [radial * radius + np.outer(gb * length, [0.0, 0.0, 1.0])], [radial]
    rings = _count(radius, spacing)
    for k in range(rings):
        r = (k + 0.5) * radius / rings
        n = max(4, _count(2.0 * math.pi * r, spacing))
        a = 2.0 * math.pi * np.arange(n) / n
        ring = np.column_stack([r * np.cos(a), r * np.sin(a), np.zeros(n)])
        for sign in (-1.0, 1.0):
            points.append(ring + np.array([0.0, 0.0, 0.5 * sign * length]))
            normals.append(np.tile([0.0, 0.0, sign], (n, 1)))
    return np.vstack(points), np.vstack(normals)


def _sphere(radius: float, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    n = max(16, math.ceil(4.0 * math.pi * radius * radius / (spacing * spacing)))
    k = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * k / n)
    azimuth = math.pi * (1.0 + math.sqrt(5.0)) * k
    unit = np.column_stack([np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)])
    return radius * unit, unit


def piece_surface(piece: Piece, spacing_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Points (M,3) on the surface of ``piece`` about ``spacing_m`` apart and their outward unit
    normals (M,3), in the body frame [m]."""
    if piece.kind == "box":
        local, normals = _box(piece.dims, spacing_m)
    elif piece.kind == "cylinder":
        local, normals = _cylinder(piece.dims[0], piece.dims[1], spacing_m)
    else:
        local, normals = _sphere(piece.dims[0], spacing_m)
    R = piece.rotation
    return local @ R.T + np.asarray(piece.position), normals @ R.T


def pieces_surface(pieces: Sequence[Piece], spacing_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Points (M,3) on the surfaces of all ``pieces`` (faces inside other pieces included) and their
    outward normals (M,3), body frame [m]."""
    if not pieces:
        return np.zeros((0, 3)), np.zeros((0, 3))
    parts = [piece_surface(p, spacing_m) for p in pieces]
    return np.vstack([p for p, _ in parts]), np.vstack([n for _, n in parts])
