"""PNG reading and writing for demo frames (OpenCV), and a header probe that decodes nothing."""

from __future__ import annotations

import struct
from pathlib import Path
from typing import NamedTuple

import cv2
import numpy as np

from binomap_core.errors import InputError
from binomap_core.io import write_bytes

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class PngHeader(NamedTuple):
    """A PNG's size [px], bit depth [bit] and colour type (0 grey, 2 RGB, 6 RGBA, ...)."""

    width: int
    height: int
    bit_depth: int
    color_type: int


def png_header(path: Path, frame: int) -> PngHeader:
    """Read the IHDR chunk of ``path`` without decoding the image.

    Raises:
        InputError: the file is missing or is not a PNG (naming the file and the frame).
    """
    try:
        with path.open("rb") as handle:
            head = handle.read(26)
    except FileNotFoundError:
        raise InputError(f"frame {frame}: image file is missing", path=path, index=frame) from None
    except OSError as exc:
        raise InputError(f"frame {frame}: cannot read: {exc.strerror}", path=path, index=frame) from None
    if len(head) < 26 or head[:8] != _PNG_SIGNATURE or head[12:16] != b"IHDR":
        raise InputError(f"frame {frame}: not a PNG file", path=path, index=frame)
    width, height, bit_depth, color_type = struct.unpack(">IIBB", head[16:26])
    return PngHeader(width, height, bit_depth, color_type)


def read_png(path: Path, frame: int, *, depth16: bool = False) -> np.ndarray:
    """Decode a PNG: 16-bit single channel if ``depth16``, else as stored (colour is RGB order).

    Raises:
        InputError: missing or undecodable, or not 16-bit single channel when ``depth16``.
    """
    flags = cv2.IMREAD_UNCHANGED
    image = cv2.imread(str(path), flags)
    if image is None:
        raise InputError(f"frame {frame}: image is missing or cannot be decoded", path=path, index=frame)
    if depth16:
        if image.dtype != np.uint16 or image.ndim != 2:
            raise InputError(
                f"frame {frame}: depth must be a 16-bit single-channel PNG, got {image.dtype} "
                f"with shape {image.shape}",
                path=path,
                index=frame,
            )
        return np.asarray(image)
    if image.ndim == 3 and image.shape[2] == 3:
        image = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
    return np.asarray(image)


def write_png(path: Path, image: np.ndarray, *, force: bool = False) -> None:
    """Encode ``image`` (uint8 grey/RGB, or uint16 grey) as PNG and write it atomically."""
    data = image
    if image.ndim == 3 and image.shape[2] == 3:
        data = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".png", data)
    if not ok:
        raise ValueError(f"OpenCV could not encode an image of dtype {image.dtype} and shape {image.shape}")
    write_bytes(path, buf.tobytes(), force=force)
