"""Nothing is lost: atomic writes survive a writer killed mid-write."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from binomap_core.errors import InputError, OutputExistsError
from binomap_core.io import atomic_open, read_json, read_text, write_json


def test_failed_write_leaves_old_file_and_no_temp(tmp_path: Path) -> None:
    path = tmp_path / "out.json"
    write_json(path, {"v": 1})
    with pytest.raises(RuntimeError), atomic_open(path, force=True) as handle:
        handle.write('{"v": 2')
        raise RuntimeError("boom")
    assert read_json(path) == {"v": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_existing_output_needs_force(tmp_path: Path) -> None:
    path = tmp_path / "out.json"
    write_json(path, {"v": 1})
    with pytest.raises(OutputExistsError, match="--force"):
        write_json(path, {"v": 2})
    write_json(path, {"v": 2}, force=True)
    assert read_json(path) == {"v": 2}


def test_killed_writer_leaves_old_file_intact(tmp_path: Path) -> None:
    path = tmp_path / "out.json"
    write_json(path, {"v": "old"})
    started = tmp_path / "started"
    script = textwrap.dedent(
        f"""
        import time
        from pathlib import Path
        from binomap_core.io import atomic_open
        with atomic_open({str(path)!r}, force=True) as handle:
            handle.write('{{"v": "new", "pad": "' + 'x' * 100000)
            handle.flush()
            Path({str(started)!r}).touch()
            time.sleep(60)
            handle.write('"}}')
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script])
    try:
        deadline = time.monotonic() + 30
        while not started.exists():
            assert proc.poll() is None, "writer exited early"
            assert time.monotonic() < deadline, "writer did not start"
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    assert read_json(path) == {"v": "old"}


def test_reading_hostile_paths(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="is a directory"):
        read_text(tmp_path)
    binary = tmp_path / "b.json"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(InputError, match="not UTF-8"):
        read_json(binary)
    truncated = tmp_path / "t.json"
    truncated.write_text('{"kind": "primitive", "left": {')
    with pytest.raises(InputError, match="invalid JSON") as info:
        read_json(truncated)
    assert info.value.line == 1


def test_new_files_get_the_usual_mode_and_overwrites_keep_theirs(tmp_path: Path) -> None:
    umask = os.umask(0o022)
    try:
        path = tmp_path / "out.json"
        write_json(path, {"v": 1})
        assert path.stat().st_mode & 0o777 == 0o644
        path.chmod(0o600)
        write_json(path, {"v": 2}, force=True)
        assert path.stat().st_mode & 0o777 == 0o600
    finally:
        os.umask(umask)
