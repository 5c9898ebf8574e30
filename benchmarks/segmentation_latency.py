"""CPU latency of SS-Net and its Mask R-CNN rival at the deployed resolution, random weights.

"frame": a 1280x720 RGB (+ depth) frame -> its window cropped and resized to the network input
(network_image: 512x288 for a 16:9 window) -> the model -> instances with masks pasted back at
1280x720 (frame_instances). "network": the model alone on the 512x288 input, masks at 512x288.
Batch 1, eval mode under torch.inference_mode, --threads threads; the models take turns run by
run. Prints parameters and the median, 10th and 90th percentiles (ms) of --runs timed runs after
--warmup untimed ones. Random weights score every box about 0.5, so each model is made to return
exactly --detections instances (score threshold 0, that many detections per image; 15 = the
largest pile) and every model pastes as many masks. Target (issue 8): a frame in <= 150 ms on 2
threads. Run it on an idle machine: other processes on the same cores stall the thread team.

    python benchmarks/segmentation_latency.py [--threads 2] [--runs 30] [--warmup 5] [--detections 15]
        [--window U0 V0 WIDTH HEIGHT]
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np
import torch

from timing import turns_ms

from ssargsim.perception.grasping.networks import count_parameters
from ssargsim.perception.segmentation import (
    MaskRCNNConfig, SSNetConfig, Window, build_maskrcnn, build_ssnet, frame_instances, network_image,
)

FRAME = (1280, 720)
MODELS = {
    ("SS-Net", "RGB"): lambda: build_ssnet(SSNetConfig(input_channels=3)),
    ("SS-Net", "RGB-D"): lambda: build_ssnet(SSNetConfig(input_channels=4)),
    ("Mask R-CNN R18", "RGB"): lambda: build_maskrcnn(MaskRCNNConfig(input_channels=3)),
    ("Mask R-CNN R18", "RGB-D"): lambda: build_maskrcnn(MaskRCNNConfig(input_channels=4)),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--detections", type=int, default=15)
    parser.add_argument("--window", type=int, nargs=4, default=(0, 0, *FRAME), metavar=("U0", "V0", "WIDTH", "HEIGHT"))
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (FRAME[1], FRAME[0], 3), dtype=np.uint8)
    depth = rng.uniform(0.6, 0.8, (FRAME[1], FRAME[0])).astype(np.float32)
    window = Window(*args.window)

    runs: dict[tuple[str, ...], Callable[[], int]] = {}
    models = {}
    for (name, channels), build in MODELS.items():
        model = build().eval()
        model.roi_heads.score_thresh = 0.0
        model.roi_heads.detections_per_img = args.detections
        models[name, channels] = model
        frame_depth = depth if channels == "RGB-D" else None
        image = network_image(rgb, frame_depth, window, SSNetConfig().detector)

        def frame(model=model, frame_depth=frame_depth) -> int:
            detections = model([network_image(rgb, frame_depth, window, SSNetConfig().detector)])[0]
            return len(frame_instances(detections, window, FRAME, score_threshold=0.0))

        def network(model=model, image=image) -> int:
            return len(model([image])[0]["scores"])

        runs[name, channels, "frame"] = frame
        runs[name, channels, "network"] = network

    with torch.inference_mode():
        found = {key: function() for key, function in runs.items()}
    size = network_image(rgb, None, window, SSNetConfig().detector).shape[1:]
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, batch 1, window {tuple(args.window)} of a "
          f"{FRAME[0]}x{FRAME[1]} frame -> network input {size[1]}x{size[0]}, random weights, "
          f"median (ms) of {args.runs} after {args.warmup} warm-up runs")
    print(f"{'model':15s} {'input':6s} {'parameters':>11s} {'MB (fp32)':>10s} {'masks':>6s} {'stage':>8s} "
          f"{'median':>7s} {'p10':>7s} {'p90':>7s}")
    for (name, channels, stage), times in turns_ms(runs, args.runs, args.warmup).items():
        parameters = count_parameters(models[name, channels])
        p10, median, p90 = np.percentile(times, (10, 50, 90))
        print(f"{name:15s} {channels:6s} {parameters:11,d} {4 * parameters / 1e6:10.2f} "
              f"{found[name, channels, stage]:6d} {stage:>8s} {median:7.1f} {p10:7.1f} {p90:7.1f}")


if __name__ == "__main__":
    main()
