"""Deprecated path of :mod:`binomap_core.robot.frames` (moved in 0.2.0; removed in 0.3.0).

Import from :mod:`binomap_core.robot.frames` instead. See ``docs/CHANGELOG.md``.
"""

import warnings

from binomap_core.robot.frames import (  # noqa: F401
    HAND_TO_TCP_DEFAULT,
    TaskFrameMapping,
    axis_order,
    invert,
    rigid,
)

warnings.warn(
    "binomap_adapters.frames is deprecated and will be removed in binomap 0.3.0: import from binomap_core.robot.frames",
    DeprecationWarning,
    stacklevel=2,
)
