"""Boxes, BitMasks and Instances: IoU against hand-computed values, boxes of masks, indexing, sorting."""

import numpy as np
import pytest

from ssargsim.errors import InputError
from ssargsim.perception.structures import BitMasks, Boxes, GraspRectangles, Instances


def test_box_area_and_iou_by_hand():
    a = Boxes([[0, 0, 2, 2], [0, 0, 4, 1]])
    b = Boxes([[1, 1, 3, 3], [0, 0, 2, 2], [10, 10, 11, 11]])
    np.testing.assert_allclose(a.area(), [4, 4])
    expected = [
        [1 / 7, 1.0, 0.0],  # (1, 1)-(2, 2) shared: 1 / (4 + 4 - 1)
        [0.0, 2 / 6, 0.0],  # (0, 0)-(2, 1) shared: 2 / (4 + 4 - 2); (1, 1)-(3, 3) only touches y = 1
    ]
    np.testing.assert_allclose(a.iou(b), expected)
    assert b.iou(a).shape == (3, 2)


def test_empty_boxes_have_iou_zero_not_nan():
    point = Boxes([[5, 5, 5, 5]])
    assert point.iou(point)[0, 0] == 0.0
    assert Boxes(np.zeros((0, 4))).iou(point).shape == (0, 1)


def test_boxes_reject_bad_corners():
    with pytest.raises(InputError, match="x1 >= x0"):
        Boxes([[2, 0, 1, 1]])
    with pytest.raises(InputError, match=r"\(N, 4\)"):
        Boxes([[0, 0, 1]])


def _masks(*rects, size=(4, 5)):
    masks = np.zeros((len(rects), *size), bool)
    for mask, (x0, y0, x1, y1) in zip(masks, rects):
        mask[y0:y1, x0:x1] = True
    return BitMasks(masks)


def test_mask_iou_by_hand():
    a = _masks((0, 0, 2, 2), (0, 0, 5, 4))
    b = _masks((1, 0, 3, 2), (4, 3, 5, 4), (0, 0, 0, 0))
    expected = [
        [2 / 6, 0.0, 0.0],  # 4 and 4 pixels, 2 shared
        [4 / 20, 1 / 20, 0.0],  # the full 4x5 image against 4 and 1 pixel
    ]
    np.testing.assert_allclose(a.iou(b), expected)
    np.testing.assert_array_equal(a.area(), [4, 20])
    assert b[2].iou(b[2])[0, 0] == 0.0  # two empty masks


def test_masks_of_different_images_do_not_compare():
    with pytest.raises(InputError, match="same image"):
        _masks((0, 0, 1, 1)).iou(_masks((0, 0, 1, 1), size=(5, 5)))


def test_mask_boxes_are_tight_pixel_boxes():
    masks = _masks((1, 2, 4, 3), (0, 0, 0, 0))
    np.testing.assert_array_equal(masks.boxes().xyxy, [[1, 2, 4, 3], [0, 0, 0, 0]])
    np.testing.assert_allclose(masks.boxes().area()[0], masks.area()[0])


def test_masks_copy_unless_given_read_only_bool():
    frame = np.zeros((2, 720, 1280), bool)
    assert not np.shares_memory(BitMasks(frame).masks, frame)
    frame.flags.writeable = False
    assert BitMasks(frame).masks is frame


def test_masks_must_be_binary():
    with pytest.raises(InputError, match="boolean"):
        BitMasks(np.full((1, 2, 2), 0.7))
    assert BitMasks(np.ones((1, 2, 2), np.uint8)).masks.dtype == bool


def test_instances_index_and_sort():
    masks = _masks((0, 0, 1, 1), (1, 1, 3, 3), (2, 0, 5, 2))
    instances = Instances(masks, masks.boxes(), [0.2, 0.9, 0.5], labels=[1, 1, 1])
    assert len(instances) == 3 and instances.image_size == (4, 5)
    best = instances.sorted()
    np.testing.assert_allclose(best.scores, [0.9, 0.5, 0.2])
    np.testing.assert_array_equal(best.boxes.xyxy[0], [1, 1, 3, 3])
    np.testing.assert_array_equal(best.masks.masks[0], masks.masks[1])
    assert len(instances[1]) == 1 and instances[-1].scores[0] == 0.5
    np.testing.assert_allclose(instances[instances.scores > 0.3].scores, [0.9, 0.5])
    assert instances[:0].labels.shape == (0,)
    assert len(Instances.empty(720, 1280)) == 0 and Instances.empty(720, 1280).image_size == (720, 1280)


def test_instances_check_their_lengths():
    masks = _masks((0, 0, 1, 1))
    with pytest.raises(InputError, match="one of each"):
        Instances(masks, Boxes(np.zeros((2, 4))), [1.0])
    with pytest.raises(InputError, match="integers"):
        Instances(masks, masks.boxes(), [1.0], labels=[0.5])


def test_the_existing_exports_remain():
    assert GraspRectangles.empty().centers.shape == (0, 2)


def test_no_masks_have_no_area():
    import numpy as np

    from ssargsim.perception.structures import BitMasks

    assert BitMasks(np.zeros((0, 4, 5), bool)).area().shape == (0,)
