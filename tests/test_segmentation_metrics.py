"""Segmentation metrics: hand-computed mean IoU and recall, one-to-one matching, COCO AP."""

import itertools

import numpy as np
import pytest

from ssargsim.errors import InputError
from ssargsim.training.segmentation_metrics import (
    ImagePrediction, grouped_metrics, matched_ious, segmentation_metrics,
)

H, W = 20, 30


def box(r0: int, r1: int, c0: int, c1: int) -> np.ndarray:
    """A (H, W) mask of rows r0..r1-1 and columns c0..c1-1."""
    mask = np.zeros((H, W), dtype=bool)
    mask[r0:r1, c0:c1] = True
    return mask


def stack(*masks: np.ndarray) -> np.ndarray:
    return np.stack(masks) if masks else np.zeros((0, H, W), dtype=bool)


GT = stack(box(0, 4, 0, 4), box(10, 13, 10, 11), box(15, 20, 20, 30))  # 16, 3 and 50 pixels


def test_hand_computed_mean_iou_and_recall_with_an_unmatched_instance():
    # The first prediction covers half the first object (8 of 16 px) and 8 px beside it: IoU 8 / 24;
    # the second is the second object exactly; the third object has no prediction (IoU 0).
    half_and_beside = box(0, 4, 2, 6)
    image = ImagePrediction(GT, stack(half_and_beside, box(10, 13, 10, 11)), np.array([0.9, 0.8]))
    np.testing.assert_allclose(matched_ious(image), [8 / 24, 1.0, 0.0])
    metrics = segmentation_metrics([image])
    assert metrics["mean_iou"] == pytest.approx((8 / 24 + 1.0 + 0.0) / 3)
    assert metrics["recall_50"] == pytest.approx(1 / 3)
    assert metrics["n_instances"] == 3 and metrics["n_images"] == 1


def test_mean_iou_averages_over_instances_of_all_images():
    perfect = ImagePrediction(GT, GT.copy(), np.ones(3))
    empty = ImagePrediction(GT[:1], stack(), np.zeros(0))
    metrics = segmentation_metrics([perfect, empty])
    assert metrics["mean_iou"] == pytest.approx(3 / 4) and metrics["recall_50"] == pytest.approx(3 / 4)


def test_each_prediction_matches_one_instance_and_the_total_iou_is_maximal():
    one_over_two = ImagePrediction(stack(box(0, 4, 0, 4), box(0, 4, 4, 8)), stack(box(0, 4, 0, 8)), np.ones(1))
    np.testing.assert_allclose(sorted(matched_ious(one_over_two)), [0.0, 0.5])
    rng = np.random.default_rng(0)
    gt = rng.uniform(size=(4, H, W)) < 0.3
    pred = rng.uniform(size=(3, H, W)) < 0.3
    ious = matched_ious(ImagePrediction(gt, pred, np.ones(3)))
    iou = np.array([[(g & p).sum() / (g | p).sum() for p in pred] for g in gt])
    best = max(sum(iou[g, p] for g, p in zip(rows, range(3))) for rows in itertools.permutations(range(4), 3))
    assert ious.sum() == pytest.approx(best) and np.count_nonzero(ious) <= 3


def test_predictions_below_the_score_threshold_are_not_matched():
    image = ImagePrediction(GT, GT.copy(), np.array([0.9, 0.2, 0.9]))
    np.testing.assert_allclose(matched_ious(image, score_threshold=0.5), [1.0, 0.0, 1.0])
    assert segmentation_metrics([image])["ap"] == pytest.approx(1.0)  # AP ranks every prediction


def test_coco_ap_is_one_for_perfect_predictions_and_lower_with_a_confident_false_positive():
    perfect = segmentation_metrics([ImagePrediction(GT, GT.copy(), np.array([0.9, 0.8, 0.7]))])
    assert perfect["ap"] == pytest.approx(1.0) and perfect["ap50"] == pytest.approx(1.0)
    assert perfect["mean_iou"] == pytest.approx(1.0) and perfect["recall_50"] == 1.0
    false_positive = box(5, 9, 20, 28)  # nothing there, and the most confident prediction
    with_fp = segmentation_metrics([ImagePrediction(GT, stack(*GT, false_positive), np.array([0.9, 0.8, 0.7, 0.99]))])
    # Ranked first, it is a miss before every hit: precision 1/2, 2/3, 3/4 at recall 1/3, 2/3, 1;
    # COCO's interpolated precision is then 3/4 at every recall.
    assert with_fp["ap"] == pytest.approx(0.75) and with_fp["ap50"] == pytest.approx(0.75)
    assert with_fp["mean_iou"] == pytest.approx(1.0)  # the matching ignores the extra prediction
    last_fp = segmentation_metrics([ImagePrediction(GT, stack(*GT, false_positive), np.array([0.9, 0.8, 0.7, 0.1]))])
    assert last_fp["ap"] == pytest.approx(1.0)  # ranked after every true positive: precision stays 1


def test_nothing_predicted_and_nothing_to_find():
    none_predicted = segmentation_metrics([ImagePrediction(GT, stack(), np.zeros(0))])
    assert none_predicted["mean_iou"] == 0.0 and none_predicted["ap"] == 0.0 and none_predicted["recall_50"] == 0.0
    nothing = segmentation_metrics([ImagePrediction(stack(), stack(box(0, 2, 0, 2)), np.ones(1))])
    assert nothing["mean_iou"] is None and nothing["ap"] is None and nothing["n_instances"] == 0


def test_metrics_are_split_by_the_images_keys():
    good = ImagePrediction(GT, GT.copy(), np.ones(3), {"arrangement": "adjacent", "split": "unknown"})
    bad = ImagePrediction(GT, stack(), np.zeros(0), {"arrangement": "stacked", "split": "unknown"})
    result = grouped_metrics([good, bad])
    assert result["all"]["mean_iou"] == pytest.approx(0.5)
    assert result["arrangement"]["adjacent"]["mean_iou"] == 1.0 and result["arrangement"]["stacked"]["mean_iou"] == 0.0
    assert set(result["split"]) == {"unknown"} and result["split"]["unknown"]["n_images"] == 2


def test_bad_inputs_are_refused():
    with pytest.raises(InputError, match="one score per"):
        ImagePrediction(GT, GT.copy(), np.ones(2))
    with pytest.raises(InputError, match="one size"):
        ImagePrediction(GT, np.zeros((1, H + 1, W), dtype=bool), np.ones(1))
