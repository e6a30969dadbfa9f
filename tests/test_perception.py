"""Perception backends: sim, geometric and the VLM plumbing with tiny random models."""

from __future__ import annotations

import json

import numpy as np
import pytest

from binomap_core import plugins
from binomap_core.errors import ModelMissingError, PerceptionError
from binomap_core.objects import get_category
from binomap_core.perception import PerceptionRequest, RegionBox, get_backend
from binomap_core.perception.geometric import GeometricBackend
from binomap_core.perception.measure import TableWorld
from binomap_core.perception.vlm import VlmBackend
from binomap_core.sensing import back_project, render_all


@pytest.fixture(scope="module")
def two_objects():
    with TableWorld() as world:
        cup, box = get_category("cup"), get_category("box")
        a = world.spawn(cup, cup.base, (0.50, 0.12)).body_id
        b = world.spawn(box, box.base, (0.58, -0.10)).body_id
        cams = world.cameras_for(box, box.base, (0.55, 0.0))
        frames = render_all(world.client_id, cams)
        yield frames, {"cup": a, "box": b}, world.table.top_height_m


def test_backends_registered():
    assert {"sim", "geometric", "vlm"} <= set(plugins.registry("perception_backend").names())


def test_sim_backend_mask_and_cloud(two_objects):
    frames, labels, _ = two_objects
    res = get_backend("sim").perceive(PerceptionRequest(frames, "cup", labels=labels))
    assert res.backend == "sim" and len(res.masks) == 2
    expected = np.vstack(
        [back_project(f.depth_m, f.camera, m).points for f, m in zip(frames, res.masks, strict=True)]
    )
    assert np.array_equal(res.cloud, expected)
    assert np.linalg.norm(res.cloud.mean(axis=0)[:2] - [0.50, 0.12]) < 0.02


def test_sim_backend_errors_name_the_query(two_objects):
    frames, labels, _ = two_objects
    with pytest.raises(PerceptionError, match=r"'teapot'.*known objects: box, cup"):
        get_backend("sim").perceive(PerceptionRequest(frames, "teapot", labels=labels))
    with pytest.raises(PerceptionError, match=r"'999'.*mask is empty"):
        get_backend("sim").perceive(PerceptionRequest(frames, "999", labels=labels))


@pytest.mark.parametrize(
    ("query", "expected"), [("largest", "box"), ("region:left", "cup"), ("region:right", "box")]
)
def test_geometric_backend_rules(two_objects, query, expected):
    frames, labels, table_z = two_objects
    regions = {"left": RegionBox(0.4, 0.7, 0.05, 0.3), "right": RegionBox(0.4, 0.7, -0.3, -0.05)}
    res = get_backend("geometric").perceive(
        PerceptionRequest(frames, query, table_height_m=table_z, regions=regions)
    )
    truth = np.vstack(
        [back_project(f.depth_m, f.camera, f.segmentation == labels[expected]).points for f in frames]
    )
    assert np.linalg.norm(res.cloud.mean(axis=0) - truth.mean(axis=0)) < 0.01
    assert abs(len(res.cloud) - len(truth)) < 0.2 * len(truth)


def test_geometric_backend_unknown_rule_and_region(two_objects):
    frames, _, _ = two_objects
    with pytest.raises(PerceptionError, match=r"'tallest'.*rules: nearest, largest"):
        get_backend("geometric").perceive(PerceptionRequest(frames, "tallest"))
    with pytest.raises(PerceptionError, match="unknown region 'far'"):
        get_backend("geometric").perceive(PerceptionRequest(frames, "region:far"))


def test_vlm_missing_models_name_the_directory(tmp_path, two_objects):
    frames, _, _ = two_objects
    with pytest.raises(ModelMissingError, match=str(tmp_path / "detector")):
        VlmBackend(tmp_path).perceive(PerceptionRequest(frames, "a cup"))


@pytest.fixture(scope="module")
def tiny_models(tmp_path_factory):
    torch = pytest.importorskip("torch")
    tf = pytest.importorskip("transformers")
    root = tmp_path_factory.mktemp("models")
    torch.manual_seed(0)
    vocab = {"<|startoftext|>": 0, "<|endoftext|>": 1}
    for ch in "abcdefghijklmnopqrstuvwxyz":
        vocab[ch] = len(vocab)
        vocab[ch + "</w>"] = len(vocab)
    (root / "vocab.json").write_text(json.dumps(vocab))
    (root / "merges.txt").write_text("#version: 0.2\n")
    tok = tf.CLIPTokenizer(str(root / "vocab.json"), str(root / "merges.txt"))
    small = {"hidden_size": 32, "intermediate_size": 64, "num_hidden_layers": 1, "num_attention_heads": 2}
    det = tf.Owlv2ForObjectDetection(
        tf.Owlv2Config(
            text_config={**small, "vocab_size": len(vocab), "max_position_embeddings": 16},
            vision_config={**small, "image_size": 64, "patch_size": 16},
            projection_dim=32,
        )
    )
    det.save_pretrained(root / "detector")
    tf.Owlv2Processor(
        image_processor=tf.Owlv2ImageProcessor(size={"height": 64, "width": 64}), tokenizer=tok
    ).save_pretrained(root / "detector")
    seg = tf.SamModel(
        tf.SamConfig(
            vision_config={
                **small,
                "image_size": 64,
                "patch_size": 16,
                "output_channels": 16,
                "global_attn_indexes": [0],
                "mlp_dim": 64,
                "num_pos_feats": 8,
            },
            prompt_encoder_config={
                "hidden_size": 16,
                "image_size": 64,
                "patch_size": 16,
                "mask_input_channels": 4,
            },
            mask_decoder_config={
                "hidden_size": 16,
                "mlp_dim": 32,
                "num_hidden_layers": 1,
                "num_attention_heads": 2,
                "iou_head_hidden_dim": 16,
            },
        )
    )
    seg.save_pretrained(root / "segmenter")
    tf.SamProcessor(
        image_processor=tf.SamImageProcessor(size={"longest_edge": 64}, pad_size={"height": 64, "width": 64})
    ).save_pretrained(root / "segmenter")
    return root


def test_vlm_plumbing_with_tiny_random_models(tiny_models, two_objects):
    frames, _, _ = two_objects
    backend = VlmBackend(tiny_models, score_threshold=0.0)
    det = backend.detect(frames[0].rgb, "a cup")
    x0, y0, x1, y1 = det.box
    H, W = frames[0].depth_m.shape
    assert 0 <= x0 < x1 <= W and 0 <= y0 < y1 <= H
    mask = backend.segment(frames[0].rgb, det.box)
    assert mask.shape == (H, W) and mask.dtype == bool
    try:
        res = backend.perceive(PerceptionRequest(frames, "a cup"))
    except PerceptionError as exc:  # random weights may find nothing: the error must name the query
        assert "'a cup'" in str(exc)
    else:
        expected = np.vstack(
            [back_project(f.depth_m, f.camera, m).points for f, m in zip(frames, res.masks, strict=True)]
        )
        assert np.array_equal(res.cloud, expected) and res.backend == "vlm"


def _strip(frame, labels, name):  # type: ignore[no-untyped-def]
    """(H,W) a vertical band of columns across the middle of object ``name`` in ``frame``."""
    cols = np.nonzero(frame.segmentation == labels[name])[1]
    mid = int(np.median(cols))
    band = np.zeros(frame.depth_m.shape, dtype=bool)
    band[:, mid - 6 : mid + 6] = True
    return band


def test_geometric_near_rule_picks_the_cluster_the_anchors_touch(two_objects):
    frames, labels, _ = two_objects
    for name in ("cup", "box"):
        truth = np.vstack(
            [back_project(f.depth_m, f.camera, f.segmentation == labels[name]).points for f in frames]
        )
        touch = truth[np.argmax(truth[:, 2])] + [0.0, 0.0, 0.01]  # a hand just above its top
        res = get_backend("geometric").perceive(PerceptionRequest(frames, "near", anchors=touch[None]))
        assert np.linalg.norm(res.cloud.mean(axis=0) - truth.mean(axis=0)) < 0.01, name
    with pytest.raises(PerceptionError, match="no anchor points"):
        get_backend("geometric").perceive(PerceptionRequest(frames, "near"))


def test_occluded_pixels_are_left_out_and_a_split_object_stays_whole(two_objects):
    frames, labels, _ = two_objects
    occluded = [_strip(f, labels, "box") for f in frames]
    box_px = [f.segmentation == labels["box"] for f in frames]
    res = get_backend("sim").perceive(PerceptionRequest(frames, "box", labels=labels, occluded=occluded))
    assert not any((m & o).any() for m, o in zip(res.masks, occluded, strict=True))
    request = PerceptionRequest(frames, "largest", occluded=occluded)
    whole = get_backend("geometric").perceive(request)
    assert not any((m & o).any() for m, o in zip(whole.masks, occluded, strict=True))
    visible = sum(int((b & ~o).sum()) for b, o in zip(box_px, occluded, strict=True))
    assert sum(int((m & b).sum()) for m, b in zip(whole.masks, box_px, strict=True)) > 0.8 * visible
    split = GeometricBackend(join_m=0.0).perceive(request)  # not joined: one side of the box only
    assert sum(int(m.sum()) for m in split.masks) < 0.7 * sum(int(m.sum()) for m in whole.masks)
    with pytest.raises(PerceptionError, match="1 occlusion masks for 2 frames"):
        PerceptionRequest(frames, "largest", occluded=occluded[:1])
