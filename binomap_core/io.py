"""Reading and writing binomap files: atomic writes, JSON with optional ``.npz`` sidecar, YAML
with line numbers, and conversion of validation failures into :class:`InputError`.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any, TypeVar

import numpy as np
import yaml
from pydantic import BaseModel, ValidationError

from binomap_core.errors import InputError, OutputExistsError
from binomap_core.models.base import VersionedFile

M = TypeVar("M", bound=BaseModel)

MAX_FILE_BYTES = 512 * 1024 * 1024
"""Largest file a loader reads [bytes]; a larger one is refused rather than exhausting memory."""

SAFE_LOADER: type[yaml.SafeLoader] = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
"""The YAML loader: PyYAML's safe loader (no object construction from tags), with libyaml's C
parser when PyYAML was built with it (about ten times faster)."""

SIDECAR_KEY = "$array"
"""JSON marker of an array stored in the sidecar: ``{"$array": "left.positions"}``."""


# --------------------------------------------------------------------------------------- writing
@contextmanager
def atomic_open(path: str | Path, *, force: bool = False, binary: bool = False) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; on success fsync it and rename it over ``path``.

    Nothing is left behind on failure, and an existing ``path`` is untouched until the rename.

    Raises:
        OutputExistsError: ``path`` exists and ``force`` is false.
    """
    target = Path(path)
    if target.exists() and not force:
        raise OutputExistsError(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.fchmod(fd, _default_mode(target))
    try:
        with os.fdopen(fd, "wb" if binary else "w", encoding=None if binary else "utf-8") as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_dir(target.parent)


def _default_mode(target: Path) -> int:
    """The mode a new file would get (0o666 less the umask), or the existing target's mode."""
    try:
        return target.stat().st_mode & 0o777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_text(path: str | Path, text: str, *, force: bool = False) -> None:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_open`)."""
    with atomic_open(path, force=force) as handle:
        handle.write(text)


def write_bytes(path: str | Path, data: bytes, *, force: bool = False) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_open`)."""
    with atomic_open(path, force=force, binary=True) as handle:
        handle.write(data)


def write_json(path: str | Path, data: Any, *, force: bool = False) -> None:
    """Write ``data`` as indented JSON, atomically."""
    write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n", force=force)


def sidecar_path(path: str | Path) -> Path:
    """The ``.npz`` sidecar beside a JSON file: ``x.json`` -> ``x.npz``."""
    return Path(path).with_suffix(".npz")


def save_model(model: BaseModel, path: str | Path, *, force: bool = False, sidecar: bool = False) -> None:
    """Save ``model`` as human-readable JSON; with ``sidecar`` its arrays go in ``<name>.npz``.

    The round trip through :func:`load_model` is exact (floats keep every bit).
    """
    data = model.model_dump(mode="python")
    arrays: dict[str, np.ndarray] = {}
    if sidecar:
        data = _extract_arrays(data, "", arrays)
        data["arrays_file"] = sidecar_path(path).name
    text = json.dumps(_jsonable(data), indent=2, allow_nan=False) + "\n"
    target = Path(path)
    if target.exists() and not force:
        raise OutputExistsError(target)
    if arrays:
        buf = io.BytesIO()
        np.savez(buf, allow_pickle=False, **arrays)
        write_bytes(sidecar_path(path), buf.getvalue(), force=True)
    write_text(path, text, force=force)


def _extract_arrays(node: Any, prefix: str, out: dict[str, np.ndarray]) -> Any:
    if isinstance(node, np.ndarray):
        out[prefix] = node
        return {SIDECAR_KEY: prefix}
    if isinstance(node, dict):
        return {k: _extract_arrays(v, f"{prefix}.{k}" if prefix else str(k), out) for k, v in node.items()}
    if isinstance(node, list):
        return [_extract_arrays(v, f"{prefix}.{i}", out) for i, v in enumerate(node)]
    return node


def _jsonable(node: Any) -> Any:
    if isinstance(node, np.ndarray):
        return node.tolist()
    if isinstance(node, dict):
        return {k: _jsonable(v) for k, v in node.items()}
    if isinstance(node, list | tuple):
        return [_jsonable(v) for v in node]
    if isinstance(node, np.generic):
        return node.item()
    if hasattr(node, "value") and not isinstance(node, int | float | str | bool):
        return node.value  # enums
    return node


# --------------------------------------------------------------------------------------- reading
def read_text(path: str | Path) -> str:
    """Read a UTF-8 text file, turning every OS or decoding failure into :class:`InputError`."""
    p = Path(path)
    if p.is_dir():
        raise InputError("is a directory, expected a file", path=p)
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise InputError(f"file is {size} bytes, larger than the limit of {MAX_FILE_BYTES}", path=p)
        raw = p.read_bytes()
    except FileNotFoundError:
        raise InputError("no such file", path=p) from None
    except PermissionError:
        raise InputError("permission denied", path=p) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", path=p) from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text (byte {exc.start})", path=p) from None


def read_json(path: str | Path) -> Any:
    """Parse a JSON file; a syntax error is an :class:`InputError` with its line."""
    text = read_text(path)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"invalid JSON: {exc.msg}", path=path, line=exc.lineno) from None
    except RecursionError:
        raise InputError("invalid JSON: nested too deeply", path=path) from None


def read_yaml(path: str | Path) -> tuple[Any, yaml.Node | None]:
    """Parse a YAML file with ``safe_load`` semantics (libyaml's parser when PyYAML has it); returns
    the data and its node tree (for lines and columns), parsed once."""
    text = read_text(path)
    loader = SAFE_LOADER(text)
    try:
        node = loader.get_single_node()
        data = None if node is None else loader.construct_document(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        line, column = (None, None) if mark is None else (mark.line + 1, mark.column + 1)
        raise InputError(f"invalid YAML: {exc.problem}", path=path, line=line, column=column) from None
    except yaml.YAMLError as exc:
        raise InputError(f"invalid YAML: {exc}", path=path) from None
    except RecursionError:
        raise InputError("invalid YAML: nested too deeply", path=path) from None
    finally:
        loader.dispose()
    return data, node


def yaml_node(node: yaml.Node, loc: Sequence[str | int], *, key: bool = False) -> yaml.Node:
    """The YAML node at ``loc`` below ``node``, or its deepest existing ancestor; with ``key``, the
    node of the last mapping key of ``loc`` rather than its value (where an unknown key is)."""
    for i, part in enumerate(loc):
        child: yaml.Node | None = None
        if isinstance(node, yaml.MappingNode):
            pair = next((kv for kv in node.value if getattr(kv[0], "value", None) == str(part)), None)
            if pair is not None:
                child = pair[0] if key and i == len(loc) - 1 else pair[1]
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int) and 0 <= part < len(node.value):
            child = node.value[part]
        if child is None:
            break
        node = child
    return node


def yaml_mark(
    node: yaml.Node | None, loc: Sequence[str | int], *, key: bool = False
) -> tuple[int, int] | None:
    """The 1-based (line, column) of the YAML node at ``loc`` (see :func:`yaml_node`)."""
    if node is None:
        return None
    mark = yaml_node(node, loc, key=key).start_mark
    return mark.line + 1, mark.column + 1


def _restore_arrays(node: Any, arrays: Any, path: Path) -> Any:
    if isinstance(node, dict):
        if set(node) == {SIDECAR_KEY}:
            key = node[SIDECAR_KEY]
            if not isinstance(key, str) or key not in arrays:
                raise InputError(f"array '{key}' is missing from the sidecar", path=sidecar_path(path))
            return arrays[key]
        return {k: _restore_arrays(v, arrays, path) for k, v in node.items()}
    if isinstance(node, list):
        return [_restore_arrays(v, arrays, path) for v in node]
    return node


def _load_sidecar(path: Path, name: Any) -> dict[str, np.ndarray]:
    if not isinstance(name, str) or Path(name).name != name:
        raise InputError("must be a file name beside the JSON file", path=path, field="arrays_file")
    npz = path.parent / name
    try:
        with np.load(npz, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise InputError("sidecar file not found", path=npz) from None
    except (OSError, ValueError, EOFError) as exc:
        raise InputError(f"unreadable .npz sidecar: {exc}", path=npz) from None


def validation_error(
    exc: ValidationError, path: str | Path | None, node: yaml.Node | None = None
) -> InputError:
    """Turn the first pydantic error into one :class:`InputError` naming field, index and line."""
    err = exc.errors()[0]
    loc = [p for p in err["loc"] if not (isinstance(p, str) and p.startswith("function-"))]
    index = (err.get("ctx") or {}).get("index")
    field = ".".join(str(p) for p in loc) or None
    msg = err["msg"]
    if isinstance(index, int):
        msg = msg.replace(f"index {index}: ", "")
    elif msg.startswith("Value error, index "):
        head, _, rest = msg.removeprefix("Value error, index ").partition(": ")
        if head.isdigit():
            index, msg = int(head), rest
    msg = msg.removeprefix("Value error, ")
    line, column = yaml_mark(node, loc) or (None, None)
    return InputError(msg, path=path, field=field, index=index, line=line, column=column)


def parse_model(
    model: type[M], data: Any, path: str | Path | None = None, node: yaml.Node | None = None
) -> M:
    """Validate ``data`` as ``model``, raising :class:`InputError` rather than pydantic's error."""
    if not isinstance(data, dict):
        raise InputError(f"expected a mapping at the top level, got {type(data).__name__}", path=path)
    if issubclass(model, VersionedFile):
        for key in ("kind", "schema_version"):
            if key not in data:
                raise InputError(f"missing (expected {getattr(model, key.upper())!r})", path=path, field=key)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise validation_error(exc, path, node) from None
    except RecursionError:
        raise InputError("nested too deeply", path=path) from None


def load_model(model: type[M], path: str | Path) -> M:
    """Load a JSON (with optional ``.npz`` sidecar) or YAML file as ``model``.

    A JSON file is first validated straight from its bytes by pydantic's own parser, which is
    about three times faster than ``json.loads`` followed by validation (a 1.8 MB primitive: about
    12 ms against 35 ms). A file it does not accept, or one that omits ``kind`` or
    ``schema_version``, or uses a sidecar, is read again the slow way, which gives the error (with
    its line) or restores the sidecar's arrays; a valid file gives the same model either way.
    """
    p = Path(path)
    node = None
    if p.suffix.lower() in {".yaml", ".yml"}:
        data, node = read_yaml(p)
    else:
        fast = _validate_json_bytes(model, p)
        if fast is not None:
            return fast
        data = read_json(p)
    if isinstance(data, dict) and "arrays_file" in data:
        arrays = _load_sidecar(p, data["arrays_file"])
        data = _restore_arrays({k: v for k, v in data.items() if k != "arrays_file"}, arrays, p)
    return parse_model(model, data, p, node)


def _validate_json_bytes(model: type[M], path: Path) -> M | None:
    """``model`` validated from the bytes of the JSON file at ``path`` by pydantic's parser, or
    ``None`` where :func:`load_model`'s slow path must decide (it reads the file again)."""
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            return None
        raw = path.read_bytes()
    except OSError:
        return None
    if b'"arrays_file"' in raw:
        return None
    try:
        parsed = model.model_validate_json(raw)
    except (ValidationError, RecursionError, ValueError):
        return None
    if issubclass(model, VersionedFile) and not {"kind", "schema_version"} <= parsed.model_fields_set:
        return None
    return parsed
