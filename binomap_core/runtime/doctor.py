"""``binomap doctor``: check the install and say what to fix."""

from __future__ import annotations

import ctypes.util
import importlib
import os
from dataclasses import asdict, dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

REQUIRED = {
    "numpy": "numpy",
    "scipy": "scipy",
    "pydantic": "pydantic",
    "pluggy": "pluggy",
    "yaml": "pyyaml",
    "pybullet": "pybullet",
    "placo": "placo",
    "ruckig": "ruckig",
    "open3d": "open3d-cpu",
    "cv2": "opencv-python-headless",
    "matplotlib": "matplotlib",
    "imageio": "imageio",
}
"""Import name -> distribution name of every required package."""

OPTIONAL = {"torch": "torch", "transformers": "transformers"}
"""Import name -> distribution of the optional ``vlm`` extra."""


@dataclass(frozen=True)
class Check:
    """One doctor check: ``ok``, what was found, and how to fix it when not ok."""

    name: str
    ok: bool
    detail: str
    fix: str = ""
    required: bool = True


def dist_version(dist: str) -> str | None:
    """The installed version of distribution ``dist`` (for a ``-cpu`` build, also of the plain one),
    ``None`` when neither is installed."""
    for candidate in (dist, dist.replace("-cpu", "")):
        try:
            return version(candidate)
        except PackageNotFoundError:
            continue
    return None


def _package(module: str, dist: str, required: bool) -> Check:
    try:
        importlib.import_module(module)
    except Exception as exc:  # any import failure is what the doctor reports
        extra = "" if required else " (optional: pip install -e '.[vlm]')"
        return Check(
            f"package {dist}", False, f"import {module} failed: {exc}", f"pip install {dist}{extra}", required
        )
    return Check(f"package {dist}", True, dist_version(dist) or "?", required=required)


def _libusb() -> Check:
    found = ctypes.util.find_library("usb-1.0")
    if found:
        return Check("system libusb-1.0", True, found)
    fix = "apt-get install -y libusb-1.0-0" if os.geteuid() == 0 else "sudo apt-get install -y libusb-1.0-0"
    return Check("system libusb-1.0", False, "libusb-1.0 not found (open3d needs it)", fix)


def _pybullet_data() -> Check:
    try:
        import pybullet_data
    except ImportError as exc:
        return Check("pybullet_data", False, str(exc), "pip install pybullet")
    root = Path(pybullet_data.getDataPath())
    missing = [
        p for p in ("franka_panda/panda.urdf", "xarm/xarm6_with_gripper.urdf") if not (root / p).exists()
    ]
    if missing:
        return Check(
            "pybullet_data",
            False,
            f"missing {', '.join(missing)} in {root}",
            "pip install --force-reinstall pybullet",
        )
    return Check("pybullet_data", True, str(root))


def _plugins() -> Check:
    from binomap_core import plugins
    from binomap_core.errors import BinomapError

    try:
        pm = plugins.build_plugin_manager()
        counts = {kind: len(plugins.collect(kind, pm)) for kind in plugins.KINDS}
    except BinomapError as exc:
        return Check("plugins", False, str(exc), "fix or uninstall the named plugin, or set BINOMAP_PLUGINS")
    return Check("plugins", True, ", ".join(f"{k}={v}" for k, v in counts.items()))


def run_checks() -> list[Check]:
    """All checks, required first."""
    checks = [_package(m, d, True) for m, d in REQUIRED.items()]
    checks += [_libusb(), _pybullet_data(), _plugins()]
    checks += [_package(m, d, False) for m, d in OPTIONAL.items()]
    return checks


def as_dicts(checks: list[Check]) -> list[dict[str, object]]:
    """The checks as JSON-able dicts."""
    return [asdict(c) for c in checks]
