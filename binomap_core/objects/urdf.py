"""URDF text for a one-link object made of convex pieces, cached by content hash.

Every ``<collision>`` piece has a matching ``<visual>`` so the camera sees what the physics feels.
Files are written once per content into a per-user temp folder, atomically, so parallel runs that
generate the same object never read a half-written file.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

from scipy.spatial.transform import Rotation

from binomap_core.io import write_text
from binomap_core.objects.pieces import MassProperties, Piece

CACHE_ENV = "BINOMAP_URDF_CACHE"
"""Environment variable: folder of the generated URDF cache (default: a per-user temp folder)."""


def _f(x: float) -> str:
    return f"{x:.9g}"


def _geometry(piece: Piece) -> str:
    if piece.kind == "box":
        return f'<box size="{" ".join(_f(d) for d in piece.dims)}"/>'
    if piece.kind == "cylinder":
        return f'<cylinder radius="{_f(piece.dims[0])}" length="{_f(piece.dims[1])}"/>'
    return f'<sphere radius="{_f(piece.dims[0])}"/>'


def _origin(piece: Piece) -> str:
    rpy = Rotation.from_quat(piece.quaternion).as_euler("xyz")
    return (
        f'<origin xyz="{" ".join(_f(v) for v in piece.position)}" '
        f'rpy="{" ".join(_f(float(v)) for v in rpy)}"/>'
    )


def urdf_text(name: str, pieces: Sequence[Piece], mass: MassProperties, rgba: Sequence[float]) -> str:
    """The URDF of one link named ``name`` with the pieces as collisions and visuals.

    Args:
        name: robot and link name.
        pieces: the convex pieces in the link frame [m].
        mass: mass [kg], centre of mass [m] and inertia about it [kg m^2], in the link axes.
        rgba: colour of the visuals (4 values in [0, 1]).
    """
    if not pieces:
        raise ValueError(f"object '{name}' has no pieces")
    inertia = mass.inertia
    colour = " ".join(_f(c) for c in rgba)
    parts = [
        f'<?xml version="1.0"?>\n<robot name="{name}">\n <material name="surface"><color rgba="{colour}"/>'
        f'</material>\n <link name="{name}">',
        f'  <inertial><origin xyz="{" ".join(_f(float(c)) for c in mass.com)}" rpy="0 0 0"/>'
        f'<mass value="{_f(mass.mass)}"/><inertia ixx="{_f(inertia[0, 0])}" ixy="{_f(inertia[0, 1])}" '
        f'ixz="{_f(inertia[0, 2])}" iyy="{_f(inertia[1, 1])}" iyz="{_f(inertia[1, 2])}" izz="{_f(inertia[2, 2])}"/></inertial>',
    ]
    for piece in pieces:
        geom, origin = _geometry(piece), _origin(piece)
        parts.append(f"  <collision>{origin}<geometry>{geom}</geometry></collision>")
        parts.append(f'  <visual>{origin}<geometry>{geom}</geometry><material name="surface"/></visual>')
    parts.append(" </link>\n</robot>\n")
    return "\n".join(parts)


def cache_dir() -> Path:
    """The folder of generated URDFs: ``$BINOMAP_URDF_CACHE`` or ``<tmp>/binomap-urdf-<uid>``."""
    override = os.environ.get(CACHE_ENV)
    if override:
        return Path(override)
    return Path(tempfile.gettempdir()) / f"binomap-urdf-{os.getuid()}"


def cached_urdf(text: str) -> Path:
    """Write ``text`` to the cache under its content hash (once, atomically) and return the path."""
    path = cache_dir() / f"{hashlib.sha256(text.encode()).hexdigest()[:24]}.urdf"
    if not path.exists():
        write_text(path, text, force=True)
    return path
