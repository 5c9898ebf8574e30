"""CPU inference latency of ARG-Net, the Baseline and GR-ConvNet (Table I's "Speed" row).

Batch 1, 1-channel 240x240 input, channels_last, eval mode under torch.inference_mode, the
thread count fixed (2 by default); each model as built and with its batch norms folded into
the convolutions (fold_batch_norm), and as built under bfloat16 CPU autocast
(`ssargsim.perception.precision`; `--precision bfloat16` of the planners and evaluations), and
(`--variants int8`, not by default) statically quantised to int8 (torch's FX graph-mode
quantisation with the x86 backend's default configuration, calibrated on 8 random inputs: the
timing does not depend on the weights), and (`--variants compiled`, not by default) compiled by
torch.compile (inductor, with its freezing of the weights; the compilation, 5–25 s, happens
before the timing), all taking turns run by run. Prints parameters,
multiply-accumulates per forward pass (torch's FlopCounterMode, halved) and the median, 10th and 90th percentiles (ms) of --runs timed forward
passes after --warmup untimed ones. Target: ARG-Net <= 25 ms.

It also times the host's float32 matrix product (2048 x 2048, the same threads; the best of 10)
and prints, per model, the time its multiply-accumulates take at that rate: a float32
convolution network seldom runs faster than the host's best matrix product, so that time is a
floor no float32 implementation of the same network is likely to beat on the host. Run it on an
idle machine: other processes on the same cores stall the thread team (a p90 far above the
median shows it).

    python benchmarks/grasp_latency.py [--threads 2] [--size 240] [--runs 50] [--warmup 10] \
        [--variants plain folded bf16 int8 compiled]
"""

from __future__ import annotations

import argparse
import copy
import warnings

import numpy as np
import torch
from torch import nn
from torch.utils.flop_counter import FlopCounterMode

from timing import turns_ms

from ssargsim.perception.grasping.config import ArgNetConfig, GRConvNetConfig
from ssargsim.perception.grasping.inference import fold_batch_norm
from ssargsim.perception.grasping.networks import build_network, count_parameters
from ssargsim.perception.precision import inference

VARIANTS = ("plain", "folded", "bf16", "int8", "compiled")
"""The forms timed: as built, batch norms folded, bfloat16 autocast, int8 (static quantisation),
torch.compile."""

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


def multiply_accumulates(model: torch.nn.Module, image: torch.Tensor) -> int:
    """Multiply-accumulates of one forward pass (half of torch's FLOP count)."""
    with torch.inference_mode(), FlopCounterMode(display=False) as counter:
        model(image)
    return counter.get_total_flops() // 2


def matmul_rate(size: int = 2048, repeats: int = 10) -> float:
    """The host's float32 matrix-product rate (multiply-accumulates per second): the best of
    `repeats` products of two size x size matrices on torch's current threads."""
    a, b = torch.randn(size, size), torch.randn(size, size)
    best = min(turns_ms({"mm": lambda: a @ b}, repeats, 3)["mm"])
    return size**3 / (best / 1e3)


def _bfloat16(model: torch.nn.Module, image: torch.Tensor) -> object:
    with inference("bfloat16"):
        return model(image)


class _Trunk(nn.Module):
    """A grasp network's layers up to the heads' convolution (B, 4, H, W): the part FX can trace
    (the input check and the `GraspMaps` output stay outside)."""

    def __init__(self, model: nn.Module) -> None:
        super().__init__()
        self.encoder, self.body, self.decoder, self.heads = model.encoder, model.body, model.decoder, model.heads.conv

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        return self.heads(self.decoder(self.body(self.encoder(image))))


def int8_model(model: nn.Module, size: int) -> nn.Module:
    """`model`'s trunk statically quantised to int8 (x86 backend; activations calibrated on 8 random
    inputs in [-1, 1]). torch.ao.quantization is deprecated in favour of torchao; it still runs."""
    from torch.ao.quantization import get_default_qconfig_mapping
    from torch.ao.quantization.quantize_fx import convert_fx, prepare_fx

    torch.backends.quantized.engine = "x86"
    trunk = _Trunk(copy.deepcopy(model).to(memory_format=torch.contiguous_format)).eval()
    example = torch.rand(1, 1, size, size) * 2 - 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        prepared = prepare_fx(trunk, get_default_qconfig_mapping("x86"), example_inputs=(example,))
        with torch.inference_mode():
            for _ in range(8):
                prepared(torch.rand(1, 1, size, size) * 2 - 1)
        return convert_fx(prepared)


def compiled_model(model: nn.Module, image: torch.Tensor) -> nn.Module:
    """`model` compiled by torch.compile (inductor; weights frozen as constants, which folds the
    batch norms), compiled here by one call on `image` under inference mode."""
    import torch._inductor.config as inductor

    inductor.freezing = True
    compiled = torch.compile(model)
    with torch.inference_mode():
        compiled(image)
    return compiled


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--size", type=int, default=240)
    parser.add_argument("--runs", type=int, default=50)
    parser.add_argument("--warmup", type=int, default=10)
    parser.add_argument("--variants", nargs="+", choices=VARIANTS, default=["plain", "folded", "bf16"],
                        help="the forms to time (bf16 is emulated, and very slow, on a CPU without bfloat16 units)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, batch 1, 1 x {args.size} x {args.size}, "
          f"channels_last, median (ms) of {args.runs} after {args.warmup} warm-up runs")
    rate = matmul_rate()
    print(f"float32 matrix product (2048 x 2048): {rate / 1e9:.1f} GMAC/s; 'floor' = GMAC at that rate")
    print(f"{'model':12s} {'parameters':>11s} {'MB (fp32)':>10s} {'GMAC':>6s} {'floor':>6s} {'BN':>7s} "
          f"{'median':>7s} {'p10':>7s} {'p90':>7s}")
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
    if "int8" in args.variants:
        plain_image = image.contiguous()
        for name in MODELS:
            calls[name, "int8"] = lambda model=int8_model(models[name, "plain"], args.size): model(plain_image)
    if "compiled" in args.variants:
        for name in MODELS:
            calls[name, "compiled"] = lambda model=compiled_model(models[name, "plain"], image): model(image)
    macs_of = {name: multiply_accumulates(models[name, "plain"], image) for name in MODELS}
    for (name, variant), times in turns_ms(calls, args.runs, args.warmup).items():
        parameters = count_parameters(models[name, "plain"])
        macs = macs_of[name]
        p10, median, p90 = np.percentile(times, (10, 50, 90))
        print(f"{name:12s} {parameters:11,d} {4 * parameters / 1e6:10.2f} {macs / 1e9:6.2f} {1e3 * macs / rate:6.1f} "
              f"{variant:>7s} {median:7.1f} {p10:7.1f} {p90:7.1f}")

if __name__ == "__main__":
    main()
