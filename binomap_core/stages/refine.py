"""Stage 2, motion smoothness optimisation (paper Sec. III-C-1, Eqs. 2-3).

Per arm: reject position spikes, fit the least-squares plane (Eq. 2, by SVD), project onto it
when the path is planar within its noise (``planar_noise_ratio``), smooth with a cubic B-spline in
plane coordinates whose smoothing factor comes from the estimated noise and whose ends are clamped
to local linear fits; pick anchor frames (start, end and the top-n intermediate frames with the
least positional error; n = 3 as in the paper unless the skill or the task pair declares its own
``n_anchors``) and SLERP between them (Eq. 3); resample both arms on one uniform timeline. Each
component can be switched off for the ablation (``smooth_points``, ``smooth_pose``;
``map_points`` belongs to stage 1). A task pair whose two hands squeeze a body between them at one
height declares ``level_grip``: both refined arms then share their mean height at every sample.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from scipy.interpolate import splev, splprep
from scipy.spatial.transform import Rotation, Slerp

from binomap_core.errors import ConfigError
from binomap_core.models import ARMS, Arm, PoseTrajectory
from binomap_core.models.primitive import HyperValue
from binomap_core.stages.filters import position_inliers
from binomap_core.stages.trajectories import CoarseTrajectory, RefinedTrajectory

END_SAMPLES = 5
"""The end deviation is measured against the median of this many first / last raw points."""


@dataclass(frozen=True)
class RefineSettings:
    """Settings of stage 2.

    Fields:
        smooth_points: plane fit, projection and B-spline smoothing of positions (off: raw
            positions interpolated linearly).
        smooth_pose: anchor frames + SLERP (off: every raw orientation, SLERPed in between).
        coplanar: project onto the fitted plane (Eq. 2) before smoothing, when the path is planar.
        planar_noise_ratio: the path counts as planar when the points' RMS distance from the
            fitted plane is at most this many times the estimated position noise [-]. A motion
            that leaves its plane on purpose (a hand opening sideways between two grips) is then
            smoothed in 3-D instead of being flattened onto the plane. Measured: the synthetic
            demos' planar paths sit at 0.6-1.3 times their noise, the real ``box_flip`` clip's
            right hand at 3.8, the face-down basket's two grips at 8.5-9.1.
        n_anchors: intermediate anchor frames n [-].
        anchor_half_window: an anchor's orientation is the mean of the raw orientations within
            this many samples of it (0: the anchor frame's own orientation, as in the paper) [samples].
        end_window: samples of the local linear fit that clamps each spline end [samples].
        end_weight: weight of the clamped ends relative to the other samples [-].
        noise_floor_m: smallest noise estimate, for noise-free input [m].
        reject_spikes: reject position spikes before smoothing.
        rate_hz: rate of the output timeline [Hz] (0: the coarse trajectory's fps).
        level_grip: set both arms' heights to their mean at every sample, the motion pattern of
            a squeeze that carries a body between the hands at one height (declared by the bowl
            flip, see :data:`binomap_skills.pivoting.pairs.BOWL_LEVEL_GRIP`). Only two-arm
            trajectories are levelled.
        face_grip: turn each hand of a two-arm trajectory by one constant rotation in its own
            frame, so that at the first sample its axis nearest the inter-arm line lies along that
            line, towards the other hand. A human hand's frame is some degrees off a gripper's
            (the synthetic demonstrator's is 6 deg, plus a 1.5 deg wobble); where both hands press
            towards each other, that tilt swings the fingertip about the TCP and so sets how deep
            it presses, which the contact adjustment's distance along the line cannot undo.
    """

    smooth_points: bool = True
    smooth_pose: bool = True
    coplanar: bool = True
    planar_noise_ratio: float = 5.0
    n_anchors: int = 3
    anchor_half_window: int = 4
    end_window: int = 5
    end_weight: float = 10.0
    noise_floor_m: float = 2e-4
    reject_spikes: bool = True
    rate_hz: float = 0.0
    level_grip: bool = False
    face_grip: bool = False

    def __post_init__(self) -> None:
        if self.n_anchors < 0 or self.anchor_half_window < 0:
            raise ConfigError("n_anchors and anchor_half_window must be non-negative")
        if (
            self.end_window < 2
            or self.end_weight <= 0.0
            or self.noise_floor_m <= 0.0
            or self.rate_hz < 0.0
            or self.planar_noise_ratio <= 0.0
        ):
            raise ConfigError(
                "end_window >= 2, end_weight > 0, noise_floor_m > 0, rate_hz >= 0 and "
                "planar_noise_ratio > 0 are required"
            )

    def as_hyperparameters(self) -> dict[str, HyperValue]:
        """The settings as serialisable values."""
        return dict(asdict(self))


@dataclass(frozen=True)
class Plane:
    """Eq. 2's plane n.p + b = 0: unit ``normal`` (3,), ``offset`` b [m], in-plane ``basis`` (2,3)
    and ``origin`` (3,) [m], with the RMS distance of the points from it [m]."""

    normal: np.ndarray
    offset: float
    basis: np.ndarray
    origin: np.ndarray
    rms_residual_m: float


@dataclass(frozen=True)
class ArmReport:
    """Figures of one refined arm.

    Fields:
        max_position_step_m: largest distance between consecutive refined samples [m].
        max_orientation_step_deg: largest rotation between consecutive refined samples [deg].
        end_deviation_m: the larger distance of the refined start / end from the median of the
            first / last five valid raw points [m].
        start_deviation_m, finish_deviation_m: those two distances [m].
        noise_m: estimated position noise per coordinate [m].
        plane_rms_m: RMS distance of the raw points from the fitted plane [m].
        projected: the points were projected onto that plane (Eq. 2): the path was planar.
        rejected_spikes: raw samples rejected as position spikes.
        anchor_times_s: times of the orientation anchors [s].
        levelled_m: the largest height change ``level_grip`` made to the arm (0: not levelled) [m].
        faced_deg: the turn ``face_grip`` gave the hand (0: not turned) [deg].
    """

    max_position_step_m: float
    max_orientation_step_deg: float
    end_deviation_m: float
    start_deviation_m: float
    finish_deviation_m: float
    noise_m: float
    plane_rms_m: float
    projected: bool
    rejected_spikes: int
    anchor_times_s: list[float]
    levelled_m: float = 0.0
    faced_deg: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        """The figures as JSON-ready values."""
        return asdict(self)


@dataclass(frozen=True)
class RefineResult:
    """Stage 2's output: the refined trajectory, a report per present arm, and the smoothing alone.

    ``smoothed`` is stage 2's estimate of the demonstrated hands: plane fit, spline and SLERP,
    before any grip rule. ``refined`` is what the robot is to do: ``smoothed`` with the grip rules
    of the settings applied (``level_grip``, then ``face_grip``), which move the hands off the
    demonstrated path on purpose. Without a grip rule the two are the same object. Accuracy against a
    demonstrator's ground truth is a measure of ``smoothed``.
    """

    refined: RefinedTrajectory
    reports: dict[str, ArmReport]
    smoothed: RefinedTrajectory


def fit_plane(points: np.ndarray) -> Plane:
    """Eq. 2: the least-squares plane of points (N,3) [m], by SVD of the centred points."""
    origin = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - origin, full_matrices=True)
    normal = vt[2]
    dist = (points - origin) @ normal
    return Plane(normal, float(-normal @ origin), vt[:2], origin, float(np.sqrt(np.mean(dist**2))))


def estimate_noise(values: np.ndarray, window: int = 9) -> float:
    """Per-coordinate noise of samples (N,D) from their residual to a local quadratic fit [their unit].

    The residual of a centred Savitzky-Golay fit of ``window`` samples has variance
    sigma^2 (1 - h), h being the fit's leverage at the centre; a smooth motion leaves almost no
    residual at demo frame rates. Unlike a difference-based estimate it is not fooled by the
    noise-free stretches that gap-filling leaves.
    """
    # scipy.signal is imported here, not at the top: it costs 0.4 s, and every command that loads
    # the skills imports this module, while only learning calls this function.
    from scipy.signal import savgol_filter

    if len(values) < window:
        return 0.0
    resid = values - savgol_filter(values, window, 2, axis=0)
    leverage = 3.0 * (3.0 * window**2 - 7.0) / (4.0 * window * (window**2 - 4.0))
    return float(np.sqrt(np.mean(resid**2) / (1.0 - leverage)))


def _end_value(times: np.ndarray, values: np.ndarray, at: float) -> np.ndarray:
    coef = np.polyfit(times - at, values, 1)
    result: np.ndarray = coef[1]
    return result


def _smooth_positions(
    times: np.ndarray, positions: np.ndarray, s: RefineSettings
) -> tuple[Callable[[np.ndarray], np.ndarray], Plane, float, bool]:
    """Fit stage 2's position smoothing to samples at ``times`` (N,) [s]: the smooth path as a
    function of time [s] -> (T,3) [m] (held at its ends outside ``times``), the plane, the noise
    estimate [m] and whether the samples were projected onto the plane (Eq. 2: only when the path
    is planar within ``planar_noise_ratio`` times its noise)."""
    plane = fit_plane(positions)
    centred = positions - plane.origin
    noise = max(estimate_noise(centred), s.noise_floor_m)
    project = s.coplanar and plane.rms_residual_m <= s.planar_noise_ratio * noise
    coords = centred @ plane.basis.T if project else centred
    if project:
        noise = max(estimate_noise(coords), s.noise_floor_m)
    m = len(times)
    clamped = coords.copy()
    k = min(s.end_window, m)
    clamped[0] = _end_value(times[:k], coords[:k], times[0])
    clamped[-1] = _end_value(times[-k:], coords[-k:], times[-1])
    weights = np.full(m, 1.0 / noise)
    weights[[0, -1]] *= s.end_weight
    degree = min(3, m - 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # FITPACK notes when s is met only approximately
        tck, _ = splprep(clamped.T, w=weights, u=times, k=degree, s=float(m * coords.shape[1]))

    def at(t: np.ndarray) -> np.ndarray:
        smooth = np.stack(splev(np.clip(t, times[0], times[-1]), tck), axis=1)
        out: np.ndarray = plane.origin + (smooth @ plane.basis if project else smooth)
        return out

    return at, plane, noise, project


def _pick_anchors(times: np.ndarray, errors: np.ndarray, n: int) -> np.ndarray:
    m = len(times)
    chosen = [0, m - 1]
    min_gap = (times[-1] - times[0]) / (2.0 * (n + 1))
    for i in np.argsort(errors[1:-1], kind="stable") + 1:
        if len(chosen) == n + 2:
            break
        if np.all(np.abs(times[chosen] - times[i]) >= min_gap):
            chosen.append(int(i))
    return np.array(sorted(chosen))


def _anchor_rotations(rotations: Rotation, anchors: np.ndarray, half: int) -> Rotation:
    means = []
    for a in anchors:
        lo, hi = max(0, a - half), min(len(rotations), a + half + 1)
        means.append(rotations[lo:hi].mean().as_quat())
    return Rotation.from_quat(np.array(means))


def _report(
    raw: PoseTrajectory,
    refined: PoseTrajectory,
    plane: Plane,
    noise: float,
    projected: bool,
    spikes: int,
    anchors: list[float],
) -> ArmReport:
    steps = np.linalg.norm(np.diff(refined.positions, axis=0), axis=1)
    rots = refined.rotations()
    angles = np.rad2deg((rots[1:] * rots[:-1].inv()).magnitude())
    start = float(np.linalg.norm(refined.positions[0] - np.median(raw.positions[:END_SAMPLES], axis=0)))
    finish = float(np.linalg.norm(refined.positions[-1] - np.median(raw.positions[-END_SAMPLES:], axis=0)))
    return ArmReport(
        max_position_step_m=float(steps.max(initial=0.0)),
        max_orientation_step_deg=float(angles.max(initial=0.0)),
        end_deviation_m=max(start, finish),
        start_deviation_m=start,
        finish_deviation_m=finish,
        noise_m=noise,
        plane_rms_m=plane.rms_residual_m,
        projected=projected,
        rejected_spikes=spikes,
        anchor_times_s=anchors,
    )


def refine_arm(
    raw: PoseTrajectory, timeline: np.ndarray, settings: RefineSettings
) -> tuple[PoseTrajectory, ArmReport]:
    """Smooth one arm's coarse trajectory and sample it on ``timeline`` (T,) [s].

    Outside the arm's own time range the first / last refined pose is held.
    """
    times, positions, rotations = raw.times, raw.positions, raw.rotations()
    keep = np.ones(len(times), dtype=bool)
    if settings.smooth_points and settings.reject_spikes:
        keep = position_inliers(positions)
    clipped = np.clip(timeline, times[0], times[-1])
    if settings.smooth_points and keep.sum() >= 2:
        path, plane, noise, projected = _smooth_positions(times[keep], positions[keep], settings)
        out_pos, at_samples = path(timeline), path(times)
    else:
        out_pos = np.stack([np.interp(clipped, times, positions[:, c]) for c in range(3)], axis=1)
        at_samples, plane, noise = positions, fit_plane(positions), estimate_noise(positions)
        projected = False
    if settings.smooth_pose:
        errors = np.linalg.norm(positions - at_samples, axis=1)
        errors[~keep] = np.inf
        anchors = _pick_anchors(times, errors, settings.n_anchors)
        key_rots = _anchor_rotations(rotations, anchors, settings.anchor_half_window)
        key_times = times[anchors]
    else:
        key_rots, key_times = rotations, times
    out_rot = Slerp(key_times, key_rots)(clipped)
    refined = PoseTrajectory(times=timeline, positions=out_pos, quaternions=out_rot.as_quat())
    report = _report(
        raw,
        refined,
        plane,
        noise,
        projected,
        int((~keep).sum()),
        [float(t) for t in key_times] if settings.smooth_pose else [],
    )
    return refined, report


def uniform_timeline(t_s: float, t_e: float, rate_hz: float) -> np.ndarray:
    """Uniform times from ``t_s`` to ``t_e`` [s] at ``rate_hz`` [Hz], both ends included."""
    n = max(2, round((t_e - t_s) * rate_hz) + 1)
    return np.linspace(t_s, t_e, n)


def level_heights(left: PoseTrajectory, right: PoseTrajectory) -> tuple[PoseTrajectory, PoseTrajectory]:
    """Both arms (on one timeline) with their heights set to the two arms' mean at every sample.

    Raises:
        ValueError: the arms are not sampled on the same timeline.
    """
    if not np.array_equal(left.times, right.times):
        raise ValueError("level_heights needs both arms on one timeline")
    mean = 0.5 * (left.positions[:, 2] + right.positions[:, 2])
    out = []
    for arm in (left, right):
        positions = arm.positions.copy()
        positions[:, 2] = mean
        out.append(arm.with_positions(positions))
    return out[0], out[1]


def face_hands(
    left: PoseTrajectory, right: PoseTrajectory
) -> tuple[PoseTrajectory, PoseTrajectory, list[float]]:
    """Both arms with ``face_grip`` applied (:class:`RefineSettings`), and each hand's turn [deg].

    Each hand's rotation R(t) becomes R(t) C, with C constant in the hand frame: the smallest turn
    that takes the hand axis most aligned with the inter-arm line at the first sample onto that line,
    towards the other hand. Positions are unchanged.
    """
    line = right.positions[0] - left.positions[0]
    unit = line / max(float(np.linalg.norm(line)), 1e-12)
    out: list[PoseTrajectory] = []
    turns: list[float] = []
    for arm, target in ((left, unit), (right, -unit)):
        rotations = arm.rotations()
        frame = rotations[0].as_matrix()
        dots = frame.T @ target
        k = int(np.argmax(np.abs(dots)))
        axis = frame[:, k] * np.sign(dots[k])
        turn = Rotation.align_vectors(target[None, :], axis[None, :])[0]
        correction = rotations[0].inv() * turn * rotations[0]
        out.append(arm.model_copy(update={"quaternions": (rotations * correction).as_quat()}))
        turns.append(float(np.degrees(turn.magnitude())))
    return out[0], out[1], turns


def refine(coarse: CoarseTrajectory, settings: RefineSettings | None = None) -> RefineResult:
    """Stage 2 on both arms: the refined trajectory on one uniform timeline, and the reports.

    ``settings`` default to :class:`RefineSettings` (the paper's n = 3); ``learn`` passes the
    demonstrated skill's (:func:`skill_settings`)."""
    settings = settings or RefineSettings()
    timeline = uniform_timeline(coarse.t_s, coarse.t_e, settings.rate_hz or coarse.fps)
    arms: dict[Arm, PoseTrajectory | None] = {"left": None, "right": None}
    reports: dict[str, ArmReport] = {}
    for arm in coarse.arms():
        raw = coarse.arm(arm)
        assert raw is not None
        arms[arm], reports[arm] = refine_arm(raw, timeline, settings)
    left, right = arms["left"], arms["right"]
    smoothed = RefinedTrajectory(
        times=timeline,
        left=left,
        right=right,
        source=coarse.source,
        skill=coarse.skill,
        object_cloud=coarse.object_cloud,
        settings=settings.as_hyperparameters(),
    )
    if not ((settings.level_grip or settings.face_grip) and left is not None and right is not None):
        return RefineResult(smoothed, reports, smoothed)
    if settings.level_grip:
        levelled = level_heights(left, right)
        for arm, before, after in zip(ARMS, (left, right), levelled, strict=True):
            change = float(np.abs(after.positions[:, 2] - before.positions[:, 2]).max())
            reports[arm] = replace(reports[arm], levelled_m=change)
        left, right = levelled
    if settings.face_grip:
        left, right, turns = face_hands(left, right)
        for arm, turn in zip(ARMS, turns, strict=True):
            reports[arm] = replace(reports[arm], faced_deg=turn)
    refined = smoothed.model_copy(update={"left": left, "right": right})
    return RefineResult(refined, reports, smoothed)
