"""A seeded depth-noise model (axial Gaussian noise growing with range, random and edge dropouts) and
the masked median filter that undoes most of it before back-projection."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from binomap_core.models.base import FrozenModel


class DepthNoise(FrozenModel):
    """Depth noise of a structured-light / stereo RGB-D camera (RealSense-like).

    Fields:
        sigma_base_m: axial standard deviation at zero range [m].
        sigma_quadratic_per_m: growth of the standard deviation with range squared [1/m]
            (sigma = base + quadratic * z^2).
        dropout_fraction: fraction of valid pixels lost at random [-].
        edge_threshold_m: a depth jump to a neighbour larger than this makes a pixel an edge [m].
        edge_dropout_fraction: fraction of edge pixels lost [-].
    """

    sigma_base_m: float = Field(default=0.0005, ge=0.0)
    sigma_quadratic_per_m: float = Field(default=0.0015, ge=0.0)
    dropout_fraction: float = Field(default=0.02, ge=0.0, lt=1.0)
    edge_threshold_m: float = Field(default=0.02, gt=0.0)
    edge_dropout_fraction: float = Field(default=0.5, ge=0.0, le=1.0)

    def apply(self, depth_m: np.ndarray, seed: int) -> np.ndarray:
        """A noisy copy of ``depth_m`` (H,W) [m]; invalid pixels are 0. Deterministic in ``seed``."""
        rng = np.random.default_rng(seed)
        valid = depth_m > 0.0
        sigma = self.sigma_base_m + self.sigma_quadratic_per_m * depth_m**2
        out = np.where(valid, depth_m + rng.standard_normal(depth_m.shape) * sigma, 0.0)
        edges = np.zeros_like(valid)
        for axis in (0, 1):
            jump = np.abs(np.diff(depth_m, axis=axis)) > self.edge_threshold_m
            pad = [(0, 0), (0, 0)]
            pad[axis] = (0, 1)
            edges |= np.pad(jump, pad)
            pad[axis] = (1, 0)
            edges |= np.pad(jump, pad)
        drop = rng.random(depth_m.shape) < self.dropout_fraction
        drop |= edges & (rng.random(depth_m.shape) < self.edge_dropout_fraction)
        out[drop] = 0.0
        return np.asarray(out, dtype=np.float32)


def masked_median(depth_m: np.ndarray, mask: np.ndarray, size: int = 5) -> np.ndarray:
    """Median of the valid depths (>0) of ``mask`` pixels in a ``size`` x ``size`` window [m].

    Pixels outside ``mask`` never leak in, so the object's silhouette keeps no background depth; a
    pixel whose window has no valid depth stays 0.
    """
    if size < 1 or size % 2 == 0:
        raise ValueError(f"the median window must be odd and positive, got {size}")
    out = np.zeros(depth_m.shape, dtype=np.float32)
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return out
    k = size // 2
    r0, r1 = max(rows.min() - k, 0), min(rows.max() + k + 1, depth_m.shape[0])
    c0, c1 = max(cols.min() - k, 0), min(cols.max() + k + 1, depth_m.shape[1])
    crop = np.where(mask[r0:r1, c0:c1] & (depth_m[r0:r1, c0:c1] > 0.0), depth_m[r0:r1, c0:c1], np.nan)
    padded = np.pad(crop, k, constant_values=np.nan)
    windows = np.lib.stride_tricks.sliding_window_view(padded, (size, size))
    inner = mask[r0:r1, c0:c1]
    with np.errstate(all="ignore"):
        med = np.full(crop.shape, np.nan)
        med[inner] = np.nanmedian(windows[inner].reshape(int(inner.sum()), -1), axis=1)
    out[r0:r1, c0:c1] = np.where(inner & np.isfinite(med), med, 0.0)
    return out
