"""Table I of the paper from our checkpoints: parameters, CPU latency and top-1 Jacquard accuracy.

Checkpoints are found in --weights-dir as the shipped names (`argnet.pt`, `baseline.pt`,
`grconvnet.pt`, `argnet_object.pt`) or any `<folder>/last.pt` (`ssargsim train argnet --out
<folder>`); the model is read from each one's
network record, so every checkpoint found gives a row and a model with none is listed as
"not trained". Latency: batch 1, C x 240 x 240 (C = 2 for a network that takes the target's mask
beside the depth, which is not scored on Cornell: no masks), --threads threads, median of --runs timed
forward passes after --warmup (`grasp_latency.latency_ms`), each model as trained and with its
batch norms folded. Accuracy (`ssargsim.training.evaluation`) on the simulated test set
(--sim-test; --sim-test-object for a network of the per-object view, whose test set must be
drawn in that view), the Jacquard samples and the Cornell samples; each evaluation's metrics.json
and per_image.jsonl are kept under --out/evals/<row>/<set>/. Writes table1.md and table1.json to
--out; `--only ROW` measures those rows again and keeps the others of an existing table1.json.
Run it on an idle machine (the latency is wall-clock).

    python benchmarks/table1.py --weights-dir runs/table1 --sim-test data/sim/test [--out benchmarks/results/table1]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).parent))
from grasp_latency import latency_ms  # noqa: E402

from ssargsim.errors import InputError, SsargsimError  # noqa: E402
from ssargsim.paths import SHARED_DIR  # noqa: E402
from ssargsim.perception.grasping.inference import fold_batch_norm  # noqa: E402
from ssargsim.training.config import MODELS  # noqa: E402
from ssargsim.perception.grasping.weights import SHIPPED, GraspNetwork, load_grasp_network  # noqa: E402
from ssargsim.training.evaluation import EvalConfig, evaluate_folder  # noqa: E402

PAPER = {  # Table I: parameters (MB), speed (ms, the paper's hardware), accuracy on Jacquard (%)
    "grconvnet": {"name": "GR-ConvNet", "mb": 7.63, "ms": 19.6, "accuracy": 90.2},
    "baseline": {"name": "Baseline", "mb": 6.33, "ms": 17.1, "accuracy": 91.6},
    "argnet": {"name": "ARG-Net", "mb": 7.52, "ms": 18.7, "accuracy": 96.2},
}
SETS = ("sim_test", "jacquard", "jacquard_separated", "cornell")
"""`jacquard_separated`: the Jacquard samples with Algorithm 1 applied through their object masks
first, as the cascade feeds its network (their background is not flattened otherwise)."""


def find_checkpoints(root: Path) -> list[tuple[str, GraspNetwork]]:
    """(row label, checkpoint) for every checkpoint in root, in the order of MODELS then label."""
    paths = {name: root / f"{name}.pt" for name in SHIPPED if (root / f"{name}.pt").is_file()}
    paths |= {folder.name: folder / "last.pt" for folder in sorted(root.iterdir()) if (folder / "last.pt").is_file()}
    found = [(label, load_grasp_network(path)) for label, path in paths.items()]
    return sorted(found, key=lambda item: (MODELS.index(item[1].name), item[0]))


def latency(checkpoint: GraspNetwork, size: int, runs: int, warmup: int) -> dict[str, float]:
    """Median forward time (ms) of the model as trained and with batch norms folded."""
    models = {("model", "plain"): checkpoint.model, ("model", "folded"): fold_batch_norm(checkpoint.model)}
    channels = checkpoint.config.input_channels  # 2: depth and the target's mask
    image = torch.rand(1, channels, size, size).mul_(2).sub_(1).to(memory_format=torch.channels_last)
    times = latency_ms({k: m.to(memory_format=torch.channels_last) for k, m in models.items()}, image, runs, warmup)
    return {variant: float(np.median(values)) for (_, variant), values in times.items()}


def table(rows: list[dict]) -> str:
    """The Markdown table: ours beside the paper's value for each model."""
    lines = ["| model | checkpoint | step | parameters | MB fp32 (paper) | CPU ms plain / folded (paper) | "
             "sim test % | Jacquard % (paper) | Jacquard, Alg. 1 via masks % | Cornell % |", "|" + "---|" * 10]
    for row in rows:
        paper = PAPER[row["model"]]
        name = paper["name"] + (" (per-object view)" if row.get("view") == "object" else "") + (
            " (depth + mask)" if row.get("input_channels") == 2 else "")
        if row["checkpoint"] is None:
            lines.append(f"| {paper['name']} | not trained | | | ({paper['mb']:.2f}) | ({paper['ms']:.1f}) | | "
                         f"({paper['accuracy']:.1f}) | | |")
            continue
        acc = {s: "n/a" if row[s] is None else f"{100 * row[s]['accuracy']:.1f} (n={row[s]['n_images']})"
               for s in SETS}
        lines.append(f"| {name} | {row['checkpoint']} | {row['step']} | {row['parameters']:,} | "
                     f"{4e-6 * row['parameters']:.2f} ({paper['mb']:.2f}) | {row['ms']['plain']:.1f} / "
                     f"{row['ms']['folded']:.1f} ({paper['ms']:.1f}) | {acc['sim_test']} | {acc['jacquard']} "
                     f"({paper['accuracy']:.1f}) | {acc['jacquard_separated']} | {acc['cornell']} |")
    return "\n".join(lines)


def table1(weights_dir: Path, sets: dict[str, Path | None], out: Path, threads: int = 2, size: int = 240,
           runs: int = 50, warmup: int = 10, overlays: int = 0, only: Sequence[str] = ()) -> list[dict]:
    """One row per checkpoint (and per untrained model); writes table1.md, table1.json, evals/.
    `sets`: sim_test, sim_test_object (the per-object view's), jacquard, cornell folders. With
    `only`, just those rows are measured; the other rows come from out/table1.json."""
    torch.set_num_threads(threads)
    checkpoints = find_checkpoints(weights_dir)
    missing = sorted(set(only) - {label for label, _ in checkpoints})
    if missing:
        raise InputError(f"--only {missing}: no such checkpoint in {weights_dir}")
    kept = []
    if only:
        if not (out / "table1.json").is_file():
            raise InputError(f"--only needs the other rows in {out / 'table1.json'}; run without --only first")
        kept = [r for r in json.loads((out / "table1.json").read_text())["rows"]
                if r.get("checkpoint") and r["checkpoint"] not in only]
    rows = []
    for label, checkpoint in checkpoints:
        if only and label not in only:
            continue
        row = {"model": checkpoint.name, "checkpoint": label, "weights": str(checkpoint.path), "view": checkpoint.view,
               "step": checkpoint.step, "parameters": checkpoint.parameters, "size": checkpoint.size,
               "input_channels": checkpoint.config.input_channels,
               "ms": latency(checkpoint, size, runs, warmup)}
        for name in SETS:
            folder = sets.get("jacquard" if name == "jacquard_separated" else
                              "sim_test_object" if name == "sim_test" and checkpoint.view == "object" else name)
            if name == "cornell" and checkpoint.takes_mask:
                folder = None  # Cornell's samples have no object mask to feed it
            row[name] = None if folder is None else evaluate_folder(
                checkpoint, folder, out / "evals" / label / name,
                EvalConfig(overlays=overlays, threads=threads, separate=name == "jacquard_separated"))
        rows.append(row)
    rows += kept
    trained = {row["model"] for row in rows}
    rows += [{"model": m, "checkpoint": None} for m in MODELS if m not in trained]
    rows.sort(key=lambda row: (MODELS.index(row["model"]), row.get("checkpoint") or ""))
    out.mkdir(parents=True, exist_ok=True)
    header = (f"Table I from {weights_dir}: latency batch 1, 1 x {size} x {size}, CPU, threads={threads}, median "
              f"of {runs} runs (torch {torch.__version__}); accuracy top-1, Jacquard metric (IoU > 0.25, angle < 30 "
              "deg). Paper values in parentheses: its accuracy is on the Jacquard dataset, its speed on an "
              "i9-10900K + RTX 3090 machine (the device is not stated).")
    (out / "table1.md").write_text(header + "\n\n" + table(rows) + "\n")
    summary = [{k: v for k, v in row.items() if k not in SETS} | {
        s: None if row.get(s) is None else {k: row[s][k] for k in ("accuracy", "n_images", "data")} for s in SETS}
        | {"paper": PAPER[row["model"]]} for row in rows]
    (out / "table1.json").write_text(json.dumps({"threads": threads, "size": size, "runs": runs, "rows": summary},
                                                indent=1))
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--weights-dir", type=Path, required=True)
    parser.add_argument("--sim-test", type=Path, default=None, help="simulated test set (ssargsim data grasps)")
    parser.add_argument("--sim-test-object", type=Path, default=None,
                        help="simulated test set in the per-object view (ssargsim data grasps --view object)")
    parser.add_argument("--only", action="append", default=[], metavar="ROW",
                        help="measure only this row (repeatable); the others are kept from --out/table1.json")
    parser.add_argument("--jacquard", type=Path, default=SHARED_DIR / "jacquard_samples")
    parser.add_argument("--cornell", type=Path, default=SHARED_DIR / "cornell_samples")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--runs", type=int, default=50)
    parser.add_argument("--warmup", type=int, default=10)
    parser.add_argument("--overlays", type=int, default=0, help="overlay PNGs per evaluation")
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/table1"))
    args = parser.parse_args()
    if not args.weights_dir.is_dir():
        print(f"table1: error: --weights-dir {args.weights_dir} is not a folder", file=sys.stderr)
        return 1
    if min(args.threads, args.runs) < 1 or args.warmup < 0 or args.overlays < 0:
        print("table1: error: --threads and --runs must be >= 1, --warmup and --overlays >= 0", file=sys.stderr)
        return 1
    try:
        table1(args.weights_dir, {"sim_test": args.sim_test, "sim_test_object": args.sim_test_object,
                                  "jacquard": args.jacquard, "cornell": args.cornell},
               args.out, args.threads, 240, args.runs, args.warmup, args.overlays, args.only)
    except SsargsimError as error:
        print(f"table1: error: {error}", file=sys.stderr)
        return 1
    print((args.out / "table1.md").read_text())
    print(f"written {args.out}/table1.md, table1.json, evals/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
