"""The grasp generator plugin kind, and its bimanual mode built on single grasps."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from binomap_core.grasping.model import GraspCandidate, GraspPair, GraspRequest, box_corners

PAIR_AXIS_DEG = 30.0
"""A pair's closing axes stay within this of the task frame's y axis [deg]."""
PAIR_SIDE_FRACTION = 0.25
"""Each grasp of a pair has its contact midpoint at least this share of the object's y extent from
the cloud's centroid, on its arm's side [-]."""
PAIR_POOL = 60
"""Best single grasps per side that are paired [-]."""
PAIR_WEIGHTS = (0.4, 0.4, 0.2)
"""Weights of the left score, the right score and the balance in a pair's score [-]."""


class GraspGenerator(ABC):
    """A grasp generator: a plugin kind registered through the ``binomap_grasp_generators`` hook
    (kind ``grasp_generator``). The built-in ``antipodal`` needs no learned model; a learned one
    (AnyGrasp, Contact-GraspNet) plugs in the same way, by implementing :meth:`generate`.

    Attributes:
        name: the registry name.
        override: replace a registration of the same name on purpose.
    """

    name: str
    override: bool = False

    @abstractmethod
    def generate(self, request: GraspRequest) -> list[GraspCandidate]:
        """Single grasps on ``request.cloud``, ranked, best first."""

    def generate_pairs(self, request: GraspRequest, limit: int = 20) -> list[GraspPair]:
        """Bimanual mode: pairs of single grasps from :meth:`generate`, the left arm's on the
        object's +y side and the right's on its -y side, ranked by the pair's score, best first, at
        most ``limit``.

        A grasp is on a side when its contact midpoint lies at least :data:`PAIR_SIDE_FRACTION` of
        the cloud's y extent from its centroid (opposite walls or rims), and its closing axis is
        within :data:`PAIR_AXIS_DEG` of y. The two hands' boxes (palm and opened fingers) must be
        separated along y. The pair's score weighs both grasps' scores and the balance: the pair's
        midpoint close to the centroid in x, relative to half the cloud's x extent
        (:data:`PAIR_WEIGHTS`)."""
        cloud = request.cloud
        centroid = cloud.mean(axis=0)
        extent = np.ptp(cloud, axis=0)
        cos_axis = np.cos(np.radians(PAIR_AXIS_DEG))
        left: list[GraspCandidate] = []
        right: list[GraspCandidate] = []
        for grasp in self.generate(request):
            if abs(grasp.closing[1]) < cos_axis:
                continue
            offset = float(grasp.contacts.mean(axis=0)[1] - centroid[1])
            if offset >= PAIR_SIDE_FRACTION * extent[1] and len(left) < PAIR_POOL:
                left.append(grasp)
            elif offset <= -PAIR_SIDE_FRACTION * extent[1] and len(right) < PAIR_POOL:
                right.append(grasp)
        if not left or not right:
            return []
        opening = request.gripper.max_opening_m
        low_l = np.array([_hand_y_range(g, request, opening)[0] for g in left])
        high_r = np.array([_hand_y_range(g, request, opening)[1] for g in right])
        mid_l = np.array([g.contacts.mean(axis=0)[0] for g in left])
        mid_r = np.array([g.contacts.mean(axis=0)[0] for g in right])
        balance = np.clip(
            1.0 - np.abs(0.5 * (mid_l[:, None] + mid_r[None, :]) - centroid[0]) / max(0.5 * extent[0], 1e-6),
            0.0,
            1.0,
        )
        w_l, w_r, w_b = PAIR_WEIGHTS
        score = (
            w_l * np.array([g.score for g in left])[:, None]
            + w_r * np.array([g.score for g in right])[None, :]
            + w_b * balance
        )
        score[low_l[:, None] <= high_r[None, :]] = -1.0
        order = np.argsort(-score, axis=None, kind="stable")
        pairs = []
        for flat in order[: max(limit, 0)]:
            i, j = np.unravel_index(flat, score.shape)
            if score[i, j] < 0.0:
                break
            pairs.append(GraspPair(left[i], right[j], float(score[i, j])))
        return pairs


def _hand_y_range(grasp: GraspCandidate, request: GraspRequest, opening_m: float) -> tuple[float, float]:
    """The task-frame y range [m] of a grasp's palm box and its fingers opened ``opening_m``."""
    g = request.gripper
    boxes = np.concatenate([g.finger_boxes(opening_m), g.palm_box()[None]])
    corners = np.concatenate([box_corners(box) for box in boxes])
    y = corners @ grasp.tcp_pose[1, :3] + grasp.tcp_pose[1, 3]
    return float(y.min()), float(y.max())
