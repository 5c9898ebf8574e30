"""Captions: white text on a darkened box at the top or bottom left of a picture."""

import numpy as np
import pytest

from ssargsim.errors import InputError
from ssargsim.perception.captions import caption


@pytest.mark.parametrize("at", ["top", "bottom"])
def test_a_caption_on_a_white_picture_is_legible_and_stays_in_its_corner(at):
    image = np.full((240, 240, 3), 255, np.uint8)  # a depth map scaled to white, the worst case
    picture = caption(image, "depth", at=at)
    assert np.all(image == 255), "the input is left as it was"
    rows, cols = np.nonzero(np.any(picture != 255, axis=2))
    assert cols.min() == 0 and cols.max() < 120
    assert (rows.max() < 40) if at == "top" else (rows.min() > 200 and rows.max() == 239)
    box = picture[rows.min():rows.max() + 1, :cols.max() + 1]
    assert np.mean(box == 102) > 0.5, "mostly white darkened to 40 %"
    assert np.any(np.all(box == 255, axis=2)), "white strokes on the box"


def test_the_font_grows_with_the_picture():
    small = caption(np.zeros((240, 1280, 3), np.uint8) + 200, "quality map")
    large = caption(np.zeros((720, 1280, 3), np.uint8) + 200, "quality map")
    width = [np.nonzero(np.any(p != 200, axis=2))[1].max() for p in (small, large)]
    assert width[1] > 2 * width[0]


def test_bad_pictures_and_corners_are_refused():
    with pytest.raises(InputError, match="uint8"):
        caption(np.zeros((10, 10, 3), np.float32), "x")
    with pytest.raises(InputError, match="top"):
        caption(np.zeros((10, 10, 3), np.uint8), "x", at="left")
