"""benchmarks/table1_paired.py: the image-by-image comparison of two grasp networks (McNemar)."""

import json

import pytest

import benchmark_scripts


def _module():
    return benchmark_scripts.load("table1_paired")


def _records(pattern: str) -> list[dict]:
    return [{"name": f"{i:07d}_mug", "correct": c == "1"} for i, c in enumerate(pattern)]


def test_discordant_images_and_the_exact_p_value():
    module = _module()
    # A right on images 0-5, B right on 0-1 and 6: A only on 4 (2-5), B only on 1 (6).
    result = module.paired(_records("1111110"), _records("1100001"))
    assert (result["images"], result["only_a"], result["only_b"]) == (7, 4, 1)
    assert result["accuracy_a"] == pytest.approx(6 / 7) and result["accuracy_b"] == pytest.approx(3 / 7)
    assert result["difference_points"] == pytest.approx(300 / 7)
    # Two-sided binomial at 1/2 on 5 discordant images with 4 and 1: 2 * (1 + 5) / 32.
    assert result["p_value"] == pytest.approx(12 / 32)


def test_identical_results_have_no_discordant_images():
    result = _module().paired(_records("101"), _records("101"))
    assert (result["only_a"], result["only_b"], result["p_value"]) == (0, 0, 1.0)


def test_evaluations_of_different_images_are_refused():
    with pytest.raises(ValueError, match="different images"):
        _module().paired(_records("11"), _records("111"))


def test_the_script_writes_its_table(tmp_path, monkeypatch):
    module = _module()
    for row, pattern in (("argnet", "110"), ("grconvnet", "011")):
        (tmp_path / row).mkdir()
        (tmp_path / row / "per_image.jsonl").write_text("\n".join(json.dumps(r) for r in _records(pattern)))
    monkeypatch.setattr("sys.argv", ["x", "--eval", f"argnet={tmp_path / 'argnet'}",
                                     "--eval", f"grconvnet={tmp_path / 'grconvnet'}", "--out", str(tmp_path / "out")])
    module.main()
    written = json.loads((tmp_path / "out" / "paired.json").read_text())
    assert [(r["a"], r["b"], r["only_a"], r["only_b"]) for r in written["rows"]] == [("argnet", "grconvnet", 1, 1)]
    assert "| argnet | grconvnet | 3 |" in (tmp_path / "out" / "paired.md").read_text()
