"""Deprecated path of :mod:`binomap_core.robot.description` (moved in 0.2.0; removed in 0.3.0).

Import from :mod:`binomap_core.robot.description` instead. See ``docs/CHANGELOG.md``.
"""

import warnings

from binomap_core.robot.description import (  # noqa: F401
    ArmSpec,
    BoxSpec,
    Embodiment,
    FingerPads,
    GripperSpec,
    RobotAdapter,
    WorkspaceBox,
    frozen_array,
)

warnings.warn(
    "binomap_adapters.base is deprecated and will be removed in binomap 0.3.0: import from binomap_core.robot.description",
    DeprecationWarning,
    stacklevel=2,
)
