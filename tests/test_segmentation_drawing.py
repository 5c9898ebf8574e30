"""Pictures of instances: coloured masks and titled panels side by side."""

import numpy as np
import pytest

from ssargsim.errors import InputError
from ssargsim.perception.segmentation.drawing import draw_instances, side_by_side


def _grey(height: int, width: int, level: int = 200) -> np.ndarray:
    return np.full((height, width, 3), level, np.uint8)


@pytest.mark.parametrize(("height", "width"), [(240, 240), (720, 1280)])
def test_a_title_is_white_on_a_dark_box_in_the_top_left_and_nothing_else_changes(height, width):
    image = _grey(height, width)
    picture = side_by_side([image], ["grasps (best q=0.90)"])
    assert picture.shape == image.shape
    assert np.all(image == 200), "the input is left as it was"
    changed = np.any(picture != image, axis=2)
    rows, cols = np.nonzero(changed)
    assert rows.max() < height / 6 and cols.max() < width * 0.9 and cols.min() <= 8
    box = picture[rows.min():rows.max() + 1, cols.min():cols.max() + 1]
    assert np.mean(box == 80) > 0.5, "mostly the darkened background (0.4 x 200)"
    assert np.any(np.all(box == 255, axis=2)), "white glyph strokes"
    assert np.all(picture[rows.max() + 1:] == 200)


def test_panels_are_resized_to_one_height_and_put_in_a_row():
    picture = side_by_side([_grey(100, 100), _grey(50, 100)], ["a", "b"], height=100)
    assert picture.shape == (100, 300, 3)


def test_panels_of_different_heights_need_a_height_and_titles_must_match():
    with pytest.raises(InputError, match="give `height`"):
        side_by_side([_grey(100, 100), _grey(50, 100)], ["a", "b"])
    with pytest.raises(InputError, match="one title per image"):
        side_by_side([_grey(100, 100)], ["a", "b"])


def test_instances_are_drawn_only_on_and_around_their_masks():
    rgb = _grey(60, 60)
    mask = np.zeros((1, 60, 60), bool)
    mask[0, 20:40, 20:40] = True
    picture = draw_instances(rgb, mask)
    assert np.any(picture[30, 30] != 200)
    assert np.all(picture[:15] == 200) and np.all(picture[45:] == 200)
