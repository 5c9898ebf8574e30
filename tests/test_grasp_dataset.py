"""The simulated grasp data set on disk: Jacquard files, object-disjoint parts, resume."""

import json

import numpy as np
import pytest
import trimesh

from ssargsim.datasets.grasp_dataset import object_parts, write_grasp_dataset
from ssargsim.datasets.grasp_scenes import GraspSceneConfig
from ssargsim.datasets.jacquard import list_jacquard_samples, load_jacquard_sample
from ssargsim.datasets.pool import load_objects
from ssargsim.datasets.procedural import KINDS, TOOL_KINDS, procedural_mesh, tool_mesh, tool_parts, write_procedural_objects
from ssargsim.errors import ConfigError, SsargsimError
from ssargsim.seeding import Stream, rng
from ssargsim.sim.objects import ObjectLibrary


def test_a_small_data_set_is_written_readable_and_resumes(tmp_path):
    card = write_grasp_dataset(tmp_path, "similar", 3, seed=3, progress=False)
    assert set(card["parts"]) == {"train", "val"} and not set(card["parts"]["train"]) & set(card["parts"]["val"])
    prefixes = list_jacquard_samples(tmp_path)
    assert len(prefixes) == sum(card["samples"].values()) >= 3
    sample = load_jacquard_sample(prefixes[0], depth="stereo")
    assert sample.depth.shape == (240, 240) and sample.mask is not None
    part = prefixes[0].parent.name
    assert sample.name.split("_", 1)[1] in card["parts"][part]  # every target belongs to its part's objects
    before = sorted(p.name for p in tmp_path.rglob("*"))
    again = write_grasp_dataset(tmp_path, "similar", 3, seed=3, progress=False)  # already done: nothing redone
    assert sorted(p.name for p in tmp_path.rglob("*")) == before and again["samples"] == card["samples"]
    with pytest.raises(SsargsimError, match="other arguments"):
        write_grasp_dataset(tmp_path, "similar", 3, seed=4, progress=False)
    assert json.loads((tmp_path / "dataset.json").read_text())["commit"]
    assert json.loads((tmp_path / "dataset.json").read_text())["versions"]["mujoco"]  # physics changes settled poses
    # a card from before the view option resumes as the view it was made with, the workspace view
    old = json.loads((tmp_path / "dataset.json").read_text())
    del old["config"]["view"], old["config"]["object_view_m"]
    (tmp_path / "dataset.json").write_text(json.dumps(old))
    assert write_grasp_dataset(tmp_path, "similar", 3, seed=3, progress=False)["samples"] == card["samples"]
    with pytest.raises(SsargsimError, match="other arguments"):
        write_grasp_dataset(tmp_path, "similar", 3, seed=3, config=GraspSceneConfig(view="object"), progress=False)


def test_the_pool_never_holds_an_unknown_or_adversarial_object(tmp_path):
    names = write_procedural_objects(tmp_path / "proc", 10, seed=0)
    library = ObjectLibrary.load(extra_roots=[tmp_path / "proc"], admit_excluded=True)
    parts = object_parts(library, "pool", 0, 0.15, names)
    pool = set(parts["train"]) | set(parts["val"])
    assert not pool & set(library.names("unknown")) and not pool & set(library.names("adversarial"))
    assert set(library.names("similar")) <= pool and set(names) <= pool
    assert "sugar_box" in pool  # out by the rule, so in neither split: a training object
    assert object_parts(library, "unknown", 0, 0.15, [])["test"] == library.names("unknown")
    with pytest.raises(ConfigError):
        object_parts(library, "adversarial", 0, 0.15, [])


def test_procedural_shapes_are_seeded_and_centred():
    for kind in KINDS:
        a = procedural_mesh(kind, rng(Stream.GRASP_DATA, 0, 5))
        b = procedural_mesh(kind, rng(Stream.GRASP_DATA, 0, 5))
        assert isinstance(a, trimesh.Trimesh) and np.allclose(a.vertices, b.vertices)
        assert np.allclose(a.bounds.mean(axis=0), 0.0, atol=1e-9)


def test_tool_composites_are_seeded_centred_and_made_of_parts_meeting_face_to_face():
    for kind in TOOL_KINDS:
        a, volume = tool_mesh(kind, rng(Stream.GRASP_DATA, 0, 7))
        b, _ = tool_mesh(kind, rng(Stream.GRASP_DATA, 0, 7))
        assert np.allclose(a.vertices, b.vertices) and np.allclose(a.bounds.mean(axis=0), 0.0, atol=1e-9)
        parts = tool_parts(kind, rng(Stream.GRASP_DATA, 0, 7))
        assert len(parts) >= 2 and volume == pytest.approx(sum(p.volume for p in parts))
        boxes = [p.bounds for p in parts]
        for i, first in enumerate(boxes):  # no two parts overlap (their volumes add up to the mass)
            for second in boxes[i + 1:]:
                overlap = np.minimum(first[1], second[1]) - np.maximum(first[0], second[0])
                assert (overlap <= 1e-9).any()
    hammer = tool_parts("hammer", rng(Stream.GRASP_DATA, 0, 7))
    handle, head = (p.extents for p in hammer)
    assert handle[0] > handle[1] and head[1] > head[0]  # a head across the handle's end


def test_tools_join_the_pool_only_and_leave_the_shapes_as_they_were(tmp_path):
    plain = write_procedural_objects(tmp_path / "plain", 5, seed=0)
    with_tools = write_procedural_objects(tmp_path / "tools", 5, seed=0, tools=4)
    assert with_tools[:5] == plain and [n.split("_")[2] for n in with_tools[5:]] == list(TOOL_KINDS)
    assert (tmp_path / "plain" / plain[0] / "mesh.obj").read_bytes() == (tmp_path / "tools" / plain[0] / "mesh.obj").read_bytes()
    with pytest.raises(ConfigError, match="training pool only"):
        load_objects("unknown", 0, 40, tools=4)
    with pytest.raises(ConfigError, match="tools >= 0"):
        load_objects("pool", 0, 40, tools=-1)
