"""What a benchmark ran on: the interpreter, the CPU and the versions of the packages that decide its
outcomes, recorded in every ``binomap bench`` result.

Trials near a physics threshold (the bowl flip) end differently on different machines with the same
code and the same learned primitive, so a result is only reproducible together with this record.
"""

from __future__ import annotations

import platform
from pathlib import Path
from typing import TypedDict

from binomap_core.runtime.doctor import dist_version

OUTCOME_PACKAGES = ("numpy", "scipy", "pybullet", "placo", "ruckig", "open3d-cpu", "opencv-python-headless")
"""The distributions whose builds feed a trial's numbers: arrays, splines and rotations, physics, IK,
timing, ICP and segmentation."""


class Environment(TypedDict):
    """The record :func:`describe` returns."""

    python: str
    machine: str
    cpu: str
    packages: dict[str, str | None]


def cpu_model() -> str:
    """The CPU's model name from ``/proc/cpuinfo``, else :func:`platform.processor` (may be empty)."""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text(errors="replace").splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name":
                return value.strip()
    return platform.processor()


def describe() -> Environment:
    """This process's interpreter, CPU and :data:`OUTCOME_PACKAGES` versions (``None``: not installed;
    see :func:`~binomap_core.runtime.doctor.dist_version`)."""
    return {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpu": cpu_model(),
        "packages": {name: dist_version(name) for name in OUTCOME_PACKAGES},
    }
