"""Write a demonstration folder (used by the synthetic demonstrator and by tests)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from binomap_core.demo.images import write_png
from binomap_core.demo.loader import DEMO_FILE, frame_path
from binomap_core.demo.models import DemoMeta, HandKeypoints
from binomap_core.errors import OutputExistsError
from binomap_core.io import save_model


def depth_to_png(depth_m: np.ndarray, unit_m: float) -> np.ndarray:
    """(H,W) depth [m] (NaN or <= 0: no reading) -> uint16 PNG units (0: no reading)."""
    units = np.where(np.isfinite(depth_m) & (depth_m > 0.0), np.round(depth_m / unit_m), 0.0)
    return np.clip(units, 0, np.iinfo(np.uint16).max).astype(np.uint16)


def write_demo(
    folder: str | Path,
    meta: DemoMeta,
    hands: HandKeypoints,
    rgb: Sequence[np.ndarray],
    depth_m: Sequence[np.ndarray],
    *,
    force: bool = False,
) -> Path:
    """Write ``demo.json``, the hand joints (JSON) and the frames into ``folder``.

    Args:
        folder: the demo folder to create.
        meta: the demo metadata (``hands_file`` must end in ``.json``).
        hands: per-frame hands.
        rgb: n_frames (H,W,3) uint8 images.
        depth_m: n_frames (H,W) depth images [m] (NaN: no reading).
        force: overwrite an existing ``demo.json``.

    Raises:
        OutputExistsError: the folder holds a demo already and ``force`` is false.
        ValueError: the frame counts do not match ``meta``.
    """
    root = Path(folder)
    if (root / DEMO_FILE).exists() and not force:
        raise OutputExistsError(root / DEMO_FILE)
    counts = {len(rgb), len(depth_m), len(hands.frames)}
    if counts != {meta.n_frames}:
        raise ValueError(f"every stream needs n_frames={meta.n_frames} frames, got {sorted(counts)}")
    if not meta.hands_file.endswith(".json"):
        raise ValueError("write_demo writes JSON joints: hands_file must end in .json")
    for i in range(meta.n_frames):
        write_png(frame_path(root, "rgb", i), rgb[i], force=True)
        write_png(frame_path(root, "depth", i), depth_to_png(depth_m[i], meta.depth_unit_m), force=True)
    save_model(hands, root / meta.hands_file, force=True)
    save_model(meta, root / DEMO_FILE, force=True)
    return root
