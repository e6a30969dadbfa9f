"""A learning run measured against its synthetic demo's ground truth, for the report only.

``learn`` never opens the ground truth; ``binomap learn`` calls :func:`ground_truth_report` after
it. The raw (stage 1) and refined (stage 2 smoothing, before the contact adjustment) trajectories
are compared with the noise-free human contact trajectories, and the estimated size and placement
with the true ones.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from binomap_core.demo.ground_truth import DemoGroundTruth, trajectory_errors
from binomap_core.demo.loader import DEMO_FILE
from binomap_core.demo.models import DemoMeta
from binomap_core.io import load_model
from binomap_core.models import ARMS
from binomap_core.runtime.learn import LearnResult


def ground_truth_report(demo_folder: str | Path, result: LearnResult) -> dict[str, Any] | None:
    """The errors of ``result`` against the ground truth of the demo in ``demo_folder``: the
    trajectories' RMS errors (``raw``: stage 1; ``refined``: stage 2's smoothing; ``grip``, when
    the pair declares a grip rule: the smoothing with that rule applied, which departs from the
    demonstrated path on purpose; position [m], orientation [deg]) and the
    object's (``object``: each size parameter's estimate minus truth [m], the placement's x, y [m]
    and yaw [deg], wrapped); ``None`` when the demo has no ground truth.

    Raises:
        InputError: the ground truth file is malformed.
    """
    folder = Path(demo_folder)
    name = load_model(DemoMeta, folder / DEMO_FILE).ground_truth_file
    if name is None or not (folder / name).is_file():
        return None
    truth = load_model(DemoGroundTruth, folder / name)
    est = result.estimate
    dyaw = est.placement.yaw - truth.placement.yaw
    return {
        "raw": trajectory_errors(truth, {a: result.coarse.arm(a) for a in ARMS}).as_dict(),
        "refined": trajectory_errors(truth, {a: result.refined.smoothed.arm(a) for a in ARMS}).as_dict(),
        **(
            {}
            if result.refined.refined is result.refined.smoothed
            else {
                "grip": trajectory_errors(truth, {a: result.refined.refined.arm(a) for a in ARMS}).as_dict()
            }
        ),
        "object": {
            "size_error_m": {k: est.size[k] - v for k, v in truth.size.items() if k in est.size},
            "placement_error": {
                "x_m": est.placement.x - truth.placement.x,
                "y_m": est.placement.y - truth.placement.y,
                "yaw_deg": math.degrees(math.atan2(math.sin(dyaw), math.cos(dyaw))),
            },
            "true_size": truth.size,
            "true_placement": truth.placement.model_dump(),
        },
    }
