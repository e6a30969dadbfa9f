"""Keyframed bimanual TCP motions, densified into a :class:`BimanualPrimitive` in the task frame.

Keys give TCP poses (the robot's tool frame: z the approach axis, y the jaws' closing axis); the
primitive stores Algorithm 1's hand frames, related by the default hand -> TCP rotation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation, Slerp

from binomap_core.models import ARMS, Arm, BimanualPrimitive, ObjectGeometry, PoseTrajectory, SkillCategory
from binomap_core.robot.frames import HAND_TO_TCP_DEFAULT

STEP_M = 0.03
"""Largest TCP translation between densified samples [m]."""
STEP_RAD = math.radians(10.0)
"""Largest TCP rotation between densified samples [rad]."""


PEAK_SPEED_RATIO = 1.875
"""Peak over mean speed of the minimum-jerk time law [-]."""


def minimum_jerk(u: np.ndarray) -> np.ndarray:
    """The minimum-jerk time law s(u) = 10u^3 - 15u^4 + 6u^5 on normalised time ``u`` in [0, 1] [-]."""
    out: np.ndarray = u**3 * (10.0 - 15.0 * u + 6.0 * u**2)
    return out


def turn_about(rotvec: npt.ArrayLike, point: npt.ArrayLike) -> np.ndarray:
    """The rigid 4x4 rotation by the rotation vector ``rotvec`` (3,) [rad] about the axis through
    ``point`` (3,) [m] (task frame)."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    T[:3, 3] = np.asarray(point, dtype=np.float64) - T[:3, :3] @ np.asarray(point, dtype=np.float64)
    return T


def tcp_rotation(approach: np.ndarray, closing: np.ndarray) -> Rotation:
    """The TCP orientation with z along ``approach`` and y along ``closing`` (made orthogonal) [-]."""
    z = np.asarray(approach, dtype=np.float64)
    z = z / np.linalg.norm(z)
    y = np.asarray(closing, dtype=np.float64)
    y = y - np.dot(y, z) * z
    norm = float(np.linalg.norm(y))
    if norm < 1e-9:
        raise ValueError("the closing axis must not be parallel to the approach axis")
    y = y / norm
    return Rotation.from_matrix(np.column_stack([np.cross(y, z), y, z]))


@dataclass(frozen=True, eq=False)
class HandKey:
    """One TCP pose: ``position`` (3,) [m] and ``rotation`` in the task frame."""

    position: np.ndarray
    rotation: Rotation

    def __post_init__(self) -> None:
        pos = np.array(self.position, dtype=np.float64)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)):
            raise ValueError("a key position must be a finite (3,) vector")
        object.__setattr__(self, "position", pos)

    def moved(self, offset: npt.ArrayLike) -> HandKey:
        """The same orientation, translated by ``offset`` (3,) [m]."""
        return HandKey(self.position + np.asarray(offset, dtype=np.float64), self.rotation)

    def transformed(self, T: np.ndarray) -> HandKey:
        """This key seen through the rigid 4x4 transform ``T`` [m]."""
        R = Rotation.from_matrix(T[:3, :3])
        return HandKey(T[:3, :3] @ self.position + T[:3, 3], R * self.rotation)


def keys_moved(
    keys: Mapping[Arm, HandKey], offset: Mapping[Arm, npt.ArrayLike] | npt.ArrayLike
) -> dict[Arm, HandKey]:
    """Both arms' keys, each moved by its arm's ``offset`` (3,) [m], or all by one."""
    return {a: keys[a].moved(offset[a] if isinstance(offset, Mapping) else offset) for a in ARMS}


def keys_turned(keys: Mapping[Arm, HandKey], centre: npt.ArrayLike, angle_rad: float) -> dict[Arm, HandKey]:
    """Both arms' keys turned rigidly by ``angle_rad`` [rad] about the task y axis through ``centre``
    (3,) [m]."""
    T = turn_about([0.0, angle_rad, 0.0], centre)
    return {a: keys[a].transformed(T) for a in ARMS}


@dataclass
class KeyTimeline:
    """Both arms' keys on one timeline: start with :meth:`__init__`, append with :meth:`to`."""

    left: HandKey
    right: HandKey
    keys: list[tuple[float, HandKey, HandKey]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.keys:
            self.keys.append((0.0, self.left, self.right))

    @property
    def last(self) -> dict[Arm, HandKey]:
        """The latest key of each arm."""
        _, left, right = self.keys[-1]
        return {"left": left, "right": right}

    def to(self, duration_s: float, left: HandKey | None = None, right: HandKey | None = None) -> KeyTimeline:
        """Move both arms to new keys (``None`` holds an arm) within ``duration_s`` [s]."""
        if not duration_s > 0.0:
            raise ValueError("a key's duration must be positive")
        t, prev_l, prev_r = self.keys[-1]
        self.keys.append((t + duration_s, left or prev_l, right or prev_r))
        return self

    def go(self, duration_s: float, keys: Mapping[Arm, HandKey]) -> KeyTimeline:
        """Move both arms to ``keys`` within ``duration_s`` [s]."""
        return self.to(duration_s, keys["left"], keys["right"])

    def transformed(self, T: np.ndarray) -> KeyTimeline:
        """All keys seen through the rigid 4x4 transform ``T`` [m]."""
        keys = [(t, a.transformed(T), b.transformed(T)) for t, a, b in self.keys]
        return KeyTimeline(keys[0][1], keys[0][2], keys)

    def dense(self) -> tuple[np.ndarray, dict[Arm, np.ndarray]]:
        """Times (T,) [s] and per arm (T,4,4) TCP poses, linear in position and slerped, with samples
        at most :data:`STEP_M` / :data:`STEP_RAD` apart. Each segment follows the minimum-jerk time
        law, so both arms come to rest at every key (no velocity jumps between segments)."""
        times: list[float] = [self.keys[0][0]]
        mats: dict[Arm, list[np.ndarray]] = {
            a: [_matrix(k)] for a, k in zip(ARMS, self.keys[0][1:], strict=True)
        }
        for (t0, *k0), (t1, *k1) in zip(self.keys[:-1], self.keys[1:], strict=True):
            n = 1
            for a, b in zip(k0, k1, strict=True):
                dist = float(np.linalg.norm(b.position - a.position))
                angle = float((a.rotation.inv() * b.rotation).magnitude())
                n = max(
                    n,
                    math.ceil(PEAK_SPEED_RATIO * dist / STEP_M),
                    math.ceil(PEAK_SPEED_RATIO * angle / STEP_RAD),
                )
            u = np.linspace(0.0, 1.0, n + 1)[1:]
            for arm, a, b in zip(ARMS, k0, k1, strict=True):
                slerp = Slerp([0.0, 1.0], Rotation.concatenate([a.rotation, b.rotation]))
                for s in minimum_jerk(u):
                    mats[arm].append(_matrix(HandKey((1 - s) * a.position + s * b.position, slerp(s))))
            times.extend(np.linspace(t0, t1, n + 1)[1:].tolist())
        return np.array(times), {a: np.stack(m) for a, m in mats.items()}

    def primitive(
        self,
        skill: str,
        category: SkillCategory,
        primary_arm: Arm | None,
        base_object: ObjectGeometry,
        hyperparameters: dict[str, float | int | str | bool] | None = None,
    ) -> BimanualPrimitive:
        """The densified motion as a primitive (hand frames) in the task frame."""
        times, mats = self.dense()
        to_hand = np.eye(4)
        to_hand[:3, :3] = HAND_TO_TCP_DEFAULT.T
        arms = {a: PoseTrajectory.from_matrices(times, mats[a] @ to_hand) for a in ARMS}
        return BimanualPrimitive(
            kind=BimanualPrimitive.KIND,
            schema_version=BimanualPrimitive.SCHEMA_VERSION,
            skill=skill,
            category=category,
            primary_arm=primary_arm,
            left=arms["left"],
            right=arms["right"],
            base_object=base_object,
            hyperparameters=hyperparameters or {},
        )


def _matrix(key: HandKey) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = key.rotation.as_matrix()
    T[:3, 3] = key.position
    return T
