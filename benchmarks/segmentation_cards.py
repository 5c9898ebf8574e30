"""Model cards for the shipped segmentation networks: `assets/weights/<name>.md` beside `ssnet.pt`
and `maskrcnn.pt`.

Each card is written from what the weights file carries (`ssargsim train export`: the training
commands, configuration, validation log, wall time and the data card) and from the measurements
of that same file by `benchmarks/segmentation.py` (its segmentation.json): nothing is typed by hand.

    python benchmarks/segmentation_cards.py [--weights-dir assets/weights]
        [--results benchmarks/results/segmentation/segmentation.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from model_cards import _commit
from ssargsim.paths import REPO_ROOT
from ssargsim.perception.segmentation.weights import DISPLAY_NAMES, SHIPPED, load_segmentation_network


def _metrics(row: dict) -> str:
    return (f"mean IoU {row['mean_iou']:.3f}, recall@0.5 {100 * row['recall_50']:.1f} %, AP {row['ap']:.3f}, "
            f"AP50 {row['ap50']:.3f} ({row['n_images']} images, {row['n_instances']} objects)")


def _data_lines(data: dict | None) -> list[str]:
    """The data section's bullets of a run's `data.json` record."""
    data = data or {}
    data_card = data.get("card") or {}
    parts = data_card.get("parts", {})
    tools = f" --tools {data_card['tools']}" if data_card.get("tools") else ""
    return [
        f"- Folder: `{data.get('path')}`; objects `{data_card.get('objects')}`, arrangement "
        f"`{data_card.get('arrangement')}`, seed {data_card.get('seed')}; images {data_card.get('images')}.",
        f"- Training objects ({len(parts.get('train', []))}): {', '.join(parts.get('train', []))}.",
        f"- Recipe: `ssargsim data segmentation --objects {data_card.get('objects')}{tools} --arrangement "
        f"{data_card.get('arrangement')} --n {data_card.get('n')} --seed {data_card.get('seed')} --out DIR` at "
        f"commit {_commit(data_card.get('commit'))}.",
    ]


def _log_lines(log: list[dict]) -> list[str]:
    """The validation table of a run's log."""
    return ["| step | loss | validation mean IoU | recall@0.5 | minutes |", "|---:|---:|---:|---:|---:|",
            *[f"| {e['step']} | {e.get('loss', float('nan')):.4f} | {e['val_mean_iou']:.3f} | "
              f"{100 * e['val_recall_50']:.1f} % | {e.get('elapsed_s', float('nan')) / 60:.1f} |"
              for e in log if e.get("val_mean_iou") is not None]]


def _init_lines(start: dict) -> list[str]:
    """The section on the weights a fine-tuned run started from (`init.json`), and theirs in turn."""
    meta = start.get("metadata") or {}
    lines = ["", "## Started from", "",
             f"The run started from `{start.get('weights')}` (`{start.get('path')}` when it was trained): "
             f"{start.get('step')} steps in {meta.get('elapsed_s', float('nan')) / 60:.1f} min, exported from "
             f"`{meta.get('run')}` at commit {_commit(meta.get('exported_at_commit'))}. Its data:", "",
             *_data_lines(meta.get("data")), "", "Its command lines:", "",
             *[f"      {command}" for command in meta.get("commands", [])], "",
             "Its validation, on its own data set's val part:", "", *_log_lines(meta.get("log", []))]
    return lines + (_init_lines(meta["init"]) if meta.get("init") else [])


def card(path: Path, measured: dict | None, results: Path) -> str:
    """The Markdown card of one segmentation weights file."""
    network = load_segmentation_network(path)
    meta, training = network.metadata, network.training
    lines = [
        f"# {DISPLAY_NAMES[network.kind]} — `{path.name}`", "",
        f"Written by `benchmarks/segmentation_cards.py` from the file's metadata and {results}.", "",
        "## Network", "",
        f"- {network.parameters:,} parameters; file {path.stat().st_size / 1e6:.1f} MB (float16 weights, float32 "
        "batch-norm statistics, no optimiser state).",
        f"- Configuration: `{network.config}`.",
        f"- Input: {network.input.upper()}, the centred window keeping {network.window_fraction:g} of the frame, "
        "resized to the detector's input (`ssargsim.perception.segmentation.inputs`); one class, object.",
        "", "## Data", "", *_data_lines(meta.get("data")),
        "", "## Training", "",
        f"- {network.step} steps in {meta.get('elapsed_s', float('nan')) / 60:.1f} min of wall time on this "
        "machine's CPU.",
        f"- Configuration: `{json.dumps(training)}`.",
        "- Command lines (one per resumed piece):", "",
        *[f"      {command}" for command in meta.get("commands", [])], "",
        *_log_lines(meta.get("log", [])), "",
        "Validation: `val_images` frames of the data set's val part (other scenes of the same pool), evenly spaced.",
        *(_init_lines(meta["init"]) if meta.get("init") else []),
        "", "## Measured (`benchmarks/segmentation.py`)", "",
    ]
    if measured is None:
        lines.append(f"Not in {results}; run `benchmarks/segmentation.py --ssnet {path.parent}/ssnet.pt ...`.")
    else:
        frame = measured["latency_ms"]["frame"]
        lines.append(f"- CPU latency of a 1280 x 720 frame, batch 1: {frame['median']:.0f} ms median "
                     f"({frame['p10']:.0f}-{frame['p90']:.0f}); the network alone "
                     f"{measured['latency_ms']['network']['median']:.0f} ms.")
        for name, row in measured["sets"].items():
            lines.append(f"- `{name}`: {_metrics(row)}.")
    lines += ["", f"Exported from `{meta.get('run')}` at commit {_commit(meta.get('exported_at_commit'))}.", ""]
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--weights-dir", type=Path, default=REPO_ROOT / "assets" / "weights")
    parser.add_argument("--results", type=Path,
                        default=REPO_ROOT / "benchmarks" / "results" / "segmentation" / "segmentation.json")
    args = parser.parse_args()
    measured = json.loads(args.results.read_text())["results"] if args.results.is_file() else {}
    written = []
    for name in SHIPPED:
        path = args.weights_dir / f"{name}.pt"
        if path.is_file():
            path.with_suffix(".md").write_text(card(path, measured.get(name), args.results))
            written.append(str(path.with_suffix(".md")))
    if not written:
        print(f"segmentation_cards: error: no shipped segmentation weights in {args.weights_dir}", file=sys.stderr)
        return 1
    print("written " + ", ".join(written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
