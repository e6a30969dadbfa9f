"""The manipulated object in a demonstration frame, found by a perception backend.

A demo's frame is handed to the backend as an :class:`~binomap_core.sensing.RGBDFrame` in the
sensing camera model (square pixels, principal point at the image centre: the demo's depth is
resampled into it when its intrinsics differ). At the first contact frame t_s the demonstrator's
hands touch the object, so the pixels their tracked 2-D joints and contact points cover (a disc
a finger wide and a margin more at each, and the palm filled) are marked occluded and left out,
and the hands' contact points (the thumb-tip/index-tip midpoints lifted with the frame's depth) are the anchors
that ``geometric``'s ``near`` rule picks the object cluster by. A real recording's forearm is not
tracked: it stays in the scene as a cluster of its own, farther from the contact points than the
object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from binomap_core.demo.loader import Demo
from binomap_core.demo.models import Camera, HandObservation
from binomap_core.errors import ConfigError, InputError
from binomap_core.perception.base import PerceptionRequest, PerceptionResult
from binomap_core.sensing import BACKGROUND, CameraExtrinsics, CameraIntrinsics, CameraSpec, RGBDFrame
from binomap_core.stages.extract import back_project
from binomap_core.stages.hand_pose import contact_point

PALM_JOINTS = (0, 1, 5, 9, 13, 17)
"""The wrist and each finger's base joint: the palm's outline."""
CONTACT_HALF_WINDOW_PX = 3
"""Half-width of the depth window a contact pixel is lifted with (its median) [px]."""
CONTACT_DEPTH_TOLERANCE_M = 0.1
"""A contact pixel whose depth differs by more than this from its hand's (the median at its joint
pixels) reads something behind the hand, and gives no anchor [m]."""


@dataclass(frozen=True)
class HandMaskSettings:
    """How much of the image a tracked hand covers.

    Fields:
        finger_width_m: width of a finger: the diameter of the disc drawn at each joint [m].
        margin_m: extra border around the hand, for the tracker's joint error and the edge pixels
            whose depth mixes hand and object [m].
        min_confidence: detections below this confidence are ignored [-].
    """

    finger_width_m: float = 0.02
    margin_m: float = 0.008
    min_confidence: float = 0.3

    def __post_init__(self) -> None:
        if self.finger_width_m <= 0.0 or self.margin_m < 0.0:
            raise ConfigError("finger_width_m must be positive and margin_m non-negative")


@dataclass(frozen=True)
class DemoView:
    """One demo frame as perception sees it.

    Fields:
        index: the frame index.
        frame: the RGB-D frame in the sensing camera model (segmentation: all background).
        occluded: (H,W) bool, the pixels the tracked hands cover (in ``frame``'s pixels).
        anchors: (K,3) the hands' contact points in the task frame [m] (K may be 0).
    """

    index: int
    frame: RGBDFrame
    occluded: np.ndarray
    anchors: np.ndarray


def sensing_camera(camera: Camera, name: str = "demo") -> CameraSpec:
    """The sensing camera (square pixels of the demo's ``fy``, centred principal point) at the
    demo camera's pose."""
    K = camera.intrinsics
    T = camera.camera_to_world
    fov = math.degrees(2.0 * math.atan(0.5 * K.height / K.fy))
    eye = T[:3, 3]
    return CameraSpec(
        name=name,
        intrinsics=CameraIntrinsics(width=K.width, height=K.height, fov_y_deg=fov),
        extrinsics=CameraExtrinsics(eye=eye, target=eye + T[:3, 2], up=-T[:3, 1]),
    )


def _source_pixels(camera: Camera) -> tuple[np.ndarray, np.ndarray] | None:
    """For each pixel of :func:`sensing_camera`, the demo pixel (u, v) it shows; None when the two
    grids coincide (square pixels and the sensing principal point)."""
    K = camera.intrinsics
    cx, cy = 0.5 * K.width, 0.5 * K.height - 1.0  # the sensing model's principal point, OpenCV rows
    if math.isclose(K.fx, K.fy) and math.isclose(K.cx, cx) and math.isclose(K.cy, cy):
        return None
    v, u = np.mgrid[0 : K.height, 0 : K.width].astype(np.float32)
    return ((u - cx) * (K.fx / K.fy) + K.cx).astype(np.float32), (v - cy + K.cy).astype(np.float32)


def _resample(image: np.ndarray, source: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
    if source is None:
        return image
    out: np.ndarray = cv2.remap(image, source[0], source[1], cv2.INTER_NEAREST, borderValue=0)
    return out


def _hand_depth(units: np.ndarray, unit_m: float, uv: np.ndarray) -> float | None:
    """The median depth [m] read at a hand's joint pixels, None when none reads."""
    h, w = units.shape
    cols, rows = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
    inside = (cols >= 0) & (cols < w) & (rows >= 0) & (rows < h)
    values = units[rows[inside], cols[inside]].astype(np.float64) * unit_m
    values = values[values > 0.0]
    return float(np.median(values)) if values.size else None


def hand_mask(
    hands: list[HandObservation], units: np.ndarray, unit_m: float, fy: float, settings: HandMaskSettings
) -> np.ndarray:
    """(H,W) bool: the pixels the detected ``hands`` cover in a depth image (``units`` of
    ``unit_m`` [m], 0 = no reading) of a camera with focal length ``fy`` [px]."""
    mask = np.zeros(units.shape, dtype=np.uint8)
    for hand in hands:
        if hand.confidence < settings.min_confidence:
            continue
        uv = hand.joints_2d
        depth = _hand_depth(units, unit_m, uv)
        if depth is None:
            continue
        radius = max(1, round(fy * (0.5 * settings.finger_width_m + settings.margin_m) / depth))
        pts = np.round(np.vstack([uv, contact_point(uv)])).astype(np.int32)
        for joint in pts:
            cv2.circle(mask, (int(joint[0]), int(joint[1])), radius, 1, -1)
        cv2.fillConvexPoly(mask, cv2.convexHull(pts[list(PALM_JOINTS)]), 1)
    return mask.astype(bool)


def contact_anchors(demo: Demo, index: int, settings: HandMaskSettings) -> np.ndarray:
    """(K,3) the detected hands' contact points of frame ``index`` lifted with its depth (the
    median of a small window; hands without a reading are skipped), task frame [m]."""
    units = demo.depth_units(index)
    h, w = units.shape
    r = CONTACT_HALF_WINDOW_PX
    out = []
    for hand in demo.hands.frames[index]:
        if hand.confidence < settings.min_confidence:
            continue
        uv = contact_point(hand.joints_2d)
        u, v = round(float(uv[0])), round(float(uv[1]))
        hand_depth = _hand_depth(units, demo.meta.depth_unit_m, hand.joints_2d)
        if not (0 <= u < w and 0 <= v < h) or hand_depth is None:
            continue
        patch = units[max(0, v - r) : v + r + 1, max(0, u - r) : u + r + 1]
        good = patch[patch > 0].astype(np.float64) * demo.meta.depth_unit_m
        depth = float(np.median(good)) if good.size else math.inf
        if abs(depth - hand_depth) <= CONTACT_DEPTH_TOLERANCE_M:
            out.append(back_project(demo, uv[None], np.array([depth]))[0])
    return np.array(out, dtype=np.float64).reshape(-1, 3)


def demo_view(demo: Demo, index: int, settings: HandMaskSettings | None = None) -> DemoView:
    """Frame ``index`` of ``demo`` as a perception backend sees it, its hands marked occluded.

    Raises:
        InputError: ``index`` is not a frame of the demo.
    """
    s = settings or HandMaskSettings()
    meta = demo.meta
    if not 0 <= index < meta.n_frames:
        raise InputError(f"frame {index} is not a frame of the demo (0-{meta.n_frames - 1})", index=index)
    units = demo.depth_units(index)
    source = _source_pixels(meta.camera)
    covered = hand_mask(demo.hands.frames[index], units, meta.depth_unit_m, meta.camera.intrinsics.fy, s)
    depth = _resample(units, source).astype(np.float32) * np.float32(meta.depth_unit_m)
    frame = RGBDFrame(
        sensing_camera(meta.camera),
        np.ascontiguousarray(_resample(demo.rgb(index), source)),
        depth,
        np.full(depth.shape, BACKGROUND, dtype=np.int32),
    )
    occluded = _resample(covered.astype(np.uint8), source).astype(bool)
    return DemoView(index, frame, occluded, contact_anchors(demo, index, s))


def demo_request(view: DemoView, backend: str, object_query: str) -> PerceptionRequest:
    """The perception request of a demo view: ``geometric`` takes the cluster ``near`` the hands'
    contact points, a text backend (``vlm``) the demo's ``object_query``.

    Raises:
        InputError: ``backend`` is ``sim``, whose segmentation a recorded demo does not have.
    """
    if backend == "sim":
        raise InputError(
            "the sim perception backend reads the simulator's segmentation, which a demonstration does "
            "not have: use geometric or vlm",
            field="--perception",
        )
    query = "near" if backend == "geometric" else object_query
    return PerceptionRequest(
        [view.frame], query, table_height_m=0.0, occluded=[view.occluded], anchors=view.anchors
    )


def segment_view(view: DemoView, backend: str, object_query: str) -> PerceptionResult:
    """The manipulated object in ``view`` segmented by perception ``backend`` (:func:`demo_request`).

    Raises:
        InputError: ``backend`` is ``sim``.
        PerceptionError: the backend finds no object.
        UnknownPluginError: no such backend.
    """
    from binomap_core.perception import get_backend

    found = get_backend(backend)
    return found.perceive(demo_request(view, backend, object_query))
