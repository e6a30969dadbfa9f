"""Hand tracker plugins: they turn a demo folder into per-frame 21-joint hands.

The default, ``keypoints``, reads joints precomputed elsewhere (WiLoR, HaMeR or MediaPipe) from a
JSON file (:class:`~binomap_core.demo.models.HandKeypoints`) or an NPZ file with the arrays
``joints_2d`` (T,H,21,2) [px], ``joints_3d`` (T,H,21,3) [m or non-metric], ``handedness`` (T,H)
(-1 no hand in this slot, 0 left, 1 right) and ``confidence`` (T,H) [0-1].
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any

import numpy as np

from binomap_core.demo.models import N_JOINTS, DemoMeta, HandKeypoints, HandObservation
from binomap_core.errors import InputError
from binomap_core.io import parse_model, read_json

NPZ_ARRAYS = ("joints_2d", "joints_3d", "handedness", "confidence")
"""The arrays an NPZ joints file must hold."""


class HandTracker(ABC):
    """Base class of a hand tracker plugin (hook ``binomap_hand_trackers``)."""

    name: str = ""

    @abstractmethod
    def track(self, folder: Path, meta: DemoMeta) -> HandKeypoints:
        """The hands detected in every frame of the demo in ``folder``.

        Raises:
            InputError: the tracker's input is malformed (naming the file and the frame).
        """


def _check_finite(path: Path, frame: int, slot: int, label: str, name: str, joints: np.ndarray) -> None:
    bad = np.flatnonzero(~np.isfinite(joints).all(axis=-1))
    if bad.size:
        raise InputError(
            f"frame {frame}: {label} hand (slot {slot}) joint {int(bad[0])} of {name} is not finite",
            path=path,
            field=f"frames.{frame}.{slot}.{name}",
            index=frame,
        )


def _check_json_frames(path: Path, data: Any) -> None:
    frames = data.get("frames") if isinstance(data, dict) else None
    if not isinstance(frames, list):
        return
    for i, hands in enumerate(frames):
        for h, hand in enumerate(hands if isinstance(hands, list) else []):
            if not isinstance(hand, dict):
                continue
            for name in ("joints_2d", "joints_3d"):
                try:
                    joints = np.asarray(hand.get(name), dtype=np.float64)
                except (TypeError, ValueError):
                    continue
                if joints.ndim == 2:
                    _check_finite(path, i, h, str(hand.get("handedness")), name, joints)


def _from_npz(path: Path) -> HandKeypoints:
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: np.asarray(data[k]) for k in NPZ_ARRAYS if k in data.files}
    except (OSError, ValueError, EOFError) as exc:
        raise InputError(f"unreadable NPZ joints file: {exc}", path=path) from None
    missing = [k for k in NPZ_ARRAYS if k not in arrays]
    if missing:
        raise InputError(f"NPZ joints file lacks the arrays {', '.join(missing)}", path=path)
    j2, j3, side, conf = (arrays[k] for k in NPZ_ARRAYS)
    n, slots = side.shape[:2] if side.ndim == 2 else (0, 0)
    expected = {
        "joints_2d": (n, slots, N_JOINTS, 2),
        "joints_3d": (n, slots, N_JOINTS, 3),
        "confidence": (n, slots),
    }
    if side.ndim != 2:
        raise InputError(f"handedness must have shape (T,H), got {side.shape}", path=path, field="handedness")
    for name, shape in expected.items():
        if arrays[name].shape != shape:
            raise InputError(f"must have shape {shape}, got {arrays[name].shape}", path=path, field=name)
    frames: list[list[HandObservation]] = []
    for i in range(n):
        hands: list[HandObservation] = []
        for h in range(slots):
            if side[i, h] < 0:
                continue
            label = "left" if side[i, h] == 0 else "right"
            _check_finite(path, i, h, label, "joints_2d", j2[i, h])
            _check_finite(path, i, h, label, "joints_3d", j3[i, h])
            if not 0.0 <= float(conf[i, h]) <= 1.0:
                raise InputError(
                    f"frame {i}: confidence {float(conf[i, h])} is outside [0, 1]",
                    path=path,
                    field="confidence",
                    index=i,
                )
            hands.append(
                HandObservation(
                    handedness=label, confidence=float(conf[i, h]), joints_2d=j2[i, h], joints_3d=j3[i, h]
                )
            )
        frames.append(hands)
    return HandKeypoints(frames=frames)


def read_keypoints(path: Path) -> HandKeypoints:
    """Read a JSON or NPZ joints file.

    Raises:
        InputError: missing, malformed, or with a non-finite joint (naming the frame).
    """
    if not path.is_file():
        raise InputError("hand joints file is missing", path=path)
    if path.suffix.lower() == ".npz":
        return _from_npz(path)
    data = read_json(path)
    _check_json_frames(path, data)
    return parse_model(HandKeypoints, data, path)


class KeypointsTracker(HandTracker):
    """Reads precomputed per-frame joints from the demo's ``hands_file`` (JSON or NPZ)."""

    name = "keypoints"

    def track(self, folder: Path, meta: DemoMeta) -> HandKeypoints:
        """The joints stored in ``folder / meta.hands_file``."""
        return read_keypoints(folder / meta.hands_file)
