"""Where ARG-Net's spatial attention (CBAM, Eq. 4) falls on a target: its middle or its outer parts.

For each labelled sample of the named objects in a simulated grasp set (those Table I scores), runs the network once, keeps the
weight map sigmoid(conv([avg; max])) of each CBAM's spatial attention (1/8 of the 240 x 240 view),
resizes it to the view and splits the target mask's pixels by their distance r from the mask's
centroid, in units of the mask's RMS radius: the middle (r < 0.5) and the outer parts (r > 1).
Writes attention.md and attention.json to --out: per object and CBAM, the mean weight on each and
their correlation with r over the mask, and the same for the product of the five maps (the
weight the body's features carry in all). `attention.png`: the first sample's input and maps.

    python benchmarks/attention_maps.py --weights argnet_mask_tools5k --data data/grasps_unknown/test \
        --object large_clamp --object extra_large_clamp --object hammer --object foam_brick \
        --out benchmarks/results/table1_mask_input/seed1/attention
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import cv2
import numpy as np
import torch

from ssargsim.datasets.jacquard import load_jacquard_sample
from ssargsim.errors import InputError
from ssargsim.perception.captions import caption
from ssargsim.perception.grasping.cbam import SpatialAttention
from ssargsim.perception.grasping.weights import GraspNetwork, load_grasp_network, resolve_weights
from ssargsim.training.evaluation import find_samples, view_mask

sys.path.insert(0, str(Path(__file__).parent))
from table1_per_object import object_of  # noqa: E402

MIDDLE, OUTER = 0.5, 1.0
"""Radii (in RMS radii of the mask) below which a pixel is the middle, above which an outer part."""


def spatial_weights(network: GraspNetwork, inputs: np.ndarray) -> list[np.ndarray]:
    """The weight map of every CBAM's spatial attention for one input (C, S, S), each resized to S x S."""
    maps: list[torch.Tensor] = []

    def keep(module: SpatialAttention, args: tuple[torch.Tensor], _: torch.Tensor) -> None:
        features = args[0]
        pooled = torch.cat((features.mean(dim=1, keepdim=True), features.amax(dim=1, keepdim=True)), dim=1)
        maps.append(torch.sigmoid(module.conv(pooled))[0, 0])

    hooks = [m.register_forward_hook(keep) for m in network.model.modules() if isinstance(m, SpatialAttention)]
    if not hooks:
        raise InputError(f"{network.path}: the network has no CBAM (the Baseline or GR-ConvNet); give ARG-Net weights")
    try:
        with torch.no_grad():
            network.predict(torch.from_numpy(inputs)[None])
    finally:
        for hook in hooks:
            hook.remove()
    size = inputs.shape[-1]
    return [cv2.resize(m.float().numpy(), (size, size), interpolation=cv2.INTER_LINEAR) for m in maps]


def split_by_radius(weights: np.ndarray, mask: np.ndarray) -> tuple[float, float, float]:
    """Mean weight on the mask's middle and outer parts, and the weight's correlation with r."""
    rows, cols = np.nonzero(mask)
    r = np.hypot(rows - rows.mean(), cols - cols.mean())
    r = r / max(float(np.sqrt((r**2).mean())), 1e-9)
    values = weights[rows, cols]
    correlation = float(np.corrcoef(values, r)[0, 1]) if values.std() > 0 and r.std() > 0 else float("nan")
    middle = float(values[r < MIDDLE].mean()) if (r < MIDDLE).any() else float("nan")
    outer = float(values[r > OUTER].mean()) if (r > OUTER).any() else float("nan")
    return middle, outer, correlation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--weights", required=True)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--object", action="append", required=True)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    network = load_grasp_network(resolve_weights(args.weights))
    _, prefixes = find_samples(args.data)
    stats: dict[str, list[list[tuple[float, float, float]]]] = {}
    picture = None
    for prefix in prefixes:
        name = object_of(prefix.name)
        if name not in args.object:
            continue
        sample = load_jacquard_sample(prefix, depth=network.depth)
        mask = view_mask(sample.mask, network.size)
        if len(sample.grasps) == 0 or not mask.any():
            continue  # as Table I: only the labelled samples
        inputs = network.inputs(sample.depth, sample.mask)
        maps = spatial_weights(network, inputs)
        stats.setdefault(name, []).append([split_by_radius(m, mask) for m in [*maps, np.prod(maps, axis=0)]])
        if picture is None:
            picture = _picture(inputs[0], maps, prefix.name)
    if not stats:
        raise InputError(f"{args.data}: no sample of {args.object}")
    args.out.mkdir(parents=True, exist_ok=True)
    rows = {name: np.nanmean(np.array(v), axis=0).tolist() for name, v in stats.items()}
    (args.out / "attention.json").write_text(json.dumps(
        {"weights": args.weights, "data": str(args.data), "middle_r": MIDDLE, "outer_r": OUTER,
         "images": {n: len(v) for n, v in stats.items()}, "middle_outer_correlation": rows}, indent=1))
    n_maps = len(next(iter(rows.values()))) - 1
    head = [f"CBAM {k + 1}" for k in range(n_maps)] + ["product"]
    lines = [f"# CBAM spatial attention on the target ({args.weights} on {args.data})", "",
             f"Per object and map: the mean weight on the mask's middle (r < {MIDDLE} RMS radii) / on its outer",
             f"parts (r > {OUTER}), and the weight's correlation with r over the mask (negative: the middle weighs more).",
             "", "| object | images | " + " | ".join(head) + " |", "|---|---:|" + "---|" * len(head)]
    for name, row in rows.items():
        cells = [f"{m:.2f} / {o:.2f} ({c:+.2f})" for m, o, c in row]
        lines.append(f"| {name} | {len(stats[name])} | " + " | ".join(cells) + " |")
    (args.out / "attention.md").write_text("\n".join(lines) + "\n")
    cv2.imwrite(str(args.out / "attention.png"), picture)
    print("\n".join(lines))


def _picture(image: np.ndarray, maps: list[np.ndarray], title: str) -> np.ndarray:
    """The input (min to max) and each spatial map (0 to 1), side by side, BGR."""
    grey = cv2.normalize(image, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    panels = [caption(cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR), title)]
    for k, weights in enumerate(maps):
        colour = cv2.applyColorMap((255 * np.clip(weights, 0, 1)).astype(np.uint8), cv2.COLORMAP_VIRIDIS)
        panels.append(caption(colour, f"CBAM {k + 1}"))
    return np.concatenate(panels, axis=1)


if __name__ == "__main__":
    main()
