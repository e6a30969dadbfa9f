"""Load and validate a demonstration folder (see :mod:`binomap_core.demo.models`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from binomap_core import plugins
from binomap_core.demo.images import png_header, read_png
from binomap_core.demo.models import DemoMeta, HandKeypoints
from binomap_core.demo.trackers import HandTracker
from binomap_core.errors import InputError, UnknownPluginError
from binomap_core.io import load_model

DEMO_FILE = "demo.json"
FRAMES_DIR = "frames"


def frame_path(folder: Path, stream: str, index: int) -> Path:
    """The path of frame ``index`` of ``stream`` (``rgb`` or ``depth``)."""
    return folder / FRAMES_DIR / f"{stream}_{index:04d}.png"


@dataclass(frozen=True)
class Demo:
    """A loaded, validated demo folder. Images are decoded on demand.

    Fields:
        folder: the demo folder.
        meta: ``demo.json``.
        hands: the tracker's per-frame hands.
    """

    folder: Path
    meta: DemoMeta
    hands: HandKeypoints

    def rgb(self, index: int) -> np.ndarray:
        """(H,W,3) uint8 RGB of frame ``index``."""
        return read_png(frame_path(self.folder, "rgb", index), index)

    def depth_units(self, index: int) -> np.ndarray:
        """(H,W) uint16 raw depth of frame ``index`` [``meta.depth_unit_m``]; 0 = no reading."""
        return read_png(frame_path(self.folder, "depth", index), index, depth16=True)

    def depth_m(self, index: int) -> np.ndarray:
        """(H,W) depth of frame ``index`` [m]; NaN where the sensor gave no reading (0)."""
        raw = self.depth_units(index)
        depth = raw.astype(np.float64) * self.meta.depth_unit_m
        depth[raw == 0] = np.nan
        return depth


def _check_frames(folder: Path, meta: DemoMeta) -> None:
    intr = meta.camera.intrinsics
    for i in range(meta.n_frames):
        rgb = png_header(frame_path(folder, "rgb", i), i)
        if (rgb.width, rgb.height) != (intr.width, intr.height):
            raise InputError(
                f"frame {i}: RGB is {rgb.width}x{rgb.height} px but the intrinsics say "
                f"{intr.width}x{intr.height}",
                path=frame_path(folder, "rgb", i),
                index=i,
            )
        depth = png_header(frame_path(folder, "depth", i), i)
        if (depth.width, depth.height) != (rgb.width, rgb.height):
            raise InputError(
                f"frame {i}: depth is {depth.width}x{depth.height} px but RGB is {rgb.width}x{rgb.height}",
                path=frame_path(folder, "depth", i),
                index=i,
            )
        if depth.bit_depth != 16 or depth.color_type != 0:
            raise InputError(
                f"frame {i}: depth must be a 16-bit greyscale PNG (got {depth.bit_depth}-bit, colour type "
                f"{depth.color_type})",
                path=frame_path(folder, "depth", i),
                index=i,
            )


def _check_hands(path: Path, meta: DemoMeta, hands: HandKeypoints) -> None:
    if len(hands.frames) != meta.n_frames:
        raise InputError(
            f"has {len(hands.frames)} frames but demo.json says n_frames={meta.n_frames}", path=path
        )
    counts = np.array([sum(h.confidence > 0.0 for h in frame) for frame in hands.frames])
    if not counts.any():
        raise InputError(f"all {meta.n_frames} frames are invalid: no hand has confidence > 0", path=path)
    if meta.bimanual and counts.max() < 2:
        raise InputError(
            f"the skill '{meta.skill}' uses both hands but at most one hand is detected in every frame "
            f"(0 to {meta.n_frames - 1}): one hand is missing throughout",
            path=path,
        )


def load_demo(folder: str | Path, tracker: HandTracker | None = None) -> Demo:
    """Load and fully validate the demo in ``folder``.

    Args:
        folder: the demo folder (holding ``demo.json``).
        tracker: the hand tracker; default: the plugin named by ``demo.json``'s ``tracker``.

    Raises:
        InputError: naming the file (and frame) of: a malformed ``demo.json`` (e.g. ``t_s >= t_e``), a
            missing or malformed frame, depth not matching the RGB size, NaN joints, all
            frames invalid, one hand missing throughout a bimanual skill, or an unknown ``tracker``.
    """
    root = Path(folder)
    meta = load_model(DemoMeta, root / DEMO_FILE)
    if tracker is None:
        try:
            tracker = plugins.get("hand_tracker", meta.tracker)
        except UnknownPluginError as exc:
            raise InputError(str(exc), path=root / DEMO_FILE, field="tracker") from None
    hands = tracker.track(root, meta)
    _check_hands(root / meta.hands_file, meta, hands)
    _check_frames(root, meta)
    return Demo(root, meta, hands)


class DemoFolderLoader:
    """The ``demo`` path loader of ``binomap validate``: detects a demo folder and loads it."""

    def detects(self, path: Path) -> bool:
        """True if ``path`` is a folder holding ``demo.json``."""
        return path.is_dir() and (path / DEMO_FILE).is_file()

    def __call__(self, path: Path) -> Demo:
        """:func:`load_demo` of ``path``."""
        return load_demo(path)


DEMO_LOADER = DemoFolderLoader()
"""The instance registered in :data:`binomap_core.files.PATH_LOADERS`."""
