"""The motion of a ``pour``: a held container carried over the receiving one and tipped by a turn
of the wrist, with the hand kept clear of the receiving container's rim (task frame [m])."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.grasping import GripperGeometry
from binomap_core.models import Arm
from binomap_core.runtime.compose.handling import TURN_STEP_RAD, Footprint, Hold, Leg, translated

SIDE_APPROACH_MIN = 0.7
"""A TCP whose approach axis has at least this horizontal component [-] (45 deg from vertical)
holds its container from the side."""
PRE_TILT_RAD = math.radians(55.0)
"""A pour tips its container this far over the receiving one before it goes down to pour (its
water still inside): the container upright there would stand in the receiving one's place [rad]."""
LIP_BACK_SHARE = 0.6
"""How far back from the receiving container's centre the pouring lip is put, as a share of that
container's half width [-]: the stream leaves the lip moving forward (in physics at about 1 m/s
from a 15 cm pitcher), so it crosses the opening and is caught by the far inner wall."""
HAND_CLEARANCE_M = 0.01
"""Wherever the hand (palm and opened fingers) is over the receiving container's footprint, its
lowest point stays this far above that container's top during the pour [m]: a hand that tips a
container held round its body swings its fingers down beside the lip, onto the rim."""
HAND_SAMPLES = 4
"""Sample points per edge of each of the hand's boxes, corners included [-]."""


def pour_direction(tcp: np.ndarray, container: Footprint, into: Footprint) -> np.ndarray:
    """The horizontal unit direction (3,) a container held at TCP pose ``tcp`` pours towards by a
    turn of the wrist: perpendicular to the approach axis, on the side facing ``into`` (for a hand
    from above, whose turn does not tip it, straight towards ``into``)."""
    towards = np.array([*(np.asarray(into.centre_xy) - container.centre_xy), 0.0])
    approach = np.array([tcp[0, 2], tcp[1, 2], 0.0])
    if float(np.linalg.norm(approach)) > SIDE_APPROACH_MIN:
        d = np.cross(approach, [0.0, 0.0, 1.0])
        d = d if float(d @ towards) >= 0.0 else -d
    else:
        d = towards
    out: np.ndarray = d / max(float(np.linalg.norm(d)), 1e-9)
    return out


def hand_points(gripper: GripperGeometry) -> np.ndarray:
    """(K,3) points on the boxes of the palm and the two fingers opened wide, TCP frame [m]: the
    hand as the pour's rim check sees it (open, since a hold keeps no jaw width)."""
    boxes = np.stack([*gripper.finger_boxes(gripper.max_opening_m), gripper.palm_box()])
    u = np.linspace(0.0, 1.0, HAND_SAMPLES)
    grid = np.stack(np.meshgrid(u, u, u, indexing="ij"), axis=-1).reshape(-1, 3)
    return np.concatenate([lo + grid * (hi - lo) for lo, hi in boxes])


def rim_overlap_m(tcp: np.ndarray, hand: np.ndarray, into: Footprint) -> float:
    """How far [m] the hand (``hand``, TCP-frame points) at TCP pose ``tcp`` dips below
    :data:`HAND_CLEARANCE_M` over ``into``'s top where it is over ``into``'s footprint (a disc of
    its half width, widened by the clearance); 0 when it is clear."""
    points = hand @ tcp[:3, :3].T + tcp[:3, 3]
    over = np.linalg.norm(points[:, :2] - into.centre_xy, axis=1) <= into.half_width + HAND_CLEARANCE_M
    if not np.any(over):
        return 0.0
    return max(0.0, into.top_z + HAND_CLEARANCE_M - float(np.min(points[over, 2])))


def _turned(T: np.ndarray, approach: np.ndarray, angle_rad: float) -> np.ndarray:
    """``T`` with its orientation turned by ``angle_rad`` about ``approach`` (its position kept)."""
    out = np.array(T)
    out[:3, :3] = Rotation.from_rotvec(approach * angle_rad).as_matrix() @ T[:3, :3]
    return out


def _tipping(
    T: np.ndarray, container: Footprint, into: Footprint, d: np.ndarray, turn: float, clearance_m: float
) -> tuple[np.ndarray, float]:
    """Where the TCP goes (position (3,)) for the container tipped by ``turn`` [rad] towards
    ``d`` to have its lip ``clearance_m`` above ``into``'s rim, :data:`LIP_BACK_SHARE` back from
    its centre, and the height [m] it is carried at on the way."""
    approach = T[:3, 2]
    lip = np.array([*container.centre_xy, container.top_z]) + container.half_width * d
    lip_after = Rotation.from_rotvec(approach * turn).apply(lip - T[:3, 3])
    lip_goal = np.array(
        [*(into.centre_xy - LIP_BACK_SHARE * into.half_width * d[:2]), into.top_z + clearance_m]
    )
    goal: np.ndarray = lip_goal - lip_after
    carry = max(float(goal[2]), T[2, 3] + into.top_z + clearance_m - container.bottom_z)
    return goal, carry


def pour_legs(
    tcp: Mapping[Arm, np.ndarray],
    hold: Hold,
    container: Footprint,
    into: Footprint,
    angle_rad: float,
    hold_s: float,
    clearance_m: float,
    room_rad: tuple[float, float],
    gripper: GripperGeometry,
) -> list[Leg] | None:
    """Pour the held container (now at ``container``) into ``into`` by a turn of the wrist: the
    holding arm's last joint turns the hand by ``angle_rad`` about its approach axis (for a
    container held from the side, a horizontal axis). It tips towards :func:`pour_direction`, or
    the opposite way, with the container on the other side of ``into``; a way is open when the
    joint has room for its turn (``room_rad``: how far it may turn up and down from where it is
    [rad]), and of the open ways the one whose hand (``gripper``'s palm and fingers) needs the
    least raising to clear ``into``'s rim (:func:`rim_overlap_m`) is taken, towards ``into`` on a
    tie. The container is first raised until its bottom clears ``into``'s top by ``clearance_m``
    and carried above where the turn brings its lip (the rim point on the side it tips to) over
    ``into``'s opening, tipped :data:`PRE_TILT_RAD` there, taken down until that lip will be
    ``clearance_m`` above ``into``'s rim (higher, where the hand would otherwise come down on the
    rim), and tipped the rest of the way; after ``hold_s`` [s] it turns back the same way (task
    frame [m]). ``None`` when the joint has room for neither turn."""
    arm = hold.arms[0]
    T = tcp[arm]
    approach = T[:3, 2]
    hand = hand_points(gripper)
    ways: list[tuple[float, float, np.ndarray, np.ndarray, float]] = []
    for d in (pour_direction(T, container, into), -pour_direction(T, container, into)):
        turn = float(np.sign(approach @ np.cross([0.0, 0.0, 1.0], d)) or 1.0) * angle_rad
        if (room_rad[0] if turn > 0.0 else room_rad[1]) < angle_rad:
            continue
        goal, carry = _tipping(T, container, into, d, turn, clearance_m)
        first = float(np.sign(turn)) * min(PRE_TILT_RAD, abs(turn))
        at = np.array(T)
        at[:3, 3] = goal
        angles = np.linspace(first, turn, math.ceil(abs(turn - first) / TURN_STEP_RAD) + 1)
        raise_m = max(rim_overlap_m(_turned(at, approach, a), hand, into) for a in angles)
        ways.append((raise_m, turn, goal, at, carry))
    if not ways:
        return None
    raise_m, turn, goal, at, carry = min(ways, key=lambda way: way[0])
    carry = max(carry, float(goal[2]) + raise_m)
    raised = translated(T, np.array([0.0, 0.0, carry - T[2, 3]]))
    over = translated(raised, np.array([goal[0] - T[0, 3], goal[1] - T[1, 3], 0.0]))
    first = float(np.sign(turn)) * min(PRE_TILT_RAD, abs(turn))
    leaning = _turned(over, approach, first)
    down = translated(leaning, np.array([0.0, 0.0, goal[2] + raise_m - carry]))
    tipped = _turned(translated(over, np.array([0.0, 0.0, goal[2] + raise_m - carry])), approach, turn)
    return [
        Leg({arm: raised}),
        Leg({arm: over}),
        Leg({arm: leaning}, "turn", turn_rad=first),
        Leg({arm: down}),
        Leg({arm: tipped}, "turn", turn_rad=turn - first),
        Leg({arm: tipped}, "hold", hold_s),
        Leg({arm: over}, "retrace", back_to=2),
    ]
