"""Appearance variation of data scenes: seeded, opt-in, and the capture reports the jittered camera."""

import ast
from pathlib import Path

import numpy as np
import pytest

import ssargsim
from ssargsim.errors import ConfigError, InputError
from ssargsim.geometry import backproject, rotation_angle, transform_points
from ssargsim.sim.appearance import AppearanceConfig, apply_appearance, texture_image
from ssargsim.sim.camera import CameraRig, camera_pose
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenes import Scene, SceneObject, build_cell

FIELDS = ("light_pos", "light_dir", "light_diffuse", "light_ambient", "mat_rgba", "mat_texid", "mat_texrepeat",
          "tex_data", "cam_pos", "cam_quat")


@pytest.fixture(scope="module")
def library():
    return ObjectLibrary.load()


@pytest.fixture(scope="module")
def scene(library):
    """A textured can and an untextured adversarial mesh on the table (poses only: nothing is simulated)."""
    objects = [
        SceneObject(k + 1, name, library.get(name).split, (0.45 + 0.1 * k, 0.02, 0.06, 1.0, 0.0, 0.0, 0.0),
                    tuple(library.get(name).extents), True, ())
        for k, name in enumerate(("tomato_soup_can", "star_prism"))
    ]
    return Scene("appearance-test", 0, 0, "adjacent", tuple(objects))


def _fields(model) -> dict:
    values = {name: np.array(getattr(model, name)) for name in FIELDS}
    values["headlight"] = np.concatenate([model.vis.headlight.diffuse, model.vis.headlight.ambient])
    return values


def _equal(a: dict, b: dict) -> bool:
    return all(a[k].shape == b[k].shape and np.array_equal(a[k], b[k]) for k in a)


def test_the_same_seed_gives_the_same_model_and_another_seed_another(library, scene):
    first, again, other = (build_cell(scene, library) for _ in range(3))
    poses = first.object_poses()
    apply_appearance(first, np.random.default_rng(5))
    apply_appearance(again, np.random.default_rng(5))
    apply_appearance(other, np.random.default_rng(6))
    assert _equal(_fields(first.model), _fields(again.model))
    assert not np.array_equal(first.model.cam_pos, other.model.cam_pos)
    assert not np.array_equal(first.model.light_diffuse, other.model.light_diffuse)
    np.testing.assert_array_equal(first.object_poses(), poses)  # the recompiled cell keeps its state
    np.testing.assert_array_equal(first.model.key_qpos, build_cell(scene, library).model.key_qpos)
    with pytest.raises(InputError, match="already applied"):
        apply_appearance(first, np.random.default_rng(5))


def test_the_default_build_is_unchanged_and_only_data_writers_ask_for_appearance(library, scene):
    before = _fields(build_cell(scene, library).model)
    apply_appearance(build_cell(scene, library), np.random.default_rng(1))
    assert _equal(_fields(build_cell(scene, library).model), before)
    root = Path(ssargsim.__file__).parent
    users = []
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text())
        if any(isinstance(node, ast.ImportFrom) and node.module == "ssargsim.sim.appearance" for node in ast.walk(tree)):
            users.append(path.relative_to(root).as_posix())
    assert "datasets/segmentation_dataset.py" in users  # data writers only: the benchmark never varies the look
    assert all(user.startswith(("datasets/", "training/")) for user in users), users


def test_the_capture_reports_the_jittered_camera_pose(library, scene):
    default = build_cell(scene, library)
    T_default = camera_pose(default.model, default.data, default.camera_id)
    cell = build_cell(scene, library)
    config = AppearanceConfig()
    apply_appearance(cell, np.random.default_rng(3), config)
    rig = CameraRig(cell.model, cell.camera_id, cell.config.camera, cell.geom_object_id)
    try:
        capture = rig.capture(cell.data, np.random.default_rng(0))
    finally:
        rig.close()
    T = capture.T_base_camera
    shift = np.abs(T[:3, 3] - T_default[:3, 3])
    tilt = np.rad2deg(rotation_angle(T[:3, :3], T_default[:3, :3]))
    assert 0 < shift.max() <= config.camera_shift_m and 0 < tilt <= config.camera_tilt_deg + 1e-9
    np.testing.assert_array_equal(capture.K, rig.K)  # intrinsics are not jittered
    assert set(np.unique(capture.segmentation)) == {0, 1, 2}
    # The table top (z = 0) seen through the jittered camera lies at z = 0 with the reported pose
    # and off it with the default one.
    v, u = np.nonzero((capture.segmentation == 0) & (capture.depth_true > 0))
    points = backproject(np.stack([u, v], axis=1)[::50], capture.depth_true[v, u][::50], capture.K)
    assert np.percentile(np.abs(transform_points(T, points)[:, 2]), 99) < 0.001
    assert np.percentile(np.abs(transform_points(T_default, points)[:, 2]), 99) > 0.003


def test_textures_are_seeded_and_plain_at_zero_contrast_and_bad_ranges_are_refused():
    a, b = (texture_image(np.random.default_rng(2), 32, 0.6) for _ in range(2))
    assert a.shape == (32, 32, 3) and a.dtype == np.uint8 and np.array_equal(a, b) and a.std() > 0
    assert np.all(texture_image(np.random.default_rng(2), 32, 0.0) == 255)
    with pytest.raises(ConfigError, match="table_value"):
        AppearanceConfig(table_value=(0.9, 0.1))
    with pytest.raises(ConfigError, match="camera_shift_m"):
        AppearanceConfig(camera_shift_m=-0.001)
