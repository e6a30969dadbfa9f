"""Deprecated path of :mod:`binomap_core.skill.base` (moved in 0.2.0; removed in 0.3.0).

Import from :mod:`binomap_core.skill.base` instead. See ``docs/CHANGELOG.md``.
"""

import warnings

from binomap_core.skill.base import (  # noqa: F401
    COPLANAR_TOLERANCE_M,
    Skill,
    path_length,
    plane_residual,
)

warnings.warn(
    "binomap_skills.base is deprecated and will be removed in binomap 0.3.0: import from binomap_core.skill.base",
    DeprecationWarning,
    stacklevel=2,
)
