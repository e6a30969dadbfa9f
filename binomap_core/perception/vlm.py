"""The ``vlm`` backend: an open-vocabulary detector (OWLv2, OWL-ViT or Grounding DINO, via transformers)
finds the text query's box, and a SAM-family model turns the box into a mask. Models load from a
local directory only: there is no network at run time."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from binomap_core.errors import ConfigError, ModelMissingError, PerceptionError
from binomap_core.perception.base import (
    PerceptionBackend,
    PerceptionRequest,
    PerceptionResult,
    cloud_from_masks,
)
from binomap_core.sensing import RGBDFrame

MODEL_DIR_ENV = "BINOMAP_MODEL_DIR"
"""Environment variable: the folder holding ``detector/`` and ``segmenter/`` model directories."""

DEFAULT_MODEL_DIR = Path.home() / ".cache" / "binomap" / "models"
SUPPORTED_DETECTORS = ("owlv2", "owlvit", "grounding-dino")


def model_root(override: str | Path | None = None) -> Path:
    """The model folder: ``override``, else ``$BINOMAP_MODEL_DIR``, else ``~/.cache/binomap/models``."""
    if override is not None:
        return Path(override)
    env = os.environ.get(MODEL_DIR_ENV)
    return Path(env) if env else DEFAULT_MODEL_DIR


def _require(path: Path, role: str, example: str) -> Path:
    if not (path / "config.json").is_file():
        raise ModelMissingError(
            f"the vlm backend's {role} model is missing: no {path / 'config.json'}. Provide it by saving a "
            f"transformers model and processor there, e.g. on a machine with network: "
            f"AutoModel.from_pretrained('{example}').save_pretrained('{path}') and the same for "
            f"AutoProcessor; or point ${MODEL_DIR_ENV} at a folder holding detector/ and segmenter/"
        )
    return path


@dataclass(frozen=True)
class Detection:
    """The best box for a query in one image: (x0, y0, x1, y1) [px] and its score [-]."""

    box: tuple[float, float, float, float]
    score: float


class VlmBackend(PerceptionBackend):
    """Open-vocabulary detection + SAM masks.

    Args:
        model_dir: folder with ``detector/`` and ``segmenter/`` (default: :func:`model_root`).
        score_threshold: smallest detector score accepted [-].
    """

    name = "vlm"

    def __init__(self, model_dir: str | Path | None = None, score_threshold: float = 0.1) -> None:
        if not 0.0 <= score_threshold <= 1.0:
            raise ConfigError(f"score_threshold must be in [0, 1], got {score_threshold}")
        self.model_dir = None if model_dir is None else Path(model_dir)
        self.score_threshold = score_threshold
        self._models: tuple[Any, Any, str, Any, Any] | None = None

    def _load(self) -> tuple[Any, Any, str, Any, Any]:
        if self._models is None:
            import json

            from transformers import AutoModel, AutoModelForZeroShotObjectDetection, AutoProcessor

            root = model_root(self.model_dir)
            det_dir = _require(root / "detector", "detector", "google/owlv2-base-patch16-ensemble")
            seg_dir = _require(root / "segmenter", "segmenter", "facebook/sam-vit-base")
            model_type = json.loads((det_dir / "config.json").read_text()).get("model_type", "")
            if model_type not in SUPPORTED_DETECTORS:
                raise ModelMissingError(
                    f"{det_dir}: detector type '{model_type}' is not supported ({', '.join(SUPPORTED_DETECTORS)})"
                )
            self._models = (
                AutoProcessor.from_pretrained(det_dir, local_files_only=True),
                AutoModelForZeroShotObjectDetection.from_pretrained(det_dir, local_files_only=True).eval(),
                model_type,
                AutoProcessor.from_pretrained(seg_dir, local_files_only=True),
                AutoModel.from_pretrained(seg_dir, local_files_only=True).eval(),
            )
        return self._models

    def detect(self, rgb: np.ndarray, query: str) -> Detection:
        """The detector's highest-scoring box for ``query`` in ``rgb`` (H,W,3), clipped to the image."""
        import torch

        processor, model, model_type, _, _ = self._load()
        H, W = rgb.shape[:2]
        if model_type == "grounding-dino":
            inputs = processor(images=rgb, text=query.lower().rstrip(".") + ".", return_tensors="pt")
        else:
            inputs = processor(text=[[query]], images=rgb, return_tensors="pt")
        with torch.no_grad():
            out = model(**inputs)
        scores = torch.sigmoid(out.logits[0]).amax(dim=-1).numpy()
        best = int(np.argmax(scores))
        cx, cy, w, h = out.pred_boxes[0, best].numpy().astype(np.float64)
        # OWLv2 pads the image to a square at the bottom/right: its boxes are relative to that square.
        sx, sy = (max(H, W), max(H, W)) if model_type == "owlv2" else (W, H)
        x0, x1 = np.clip([(cx - w / 2) * sx, (cx + w / 2) * sx], 0, W - 1)
        y0, y1 = np.clip([(cy - h / 2) * sy, (cy + h / 2) * sy], 0, H - 1)
        return Detection(
            (float(x0), float(y0), float(max(x1, x0 + 1)), float(max(y1, y0 + 1))), float(scores[best])
        )

    def segment(self, rgb: np.ndarray, box: tuple[float, float, float, float]) -> np.ndarray:
        """The segmenter's (H,W) bool mask of the object in ``box`` [px]."""
        import torch

        _, _, _, processor, model = self._load()
        inputs = processor(images=rgb, input_boxes=[[list(box)]], return_tensors="pt")
        with torch.no_grad():
            out = model(**inputs, multimask_output=False)
        masks = processor.image_processor.post_process_masks(
            out.pred_masks, inputs["original_sizes"], inputs["reshaped_input_sizes"]
        )
        return np.asarray(masks[0][0, 0].numpy(), dtype=bool)

    def _mask(self, frame: RGBDFrame, query: str) -> np.ndarray:
        det = self.detect(frame.rgb, query)
        if det.score < self.score_threshold:
            return np.zeros(frame.depth_m.shape, dtype=bool)
        return self.segment(frame.rgb, det.box)

    def perceive(self, request: PerceptionRequest) -> PerceptionResult:
        """Detect, segment and back-project in every frame; frames without a detection add nothing."""
        if not request.query.strip():
            raise PerceptionError("query '' (vlm): the text query is empty")
        masks = request.unoccluded([self._mask(f, request.query) for f in request.frames])
        if not any(m.any() for m in masks):
            raise PerceptionError(
                f"query '{request.query}' (vlm): no detection scored {self.score_threshold} or more in any view"
            )
        return cloud_from_masks(request.frames, masks, request.query, self.name, request.denoise)
