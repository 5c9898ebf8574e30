"""CPU inference latency of ARG-Net, the Baseline and GR-ConvNet (Table I's "Speed" row).

Batch 1, 1-channel 240x240 input, channels_last, eval mode under torch.inference_mode, the
thread count fixed (2 by default); each model as built and with its batch norms folded into
the convolutions (fold_batch_norm), and as built under bfloat16 CPU autocast
(`ssargsim.perception.precision`; `--precision bfloat16` of the planners and evaluations), all
taking turns run by run. Prints parameters and the
median, 10th and 90th percentiles (ms) of --runs timed forward passes after --warmup untimed
ones. Target: ARG-Net <= 25 ms. Run it on an idle machine: other processes on the same cores
stall the thread team (a p90 far above the median shows it).

    python benchmarks/grasp_latency.py [--threads 2] [--size 240] [--runs 50] [--warmup 10] [--variants plain folded bf16]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from timing import turns_ms

from ssargsim.perception.grasping.config import ArgNetConfig, GRConvNetConfig
from ssargsim.perception.grasping.inference import fold_batch_norm
from ssargsim.perception.grasping.networks import build_network, count_parameters
from ssargsim.perception.precision import inference

VARIANTS = ("plain", "folded", "bf16")
"""The forms timed: as built, batch norms folded, bfloat16 autocast."""

MODELS = {
    "ARG-Net": ArgNetConfig(),
    "Baseline": ArgNetConfig(attention=False),
    "GR-ConvNet": GRConvNetConfig(),
}


def latency_ms(models: dict[tuple[str, str], torch.nn.Module], image: torch.Tensor, runs: int,
               warmup: int) -> dict[tuple[str, str], np.ndarray]:
    """Wall-clock times (ms) of `runs` forward passes of each model after `warmup` untimed ones,
    the models taking turns (`timing.turns_ms`)."""
    return turns_ms({key: (lambda model=model: model(image)) for key, model in models.items()}, runs, warmup)


def _bfloat16(model: torch.nn.Module, image: torch.Tensor) -> object:
    with inference("bfloat16"):
        return model(image)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--size", type=int, default=240)
    parser.add_argument("--runs", type=int, default=50)
    parser.add_argument("--warmup", type=int, default=10)
    parser.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS),
                        help="the forms to time (bf16 is emulated, and very slow, on a CPU without bfloat16 units)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, batch 1, 1 x {args.size} x {args.size}, "
          f"channels_last, median (ms) of {args.runs} after {args.warmup} warm-up runs")
    print(f"{'model':12s} {'parameters':>11s} {'MB (fp32)':>10s} {'BN':>7s} {'median':>7s} {'p10':>7s} {'p90':>7s}")
    models = {}
    for name, config in MODELS.items():
        model = build_network(config).eval()
        models[name, "plain"] = model.to(memory_format=torch.channels_last)
        models[name, "folded"] = fold_batch_norm(model).to(memory_format=torch.channels_last)
    image = torch.rand(1, 1, args.size, args.size).mul_(2).sub_(1).to(memory_format=torch.channels_last)
    calls = {key: (lambda model=model: model(image)) for key, model in models.items() if key[1] in args.variants}
    if "bf16" in args.variants:
        for name in MODELS:
            calls[name, "bf16"] = lambda model=models[name, "plain"]: _bfloat16(model, image)
    for (name, variant), times in turns_ms(calls, args.runs, args.warmup).items():
        parameters = count_parameters(models[name, "plain"])
        p10, median, p90 = np.percentile(times, (10, 50, 90))
        print(f"{name:12s} {parameters:11,d} {4 * parameters / 1e6:10.2f} {variant:>7s} {median:7.1f} {p10:7.1f} {p90:7.1f}")

if __name__ == "__main__":
    main()
