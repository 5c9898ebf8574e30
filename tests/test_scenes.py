"""The cell, the camera and the pile generator: geometry, statistics, determinism and errors."""

from dataclasses import replace
import json
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from ssargsim.errors import SceneGenerationError
from ssargsim.geometry import backproject, transform_points
from ssargsim.sim.camera import CameraRig
from ssargsim.sim.cell import Cell, PlacedObject
from ssargsim.sim.robot import CAMERA_NAME
from ssargsim.sim.config import CellConfig, GenerationConfig
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenario import Scenario, load_scenario
from ssargsim.sim.scenes import (
    Scene, _heap_anchor, _settled_view, _TopView, build_cell, contact_graph, generate_scene, neighbour_distances,
)
from boxes import box_asset
from kernels import other_kernels_env


@pytest.fixture(scope="module")
def library():
    return ObjectLibrary.load()


def _small(name: str, count: int) -> Scenario:
    return replace(load_scenario(name), counts=(count,))


@pytest.fixture(scope="module")
def stacked_scene(library):
    return generate_scene(_small("similar-stacked", 8), 0, library)


@pytest.fixture(scope="module")
def stacked_capture(library, stacked_scene):
    cell = build_cell(stacked_scene, library)
    rig = CameraRig(cell.model, cell.camera_id, cell.config.camera, cell.geom_object_id)
    capture = rig.capture(cell.data, np.random.default_rng(0))
    rig.close()
    return cell, capture


def test_cell_solver_options_and_home():
    cell = Cell(CellConfig())
    m = cell.model
    assert m.opt.impratio == pytest.approx(10.0)  # the attach would have dropped the gripper's
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    np.testing.assert_allclose(cell.data.qpos[cell.arm_qpos_adr], CellConfig().home_qpos)
    # The TCP sits between the finger pads, the gripper pointing down at home.
    tcp_z = cell.data.site_xmat[cell.tcp_site_id].reshape(3, 3)[:, 2]
    np.testing.assert_allclose(tcp_z, [0, 0, -1], atol=1e-3)


def test_intrinsics_match_the_render():
    """A point projected with K lands where MuJoCo renders it (segmentation centroid)."""
    config = CellConfig()
    cell = Cell(config)
    spec = cell.spec
    spec.worldbody.add_geom(name="probe", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01], pos=[0.62, 0.17, 0.05])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    probe = model.geom("probe").id
    lookup = np.zeros(model.ngeom, dtype=np.int32)
    lookup[probe] = 1
    rig = CameraRig(model, model.camera(CAMERA_NAME).id, config.camera, lookup)
    seg = rig.render_segmentation(data)
    _, depth = rig.render_rgbd(data)
    K = rig.K
    from ssargsim.sim.camera import camera_pose

    T = camera_pose(model, data, rig.camera_id)
    rig.close()
    p_cam = np.linalg.inv(T) @ np.array([0.62, 0.17, 0.05, 1.0])
    u, v = K[0, 0] * p_cam[0] / p_cam[2] + K[0, 2], K[1, 1] * p_cam[1] / p_cam[2] + K[1, 2]
    rows, cols = np.nonzero(seg == 1)
    assert abs(cols.mean() + 0.5 - u) < 1.0 and abs(rows.mean() + 0.5 - v) < 1.0
    # The nearest rendered point of the sphere is its top, 1 cm above its centre.
    assert depth[rows, cols].min() == pytest.approx(p_cam[2] - 0.01, abs=2e-3)
    assert T[2, 3] == pytest.approx(config.camera.position[2])
    assert T[2, 3] > 0.5  # more than 0.5 m above the table (paper Sec. VI)


def test_depth_is_metres_and_table_is_at_z0(stacked_capture):
    cell, capture = stacked_capture
    assert capture.depth.dtype == np.float32 and capture.depth.shape == (720, 1280)
    table = (capture.segmentation == 0) & (capture.depth_true > 0)
    rows, cols = np.nonzero(table)
    pick = np.random.default_rng(0).choice(len(rows), 500, replace=False)
    uv = np.stack([cols[pick], rows[pick]], axis=1)
    pts = transform_points(capture.T_base_camera, backproject(uv, capture.depth_true[rows[pick], cols[pick]], capture.K))
    on_table = np.abs(pts[:, 2]) < 2e-3
    assert on_table.mean() > 0.9  # the rest is robot or bin, none of it is in view at home
    assert 0.7 < float(np.median(capture.depth_true[table])) < 0.85


def test_backprojected_object_pixels_land_on_their_object(stacked_capture):
    cell, capture = stacked_capture
    poses = cell.object_poses()
    for k, placed in enumerate(cell.objects, start=1):
        rows, cols = np.nonzero(capture.segmentation == k)
        if len(rows) == 0:
            continue  # fully hidden under another object
        uv = np.stack([cols, rows], axis=1)
        pts = transform_points(capture.T_base_camera, backproject(uv, capture.depth_true[rows, cols], capture.K))
        R = cell.data.xmat[cell.object_body_ids[k - 1]].reshape(3, 3)
        local = (pts - poses[k - 1][:3]) @ R  # into the object frame
        half = np.asarray(placed.asset.extents) / 2 + 0.003
        inside = np.all(np.abs(local) <= half, axis=1)
        assert inside.mean() > 0.97, placed.asset.name


def test_segmentation_ids_are_object_bodies(stacked_capture):
    cell, capture = stacked_capture
    ids = set(np.unique(capture.segmentation)) - {0}
    assert ids <= set(range(1, len(cell.objects) + 1))
    assert len(ids) >= len(cell.objects) - 2  # at most a couple fully hidden in a stacked pile
    body = cell.model.body(f"object_{max(ids)}").id
    assert cell.object_body_ids[max(ids) - 1] == body


def test_timed_capture_is_the_capture_and_times_the_sensor_part(library, stacked_scene):
    cell = build_cell(stacked_scene, library)
    rig = CameraRig(cell.model, cell.camera_id, cell.config.camera, cell.geom_object_id)
    plain = rig.capture(cell.data, np.random.default_rng(0))
    timed, sensor_s = rig.capture_timed(cell.data, np.random.default_rng(0))
    rig.close()
    for name in ("rgb", "depth", "depth_true", "segmentation", "K", "T_base_camera"):
        np.testing.assert_array_equal(getattr(timed, name), getattr(plain, name))
    assert 0.0 < sensor_s < 60.0


def test_robust_depth_is_close_to_truth(stacked_capture):
    _, capture = stacked_capture
    both = (capture.depth > 0) & (capture.depth_true > 0)
    error = np.abs(capture.depth[both] - capture.depth_true[both])
    assert np.median(error) < 2e-3


def test_same_seed_same_scene_bit_for_bit(library, stacked_scene):
    again = generate_scene(_small("similar-stacked", 8), 0, library)
    assert again.to_dict() == stacked_scene.to_dict()
    other = generate_scene(_small("similar-stacked", 8), 0, library, seed=99)
    assert other.to_dict()["objects"] != stacked_scene.to_dict()["objects"]
    assert again.digest == stacked_scene.digest != other.digest and len(stacked_scene.digest) == 16
    first = stacked_scene.objects[0]
    nudged = replace(stacked_scene, objects=(replace(first, pose=(first.pose[0] + 1e-6, *first.pose[1:])),
                                             *stacked_scene.objects[1:]))
    assert nudged.digest != stacked_scene.digest  # a micrometre moves the digest


def test_scene_json_replays_exactly(library, stacked_scene, tmp_path):
    stacked_scene.save(tmp_path / "scene.json")
    loaded = Scene.load(tmp_path / "scene.json")
    assert loaded == stacked_scene
    cell = build_cell(loaded, library)
    np.testing.assert_array_equal(cell.object_poses(), np.array([o.pose for o in stacked_scene.objects]))


@pytest.mark.parametrize("round_index", [0, 1, 2])
def test_adjacent_statistics(library, round_index):
    scenario = load_scenario("similar-adjacent")
    scene = generate_scene(scenario, round_index, library)
    cell = build_cell(scene, library)
    assert len(scene.objects) == scenario.count(round_index)
    assert all(o.on_table and not o.resting_on for o in scene.objects)
    assert neighbour_distances(cell, 0.05).max() <= 0.01  # each object within 1 cm of a neighbour
    assert scene.stats["max_overlap"] <= 0.05  # no two overlapping in the top view
    for o in scene.objects:
        assert cell.in_workspace(np.array(o.pose[:3]), margin=0.0)


@pytest.mark.parametrize("round_index", [0, 1, 2])
def test_stacked_statistics(library, round_index):
    scenario = load_scenario("unknown-stacked")
    scene = generate_scene(scenario, round_index, library)
    on_others = sum(1 for o in scene.objects if o.resting_on)
    assert on_others >= 0.3 * len(scene.objects)
    cell = build_cell(scene, library)
    _, below, _ = contact_graph(cell)
    assert sum(1 for k in below if below[k]) == on_others


def test_counts_beyond_the_split(library):
    too_many = replace(load_scenario("adversarial-adjacent"), counts=(len(library.names("adversarial")) + 1,))
    with pytest.raises(SceneGenerationError, match="only"):
        generate_scene(too_many, 0, library)


def test_counts_the_workspace_cannot_hold(library):
    tiny = CellConfig(workspace_half_extents=(0.06, 0.06))
    with pytest.raises(SceneGenerationError, match="workspace cannot hold"):
        generate_scene(_small("unknown-adjacent", 12), 0, library, cell_config=tiny)


def test_missing_menagerie_names_the_variable(monkeypatch, tmp_path):
    from ssargsim.errors import MissingDataError

    monkeypatch.setenv("MENAGERIE_ROOT", str(tmp_path))
    with pytest.raises(MissingDataError, match="MENAGERIE_ROOT"):
        Cell(CellConfig())


def test_unknown_object_in_a_scenario(library, tmp_path):
    from ssargsim.errors import UnknownObjectError
    from ssargsim.sim.scenario import load_scenario_file

    f = tmp_path / "bad.toml"
    f.write_text('[groups.g]\nobjects = ["apple", "appel"]\narrangement = "adjacent"\ncounts = [2]\nrounds = 1\n')
    with pytest.raises(UnknownObjectError, match="appel"):
        generate_scene(load_scenario_file(f)["g"], 0, library)


def test_scene_command_writes_every_file(tmp_path):
    import json

    from ssargsim.cli import main

    f = tmp_path / "two.toml"
    f.write_text('[groups.two]\nobjects = ["apple", "lemon"]\narrangement = "adjacent"\ncounts = [2]\nrounds = 1\n')
    out = tmp_path / "scene"
    assert main(["scene", "--scenario", f"{f}:two", "--round", "0", "--seed", "3", "--out", str(out)]) == 0
    for name in ("scene.json", "rgb.png", "depth.npy", "depth.png", "segmentation.npy", "segmentation.png",
                 "camera.json", "overview.png", "sheet.png"):
        assert (out / name).is_file(), name
    depth = np.load(out / "depth.npy")
    seg = np.load(out / "segmentation.npy")
    assert depth.shape == (720, 1280) and depth.dtype == np.float32
    assert seg.dtype == np.int32 and set(np.unique(seg)) == {0, 1, 2}
    camera = json.loads((out / "camera.json").read_text())
    assert np.array(camera["K"]).shape == (3, 3) and np.array(camera["T_base_camera"]).shape == (4, 4)
    scene = json.loads((out / "scene.json").read_text())
    assert [o["id"] for o in scene["objects"]] == [1, 2] and len(scene["objects"][0]["pose"]) == 7
    # Replaying the written scene reproduces it.
    again = tmp_path / "replay"
    assert main(["scene", "--replay", str(out / "scene.json"), "--out", str(again)]) == 0
    np.testing.assert_array_equal(np.load(again / "segmentation.npy"), seg)


def test_scene_command_reports_bad_input(capsys):
    from ssargsim.cli import main

    assert main(["scene", "--scenario", "no-such-group", "--out", "/tmp/unused"]) == 1
    assert "unknown scenario 'no-such-group'" in capsys.readouterr().err


def test_material_friction_in_the_compiled_model(library):
    from ssargsim.sim.cell import PlacedObject

    foam, can = library.get("foam_brick"), library.get("tomato_soup_can")
    assert (foam.material, can.material) == ("foam", "metal") and foam.friction > can.friction
    cell = Cell(CellConfig(object_friction_scale=0.5), [PlacedObject(foam, (0.5, 0.0, 0.1), (1, 0, 0, 0)),
                                                       PlacedObject(can, (0.5, 0.2, 0.1), (1, 0, 0, 0))])
    for k, asset in enumerate((foam, can), start=1):
        hulls = np.flatnonzero((cell.geom_object_id == k) & (cell.model.geom_contype > 0))
        assert len(hulls) == len(asset.hull_meshes)
        np.testing.assert_array_equal(cell.model.geom_friction[hulls, 0], asset.friction * 0.5)
    # The pads and the table are scaled too, so every contact an object makes is scaled by 0.5.
    from ssargsim.sim.robot import GRIPPER_PREFIX, TABLE_GEOM

    config = CellConfig()
    assert cell.model.geom(TABLE_GEOM).friction[0] == config.table_friction * 0.5
    assert cell.model.geom(GRIPPER_PREFIX + "right_pad1").friction[0] == config.pad_friction * 0.5


def test_friction_scale_replays_exactly(library, tmp_path):
    scenario = replace(_small("unknown-adjacent", 4), friction_scale=0.5)
    scene = generate_scene(scenario, 0, library)
    assert scene.friction_scale == 0.5 and scene.to_dict()["friction_scale"] == 0.5
    assert scene.graspable_poses is False and scene.to_dict()["graspable_poses"] is False
    scene.save(tmp_path / "scene.json")
    loaded = Scene.load(tmp_path / "scene.json")
    assert loaded == scene
    cell = build_cell(loaded, library, CellConfig(object_friction_scale=2.0))
    np.testing.assert_array_equal(cell.object_poses(), np.array([o.pose for o in scene.objects]))
    hulls = np.flatnonzero((cell.geom_object_id == 1) & (cell.model.geom_contype > 0))
    np.testing.assert_array_equal(cell.model.geom_friction[hulls, 0], library.get(scene.objects[0].name).friction * 1.0)


def _one_box_view(tmp_path, quat: tuple[float, float, float, float], z: float) -> tuple[Cell, "_TopView"]:
    cube = box_asset(tmp_path, "cube", (0.05, 0.05, 0.05), 0.2)
    cell = Cell(CellConfig(), [PlacedObject(cube, (0.5, 0.0, z), quat)])
    mujoco.mj_forward(cell.model, cell.data)
    return cell, _settled_view(cell, 0.002)


def _height_at(view, x: float, y: float) -> float:
    """The view's height at a grid point (cell (r, c) is centred at origin + (c, r) res)."""
    cells = (np.array([x, y]) - view.origin) / view.res
    assert np.allclose(cells, np.round(cells)), "not a grid point"
    col, row = np.round(cells).astype(int)
    return float(view.height[row, col])


def test_settled_view_of_a_turned_cube(tmp_path):
    s = np.sin(np.pi / 8)  # 45 degrees about z: the top view is a diamond of half-diagonal 0.025 sqrt 2
    _, view = _one_box_view(tmp_path, (np.cos(np.pi / 8), 0.0, 0.0, s), 0.025)
    assert _height_at(view, 0.5, 0.0) == pytest.approx(0.05, abs=1e-6)
    assert _height_at(view, 0.53, 0.0) == pytest.approx(0.05, abs=1e-6)  # 0.030 < 0.0354 along a diagonal
    assert _height_at(view, 0.524, 0.024) == 0.0  # |x| + |y| = 0.048 > 0.0354: beside it
    assert view.occupancy.sum() == pytest.approx((0.05 / 0.002) ** 2, rel=0.1)  # 5 cm x 5 cm in 2 mm cells


def test_settled_view_of_a_tilted_cube(tmp_path):
    tilt = np.pi / 6  # 30 degrees about y: over its centre the top face is (h/2) / cos(tilt) above it
    _, view = _one_box_view(tmp_path, (np.cos(tilt / 2), 0.0, np.sin(tilt / 2), 0.0), 0.1)
    assert _height_at(view, 0.5, 0.0) == pytest.approx(0.1 + 0.025 / np.cos(tilt), abs=1e-6)
    # towards -x the top face (normal (sin t, 0, cos t)) rises by tan(tilt) per metre up to its ridge
    # with the -x face, 0.025 (cos t - sin t) = 9.2 mm away; past it the -x face falls
    assert _height_at(view, 0.494, 0.0) == pytest.approx(0.1 + 0.025 / np.cos(tilt) + 0.006 * np.tan(tilt), abs=1e-6)
    assert _height_at(view, 0.488, 0.0) == pytest.approx(0.1 + (0.025 - 0.012 * np.cos(tilt)) / np.sin(tilt), abs=1e-6)


def test_heap_drops_go_on_the_high_level_spot():
    view = _TopView(CellConfig(), 0.002)
    view.height[20:60, 20:60] = 0.05  # a level plateau
    view.height[100:140, 100:140] = np.where(np.indices((40, 40)).sum(axis=0) % 2, 0.03, 0.09)  # rough, higher
    view.occupancy = (view.height > 0.005).astype(np.uint8)
    mask = np.ones((10, 10), dtype=np.uint8)
    config = GenerationConfig(heap_top_quantile=0.05)
    for seed in range(5):
        r, c = _heap_anchor(view, mask, np.random.default_rng(seed), config, support=0.8)
        assert 20 <= r and r + 10 <= 60 and 20 <= c and c + 10 <= 60
    flat = replace(config, heap_roughness=0.0)  # ranked by mean height alone, the rough patch wins
    r, c = _heap_anchor(view, mask, np.random.default_rng(0), flat, support=0.8)
    assert 100 <= r < 140 and 100 <= c < 140
    assert _heap_anchor(view, np.ones((50, 50), dtype=np.uint8), np.random.default_rng(0), config, 0.8) is None


@pytest.fixture(scope="module")
def heap_scene(library):
    return generate_scene(replace(_small("similar-stacked", 6), stacking="heap"), 0, library)


def test_a_heap_is_seeded_and_replays_exactly(library, heap_scene, tmp_path):
    again = generate_scene(replace(_small("similar-stacked", 6), stacking="heap"), 0, library)
    assert again.to_dict() == heap_scene.to_dict()
    assert heap_scene.stacking == "heap" and heap_scene.to_dict()["stacking"] == "heap"
    heap_scene.save(tmp_path / "scene.json")
    loaded = Scene.load(tmp_path / "scene.json")
    assert loaded == heap_scene
    cell = build_cell(loaded, library)
    np.testing.assert_array_equal(cell.object_poses(), np.array([o.pose for o in heap_scene.objects]))


_HEAP_IN_A_SUBPROCESS = """
import json
from dataclasses import replace
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenario import load_scenario
from ssargsim.sim.scenes import generate_scene
scenario = replace(load_scenario("similar-stacked"), counts=(6,), stacking="heap")
print(json.dumps(generate_scene(scenario, 0, ObjectLibrary.load()).to_dict()["objects"]))
"""


def test_a_heap_is_the_same_under_other_numeric_kernels(heap_scene):
    """Another host's BLAS and libm round differently in the last bit; the pile must not change.
    Emulated here by OpenBLAS's SSE kernels and glibc's non-FMA maths in a subprocess (unsnapped
    poses give another heap under them)."""
    env = other_kernels_env()
    done = subprocess.run([sys.executable, "-c", _HEAP_IN_A_SUBPROCESS], env=env, capture_output=True, text=True,
                          check=True)
    objects = json.loads(done.stdout.strip().splitlines()[-1])
    assert objects == heap_scene.to_dict()["objects"]


def test_a_heap_stacks_and_counts_what_carries(library, heap_scene):
    on_others = [o for o in heap_scene.objects if o.resting_on]
    assert len(on_others) >= 0.3 * len(heap_scene.objects)
    assert heap_scene.stats["resting_on_others"] == len(on_others)
    assert heap_scene.stats["carrying_others"] == len({name for o in on_others for name in o.resting_on})
    cell = build_cell(heap_scene, library)
    for o in heap_scene.objects:
        assert cell.in_workspace(np.array(o.pose[:3]), margin=0.0)


def test_scenes_recorded_before_stacking_load_as_layers(stacked_scene):
    recorded = stacked_scene.to_dict()
    del recorded["stacking"]
    assert Scene.from_dict(recorded).stacking == "layer"
