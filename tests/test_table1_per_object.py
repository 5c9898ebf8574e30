"""benchmarks/table1_per_object.py: per-object accuracy from per-image results."""

import json
import pytest

import benchmark_scripts


def _module():
    return benchmark_scripts.load("table1_per_object")


def _record(name: str, correct: bool, labels: int = 10, iou: float | None = 0.5) -> dict:
    return {"name": name, "correct": correct, "best_iou": iou, "n_ground_truth": labels}


def test_accuracy_is_split_by_the_object_in_each_sample_name():
    module = _module()
    results = {
        "argnet": [_record("0000001_hammer", False, 200, 0.0), _record("0000002_hammer", True, 100, 0.4),
                   _record("0000003_tennis_ball", True)],
        "grconvnet": [_record("0000001_hammer", True), _record("0000002_hammer", True),
                      _record("0000003_tennis_ball", False)],
    }
    rows = {r["object"]: r for r in module.per_object(results)}
    assert rows["hammer"]["images"] == 2
    assert rows["hammer"]["accuracy"] == {"argnet": 0.5, "grconvnet": 1.0}
    assert rows["hammer"]["labels_median"] == 150.0 and rows["hammer"]["best_iou_median"] == 0.2
    assert rows["tennis_ball"]["accuracy"] == {"argnet": 1.0, "grconvnet": 0.0}
    table = module.markdown(module.per_object(results), ["argnet", "grconvnet"], "test")
    assert "| all | 3 | 66.7 % | 66.7 % |" in table


def test_models_scored_on_different_images_are_refused(tmp_path):
    module = _module()
    with pytest.raises(ValueError, match="different images"):
        module.per_object({"argnet": [_record("0000001_knife", True)],
                           "baseline": [_record("0000001_knife", True), _record("0000002_knife", False)]})
    with pytest.raises(ValueError, match="<index>_<object>"):
        module.object_of("knife.png")
    with pytest.raises(FileNotFoundError, match="per-image"):
        module.read_records(tmp_path / "per_image.jsonl")


def test_the_script_writes_its_tables(tmp_path, monkeypatch):
    module = _module()
    for model in ("argnet", "baseline"):
        folder = tmp_path / "evals" / model / "sim_test"
        folder.mkdir(parents=True)
        (folder / "per_image.jsonl").write_text(json.dumps(_record("0000007_spatula", model == "argnet")) + "\n")
    monkeypatch.setattr("sys.argv", ["x", "--evals", str(tmp_path / "evals"), "--models", "argnet", "baseline",
                                     "--out", str(tmp_path / "out")])
    module.main()
    written = json.loads((tmp_path / "out" / "per_object.json").read_text())
    assert written["rows"][0]["accuracy"] == {"argnet": 1.0, "baseline": 0.0}
    assert (tmp_path / "out" / "per_object.md").read_text().count("spatula") == 1
