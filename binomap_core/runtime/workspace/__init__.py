"""A skill's workspace: the object placements a robot can reach with a learned primitive, stored
per robot and task pair with the hash of the primitive (:mod:`.model`), computed with the trial's
planner (:mod:`.compute`) and shown as a map and a PNG (:mod:`.plot`)."""

from binomap_core.runtime.workspace.compute import (
    compute_workspace,
    default_grid,
    workspace_for,
    workspace_path,
)
from binomap_core.runtime.workspace.model import (
    Workspace,
    WorkspaceCell,
    WorkspaceGrid,
    load_workspace,
)

__all__ = [
    "Workspace",
    "WorkspaceCell",
    "WorkspaceGrid",
    "compute_workspace",
    "default_grid",
    "load_workspace",
    "workspace_for",
    "workspace_path",
]
