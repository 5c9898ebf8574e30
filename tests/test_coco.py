"""COCO segmentation data: the writer's round trip through pycocotools, the data set on disk, resume."""

import contextlib
import io
import json
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from pycocotools.coco import COCO

from ssargsim.cli import main
from ssargsim.datasets.coco import (
    CocoSegmentation, annotations_path, instance_annotations, read_depth_png, write_coco, write_frame,
)
from ssargsim.datasets.segmentation_dataset import (
    SegmentationDataConfig, object_sets, segmentation_scene, write_segmentation_dataset,
)
from ssargsim.errors import ConfigError, InputError, MissingDataError
from ssargsim.sim.objects import ObjectLibrary

SMALL = SegmentationDataConfig(max_objects=3)


@pytest.fixture(autouse=True)
def _keep_gl(monkeypatch: pytest.MonkeyPatch) -> None:
    """main() may set MUJOCO_GL; undo it after each test."""
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))


def _pycocotools(path: Path) -> COCO:
    with contextlib.redirect_stdout(io.StringIO()):
        return COCO(str(path))


def test_masks_boxes_areas_and_depth_round_trip_through_pycocotools(tmp_path):
    segmentation = np.zeros((40, 60), dtype=np.int32)
    segmentation[5:15, 10:30] = 1  # 200 px
    segmentation[10:12, 20:25] = 3  # covers part of object 1
    segmentation[30:40, 55:60] = 3  # object 3 in two pieces, at the image's corner
    segmentation[0, 0] = 4  # a one-pixel sliver: below min_pixels; object 2 is not visible at all
    names = ["can", "box", "cup", "ball"]
    annotations = instance_annotations(segmentation, names, min_pixels=2)
    assert [a["object_name"] for a in annotations] == ["can", "cup"]
    rgb = np.random.default_rng(0).integers(0, 256, size=(40, 60, 3), dtype=np.uint8)
    depth = np.where(segmentation > 0, 0.6123, 0.75).astype(np.float32)
    depth[0, :5] = 0.0  # invalid
    image = write_frame(tmp_path, "val", "000007", rgb, depth) | {"scene": 7}
    write_coco(annotations_path(tmp_path, "val"), [(image, annotations)])

    coco = _pycocotools(annotations_path(tmp_path, "val"))
    (loaded,) = coco.loadImgs(coco.getImgIds())
    assert loaded["scene"] == 7 and loaded["id"] == 1 and [c["name"] for c in coco.loadCats(coco.getCatIds())] == ["object"]
    for annotation, object_id in zip(coco.loadAnns(coco.getAnnIds()), (1, 3)):
        truth = segmentation == object_id
        np.testing.assert_array_equal(coco.annToMask(annotation).astype(bool), truth)
        v, u = np.nonzero(truth)
        assert annotation["bbox"] == [u.min(), v.min(), u.max() - u.min() + 1, v.max() - v.min() + 1]
        assert annotation["area"] == truth.sum() and annotation["iscrowd"] == 0 and annotation["category_id"] == 1
        assert annotation["id"] >= 1 and annotation["object_id"] == object_id

    sample = CocoSegmentation(tmp_path, "val")[0]
    np.testing.assert_array_equal(sample.rgb, rgb)
    np.testing.assert_array_equal(sample.masks, np.stack([segmentation == 1, segmentation == 3]))
    np.testing.assert_allclose(sample.boxes[1], [20, 10, 60, 40])  # x0, y0, x1, y1 of the cup's two pieces
    np.testing.assert_allclose(sample.depth, depth, atol=0.0005)
    assert np.all(sample.depth[0, :5] == 0) and np.array_equal(read_depth_png(tmp_path / image["depth_file"]), sample.depth)


def test_reading_names_the_missing_part_and_bad_inputs_are_refused(tmp_path):
    with pytest.raises(MissingDataError, match="train.json"):
        CocoSegmentation(tmp_path, "train")
    with pytest.raises(InputError, match="one name per object"):
        instance_annotations(np.full((4, 4), 2), ["only one"])


def test_the_pool_holds_no_unknown_or_adversarial_object_and_test_sets_one_split_each():
    library = ObjectLibrary.load(admit_excluded=True)
    parts = object_sets(library, "pool", ["proc_box_000"])
    assert set(parts) == {"train", "val"} and parts["train"] == parts["val"]
    assert not set(parts["train"]) & (set(library.names("unknown")) | set(library.names("adversarial")))
    assert {"sugar_box", "proc_box_000"} <= set(parts["train"]) and set(library.names("similar")) <= set(parts["train"])
    assert object_sets(library, "adversarial", []) == {"test": library.names("adversarial")}
    with pytest.raises(ConfigError, match="--objects 'nope'"):
        object_sets(library, "nope", [])


def _files(root: Path) -> dict[str, bytes]:
    """Every file's bytes; of the data card, all but the commit (others may commit meanwhile)."""
    files = {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}
    card = json.loads(files["dataset.json"])
    files["dataset.json"] = json.dumps({k: v for k, v in card.items() if k != "commit"}).encode()
    return files


def test_a_data_set_is_written_and_a_resumed_run_gives_the_same_files(tmp_path):
    whole = write_segmentation_dataset(tmp_path / "whole", "similar", "mixed", 2, seed=2, config=SMALL, progress=False)
    card = whole.card
    assert card["images"] == {"test": 2} and whole.new_scenes == card["scenes"] >= 2 and card["commit"]
    coco = _pycocotools(tmp_path / "whole" / "annotations" / "test.json")
    library = ObjectLibrary.load()
    for image in coco.loadImgs(coco.getImgIds()):
        assert image["split"] == "similar" and image["part"] == "test" and image["arrangement"] in ("adjacent", "stacked")
        assert (image["width"], image["height"]) == (1280, 720) and 1 <= len(image["objects"]) <= 3
        assert set(image["objects"]) <= set(library.names("similar"))
        anns = coco.loadAnns(coco.getAnnIds(imgIds=image["id"]))
        assert anns and all(a["object_name"] == image["objects"][a["object_id"] - 1] for a in anns)
    sample = CocoSegmentation(tmp_path / "whole", "test")[0]
    assert sample.rgb.shape == (720, 1280, 3) and sample.masks.shape[1:] == (720, 1280)
    assert 0.3 < np.median(sample.depth[sample.depth > 0]) < 0.9  # the table, about 0.78 m below the camera

    resumed = tmp_path / "resumed"
    write_segmentation_dataset(resumed, "similar", "mixed", 1, seed=2, config=SMALL, progress=False)
    write_segmentation_dataset(resumed, "similar", "mixed", 2, seed=2, config=SMALL, progress=False)
    assert _files(resumed) == _files(tmp_path / "whole")
    # A kill while the last scene was being logged: its line is cut, the COCO file not yet rewritten.
    log = resumed / "scenes.jsonl"
    lines = log.read_bytes().splitlines(keepends=True)
    log.write_bytes(b"".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2])
    (resumed / "annotations" / "test.json").unlink()
    again = write_segmentation_dataset(resumed, "similar", "mixed", 2, seed=2, config=SMALL, progress=False)
    assert again.new_scenes == 1 and _files(resumed) == _files(tmp_path / "whole")
    with pytest.raises(Exception, match="other arguments"):
        write_segmentation_dataset(resumed, "similar", "stacked", 2, seed=2, config=SMALL, progress=False)


@pytest.mark.parametrize("objects, arrangement, n, seed, message", [
    ("nope", "mixed", 1, 0, "--objects 'nope'"),
    ("pool", "piled", 1, 0, "--arrangement 'piled'"),
    ("pool", "mixed", 0, 0, "--n"),
    ("pool", "mixed", 1, -1, "--seed"),
])
def test_bad_arguments_fail_clearly_and_write_nothing(tmp_path, objects, arrangement, n, seed, message):
    with pytest.raises(ConfigError, match=message):
        write_segmentation_dataset(tmp_path / "out", objects, arrangement, n, seed=seed, progress=False)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("extra, message", [
    (["--objects", "nope"], "--objects"),
    (["--arrangement", "piled"], "--arrangement"),
    (["--n", "0"], "--n"),
    (["--seed", "-1"], "--seed"),
])
def test_the_command_line_refuses_bad_arguments_before_writing(tmp_path, capsys, extra, message):
    out = tmp_path / "seg"
    with pytest.raises(SystemExit) as exit_:
        main(["data", "segmentation", "--n", "1", *extra, "--out", str(out)])
    assert exit_.value.code == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("ssargsim data segmentation: error: argument ") and message in line
    assert not out.exists()


def test_bad_configs_are_refused():
    with pytest.raises(ConfigError, match="min_objects"):
        SegmentationDataConfig(min_objects=4, max_objects=3)
    with pytest.raises(ConfigError, match="stacked_probability"):
        replace(SMALL, stacked_probability=1.5)


def test_heaped_scenes_are_the_stacked_scenes_counts_built_as_heaps():
    library = ObjectLibrary.load()
    names = library.names("similar")
    layered, _ = segmentation_scene(library, names, "stacked", 3, 2, SMALL)
    heaped, _ = segmentation_scene(library, names, "heaped", 3, 2, SMALL)
    assert (layered.stacking, heaped.stacking) == ("layer", "heap")
    assert heaped.arrangement == layered.arrangement == "stacked"
    assert len(heaped.objects) == len(layered.objects)
