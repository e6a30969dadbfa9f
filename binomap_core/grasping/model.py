"""The grasp generator's data: the gripper geometry it checks, its settings, a request and the
candidates it returns.

Frames: the task frame has the table top at z = 0, x away from the demonstrator and +y towards the
left arm. In the TCP frame z is the approach axis (from the palm to the fingertips, into the object),
y the jaws' closing axis and x = y x z. Units: m, rad (settings in degrees say so).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal

import numpy as np

from binomap_core.errors import ConfigError, InputError
from binomap_core.robot.description import ArmSpec

FINGER_DEPTH_M = 0.04
"""Pad length along the approach axis of an arm that declares no lower ``palm_above_tcp_m`` [m]: the
Panda's hand body starts 37 mm above its TCP and the xArm's inner knuckles 47 mm above its TCP
(their URDF collision meshes)."""
PALM_HALF_EXTENTS_M = (0.04, 0.105, 0.056)
"""Half extents of the hand body box along TCP x, y, z [m]: large enough for both built-in hands
(half extents of the Panda hand's collision mesh: 32, 104 and 46 mm; of the xArm gripper base: 38,
51 and 56 mm, its knuckles reaching 89 mm out along y). The robot description does not declare the hand's size, so
:meth:`GripperGeometry.of_arm` uses this conservative box for every arm."""


_CORNERS = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])


def box_corners(box: np.ndarray) -> np.ndarray:
    """(8,3) corners of a box given as (2,3) [lower, upper] corners [m]."""
    return np.asarray(box)[_CORNERS, np.arange(3)]


def _positive(value: float, name: str) -> None:
    if not (np.isfinite(value) and value > 0.0):
        raise ConfigError(f"{name} must be positive, got {value}", field=name)


@dataclass(frozen=True)
class GripperGeometry:
    """Parallel-jaw geometry a generator checks, in the TCP frame [m].

    Fields:
        max_opening_m: widest jaw gap [m].
        finger_depth_m: pad length along the approach axis, measured up from the TCP, which sits at
            the fingertips' centre [m]; the closing region spans z in [-finger_depth_m, 0].
        finger_width_m: pad extent along TCP x [m].
        finger_thickness_m: each finger's thickness along the closing axis y [m].
        palm_half_extents_m: (3,) half extents of the hand body box, which starts finger_depth_m
            above the TCP (along -z) and reaches 2 * palm_half_extents_m[2] further up [m].
    """

    max_opening_m: float
    finger_depth_m: float
    finger_width_m: float
    finger_thickness_m: float
    palm_half_extents_m: np.ndarray

    def __post_init__(self) -> None:
        for name in ("max_opening_m", "finger_depth_m", "finger_width_m", "finger_thickness_m"):
            _positive(float(getattr(self, name)), name)
        palm = np.array(self.palm_half_extents_m, dtype=np.float64)
        if palm.shape != (3,) or not np.all(np.isfinite(palm)) or np.any(palm <= 0.0):
            raise ConfigError(
                "palm_half_extents_m must be 3 positive half extents", field="palm_half_extents_m"
            )
        palm.setflags(write=False)
        object.__setattr__(self, "palm_half_extents_m", palm)

    @classmethod
    def of_arm(cls, arm: ArmSpec) -> GripperGeometry:
        """The geometry of an arm's gripper: the widest gap of ``gripper.widths_m`` (the jaw links'
        collision shapes fully open), the finger width from ``finger_half_extents_m`` (twice its x
        half extent) and each finger's thickness from its y half extent (half the closed pair, whose
        gap is about zero); 0.02 m where the arm declares no such box. The pad length is :data:`FINGER_DEPTH_M`, or ``palm_above_tcp_m`` when
        the arm declares a lower one (the built-in arms declare no finger length: their contact
        box's z half extent is 0). The hand body is :data:`PALM_HALF_EXTENTS_M`."""
        half = arm.finger_half_extents_m
        depth = FINGER_DEPTH_M if arm.palm_above_tcp_m is None else min(FINGER_DEPTH_M, arm.palm_above_tcp_m)
        return cls(
            max_opening_m=float(arm.gripper.widths_m[-1]),
            finger_depth_m=depth,
            finger_width_m=float(2.0 * half[0]) if half[0] > 0.0 else 0.02,
            finger_thickness_m=float(half[1]) if half[1] > 0.0 else 0.02,
            palm_half_extents_m=np.array(PALM_HALF_EXTENTS_M),
        )

    def finger_boxes(self, opening_m: float) -> np.ndarray:
        """(2,2,3) [lower, upper] corners, in the TCP frame, of the +y and the -y finger with the
        jaws ``opening_m`` apart [m]."""
        hx, g, t, d = 0.5 * self.finger_width_m, 0.5 * opening_m, self.finger_thickness_m, self.finger_depth_m
        return np.array([[[-hx, g, -d], [hx, g + t, 0.0]], [[-hx, -g - t, -d], [hx, -g, 0.0]]])

    def palm_box(self) -> np.ndarray:
        """(2,3) [lower, upper] corners of the hand body box in the TCP frame [m]."""
        hx, hy, hz = self.palm_half_extents_m
        return np.array([[-hx, -hy, -self.finger_depth_m - 2.0 * hz], [hx, hy, -self.finger_depth_m]])


Approach = Literal["down", "side"]
"""How a grasp's approach axis may point: from above, or horizontally (see :class:`GraspSettings`)."""


@dataclass(frozen=True)
class GraspSettings:
    """What the generator samples and checks.

    Fields:
        friction: Coulomb coefficient of the friction-cone check [-].
        samples: surface points sampled [-].
        axes_per_sample: closing-axis directions tried per sampled point (around its normal) [-].
        max_tilt_deg: the approach axis stays within this of straight down (-z) [deg].
        table_clearance_m: fingers and palm keep this above the table top [m].
        width_margin_m: the jaws open this much wider than the object span before closing [m].
        min_contact_points: cloud points each pad must meet [-].
        seed: seed of the sampling [-].
        normal_radius_m: neighbourhood radius of the normal estimation [m]; below the thinnest
            wall's thickness, so that a thin wall's two faces keep their own normals.
        approach: ``down``, the approach within ``max_tilt_deg`` of straight down (a rim pinched
            from above), or ``side``, a horizontal approach (a container held round its body, to
            pour from).
    """

    friction: float = 0.5
    samples: int = 400
    axes_per_sample: int = 4
    max_tilt_deg: float = 60.0
    table_clearance_m: float = 0.005
    width_margin_m: float = 0.01
    min_contact_points: int = 3
    seed: int = 0
    normal_radius_m: float = 0.002
    approach: Approach = "down"

    def __post_init__(self) -> None:
        _positive(self.friction, "friction")
        _positive(self.normal_radius_m, "normal_radius_m")
        for name in ("samples", "axes_per_sample", "min_contact_points"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"{name} must be at least 1, got {getattr(self, name)}", field=name)
        if not 0.0 < self.max_tilt_deg <= 90.0:
            raise ConfigError(
                f"max_tilt_deg must be in (0, 90], got {self.max_tilt_deg}", field="max_tilt_deg"
            )
        for name in ("table_clearance_m", "width_margin_m"):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and value >= 0.0):
                raise ConfigError(f"{name} must be non-negative, got {value}", field=name)


@dataclass(frozen=True, eq=False)
class GraspCandidate:
    """One grasp.

    Fields:
        tcp_pose: 4x4 TCP pose in the task frame at the grasp [m].
        width_m: object span between the pads along the closing axis [m].
        contacts: (2,3) the two contact points in the task frame, the +y pad's first [m].
        score: higher is better, in [0, 1] [-].
        terms: the score's named terms, each in [0, 1], for the log [-].
    """

    tcp_pose: np.ndarray
    width_m: float
    contacts: np.ndarray
    score: float
    terms: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name, shape in (("tcp_pose", (4, 4)), ("contacts", (2, 3))):
            value = np.array(getattr(self, name), dtype=np.float64)
            if value.shape != shape or not np.all(np.isfinite(value)):
                raise InputError(f"{name} must be a finite {shape} array", field=name)
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "terms", MappingProxyType(dict(self.terms)))

    @property
    def position(self) -> np.ndarray:
        """(3,) TCP position in the task frame [m]."""
        return self.tcp_pose[:3, 3]

    @property
    def approach(self) -> np.ndarray:
        """(3,) the approach axis (TCP z) in the task frame [-]."""
        return self.tcp_pose[:3, 2]

    @property
    def closing(self) -> np.ndarray:
        """(3,) the closing axis (TCP y) in the task frame [-]."""
        return self.tcp_pose[:3, 1]

    def to_dict(self) -> dict[str, object]:
        """JSON-ready: the pose as a 4x4 list, the contacts as a 2x3 list [m]."""
        return {
            "tcp_pose": self.tcp_pose.tolist(),
            "width_m": float(self.width_m),
            "contacts": self.contacts.tolist(),
            "score": float(self.score),
            "terms": {k: float(v) for k, v in self.terms.items()},
        }


@dataclass(frozen=True)
class GraspPair:
    """A bimanual grasp: the left arm's on the object's +y side, the right's on its -y side, and the
    pair's score in [0, 1] [-]."""

    left: GraspCandidate
    right: GraspCandidate
    score: float

    def to_dict(self) -> dict[str, object]:
        """JSON-ready: both grasps and the pair's score."""
        return {"left": self.left.to_dict(), "right": self.right.to_dict(), "score": float(self.score)}


def _cloud(value: object, name: str, allow_empty: bool) -> np.ndarray:
    arr = np.array(value, dtype=np.float64)
    if arr.size == 0 and allow_empty:
        arr = arr.reshape(0, 3)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"{name} must be an (N,3) array of points [m], got shape {arr.shape}", field=name)
    if not allow_empty and len(arr) == 0:
        raise InputError(f"{name} is empty: no points to grasp", field=name)
    bad = ~np.all(np.isfinite(arr), axis=1)
    if np.any(bad):
        raise InputError(f"{name} holds {int(bad.sum())} non-finite points (NaN or inf)", field=name)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class GraspRequest:
    """What a generator is asked: the target object's segmented ``cloud`` (N,3) and the other
    objects' points ``obstacles`` (M,3), both in the task frame [m], the gripper and the settings.

    Raises:
        InputError: a cloud is not (N,3), holds NaN or inf, or the target's is empty (the message
            names the field).
    """

    cloud: np.ndarray
    gripper: GripperGeometry
    obstacles: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    settings: GraspSettings = field(default_factory=GraspSettings)

    def __post_init__(self) -> None:
        object.__setattr__(self, "cloud", _cloud(self.cloud, "cloud", allow_empty=False))
        object.__setattr__(self, "obstacles", _cloud(self.obstacles, "obstacles", allow_empty=True))
