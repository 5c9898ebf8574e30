"""SS-Net against its Mask R-CNN rival in one run (the paper's Fig. 6, Sec. V-A and V-B): parameters,
CPU latency at the deployed resolution, and mean IoU, recall@0.5, AP and AP50 on each test set.

    python benchmarks/segmentation.py --data DIR [--data DIR ...] [--ssnet ssnet] [--maskrcnn maskrcnn]
        [--also ssnet_rgbd ...] [--threads 2] [--runs 20] [--warmup 3] [--max-images N] [--overlays 4] [--precision float32|bfloat16] --out DIR

Weights: shipped names (ssnet, maskrcnn, ssnet_rgbd) or files of `ssargsim train ssnet` / `ssargsim
train export`; `--also` adds further networks to the same run (keyed by the file's stem).
Latency: the first frame of the first data set, "frame" = the deployed path (the weights' window
of the 1280x720 frame -> network input -> instances pasted back in frame px at the weights' score
threshold, `SegmentationNetwork.segment`), "network" = the model alone on its input; median, 10th
and 90th percentile (ms) of `turns_ms` (benchmarks/timing.py), the models taking
turns, batch 1, --threads threads, every network at --precision (bfloat16: CPU autocast,
`ssargsim.perception.precision`). Run it on an idle machine. Metrics: `evaluate_segmentation`
on every part but train of each data set (per-image results and overlays under
--out/<model>/<set>/). Writes --out/segmentation.md and segmentation.json. Paper (GraspNet-1Billion,
validation accuracy = mean IoU): SS-Net 0.743, Mask R-CNN 0.718.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

from ssargsim.datasets.coco import CocoSegmentation
from ssargsim.perception.precision import PRECISIONS
from ssargsim.perception.segmentation import network_image
from ssargsim.perception.segmentation.weights import (
    DISPLAY_NAMES, load_segmentation_network, resolve_segmentation_weights,
)
from ssargsim.provenance import provenance
from ssargsim.training.segmentation_evaluation import SegEvalConfig, evaluate_segmentation, evaluation_parts

sys.path.insert(0, str(Path(__file__).parent))
from timing import turns_ms  # noqa: E402

PAPER_MEAN_IOU = {"ssnet": 0.743, "maskrcnn": 0.718}
"""The paper's validation accuracy (mean IoU) on GraspNet-1Billion (Fig. 6)."""
METRICS = ("mean_iou", "recall_50", "ap", "ap50", "n_images", "n_instances")


def _number(value: float | None, digits: int = 3) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}"


def _percent(value: float | None) -> str:
    return "n/a" if value is None else f"{100 * value:.1f} %"


def _display(model: dict) -> str:
    """The table's name of a measured network: its kind, its input when it takes depth, and its
    weights file's stem (two networks of a kind stay apart)."""
    return (DISPLAY_NAMES[model["kind"]] + (" (RGB-D)" if model["input"] == "rgbd" else "")
            + f" `{Path(model['weights']).stem}`")


def markdown(results: dict, threads: int, precision: str = "float32") -> str:
    """The two tables: the models (parameters, latency, paper) and the metrics per test set and arrangement."""
    lines = [f"# SS-Net vs Mask R-CNN ({threads} CPU threads, {precision})", "",
             "| model | weights | step | input | parameters | frame ms, median (p10-p90) | network ms | "
             "paper mean IoU |", "|---|---|---|---|---|---|---|---|"]
    for model in results.values():
        frame, network = model["latency_ms"]["frame"], model["latency_ms"]["network"]
        lines.append(f"| {_display(model)} | {Path(model['weights']).name} | {model['step']} | {model['input']} | "
                     f"{model['parameters']:,} | {frame['median']:.0f} ({frame['p10']:.0f}-{frame['p90']:.0f}) | "
                     f"{network['median']:.0f} | {PAPER_MEAN_IOU[model['kind']]} |")
    lines += ["", "| test set | arrangement | model | mean IoU | recall@0.5 | AP | AP50 | images | objects |",
              "|---|---|---|---|---|---|---|---|---|"]
    sets = next(iter(results.values()))["sets"]
    for name in sets:
        groups = ["all", *sets[name]["arrangement"]]
        for group in groups:
            for model in results.values():
                found = model["sets"][name]
                row = found if group == "all" else found["arrangement"].get(group, {})
                lines.append(f"| {name} | {group} | {_display(model)} | {_number(row.get('mean_iou'))} | "
                             f"{_percent(row.get('recall_50'))} | "
                             f"{_number(row.get('ap'))} | {_number(row.get('ap50'))} | {row.get('n_images')} | "
                             f"{row.get('n_instances')} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", action="append", required=True, help="a test set (COCO folder); repeatable")
    parser.add_argument("--ssnet", default="ssnet", help="SS-Net weights (default: shipped)")
    parser.add_argument("--maskrcnn", default="maskrcnn", help="Mask R-CNN weights (default: shipped)")
    parser.add_argument("--also", action="append", default=[], help="a further network to measure (repeatable)")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--max-images", type=int, default=None, help="at most this many frames a part")
    parser.add_argument("--overlays", type=int, default=4)
    parser.add_argument("--precision", choices=PRECISIONS, default="float32",
                        help="inference precision of every network (bfloat16: CPU autocast)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    data = [Path(d) for d in args.data]
    for folder in data:
        evaluation_parts(folder)  # a bad --data fails before the models are loaded
    torch.set_num_threads(args.threads)
    networks = {kind: load_segmentation_network(resolve_segmentation_weights(weights), args.precision)
                for kind, weights in (("ssnet", args.ssnet), ("maskrcnn", args.maskrcnn))}
    for kind, network in networks.items():
        if network.kind != kind:
            parser.error(f"--{kind} holds a {network.kind} network")
    for weights in args.also:
        path = resolve_segmentation_weights(weights)
        if path.stem in networks:
            parser.error(f"--also {weights}: {path.stem} is measured already")
        networks[path.stem] = load_segmentation_network(path, args.precision)
    sample = CocoSegmentation(data[0], evaluation_parts(data[0])[0])[0]
    runs = {}
    for key, network in networks.items():
        height, width = sample.depth.shape
        image = network_image(sample.rgb, sample.depth if network.input == "rgbd" else None,
                              network.window(width, height), network.config.detector)
        runs[key, "frame"] = lambda network=network: len(network.segment(sample.rgb, sample.depth))
        runs[key, "network"] = lambda network=network, image=image: len(network.detect(image)["scores"])
    times = turns_ms(runs, args.runs, args.warmup)
    names = [folder.name if [d.name for d in data].count(folder.name) == 1 else str(folder) for folder in data]
    results = {}
    for key, network in networks.items():
        latency = {stage: dict(zip(("p10", "median", "p90"), map(float, np.percentile(times[key, stage], (10, 50, 90)))))
                   for stage in ("frame", "network")}
        results[key] = {"weights": str(network.path), "kind": network.kind, "step": network.step, "input": network.input,
                         "parameters": network.parameters, "window_fraction": network.window_fraction,
                         "latency_ms": latency, "sets": {}}
        for name, folder in zip(names, data):
            metrics = evaluate_segmentation(network, folder, args.out / key / Path(name).name, SegEvalConfig(
                overlays=args.overlays, max_images=args.max_images, threads=args.threads))
            results[key]["sets"][name] = {key: metrics[key] for key in METRICS} | {
                "arrangement": metrics["arrangement"], "split": metrics["split"], "path": str(folder)}
    table = markdown(results, args.threads, args.precision)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "segmentation.md").write_text(table)
    (args.out / "segmentation.json").write_text(json.dumps(
        {"results": results, "paper_mean_iou": PAPER_MEAN_IOU, "threads": args.threads, "precision": args.precision,
         "runs": args.runs,
         "latency_frame": sample.image["file_name"], "provenance": provenance()}, indent=1))
    print(table)
    print(f"{args.out}/segmentation.md, segmentation.json")


if __name__ == "__main__":
    main()
