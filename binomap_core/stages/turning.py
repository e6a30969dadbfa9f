"""The frame of an object turning about one of its bottom edges (a lying box or bottle raised by
pivoting), for stage 3's ``pivot_frame`` size rule.

Positions are described in the vertical plane through the pivot edge's normal: ``a`` along the
horizontal unit ``outward`` (from the object's centre past the pivot edge), ``b`` up, both measured
from the pivot edge [m]; the coordinate along the edge is left alone. An object raised about that
edge turns by an angle theta(t) in that plane; a point fixed on the object keeps its coordinates in
the object's own (turned) frame, ``R(-theta) (a, b)``. A hand that rides the object keeps them too,
so its path can be mapped onto another size of object in that frame, waypoint by waypoint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def turn_angles(positions: np.ndarray, pivot: np.ndarray, outward: np.ndarray) -> np.ndarray:
    """The angle (T,) [rad] of each of ``positions`` (T,3) [m] about the pivot edge through ``pivot``
    (3,) [m], relative to the first position's, unwrapped (negative: turning up and over towards
    ``outward``): the object's turn, for a hand that rides a fixed point of it."""
    rel = np.asarray(positions, dtype=np.float64) - pivot
    phi = np.unwrap(np.arctan2(rel[:, 2], rel @ outward))
    out: np.ndarray = phi - phi[0]
    return out


@dataclass(frozen=True)
class BodyMap:
    """An affine map of the object-frame coordinates: a' = a + shift_a_m, b' = scale_b * b + shift_b_m
    ([m], [-], [m])."""

    shift_a_m: float = 0.0
    scale_b: float = 1.0
    shift_b_m: float = 0.0


def map_in_turning_frame(
    positions: np.ndarray,
    pivot: np.ndarray,
    new_pivot: np.ndarray,
    outward: np.ndarray,
    angles: np.ndarray,
    body: BodyMap,
) -> np.ndarray:
    """``positions`` (T,3) [m] mapped by ``body`` in the frame of an object turned by ``angles`` (T,)
    [rad] about the edge through ``pivot`` (3,) [m], and placed about the edge through ``new_pivot``
    (3,) [m] (z = 0 both); ``outward`` (3,) is the horizontal unit from the object's centre past
    the edge [-]."""
    rel = np.asarray(positions, dtype=np.float64) - pivot
    a, b = rel @ outward, rel[:, 2]
    c, s = np.cos(angles), np.sin(angles)
    wa = c * a + s * b + body.shift_a_m
    wb = body.scale_b * (-s * a + c * b) + body.shift_b_m
    a_new, b_new = c * wa - s * wb, s * wa + c * wb
    along = rel - np.outer(a, outward)
    along[:, 2] = 0.0
    out: np.ndarray = new_pivot + along + np.outer(a_new, outward)
    out[:, 2] = new_pivot[2] + b_new
    return out
