"""The simulated grasp data set on disk: Jacquard files, object-disjoint parts, resume."""

import json

import numpy as np
import pytest
import trimesh

from ssargsim.datasets.grasp_dataset import object_parts, write_grasp_dataset
from ssargsim.datasets.grasp_scenes import GraspSceneConfig
from ssargsim.datasets.jacquard import list_jacquard_samples, load_jacquard_sample
from ssargsim.datasets.procedural import KINDS, procedural_mesh, write_procedural_objects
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
