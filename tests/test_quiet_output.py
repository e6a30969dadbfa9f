"""Every command prints only its own output: PyBullet's import banner and its ``argv[0]=`` connect
lines stay off the terminal, while what is written to standard error still shows."""

from __future__ import annotations

import ctypes
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from binomap_core.sensing.bullet import native_output_to, silenced

NATIVE_LINES = ("pybullet build time", "argv[0]=")
NOMINAL_BALL = ("nominal", "--skill", "wrapping", "--object", "ball", "--trials", "1", "--json")


def test_a_command_that_connects_pybullet_prints_only_its_result() -> None:
    # A designed motion's trial imports PyBullet and connects both kinds of client: the sim
    # backend's and the safety layer's BulletClient.
    proc = subprocess.run(
        [sys.executable, "-m", "binomap_core.runtime.cli.main", *NOMINAL_BALL],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    for line in NATIVE_LINES:
        assert line not in proc.stdout and line not in proc.stderr
    assert proc.stderr == ""
    assert json.loads(proc.stdout)["trials"] == 1


WORKER_SCRIPT = """
from binomap_core.runtime.cli.main import main  # as the console script does


def connect(_: int) -> int:
    import pybullet  # noqa: F401  (as a worker's modules do: the banner would print here)

    from binomap_core.sensing.bullet import bullet_client

    client = bullet_client()
    return client.getConnectionInfo()["isConnected"]


if __name__ == "__main__":
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(1) as pool:
        print(pool.map(connect, [0]))
"""


def test_a_spawned_worker_of_the_cli_is_quiet_too(tmp_path: Path) -> None:
    # multiprocessing's spawn runs the parent's main script again in the worker, which imports the
    # CLI first, as the workers of --workers do.
    script = tmp_path / "spawn_worker.py"
    script.write_text(WORKER_SCRIPT)
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "[1]\n" and proc.stderr == ""


def test_silenced_drops_native_buffered_output_and_keeps_other_descriptors(
    capfd: pytest.CaptureFixture[str],
) -> None:
    libc = ctypes.CDLL(None)
    with silenced(1):
        libc.printf(b"native stdout\n")  # held in C's buffer: it must be flushed before restoring
        os.write(2, b"a real error\n")
    print("after", flush=True)
    out, err = capfd.readouterr()
    assert out == "after\n" and err == "a real error\n"


def test_native_output_to_sends_python_and_native_writes_after_it(
    capfd: pytest.CaptureFixture[str],
) -> None:
    print("before", end=" ")  # buffered by Python: flushed to stdout on entry, not redirected
    with native_output_to(2, 1):
        os.write(1, b"native\n")
    out, err = capfd.readouterr()
    assert out == "before " and err == "native\n"
