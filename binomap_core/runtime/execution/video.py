"""Optional trial videos: TinyRenderer frames every few physics steps, written as MP4 with imageio."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from binomap_adapters.sim.backend import SimBackend
from binomap_core.errors import ConfigError
from binomap_core.io import atomic_open

ROBOT_EYES_TASK_M: dict[str, tuple[float, float, float]] = {"dual_xarm6": (0.55, -0.35, 0.40)}
"""Camera eyes (task frame [m]) of robots for which the default, from -x, looks through the robot:
the xArm's torso stands on that side of the table."""


@dataclass(frozen=True)
class VideoSettings:
    """Video frames: size [px], frame period [s], camera eye and target in the task frame [m]."""

    width: int = 256
    height: int = 192
    frame_period_s: float = 1.0 / 12.0
    eye_task_m: tuple[float, float, float] = (-0.55, -0.35, 0.40)
    target_task_m: tuple[float, float, float] = (0.02, 0.0, 0.05)

    def __post_init__(self) -> None:
        if min(self.width, self.height) < 16 or not self.frame_period_s > 0.0:
            raise ConfigError("video frames must be at least 16 px and the frame period positive")

    @classmethod
    def for_robot(cls, robot: str) -> VideoSettings:
        """The defaults, with the camera eye of :data:`ROBOT_EYES_TASK_M` for ``robot`` if it has one."""
        eye = ROBOT_EYES_TASK_M.get(robot)
        return cls() if eye is None else cls(eye_task_m=eye)

    @property
    def fps(self) -> float:
        """Frames per second of the written file [1/s]."""
        return 1.0 / self.frame_period_s


@dataclass
class FrameRecorder:
    """Collects frames of ``backend`` from the settings' camera."""

    backend: SimBackend
    settings: VideoSettings
    frames: list[np.ndarray] = field(default_factory=list)

    def capture(self) -> None:
        """Render one frame now."""
        T = self.backend.adapter.task_to_world()
        eye = T[:3, :3] @ np.array(self.settings.eye_task_m) + T[:3, 3]
        target = T[:3, :3] @ np.array(self.settings.target_task_m) + T[:3, 3]
        self.frames.append(self.backend.render(eye, target, self.settings.width, self.settings.height).rgb)

    def write(self, path: Path) -> None:
        """Write the frames as an MP4 file (atomically)."""
        import imageio.v3 as iio

        if not self.frames:
            return
        data = iio.imwrite("<bytes>", np.stack(self.frames), extension=".mp4", fps=self.settings.fps)
        with atomic_open(path, force=True, binary=True) as fh:
            fh.write(data)
