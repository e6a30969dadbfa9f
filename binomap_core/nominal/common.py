"""What the nominal motions share: hand geometry, object geometry and side-contact hand poses.

Task frame: x away from the demonstrator, y left, z up; the left arm works on the +y side of the
object and the right arm on the -y side.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.geometry.keyframes import HandKey, tcp_rotation
from binomap_core.models import Arm, ObjectGeometry
from binomap_core.nominal.model import TrialPlacement
from binomap_core.objects import get_category

FINGER_HALF_DEPTH_M = 0.010
"""Distance from the TCP to the side face of the closed fingers, along the TCP x axis [m] (Panda:
10 mm; xArm: 15 mm)."""
FINGERTIP_BEYOND_TCP_M = 0.010
"""How far the closed fingers' collision shape reaches beyond the TCP along the approach axis [m]
(Panda: 10 mm, measured against the table)."""
TOUCH_GAP_M = 0.006
"""Gap between a hand and the object where the move into a pressed contact (a pivot's fingertips,
the face-down basket's squeeze) ends and the press begins [m]. The press is then part of the
contact window that a demonstration records, so a primitive whose contact adjustment (Eq. 4)
leaves a gap d_k at t_s still presses, by the motion's press + ``TOUCH_GAP_M`` - d_k."""
PRESS_S = 1.0
"""Duration of the press from :data:`TOUCH_GAP_M` off the object into it [s]: a shorter stroke is
smoothed away by stage 2's B-spline."""
SIDE = {"left": 1.0, "right": -1.0}
"""The y side of the object each arm works on [-]."""
CLOSING = {"left": np.array([-1.0, 0.0, 0.0]), "right": np.array([1.0, 0.0, 0.0])}
"""The jaws' closing axis of each arm in the task frame when the hand works on its side of the object
without a wrist twist (the Panda's home orientation) [-]."""


def object_geometry(category: str, size: Mapping[str, float], placement: TrialPlacement) -> ObjectGeometry:
    """The base object's geometry in the task frame, from its category, size [m] and placement."""
    cat = get_category(category)
    s = dict(size)
    height = cat.height(s)
    d = cat.characteristic_dimension(s)
    return ObjectGeometry(
        centroid=np.array([placement.x, placement.y, 0.5 * height]),
        extents=np.array([d, d, height]),
        characteristic_dimension_m=d,
        direction=np.array([0.0, 1.0, 0.0]),
        slice_height_m=cat.default_contact_height(s),
        category=category,
        size=s,
    )


def side_face_key(
    arm: Arm, contact: np.ndarray, normal: np.ndarray, along_m: float, squeeze_m: float, lean_rad: float = 0.0
) -> HandKey:
    """TCP key whose finger side face touches ``contact`` (3,) [m] with outward surface ``normal`` (3,).

    The TCP x axis lies along the normal and the approach axis along the surface, pointing down;
    the jaws close along :data:`CLOSING` of the arm. ``lean_rad`` [rad] then tips the approach axis
    towards the surface about the closing axis, so that only the face's lower part touches and the
    palm (about 11 mm proud of the fingers from 46 mm above the tip on a Panda) stays clear of a
    convex surface. The touching point is ``along_m`` [m] above the fingertip and the face is pressed
    ``squeeze_m`` [m] into the surface.
    """
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    down = np.array([0.0, 0.0, -1.0])
    R = tcp_rotation(down - np.dot(down, n) * n, CLOSING[arm])
    axes = R.as_matrix()
    tip = Rotation.from_rotvec(np.sign(np.dot(np.cross(axes[:, 2], -n), axes[:, 1])) * lean_rad * axes[:, 1])
    R = tip * R
    x, z = R.as_matrix()[:, 0], R.as_matrix()[:, 2]
    out = x if np.dot(x, n) > 0.0 else -x
    return HandKey(np.asarray(contact) + (FINGER_HALF_DEPTH_M - squeeze_m) * out + along_m * z, R)
