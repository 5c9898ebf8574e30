"""Model cards for the shipped grasp networks: `assets/weights/<name>.md` beside each `<name>.pt`.

Each card is written from what the weights file carries (`ssargsim train export`: the training
commands, configuration, validation log, wall time and the data card) and from the Table I
measurements of that same file (`benchmarks/table1.py --weights-dir assets/weights`): nothing in
a card is typed by hand.

    python benchmarks/model_cards.py [--weights-dir assets/weights] [--table1 benchmarks/results/table1/table1.json] [--only NAME]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ssargsim.paths import REPO_ROOT
from ssargsim.perception.grasping.weights import SHIPPED, load_grasp_network

TITLES = {"argnet": "ARG-Net", "baseline": "Baseline (ARG-Net without CBAM)", "grconvnet": "GR-ConvNet",
          "argnet_object": "ARG-Net on the per-object view",
          "argnet_tools5k": "ARG-Net on the 5,000-sample pool with tool-like shapes, weights averaged",
          "grconvnet_tools5k": "GR-ConvNet on the 5,000-sample pool with tool-like shapes, weights averaged",
          "argnet_mask_tools5k": "ARG-Net with the target's mask as a second channel, on the same 5,000 samples, "
                                 "weights averaged",
          "baseline_mask_tools5k": "Baseline (ARG-Net without CBAM) with the target's mask as a second channel, on the "
                                   "same 5,000 samples, weights averaged"}
"""Each shipped file's title, by file name."""


def _shown(path: Path) -> str:
    """`path` relative to the repository when it lies inside it (a card reads the same on every
    checkout), else as given."""
    try:
        return str(Path(path).resolve().relative_to(REPO_ROOT.resolve()))
    except ValueError:
        return str(path)


def _accuracy(result: dict | None) -> str:
    if not result:
        return "not measured"
    return f"{100 * result['accuracy']:.1f} % of {result['n_images']} images ({result['data']['path']})"


def _commit(record: dict | None) -> str:
    if not isinstance(record, dict) or not record.get("commit"):
        return "unknown"
    return record["commit"][:12] + (" (uncommitted changes)" if record.get("dirty") else "")


def _test_recipe(result: dict | None) -> str:
    """The simulated test set's recipe from its data card (beside or above the scored folder)."""
    folder = Path(result["data"]["path"])
    for candidate in (folder / "dataset.json", folder.parent / "dataset.json"):
        if candidate.is_file():
            card = json.loads(candidate.read_text())
            return (f"`ssargsim data grasps --objects {card['objects']} --n {card['n']} --seed {card['seed']} --out DIR` "
                    f"({card.get('samples')} samples, objects {', '.join(card['parts'].get('test', []))})")
    return f"{folder} (no data card found)"


def _pool_flags(data_card: dict) -> str:
    """The data command's flags beyond --objects and --n: ` --tools N` for a pool with tool-like
    composites, ` --view object` for a data set of the per-object view (nothing for the defaults)."""
    tools = int(data_card.get("tools") or 0)
    view = (data_card.get("config") or {}).get("view", "workspace")
    return (f" --tools {tools}" if tools else "") + ("" if view == "workspace" else f" --view {view}")


def _view(network) -> str:
    """The input view in words (`ssargsim.planning.ssargnet.view`)."""
    if network.view == "object":
        return (f"the per-object view (a square of {network.object_view_m:.2f} m around the target's mask, "
                "`object_view`)")
    return "the paper's view (the square of the frame around the workspace, `workspace_view`)"


def card(path: Path, row: dict | None, table1: Path) -> str:
    """The Markdown card of one weights file."""
    network = load_grasp_network(path)
    meta, training = network.metadata, network.training
    data = (meta.get("data") or {})
    data_card = data.get("card") or {}
    samples = data_card.get("samples", {})
    parts = data_card.get("parts", {})
    lines = [
        f"# {TITLES.get(path.stem, TITLES[network.name])} — `{path.name}`", "",
        f"Written by `benchmarks/model_cards.py` from the file's metadata and `{_shown(table1)}`.", "",
        "## Network", "",
        f"- {network.parameters:,} parameters; file {path.stat().st_size / 1e6:.2f} MB (float32 weights and "
        "batch-norm statistics, no optimiser state).",
        f"- Configuration: `{network.config}`.",
        f"- Input: a single-target depth map (Algorithm 1) in {_view(network)}, resized to {network.size} x "
        f"{network.size}, min-max normalised to [-1, 1] (`ssargsim.perception.grasping.inputs`); trained on the "
        f"`{network.depth}` depth" + ("; beside it, the target's mask as a second channel (-1 on the mask, +1 off "
                                      "it; not the paper's input)." if network.takes_mask else "."),
        "- Output: quality, cos 2θ, sin 2θ and width maps; decoded by `ssargsim.perception.grasping.decoding`.",
        "", "## Data", "",
        f"- Folder: `{data.get('path')}`; objects `{data_card.get('objects')}`, seed {data_card.get('seed')}, "
        f"{data_card.get('scenes')} scenes; samples {samples}.",
        f"- Train objects ({len(parts.get('train', []))}): {', '.join(parts.get('train', []))}.",
        f"- Validation objects ({len(parts.get('val', []))}): {', '.join(parts.get('val', []))}.",
        f"- Recipe: `ssargsim data grasps --objects {data_card.get('objects')}{_pool_flags(data_card)} --n "
        f"{data_card.get('n')} --seed {data_card.get('seed')} --out DIR` at commit {_commit(data_card.get('commit'))}; scene config "
        f"`{json.dumps(data_card.get('config'))}`.",
        "", "## Training", "",
        f"- {network.step} steps in {meta.get('elapsed_s', float('nan')) / 60:.1f} min of wall time on this "
        "machine's CPU.",
        f"- Configuration: `{json.dumps(training)}`.",
        "- Command lines (one per resumed piece):", "",
        *[f"      {command}" for command in meta.get("commands", [])], "",
        "| step | loss | validation accuracy | minutes | BN recalibrated |", "|---:|---:|---:|---:|---|",
        *[f"| {e['step']} | {'' if e.get('loss') is None else format(e['loss'], '.4f')} | "
          f"{100 * e['val_accuracy']:.1f} % | {e.get('elapsed_s', float('nan')) / 60:.1f} | "
          f"{'yes' if e.get('bn_recalibrated') else 'no'} |" for e in meta.get("log", [])],
        "",
        "Validation: top-1 Jacquard accuracy on the validation objects (never trained on). Entries without "
        "batch-norm recalibration used the running averages of training, which lag behind the weights at high "
        "learning rates (`ssargsim.training.argnet`); the shipped weights are recalibrated.",
        "", "## Measured (Table I)", "",
    ]
    if row is None:
        lines.append(f"Not in {table1}; run `benchmarks/table1.py --weights-dir {path.parent}`.")
    else:
        lines += [f"- Test data: {_test_recipe(row.get('sim_test'))}."] if row.get("sim_test") else []
        lines += [
            f"- CPU latency, batch 1, 240 x 240: {row['ms']['plain']:.1f} ms as trained, {row['ms']['folded']:.1f} ms "
            "with batch norms folded (median; threads and runs in table1.md).",
            f"- Top-1 Jacquard accuracy (IoU > 0.25, angle < 30°): simulated test set {_accuracy(row.get('sim_test'))}; "
            f"Jacquard samples {_accuracy(row.get('jacquard'))}, with Algorithm 1 applied through their masks "
            f"{_accuracy(row.get('jacquard_separated'))}; Cornell samples {_accuracy(row.get('cornell'))}.",
        ]
    lines += ["", f"Exported from `{meta.get('run')}` at commit {_commit(meta.get('exported_at_commit'))}.", ""]
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--weights-dir", type=Path, default=REPO_ROOT / "assets" / "weights")
    parser.add_argument("--table1", type=Path, default=REPO_ROOT / "benchmarks" / "results" / "table1" / "table1.json")
    parser.add_argument("--only", action="append", default=[], metavar="NAME",
                        help="write only these shipped names' cards (repeatable; default: every shipped file's)")
    args = parser.parse_args()
    unknown = sorted(set(args.only) - set(SHIPPED))
    if unknown:
        print(f"model_cards: error: --only {unknown}: not shipped names ({', '.join(SHIPPED)})", file=sys.stderr)
        return 1
    rows = {}
    if args.table1.is_file():
        rows = {Path(r["weights"]).name: r for r in json.loads(args.table1.read_text())["rows"] if r.get("checkpoint")}
    written = []
    for name in args.only or SHIPPED:
        path = args.weights_dir / f"{name}.pt"
        if path.is_file():
            path.with_suffix(".md").write_text(card(path, rows.get(path.name), args.table1))
            written.append(str(path.with_suffix(".md")))
    if not written:
        print(f"model_cards: error: no shipped weights in {args.weights_dir}", file=sys.stderr)
        return 1
    print("written " + ", ".join(written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
