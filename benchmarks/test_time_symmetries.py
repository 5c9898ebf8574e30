"""Table I's simulated test accuracy with the grasp maps averaged over the 8 symmetries of the square.

A variant measured and rejected (docs/results/grasping.md), kept so that the figure can be rerun.
The networks train on the 8 symmetries of the square (flips and transposes of image and
rectangles, `ssargsim.training.argnet`), so at test time each input can be run in all 8 and the
maps brought back and averaged: quality and width as they are, the angle channels with their signs
restored (a flip of x or of y turns theta into -theta: sin 2θ changes sign; a transpose turns theta
into pi/2 - theta: cos 2θ changes sign). The averaged network costs 8 forward passes an image.

Each `--weights` is scored on `--data` as `ssargsim eval argnet` scores it (with `--in-mask
--centroid-prior S` when `--centroid-prior` is given), once as it is and once averaged, into
`--out/<name>[_prior<S>]/{plain,averaged}/` (metrics.json, per_image.jsonl); then
`benchmarks/table1_paired.py --eval ...` pairs them image by image.

    python benchmarks/test_time_symmetries.py --weights argnet_tools5k --data data/grasps_unknown/test \
        [--centroid-prior 3] --out benchmarks/results/test_time_symmetries
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import torch
from torch import nn

from ssargsim.perception.grasping.config import DecodeConfig
from ssargsim.perception.grasping.maps import GraspMaps
from ssargsim.perception.grasping.weights import load_grasp_network, resolve_weights
from ssargsim.training.evaluation import EvalConfig, evaluate_folder

SYMMETRIES = range(8)
"""Symmetry k of the square: bit 0 flips x (columns), bit 1 flips y (rows), bit 2 transposes, in that order."""


def transformed(images: torch.Tensor, k: int) -> torch.Tensor:
    """Images (B, C, S, S) under symmetry k."""
    if k & 1:
        images = images.flip(-1)
    if k & 2:
        images = images.flip(-2)
    return images.transpose(-1, -2) if k & 4 else images


def restored(maps: GraspMaps, k: int) -> GraspMaps:
    """Maps predicted on images under symmetry k, brought back to the untransformed image."""
    def back(t: torch.Tensor) -> torch.Tensor:
        if k & 4:
            t = t.transpose(-1, -2)
        if k & 2:
            t = t.flip(-2)
        return t.flip(-1) if k & 1 else t

    quality, cos, sin, width = (back(t) for t in maps)
    sin_sign = -1.0 if (k & 1) ^ ((k >> 1) & 1) else 1.0  # each flip: theta -> -theta
    cos_sign = -1.0 if k & 4 else 1.0  # transpose: 2 theta -> pi - 2 theta
    return GraspMaps(quality, cos_sign * cos, sin_sign * sin, width)


class SymmetryAverage(nn.Module):
    """A grasp network whose maps are the mean over the 8 symmetries of its input (8 passes, one batch)."""

    def __init__(self, network: nn.Module) -> None:
        super().__init__()
        self.network = network

    def forward(self, images: torch.Tensor) -> GraspMaps:
        batch = images.shape[0]
        maps = self.network(torch.cat([transformed(images, k) for k in SYMMETRIES]))
        parts = [restored(GraspMaps(*(t[k * batch:(k + 1) * batch] for t in maps)), k) for k in SYMMETRIES]
        return GraspMaps(*(torch.stack(channel).mean(dim=0) for channel in zip(*parts)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--weights", action="append", required=True, help="a shipped name or a file (repeatable)")
    parser.add_argument("--data", type=Path, required=True, help="a simulated test set (ssargsim data grasps)")
    parser.add_argument("--centroid-prior", type=float, default=None, metavar="S",
                        help="decode inside the mask with the centroid prior of sigma S RMS radii")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    prior = args.centroid_prior
    config = EvalConfig(overlays=0, threads=args.threads, in_mask=prior is not None,
                        decode=DecodeConfig(centroid_prior=prior))
    for weights in args.weights:
        network = load_grasp_network(resolve_weights(weights))
        name = Path(weights).stem + ("" if prior is None else f"_prior{prior:g}")
        for form, model in (("plain", network.model), ("averaged", SymmetryAverage(network.model).eval())):
            metrics = evaluate_folder(replace(network, model=model), args.data, args.out / name / form, config)
            print(json.dumps({"weights": weights, "form": form, "centroid_prior": prior,
                              "accuracy": metrics["accuracy"], "n_correct": metrics["n_correct"],
                              "n_images": metrics["n_images"]}), flush=True)


if __name__ == "__main__":
    main()
