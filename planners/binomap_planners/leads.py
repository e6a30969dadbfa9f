"""The lead-in and lead-out around a primitive that starts and ends in contact: each working arm
comes in from a pre-contact pose ``clearance_m`` outwards (horizontally, away from the object's
centroid) and, at the end, leaves the same way and then rises (a hand that held the object from the
side lets go before it rises). Both the sim verifier and a benchmark trial of a learned primitive
run it so led, on one timeline for both arms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from binomap_core.errors import ConfigError
from binomap_core.geometry.keyframes import minimum_jerk
from binomap_core.models import ARMS, BimanualPrimitive, PoseTrajectory, other_arm

IDLE_TRAVEL_M = 0.01
"""An arm that travels less than this over the primitive is idle and gets no lead [m]."""


@dataclass(frozen=True)
class LeadSettings:
    """The lead-in and lead-out added around a candidate.

    Fields:
        clearance_m: horizontal distance of the pre-contact and release poses from contact [m].
        rise_m: rise of the release pose [m].
        lead_in_s, lead_out_s: durations [s]; the lead-out spends half its time going out, half rising.
        samples: samples per lead segment (the lead-out has two) [-].
    """

    clearance_m: float = 0.03
    rise_m: float = 0.03
    lead_in_s: float = 0.8
    lead_out_s: float = 0.6
    samples: int = 8

    def __post_init__(self) -> None:
        if min(self.clearance_m, self.rise_m) < 0.0 or min(self.lead_in_s, self.lead_out_s) <= 0.0:
            raise ConfigError("clearances must be non-negative and lead durations positive")
        if self.samples < 1:
            raise ConfigError("samples must be >= 1")


def _outwards(point: np.ndarray, centre: np.ndarray) -> np.ndarray:
    d = np.asarray(point - centre, dtype=np.float64)
    d[2] = 0.0
    n = float(np.linalg.norm(d))
    return d / n if n > 1e-9 else np.zeros(3)


def _leaving(point: np.ndarray, centre: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Unit horizontal direction in which a hand at ``point`` (3,) [m] lets go: away from the object's
    ``centre`` (3,) [m], unless that heads towards the other hand at ``other`` (3,) [m] (a pivot's
    primary ends past the centre, over the support's side), when it rises straight away (zero)."""
    out = _outwards(point, centre)
    return np.zeros(3) if float(out @ (other - point)) > 0.0 else out


def with_lead(primitive: BimanualPrimitive, settings: LeadSettings | None = None) -> BimanualPrimitive:
    """``primitive`` with a lead-in from pre-contact and a lead-out to release, on one timeline.

    Idle arms hold their first / last pose during the leads.
    """
    s = settings or LeadSettings()
    centre = primitive.base_object.centroid
    times = primitive.times - primitive.times[0]
    u = np.linspace(0.0, 1.0, s.samples + 1)[:-1]
    w_in = 1.0 - minimum_jerk(u)  # weight of the clearance offset, 1 -> 0
    v = np.linspace(0.0, 2.0, 2 * s.samples + 1)[1:]  # the lead-out: out (0..1), then up (1..2)
    w_out, w_up = minimum_jerk(np.clip(v, 0.0, 1.0)), minimum_jerk(np.clip(v - 1.0, 0.0, 1.0))
    t_in = u * s.lead_in_s
    t_out = s.lead_in_s + times[-1] + 0.5 * v * s.lead_out_s
    new_times = np.concatenate([t_in, s.lead_in_s + times, t_out])
    arms: dict[str, PoseTrajectory] = {}
    for arm in ARMS:
        traj = primitive.arm(arm)
        travel = float(np.linalg.norm(np.diff(traj.positions, axis=0), axis=1).sum())
        first, last = traj.positions[0], traj.positions[-1]
        idle = travel < IDLE_TRAVEL_M
        lead = np.zeros(3) if idle else s.clearance_m * _outwards(first, centre)
        leave = (
            np.zeros(3)
            if idle
            else s.clearance_m * _leaving(last, centre, primitive.arm(other_arm(arm)).positions[-1])
        )
        rise = np.zeros(3) if idle else np.array([0.0, 0.0, s.rise_m])
        positions = np.concatenate(
            [
                first + np.outer(w_in, lead),
                traj.positions,
                last + np.outer(w_out, leave) + np.outer(w_up, rise),
            ]
        )
        quats = np.concatenate(
            [
                np.tile(traj.quaternions[0], (len(t_in), 1)),
                traj.quaternions,
                np.tile(traj.quaternions[-1], (len(t_out), 1)),
            ]
        )
        arms[arm] = PoseTrajectory(times=new_times, positions=positions, quaternions=quats)
    return primitive.model_copy(update=arms)
