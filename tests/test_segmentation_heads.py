"""SS-Net and the rival after the backbone: anchors, box coding, the box and mask heads, the loss
(Eq. 5-7), a few training steps, the frame-to-network input and the network-to-frame instances."""

import math

import cv2
import numpy as np
import pytest
import torch
from torchvision.models.detection.image_list import ImageList

from ssargsim.errors import ConfigError, InputError
from ssargsim.perception.segmentation import (
    DetectorConfig, LossWeights, MaskRCNNConfig, SSNetConfig, SwinConfig, Window, build_maskrcnn, build_ssnet,
    frame_instances, network_image, segmentation_loss,
)
from ssargsim.perception.segmentation.proposal_generator import build_anchor_generator

TINY = DetectorConfig(
    min_size=64, max_size=96, fpn_channels=16, anchor_sizes=(8, 16, 32, 64, 128), rpn_pre_nms_top_n_train=200,
    rpn_post_nms_top_n_train=100, rpn_pre_nms_top_n_test=100, rpn_post_nms_top_n_test=50, rpn_batch_size=64,
    box_head_width=32, box_batch_size=64, mask_head_convs=2, mask_head_channels=16,
)
TINY_MODELS = {
    "ssnet": lambda: build_ssnet(SSNetConfig(
        swin=SwinConfig(embed_dim=16, num_heads=(1, 2, 4, 8), stochastic_depth=0.0), detector=TINY)),
    "maskrcnn": lambda: build_maskrcnn(MaskRCNNConfig(detector=TINY)),
}


pytestmark = pytest.mark.usefixtures("seeded_one_thread")


@pytest.mark.parametrize("make, message", [
    (lambda: DetectorConfig(max_size=256), r"DetectorConfig.max_size = 256: expected at least min_size = 288"),
    (lambda: DetectorConfig(anchor_sizes=(32, 64)), r"DetectorConfig.anchor_sizes = \(32, 64\): expected 5"),
    (lambda: DetectorConfig(score_threshold=1.5), r"DetectorConfig.score_threshold = 1.5: expected a number in"),
    (lambda: DetectorConfig(rpn_bg_iou=0.8), r"DetectorConfig.rpn_bg_iou = 0.8: expected at most rpn_fg_iou"),
    (lambda: DetectorConfig(rgb_std=(1.0, 0.0, 1.0)), r"DetectorConfig.rgb_std .* three positive numbers"),
    (lambda: LossWeights(alpha=1.2), r"LossWeights.alpha = 1.2: expected a number in \[0, 1\]"),
    (lambda: LossWeights(beta=-1), r"LossWeights.beta = -1: expected a non-negative number"),
])
def test_configs_name_the_field_and_what_they_expect(make, message):
    with pytest.raises(ConfigError, match=message):
        make()


def test_anchors_per_level_sizes_and_strides():
    config = DetectorConfig()
    generator = build_anchor_generator(config)
    assert generator.num_anchors_per_location() == [3] * 5
    shapes = [(72, 128), (36, 64), (18, 32), (9, 16), (5, 8)]  # 512x288 at strides 4, 8, 16, 32, 64
    features = [torch.zeros(1, 1, *shape) for shape in shapes]
    anchors = generator(ImageList(torch.zeros(1, 3, 288, 512), [(288, 512)]), features)[0]
    counts = [3 * h * w for h, w in shapes]
    assert anchors.shape == (sum(counts), 4)
    start = 0
    # torchvision's stride is image size // feature size: the pooled level (stride 64) is 5 rows of a 288 px image
    strides = [(4, 4), (8, 8), (16, 16), (32, 32), (288 // 5, 64)]
    for count, (h, w), size, (row_stride, stride) in zip(counts, shapes, config.anchor_sizes, strides):
        level = anchors[start : start + count]
        start += count
        width, height = level[:, 2] - level[:, 0], level[:, 3] - level[:, 1]  # torchvision rounds corners to px
        torch.testing.assert_close(width * height, torch.full_like(width, float(size**2)), rtol=0.05, atol=0)
        torch.testing.assert_close((height / width)[:3].sort().values, torch.tensor([0.5, 1.0, 2.0]), rtol=0.1,
                                   atol=0)
        centres = (level[:, :2] + level[:, 2:]) / 2
        torch.testing.assert_close(centres[3] - centres[0], torch.tensor([float(stride), 0.0]))  # next column
        torch.testing.assert_close(centres[3 * w] - centres[0], torch.tensor([0.0, float(row_stride)]))  # next row


@pytest.mark.parametrize("coder", ["rpn", "roi_heads"])
def test_box_coding_round_trip(coder):
    model = build_ssnet(SSNetConfig(swin=SwinConfig(embed_dim=16, num_heads=(1, 2, 4, 8)), detector=TINY))
    box_coder = getattr(model, coder).box_coder
    proposals = torch.tensor([[0.0, 0.0, 10.0, 10.0], [20.0, 30.0, 60.0, 50.0]])
    boxes = torch.tensor([[5.0, 0.0, 15.0, 20.0], [18.0, 33.0, 70.0, 47.0]])
    codes = box_coder.encode_single(boxes, proposals)
    weights = torch.tensor(box_coder.weights)
    # centre (5, 5) -> (10, 10) on a 10 x 10 proposal; the box is as wide and twice as tall
    torch.testing.assert_close(codes[0], weights * torch.tensor([0.5, 0.5, 0.0, math.log(2.0)]))
    torch.testing.assert_close(box_coder.decode_single(codes, proposals), boxes)
    assert box_coder.weights == ((1.0, 1.0, 1.0, 1.0) if coder == "rpn" else (10.0, 10.0, 5.0, 5.0))


def test_the_heads_have_the_configured_sizes():
    model = build_ssnet()
    heads = model.roi_heads
    assert heads.box_head.fc6.in_features == 64 * 7 * 7 and heads.box_head.fc7.out_features == 256
    assert heads.box_predictor.cls_score.out_features == 2 and heads.box_predictor.bbox_pred.out_features == 8
    convs = [m for m in heads.mask_head.modules() if isinstance(m, torch.nn.Conv2d)]
    assert [(c.in_channels, c.out_channels, c.kernel_size) for c in convs] == [(64, 64, (3, 3))] * 4
    assert heads.mask_predictor.mask_fcn_logits.out_channels == 2
    assert heads.box_roi_pool.output_size == (7, 7) and heads.mask_roi_pool.output_size == (14, 14)
    assert model.rpn._post_nms_top_n == {"training": 500, "testing": 100}
    assert (model.transform.min_size, model.transform.max_size) == ((288,), 512)
    assert heads.score_thresh == 0.5 and heads.detections_per_img == 100


def test_the_loss_weights_eq_5_and_6():
    losses = {"loss_objectness": torch.tensor(2.0), "loss_rpn_box_reg": torch.tensor(1.0),
              "loss_mask": torch.tensor(3.0), "loss_classifier": torch.tensor(4.0), "loss_box_reg": torch.tensor(5.0)}
    loss = segmentation_loss(losses, LossWeights(alpha=0.25, beta=2.0, box_weight=0.5))
    assert float(loss.rpn) == 1.0 + 2.0 * 2.0  # Eq. 6
    assert float(loss.mask) == 3.0 and float(loss.box) == 9.0
    assert float(loss.total) == 0.25 * 5.0 + 0.75 * 3.0 + 0.5 * 9.0  # Eq. 5 plus the box head
    assert float(segmentation_loss(losses, LossWeights()).total) == pytest.approx(0.5 * sum(map(float, losses.values())))
    with pytest.raises(InputError, match="loss_mask"):
        segmentation_loss({"loss_objectness": torch.tensor(1.0)}, LossWeights())


def _scene(seed, height=64, width=96):
    """An image with a rectangle, an ellipse and another rectangle over a grey table, and its targets."""
    rng = np.random.default_rng(seed)
    image = np.full((height, width, 3), 0.4, np.float32)
    masks = []
    for k in range(3):
        mask = np.zeros((height, width), np.uint8)
        cx, cy = int(rng.integers(15, width - 15)), int(rng.integers(12, height - 12))
        if k == 1:
            cv2.ellipse(mask, (cx, cy), (int(rng.integers(6, 14)), int(rng.integers(5, 10))), 0, 0, 360, 1, -1)
        else:
            cv2.rectangle(mask, (cx - 8, cy - 6), (cx + 8, cy + 6), 1, -1)
        for earlier in masks:  # the later object is on top
            earlier[mask > 0] = 0
        masks.append(mask)
        image[mask > 0] = rng.random(3)
    boxes = [[xs.min(), ys.min(), xs.max() + 1, ys.max() + 1] for ys, xs in (np.nonzero(m) for m in masks)]
    target = {"boxes": torch.tensor(boxes, dtype=torch.float32), "labels": torch.ones(3, dtype=torch.int64),
              "masks": torch.from_numpy(np.stack(masks))}
    return torch.from_numpy(image.transpose(2, 0, 1).copy()), target


@pytest.mark.parametrize("name", TINY_MODELS)
def test_a_few_training_steps_reduce_the_loss(name):
    model = TINY_MODELS[name]().train()
    images, targets = zip(*(_scene(seed) for seed in (0, 1)))
    optimiser = torch.optim.Adam(model.parameters(), lr=1e-3)
    totals = []
    for _ in range(6):
        loss = segmentation_loss(model(list(images), list(targets)), LossWeights())
        totals.append(loss.total.item())
        optimiser.zero_grad()
        loss.total.backward()
        optimiser.step()
    assert all(math.isfinite(t) for t in totals)
    assert totals[-1] < 0.8 * totals[0], totals


@pytest.mark.parametrize("name", TINY_MODELS)
def test_eval_returns_masks_at_the_input_size(name):
    model = TINY_MODELS[name]().eval()
    model.roi_heads.score_thresh = 0.0
    with torch.inference_mode():
        (out,) = model([torch.rand(3, 64, 96)])
    n = len(out["scores"])
    assert 0 < n <= 100 and out["boxes"].shape == (n, 4) and out["masks"].shape == (n, 1, 64, 96)
    assert torch.all(out["labels"] == 1)


def _detections(boxes, scores, masks):
    return {"boxes": torch.tensor(boxes, dtype=torch.float32), "scores": torch.tensor(scores),
            "labels": torch.ones(len(scores), dtype=torch.int64), "masks": torch.from_numpy(masks)[:, None]}


def test_postprocess_maps_a_hand_made_mask_into_the_frame():
    """A 512x288 network input made from the frame's window (40, 20, 1024, 576): 2 frame px per
    network px. Network rows 10-19 and columns 20-39 become frame rows 40-59 and columns 80-119: a
    frame pixel's centre samples the network map halfway between two network pixels' centres at
    the edges (0.25 or 0.75 of the way)."""
    masks = np.zeros((2, 288, 512), np.float32)
    masks[0, 10:20, 20:40] = 1.0
    masks[1, 100:110, 0:5] = 0.9  # touches the window's left edge
    detections = _detections([[20, 10, 40, 20], [0, 100, 5, 110]], [0.8, 0.9], masks)
    window = Window(40, 20, 1024, 576)
    instances = frame_instances(detections, window, (1280, 720))
    assert len(instances) == 2 and instances.image_size == (720, 1280)
    np.testing.assert_allclose(instances.scores, [0.9, 0.8])  # best first
    expected = np.zeros((720, 1280), bool)
    expected[40:60, 80:120] = True
    np.testing.assert_array_equal(instances.masks.masks[1], expected)
    np.testing.assert_allclose(instances.boxes.xyxy[1], [80, 40, 120, 60])
    np.testing.assert_array_equal(instances.masks.boxes().xyxy[0], [40, 220, 50, 240])  # nothing left of u0
    assert len(frame_instances(detections, window, (1280, 720), score_threshold=0.85)) == 1


def test_postprocess_agrees_with_resizing_the_whole_map():
    rng = np.random.default_rng(3)
    probability = np.zeros((1, 288, 512), np.float32)
    probability[0, 50:130, 200:330] = cv2.GaussianBlur(rng.random((80, 130)).astype(np.float32), (0, 0), 4)
    instances = frame_instances(_detections([[200, 50, 330, 130]], [1.0], probability), Window.full(1280, 720),
                                (1280, 720), mask_threshold=0.5)
    resized = cv2.resize(probability[0], (1280, 720), interpolation=cv2.INTER_LINEAR) > 0.5
    disagree = np.count_nonzero(instances.masks.masks[0] != resized)
    assert resized.sum() > 1000 and disagree <= 0.005 * resized.sum()  # cv2's warp rounds to 1/32 px


def test_postprocess_checks_the_window_and_the_detections():
    detections = _detections(np.zeros((0, 4)), [], np.zeros((0, 288, 512), np.float32))
    assert len(frame_instances(detections, Window.full(1280, 720), (1280, 720))) == 0
    with pytest.raises(InputError, match="reaches past"):
        frame_instances(detections, Window(400, 0, 1024, 576), (1280, 720))
    with pytest.raises(InputError, match="lack"):
        frame_instances({"boxes": torch.zeros(0, 4)}, Window.full(1280, 720), (1280, 720))


def test_network_image_crops_and_resizes_the_window():
    rgb = np.zeros((720, 1280, 3), np.uint8)
    rgb[20:596, 40:1064] = 255
    depth = np.full((720, 1280), 0.75, np.float32)
    depth[200:300, 300:400] = 0.70
    depth[500:596, 900:1064] = 0.0  # invalid: network rows 240-287, columns 430-511
    window = Window(40, 20, 1024, 576)
    assert window.network_size(DetectorConfig()) == (512, 288)
    assert Window(0, 0, 800, 600).network_size(DetectorConfig()) == (384, 288)
    image = network_image(rgb, depth, window, DetectorConfig())
    assert image.shape == (4, 288, 512) and image.dtype == torch.float32
    torch.testing.assert_close(image[:3], torch.ones(3, 288, 512))
    assert float(image[3, 0, 0]) == 0.0  # the median depth of the window
    assert float(image[3, (250 - 20) // 2, (350 - 40) // 2]) == pytest.approx(-0.05)  # 5 cm above it
    assert float(image[3, 260, 470]) == 0.0  # invalid depth is not 0.75 m below the table
    assert network_image(rgb, None, Window.full(1280, 720), DetectorConfig()).shape == (3, 288, 512)
    with pytest.raises(InputError, match="uint8"):
        network_image(rgb.astype(np.float32), None, window, DetectorConfig())
    with pytest.raises(InputError, match="Window.width = 0"):
        Window(0, 0, 0, 10)


def test_a_frame_goes_through_a_network_and_back():
    model = TINY_MODELS["ssnet"]().eval()
    model.roi_heads.score_thresh = 0.0
    rgb = np.random.default_rng(0).integers(0, 256, (720, 1280, 3), dtype=np.uint8)
    window = Window(160, 90, 960, 540)
    image = network_image(rgb, None, window, TINY)
    assert image.shape == (3, 54, 96)
    with torch.inference_mode():
        instances = frame_instances(model([image])[0], window, (1280, 720), score_threshold=0.0)
    assert len(instances) > 0 and instances.image_size == (720, 1280)
    assert not instances.masks.masks[:, :90].any() and not instances.masks.masks[:, :, :160].any()
    assert np.all(instances.boxes.xyxy[:, :2] >= [160, 90]) and np.all(instances.boxes.xyxy[:, 2:] <= [1120, 630])
