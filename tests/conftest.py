"""Shared fixtures. Expensive objects (robots, demos, learned primitives) are session-scoped."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

from binomap_core import plugins
from binomap_core.models import BimanualPrimitive, ObjectGeometry, PoseTrajectory
from binomap_core.runtime.execution import RolloutRunner

# Locally hypothesis explores new examples every run; CI replays a fixed set so that a red run
# always reproduces (bugs found locally are kept as explicit tests).
settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"

RESULT_KEYS = frozenset(
    {"skill", "object", "robot", "level", "trials", "successes", "success_rate", "wall_s", "per_trial"}
)
"""Top-level keys every bench / nominal result must have (issues 5 and 7)."""
TRIAL_KEYS = frozenset(
    {
        "seed",
        "placement",
        "size",
        "success",
        "outcome",
        "evidence",
        "failure_reason",
        "wall_s",
        "initial_object_pose",
        "final_object_pose",
    }
)
"""Keys of every per-trial entry (issues 5 and 7; ``outcome`` and ``evidence``: issue 23)."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Run the ``slow`` tests first, in their module's order. ``make test`` runs ``pytest -n 2
    --maxschedchunk 1``: each worker is handed its next test when it starts one, so long tests handed
    out first spread over both workers. Collected last (``test_skills_end_to_end`` sorts late), they
    went to one worker in one consecutive batch, and the run took 610 s where its tests' sum is 760 s.

    The learned-primitive tests (``test_skills_end_to_end``) go first of all: each leaves its seed-0
    primitive where ``binomap run`` and ``binomap plan`` look for it (``out/primitives/``), so the
    slow planner tests after them plan with it instead of learning the bowl a second time."""
    items.sort(
        key=lambda item: (
            item.get_closest_marker("slow") is None,
            item.path.name != "test_skills_end_to_end.py",
        )
    )


def make_trajectory(n: int = 20, offset: float = 0.0) -> PoseTrajectory:
    """A smooth test trajectory: a quarter circle with a rotation about z."""
    t = np.linspace(0.0, 2.0, n)
    angle = np.linspace(0.0, np.pi / 2, n)
    positions = np.stack([0.1 * np.cos(angle), offset + 0.1 * np.sin(angle), 0.05 + 0.01 * t], axis=1)
    quats = np.stack([np.zeros(n), np.zeros(n), np.sin(angle / 2), np.cos(angle / 2)], axis=1)
    return PoseTrajectory(times=t, positions=positions, quaternions=quats)


@pytest.fixture
def primitive() -> BimanualPrimitive:
    """A small valid primary-support primitive."""
    geometry = ObjectGeometry(
        centroid=[0.0, 0.0, 0.04],
        extents=[0.12, 0.12, 0.07],
        characteristic_dimension_m=0.12,
        direction=[0.0, 1.0, 0.0],
        slice_height_m=0.03,
        category="bowl",
        size={"radius": 0.06},
    )
    return BimanualPrimitive(
        skill="pivoting",
        category="primary_support",
        primary_arm="right",
        left=make_trajectory(offset=0.1),
        right=make_trajectory(offset=-0.1),
        base_object=geometry,
        base_cloud=np.random.default_rng(0).uniform(-0.06, 0.06, size=(50, 3)),
        hyperparameters={"d1_m": 0.005, "gamma": 0.85},
    )


@pytest.fixture(scope="session")
def runner() -> RolloutRunner:
    """The rollout runner of dual_panda, shared by a worker's tests."""
    return RolloutRunner(plugins.get("robot", "dual_panda"))
