"""The `ssargsim` command line: objects, scene, run, planners, demo."""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from ssargsim import seeding
from ssargsim.errors import MissingDataError, ScenarioError, SsargsimError
from ssargsim.perception.precision import PRECISIONS
from ssargsim.seeding import Stream

if TYPE_CHECKING:
    from ssargsim.sim.scenario import Scenario
    from ssargsim.sim.scenes import Scene


def _default_gl() -> None:
    """Headless Linux renders through EGL unless MUJOCO_GL says otherwise (mujoco reads it at import)."""
    has_display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    if sys.platform.startswith("linux") and "MUJOCO_GL" not in os.environ and not has_display:
        os.environ["MUJOCO_GL"] = "egl"


class _Parser(argparse.ArgumentParser):
    """Reports argument errors on one line: `ssargsim <command>: error: ...`."""

    def error(self, message: str) -> None:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _int_at_least(minimum: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{value} is too small; give an integer >= {minimum}")
        return value

    return parse


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text} must be a finite number > 0")
    return value


def _fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"{text} must be a fraction in [0, 1] (0.5 for 50 %)")
    return value


def _scene_data_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments `data grasps` and `data segmentation` share: tools, seed, workers, executor, output."""
    parser.add_argument("--tools", type=_int_at_least(0), default=0,
                        help="--objects pool: add this many tool-like procedural composites (a handle and a head; "
                             "ssargsim.datasets.procedural); 0: the pool as the shipped weights learnt it")
    parser.add_argument("--seed", type=_int_at_least(0), default=0)
    parser.add_argument("--workers", type=_int_at_least(1), default=1,
                        help="scenes made at once: local processes (--executor local) or the CPUs of a local Ray instance")
    _executor_arguments(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--out", type=_out_dir, required=True)


def _executor_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--executor", choices=("local", "ray"), default="local",
                        help="local: this process or --workers processes; ray: Ray tasks (pip install 'ssargsim[ray]')")
    parser.add_argument("--ray-address", metavar="ADDR",
                        help="join the Ray cluster at ADDR (e.g. 10.0.0.1:6379); default: a local instance of --workers CPUs")


def _precision_argument(parser: argparse.ArgumentParser, text: str = "network inference precision: float32, or "
                        "bfloat16 CPU autocast (faster on CPUs with AVX-512 BF16 or AMX)") -> None:
    parser.add_argument("--precision", choices=PRECISIONS, default="float32", help=text)


def _grasp_weights_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--grasp-weights", metavar="NAME|FILE",
                        help="the grasp network the planners run in place of their own: a shipped name (e.g. "
                             "argnet_tools5k; see assets/weights/) or a weights file (default: each planner's own)")


def _out_dir(text: str) -> Path:
    """An output folder: it may exist (as a folder) or be created under a writable folder."""
    path = Path(text)
    existing = next(p for p in (path, *path.parents) if p.exists())
    if not existing.is_dir():
        raise argparse.ArgumentTypeError(f"{existing} is a file, not a folder; give a folder path")
    if not os.access(existing, os.W_OK):
        raise argparse.ArgumentTypeError(f"{existing} is not writable; give a folder you can write to")
    return path


def _library(extra: list[str] | None = None):
    from ssargsim.sim.objects import ObjectLibrary

    return ObjectLibrary.load(extra_roots=[Path(p) for p in extra or []])


def cmd_objects(args: argparse.Namespace) -> int:
    from ssargsim.sim.objects import library_table

    library = _library(args.extra)
    if args.split:
        library.split(args.split)  # validates the split name
    print(library_table(library, decompose=args.decompose, split=args.split))
    return 0


def _load_replay(path: Path) -> "Scene":
    """The scene of a `scene.json` written by `ssargsim scene`."""
    from ssargsim.sim.scenes import Scene

    if not path.is_file():
        raise ScenarioError(f"--replay {path} does not exist; give a scene.json written by `ssargsim scene`")
    try:
        return Scene.load(path)
    except (OSError, ValueError, KeyError, TypeError) as error:
        why = f"missing key {error}" if isinstance(error, KeyError) else f"{type(error).__name__}: {error}"
        raise ScenarioError(
            f"--replay {path} is not a scene file ({why}); give a scene.json written by `ssargsim scene`"
        ) from None


def _with_friction(scenarios: list["Scenario"], friction_scale: float | None) -> list["Scenario"]:
    """The scenarios with `friction_scale` set, or unchanged when it is None."""
    if friction_scale is None:
        return scenarios
    return [replace(s, friction_scale=friction_scale) for s in scenarios]


def cmd_scene(args: argparse.Namespace) -> int:
    from ssargsim.sim.scenario import load_scenario
    from ssargsim.sim.scenes import build_cell, generate_scene
    from ssargsim.sim.snapshot import write_scene_snapshot

    if args.replay:
        scene = _load_replay(args.replay)
        library = _library(list(scene.extra_objects))
    else:
        [scenario] = _with_friction([load_scenario(args.scenario)], args.friction_scale)
        library = _library(list(scenario.extra_objects))
        t0 = time.perf_counter()
        round_index = args.round or 0
        scene = generate_scene(scenario, round_index, library, seed=args.seed)
        print(f"generated {scenario.name} round {round_index} seed {scene.seed} in {time.perf_counter() - t0:.1f} s "
              f"({scene.tries} tries): {len(scene.objects)} objects")
    cell = build_cell(scene, library)
    write_scene_snapshot(scene, cell, args.out, seeding.rng(Stream.SNAPSHOT, scene.seed, scene.round))
    for o in scene.objects:
        where = "table" if o.on_table else ""
        if o.resting_on:
            where += (" + " if where else "") + "on " + ", ".join(o.resting_on)
        print(f"  {o.id:2d} {o.name:24s} {where}")
    print(f"wrote {args.out}/scene.json, rgb.png, depth.npy, depth.png, segmentation.npy, segmentation.png, "
          "camera.json, overview.png, sheet.png")
    return 0


def cmd_data_grasps(args: argparse.Namespace) -> int:
    """Simulated grasp data in Jacquard's format (ssargsim.datasets.grasp_dataset)."""
    from ssargsim.datasets.grasp_dataset import write_grasp_dataset
    from ssargsim.datasets.grasp_scenes import GraspSceneConfig

    config = GraspSceneConfig(view=args.view, object_view_m=args.object_view_m)
    card = write_grasp_dataset(Path(args.out), args.objects, args.n, seed=args.seed, config=config,
                               tools=args.tools, progress=not args.quiet, executor=args.executor, workers=args.workers,
                               ray_address=args.ray_address)
    parts = ", ".join(f"{part} {count} samples ({len(card['parts'][part])} objects)" for part, count in card["samples"].items())
    print(f"{args.out}: {parts}; data card in {args.out}/dataset.json")
    return 0


def cmd_data_segmentation(args: argparse.Namespace) -> int:
    """Simulated instance segmentation data in COCO format (ssargsim.datasets.segmentation_dataset)."""
    from ssargsim.datasets.segmentation_dataset import write_segmentation_dataset

    run = write_segmentation_dataset(Path(args.out), args.objects, args.arrangement, args.n, seed=args.seed,
                                     tools=args.tools, progress=not args.quiet, executor=args.executor, workers=args.workers,
                                     ray_address=args.ray_address)
    images = ", ".join(f"{part} {count} images" for part, count in run.card["images"].items())
    pace = f", {run.seconds / run.new_scenes:.1f} s a scene" if run.new_scenes else ""
    print(f"{args.out}: {images} ({run.new_scenes} new scenes in {run.seconds:.0f} s{pace}); COCO files in "
          f"{args.out}/annotations/, data card {args.out}/dataset.json")
    return 0


def cmd_train_argnet(args: argparse.Namespace) -> int:
    """Trains (or resumes) a grasp network on Jacquard-format data (ssargsim.training.argnet)."""
    from ssargsim.training.argnet import train
    from ssargsim.training.config import TrainConfig

    config = TrainConfig(model=args.model, steps=args.steps, max_minutes=args.minutes, seed=args.seed,
                         depth=args.depth, batch_size=args.batch_size, positive_weight=args.positive_weight,
                         validate_every=args.validate_every, threads=args.threads, precision=args.precision,
                         ema_decay=args.ema_decay, mask_input=args.mask_input)
    entry = train(Path(args.data), Path(args.out), config, progress=not args.quiet,
                  command=" ".join(["ssargsim", *sys.argv[1:]]))
    print(f"{args.out}: step {entry['step']}, validation accuracy {entry.get('val_accuracy', 'n/a')}; "
          f"checkpoint {args.out}/last.pt, log {args.out}/log.jsonl")
    return 0


def cmd_train_ssnet(args: argparse.Namespace) -> int:
    """Trains (or resumes) SS-Net or its Mask R-CNN rival on COCO-format piles (ssargsim.training.ssnet)."""
    from ssargsim.training.segmentation_config import SegTrainConfig
    from ssargsim.training.ssnet import train

    given = {"model": args.model, "input": args.input, "steps": args.steps, "batch_size": args.batch_size,
             "max_minutes": args.minutes, "seed": args.seed, "threads": args.threads,
             "validate_every": args.validate_every, "checkpoint_every": args.checkpoint_every,
             "val_images": args.val_images, "warmup_steps": args.warmup_steps, "init": args.init,
             "precision": args.precision}
    config = SegTrainConfig(**{k: v for k, v in given.items() if v is not None})
    entry = train(Path(args.data), Path(args.out), config, progress=not args.quiet,
                  command=" ".join(["ssargsim", *sys.argv[1:]]))
    print(f"{args.out}: step {entry['step']}, validation mean IoU {entry.get('val_mean_iou')}, recall@0.5 "
          f"{entry.get('val_recall_50')}; checkpoint {args.out}/last.pt, log {args.out}/log.jsonl")
    return 0


def cmd_train_export(args: argparse.Namespace) -> int:
    """The shipped form of a training run (weights without the optimiser, its commands, log and data card)."""
    from ssargsim.training.export import export_run

    out = export_run(Path(args.run), Path(args.out))
    print(f"{out}: {out.stat().st_size / 1e6:.2f} MB from {args.run}/last.pt")
    return 0


def cmd_eval_argnet(args: argparse.Namespace) -> int:
    """Top-1 Jacquard accuracy of a checkpoint on a labelled folder (ssargsim.training.evaluation)."""
    from ssargsim.perception.grasping.config import DecodeConfig
    from ssargsim.perception.grasping.weights import load_grasp_network, resolve_weights
    from ssargsim.training.evaluation import EvalConfig, evaluate_folder, find_samples

    if args.centroid_prior is not None and not args.in_mask:
        raise SsargsimError("--centroid-prior weights the quality around each sample's mask: give --in-mask too")
    weights = resolve_weights(args.weights)
    find_samples(Path(args.data))  # a bad --data fails here, before the checkpoint is loaded
    checkpoint = load_grasp_network(weights, args.precision)
    metrics = evaluate_folder(checkpoint, Path(args.data), Path(args.out),
                              EvalConfig(overlays=args.overlays, depth=args.depth, threads=args.threads,
                                         separate=args.separate, in_mask=args.in_mask,
                                         decode=DecodeConfig(centroid_prior=args.centroid_prior)))
    print(f"{checkpoint.name} step {checkpoint.step} on {args.data} ({metrics['data']['format']}): accuracy "
          f"{100 * metrics['accuracy']:.1f} % ({metrics['n_correct']}/{metrics['n_images']}); {args.out}/metrics.json")
    return 0


def cmd_eval_ssnet(args: argparse.Namespace) -> int:
    """Mean IoU, recall@0.5 and COCO AP of a segmentation network on COCO frames (ssargsim.training.segmentation_evaluation)."""
    from ssargsim.perception.segmentation.weights import load_segmentation_network, resolve_segmentation_weights
    from ssargsim.training.segmentation_evaluation import SegEvalConfig, evaluate_segmentation, evaluation_parts

    config = SegEvalConfig(parts=tuple(args.part or ()), overlays=args.overlays, max_images=args.max_images,
                           threads=args.threads)
    weights = resolve_segmentation_weights(args.weights)
    evaluation_parts(Path(args.data), config.parts)  # a bad --data fails here, before the weights are loaded
    network = load_segmentation_network(weights, args.precision)
    metrics = evaluate_segmentation(network, Path(args.data), Path(args.out), config)
    ap = "n/a" if metrics["ap"] is None else f"{metrics['ap']:.3f}"
    print(f"{network.kind} step {network.step} on {args.data} {metrics['data']['parts']}: mean IoU "
          f"{metrics['mean_iou']:.3f}, recall@0.5 {100 * metrics['recall_50']:.1f} %, AP {ap} "
          f"({metrics['n_images']} images, {metrics['n_instances']} objects); {args.out}/metrics.json")
    return 0


def cmd_segment(args: argparse.Namespace) -> int:
    """Instance masks of one image file (ssargsim.training.segment)."""
    import torch

    from ssargsim.perception.segmentation import Window
    from ssargsim.perception.segmentation.weights import load_segmentation_network, resolve_segmentation_weights
    from ssargsim.training.segment import read_frame, segment_file

    read_frame(Path(args.rgb), args.depth and Path(args.depth), args.depth_scale)  # bad images fail before loading
    network = load_segmentation_network(resolve_segmentation_weights(args.weights), args.precision)
    torch.set_num_threads(args.threads)
    summary = segment_file(network, Path(args.rgb), Path(args.out), args.depth and Path(args.depth), args.depth_scale,
                           Window(*args.window) if args.window else None, args.score_threshold)
    print(f"{args.rgb}: {len(summary['instances'])} instances ({network.kind}, {1e3 * summary['seconds']:.0f} ms); "
          f"{args.out}/overlay.png, masks.png, masks.npz, instances.json")
    return 0


def cmd_plan(args: argparse.Namespace) -> int:
    """The cascade on a recorded RGB-D frame (ssargsim.bench.frame_plan)."""
    import torch

    from ssargsim.bench.frame_plan import plan_frame
    from ssargsim.perception.grasping.weights import load_grasp_network, resolve_weights
    from ssargsim.planning.config import CascadeConfig, VerifyConfig
    from ssargsim.perception.segmentation.weights import load_segmentation_network, resolve_segmentation_weights

    segmenter = load_segmentation_network(resolve_segmentation_weights(args.segmentation_weights), args.precision)
    network = load_grasp_network(resolve_weights(args.grasp_weights), args.precision)
    torch.set_num_threads(args.threads)
    record = plan_frame(segmenter, network, Path(args.rgb), Path(args.depth), Path(args.intrinsics), args.out,
                        args.camera_pose and Path(args.camera_pose), args.table_height,
                        args.workspace_mask and Path(args.workspace_mask), args.depth_scale,
                        CascadeConfig(verify=VerifyConfig() if args.verify else None))
    best = record["grasps"][0]["vector"] if record["grasps"] else None
    print(f"{args.rgb}: {record['segmentation']['instances']} masks, {len(record['grasps'])} grasps; best "
          f"(x, y, z, Rx, Ry, Rz, w) = {None if best is None else [round(v, 4) for v in best]} in the "
          f"{record['frame']} frame; {args.out}/grasps.json, masks.png, grasps.png")
    return 0


def cmd_planners(args: argparse.Namespace) -> int:
    from ssargsim.planning.registry import available_planners

    print("\n".join(available_planners()))
    return 0


def _scenarios(refs: list[str]) -> list["Scenario"]:
    from ssargsim.sim.scenario import load_scenario, load_scenario_file

    scenarios = []
    for ref in refs:
        if ref.endswith(".toml") and Path(ref).is_file():
            scenarios += list(load_scenario_file(Path(ref)).values())
        else:
            scenarios.append(load_scenario(ref))
    return scenarios


def cmd_run(args: argparse.Namespace) -> int:
    from ssargsim.bench.config import HarnessConfig
    from ssargsim.bench.harness import run_benchmark
    from ssargsim.planning.registry import planner_factory

    scenarios = _with_friction(_scenarios(args.scenario), args.friction_scale)
    planner_factory(args.planner)  # an unknown planner fails here, before --out is created
    _check_grasp_weights(args.grasp_weights)
    summary = run_benchmark(
        scenarios, args.planner, args.out, rounds=args.rounds, seed=args.seed, workers=args.workers,
        config=replace(HarnessConfig(), video=args.video, precision=args.precision, grasp_weights=args.grasp_weights),
        progress=not args.quiet,
        executor=args.executor, ray_address=args.ray_address,
    )
    print(summary["table"])
    print(f"results in {args.out}: attempts.jsonl, rounds.jsonl, summary.json, run.json")
    return 0


def _check_grasp_weights(name: str | None) -> None:
    """An unknown name or a missing file of --grasp-weights fails before --out is created."""
    if name is not None:
        from ssargsim.perception.grasping.weights import SHIPPED, resolve_weights

        if not resolve_weights(name).is_file():
            raise MissingDataError(f"--grasp-weights {name!r} is neither a shipped network ({', '.join(SHIPPED)}) "
                                   "nor a weights file")


def cmd_bench(args: argparse.Namespace) -> int:
    """The paper's tables (ssargsim.bench.tables): Table III, Table IV, the collision ablation."""
    from ssargsim.bench import tables
    from ssargsim.bench.config import HarnessConfig
    from ssargsim.planning.registry import planner_factory

    chosen = tables.profile(args.profile)
    _check_grasp_weights(args.grasp_weights)
    common = {"config": HarnessConfig(precision=args.precision, grasp_weights=args.grasp_weights),
              "seed_offset": args.seed_offset,
              "workers": args.workers, "progress": not args.quiet, "scenario_file": args.scenarios, "executor": args.executor, "ray_address": args.ray_address}
    if args.bench_command == "table3":
        if args.planner and len(args.planner) != 1:
            raise SsargsimError(f"table3 runs one planner; got {args.planner}")
        planner = (args.planner or ["ss-argnet"])[0]
        planner_factory(planner)  # an unknown planner fails here, before --out is created
        rows = tables.write_table3(args.out, planner, chosen, **common)
        report, written = "table3.md", "table3.md, table3.csv, table3.json"
        overall = rows["overall"]["completion_rate"]
    elif args.bench_command == "table4":
        planners = args.planner or list(tables.TABLE4_PLANNERS)
        for name in planners:
            planner_factory(name)
        tables.write_table4(args.out, planners, chosen, **common)
        report, written = "table4.md", "table4.md, table4.csv, table4.json"
    else:
        pair = tuple(args.planner) if args.planner else ("ss-argnet", "ss-argnet-no-cf")
        if len(pair) != 2:
            raise SsargsimError(f"collision-ablation compares two planners (with, without); got {list(pair)}")
        for name in pair:
            planner_factory(name)
        tables.write_collision_ablation(args.out, chosen, planners=pair, **common)
        report, written = "collision_ablation.md", "collision_ablation.md, collision_ablation.json"
    print((Path(args.out) / report).read_text())
    print(f"written {args.out}: {written}; run folders in {args.out}/runs/")
    if args.bench_command == "table3" and args.fail_below is not None and overall < args.fail_below:
        print(f"FAILED: overall C_R {100 * overall:.1f} % is below the floor --fail-below {args.fail_below}",
              file=sys.stderr)
        return 3
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """A static HTML report of run and bench folders (ssargsim.bench.report)."""
    from ssargsim.bench.report import ReportConfig, write_report

    config = ReportConfig() if args.max_attempts is None else ReportConfig(max_attempts_per_group=args.max_attempts)
    index = write_report([Path(p) for p in args.inputs], args.out, config)
    print(f"wrote {index} and its images and videos in {index.parent / 'media'}; open it in a browser")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """Two run folders on the scenes they share: C_R of each and the paired difference (ssargsim.bench.compare)."""
    from ssargsim.bench.compare import write_comparison

    _, text = write_comparison(Path(args.a), Path(args.b), args.out, [(Path(x), Path(y)) for x, y in args.pool])
    print(text, end="")
    if args.out is not None:
        print(f"written {args.out}/compare.md and compare.json")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """A quick, visible benchmark: the quick Table III profile (every group, one round), with panels,
    a bar chart and episode videos, and the pictures of one stacked pile."""
    from ssargsim.bench import tables
    from ssargsim.bench.config import HarnessConfig
    from ssargsim.planning.registry import planner_factory
    from ssargsim.sim.scenario import load_scenario
    from ssargsim.sim.scenes import build_cell, generate_scene
    from ssargsim.sim.snapshot import write_scene_snapshot

    planner_factory(args.planner)  # an unknown planner fails here, before --out is created
    library = _library()
    scene = generate_scene(replace(load_scenario("similar-stacked"), counts=(8,)), 0, library)
    write_scene_snapshot(
        scene, build_cell(scene, library), args.out / "scene", seeding.rng(Stream.SNAPSHOT, scene.seed, scene.round)
    )
    print(f"scene pictures in {args.out / 'scene'}")
    report = args.out / "table3"
    rows = tables.write_table3(report, args.planner, tables.profile("quick"), config=replace(HarnessConfig(), video=True))
    print((report / "table3.md").read_text())
    print(f"the report: {report}/table3.md (.csv, .json), the bar chart {report}/table3.png, panels in "
          f"{report}/panels/, episode videos in {report}/runs/{args.planner}/videos/; "
          f"overall C_R {100 * rows['overall']['completion_rate']:.1f} %")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from ssargsim.training.config import TrainConfig  # torch-free: the defaults of `train argnet`

    parser = _Parser(prog="ssargsim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    friction_help = "multiply the objects' sliding friction by this (> 0; default: the scenario's)"

    p = sub.add_parser("objects", help="list the object library")
    p.add_argument("--split", help="only this split (similar, unknown, adversarial, extra)")
    p.add_argument("--decompose", action="store_true", help="run/lookup convex decomposition to show hull counts")
    p.add_argument("--extra", action="append", help="extra object root folder (repeatable)")
    p.set_defaults(func=cmd_objects)

    p = sub.add_parser("scene", help="generate (or replay) a scene and write its camera view")
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument("--scenario", help="group name (scenes/*.toml) or file.toml:group")
    source.add_argument("--replay", type=Path, help="scene.json to rebuild exactly instead of generating")
    p.add_argument("--round", type=_int_at_least(0), default=None, help="round index (default: 0)")
    p.add_argument("--seed", type=_int_at_least(0), default=None, help="base seed (default: the scenario's)")
    p.add_argument("--friction-scale", type=_positive_float, default=None, help=friction_help)
    p.add_argument("--out", type=_out_dir, required=True)
    p.set_defaults(func=cmd_scene)

    p = sub.add_parser("run", help="run the closed-loop benchmark")
    p.add_argument("--scenario", action="append", required=True,
                   help="group name, file.toml:group, or a whole file.toml (repeatable)")
    p.add_argument("--planner", required=True, help="registered planner name (see `ssargsim planners`) or module:Class")
    p.add_argument("--rounds", type=_int_at_least(1), default=None,
                   help="rounds per scenario (default: the scenario's)")
    p.add_argument("--seed", type=_int_at_least(0), default=None)
    p.add_argument("--workers", type=_int_at_least(1), default=1)
    _executor_arguments(p)
    p.add_argument("--friction-scale", type=_positive_float, default=None, help=friction_help)
    p.add_argument("--video", action="store_true", help="write an H.264 MP4 per round and key frames")
    _grasp_weights_argument(p)
    _precision_argument(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", type=_out_dir, required=True)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("data", help="make training and test data in simulation")
    data = p.add_subparsers(dest="data_command", required=True)
    q = data.add_parser("grasps", help="grasp samples in Jacquard's format (resumable)")
    q.add_argument("--objects", choices=("pool", "similar", "unknown"), default="pool",
                   help="pool: similar split + YCB objects in neither split + procedural shapes (train/val by "
                        "object); unknown: test only")
    q.add_argument("--n", type=_int_at_least(1), required=True, help="samples to write (at least)")
    q.add_argument("--view", choices=("workspace", "object"), default="workspace",
                   help="workspace: the paper's 240 x 240 view of the pile region; object: a square of "
                        "--object-view-m around each target")
    q.add_argument("--object-view-m", type=_positive_float, default=0.25, help="side of the object view (m)")
    _scene_data_arguments(q)
    q.set_defaults(func=cmd_data_grasps)
    q = data.add_parser("segmentation", help="instance segmentation of piles in COCO format (resumable)")
    q.add_argument("--objects", choices=("pool", "similar", "unknown", "adversarial"), default="pool",
                   help="pool: the grasp data's training pool, train/val by scene; a split: test only")
    q.add_argument("--arrangement", choices=("adjacent", "stacked", "heaped", "mixed"), default="mixed",
                   help="heaped: stacked piles built as heaps (objects dropped one at a time onto the pile's top)")
    q.add_argument("--n", type=_int_at_least(1), required=True, help="images to write (at least), one a scene")
    _scene_data_arguments(q)
    q.set_defaults(func=cmd_data_segmentation)

    p = sub.add_parser("train", help="train the networks (seeded, checkpointed, resumable)")
    train_sub = p.add_subparsers(dest="train_command", required=True)
    train_defaults = TrainConfig()
    q = train_sub.add_parser("argnet", help="ARG-Net, its Baseline or GR-ConvNet on Jacquard-format data")
    q.add_argument("--model", choices=("argnet", "baseline", "grconvnet"), default="argnet")
    q.add_argument("--data", required=True, help="a folder with train/ and val/ (ssargsim data grasps)")
    q.add_argument("--steps", type=_int_at_least(1), default=train_defaults.steps,
                   help="the schedule's length (the cosine learning rate reaches 0 there)")
    q.add_argument("--minutes", type=_positive_float, default=85.0, help="wall-time limit of this piece")
    q.add_argument("--batch-size", type=_int_at_least(1), default=8)
    q.add_argument("--depth", choices=("stereo", "perfect"), default="stereo")
    q.add_argument("--positive-weight", type=_positive_float, default=train_defaults.positive_weight,
                   help="weight of grasp pixels in the loss's means (1 = plain mean)")
    q.add_argument("--validate-every", type=_int_at_least(1), default=train_defaults.validate_every, help="steps")
    q.add_argument("--threads", type=_int_at_least(1), default=2)
    q.add_argument("--ema-decay", type=_fraction, default=train_defaults.ema_decay,
                   help="validate and keep an exponential moving average of the weights with this decay per "
                        "step, in [0, 1) (e.g. 0.998: about 500 steps); 0 = the last weights")
    q.add_argument("--mask-input", action="store_true",
                   help="not the paper's input: the target's mask as a second channel beside the single-target "
                        "depth (Algorithm 1 hides the target's parts deeper than its mean)")
    _precision_argument(q, "bfloat16: each step's forward pass under CPU autocast (mixed precision; faster on "
                           "CPUs with AMX or AVX-512 BF16); validation in float32")
    q.add_argument("--seed", type=_int_at_least(0), default=0)
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.add_argument("--out", type=_out_dir, required=True)
    q.set_defaults(func=cmd_train_argnet)
    q = train_sub.add_parser("ssnet", help="SS-Net or its Mask R-CNN rival on COCO-format piles")
    q.add_argument("--model", choices=("ssnet", "maskrcnn"), default="ssnet")
    q.add_argument("--data", required=True, help="a folder with annotations/train.json and val.json "
                                                 "(ssargsim data segmentation --objects pool)")
    q.add_argument("--input", choices=("rgb", "rgbd"), default=None, help="network input (default: rgb)")
    q.add_argument("--steps", type=_int_at_least(1), default=None,
                   help="the schedule's length (the cosine learning rate reaches 0 there; default 16000)")
    q.add_argument("--warmup-steps", type=_int_at_least(0), default=None,
                   help="steps of the linear warm-up of the learning rate, fewer than --steps (default 500)")
    q.add_argument("--batch-size", type=_int_at_least(1), default=None, help="frames a step (default 2)")
    q.add_argument("--minutes", type=_positive_float, default=None,
                   help="wall-time limit of this piece, at most 120 (default 110); the same command resumes")
    q.add_argument("--validate-every", type=_int_at_least(1), default=None, help="steps (default 500)")
    q.add_argument("--checkpoint-every", type=_int_at_least(1), default=None,
                   help="steps between checkpoints: a kill loses at most this many (default 50)")
    q.add_argument("--val-images", type=_int_at_least(1), default=None,
                   help="val frames scored at each validation (default 60)")
    q.add_argument("--threads", type=_int_at_least(1), default=None, help="torch threads (default 2)")
    q.add_argument("--seed", type=_int_at_least(0), default=None, help="default 0")
    q.add_argument("--init", default=None, metavar="WEIGHTS",
                   help="start from these weights (a shipped name: ssnet, ssnet_rgbd, maskrcnn, or a file of the same "
                        "--model and --input) instead of random ones; the run has its own schedule")
    _precision_argument(q, "bfloat16: each step's forward pass and losses under CPU autocast (mixed precision; "
                           "faster on CPUs with AMX or AVX-512 BF16); validation in float32")
    q.add_argument("--quiet", action="store_true", help="no progress bar")
    q.add_argument("--out", type=_out_dir, required=True)
    q.set_defaults(func=cmd_train_ssnet)
    q = train_sub.add_parser("export", help="a training run as a small weights file (no optimiser; segmentation in float16; with provenance)")
    q.add_argument("run", help="the --out folder of `ssargsim train argnet` or `ssargsim train ssnet`")
    q.add_argument("--out", required=True, help="the weights file to write, e.g. assets/weights/argnet.pt")
    q.set_defaults(func=cmd_train_export)

    p = sub.add_parser("eval", help="evaluate the networks")
    eval_sub = p.add_subparsers(dest="eval_command", required=True)
    q = eval_sub.add_parser("argnet", help="top-1 Jacquard accuracy of a grasp-network checkpoint")
    q.add_argument("--weights", required=True, help="a last.pt of `ssargsim train argnet`, or 'default' (shipped)")
    q.add_argument("--data", required=True, help="a folder of simulated, Jacquard or Cornell samples (recursive)")
    q.add_argument("--overlays", type=_int_at_least(0), default=12, help="overlay PNGs of the first N images")
    q.add_argument("--depth", choices=("stereo", "perfect"), default=None,
                   help="Jacquard-format depth to read (default: the checkpoint's training depth)")
    q.add_argument("--separate", action="store_true",
                   help="apply Algorithm 1 with each sample's mask first (real Jacquard images; as the cascade does)")
    q.add_argument("--in-mask", action="store_true",
                   help="the best grasp inside each sample's object mask (as the cascade decodes), not over the whole view")
    q.add_argument("--centroid-prior", type=_positive_float, default=None, metavar="S",
                   help="with --in-mask, a variant: quality times a Gaussian around the mask's centroid, "
                        "sigma S times its RMS radius")
    q.add_argument("--threads", type=_int_at_least(1), default=2)
    _precision_argument(q)
    q.add_argument("--out", type=_out_dir, required=True)
    q.set_defaults(func=cmd_eval_argnet)
    q = eval_sub.add_parser("ssnet", help="mean IoU, recall@0.5 and COCO AP of a segmentation network")
    q.add_argument("--weights", required=True,
                   help="a last.pt of `ssargsim train ssnet`, an exported file, or a shipped name: ssnet (= default), "
                        "maskrcnn")
    q.add_argument("--data", required=True, help="a folder of `ssargsim data segmentation` (COCO)")
    q.add_argument("--part", action="append", help="COCO part to score (repeatable; default: all but train)")
    q.add_argument("--max-images", type=_int_at_least(1), default=None, help="at most this many frames a part")
    q.add_argument("--overlays", type=_int_at_least(0), default=12, help="overlay PNGs of the first N frames")
    q.add_argument("--threads", type=_int_at_least(1), default=2)
    _precision_argument(q)
    q.add_argument("--out", type=_out_dir, required=True)
    q.set_defaults(func=cmd_eval_ssnet)

    p = sub.add_parser("segment", help="instance masks of an image (e.g. a RealSense frame) with a segmentation network")
    p.add_argument("--rgb", required=True, help="colour image (8-bit PNG or JPEG)")
    p.add_argument("--depth", help="registered depth: 16-bit PNG (units of --depth-scale m) or float32 TIFF (m)")
    p.add_argument("--depth-scale", type=_positive_float, default=0.001, help="metres a unit of a 16-bit depth PNG")
    p.add_argument("--weights", default="default",
                   help="ssnet (= default) or maskrcnn (shipped), or a weights file")
    p.add_argument("--window", type=_int_at_least(0), nargs=4, metavar=("U0", "V0", "WIDTH", "HEIGHT"),
                   help="the frame window (px) the network sees (default: the weights' rule)")
    p.add_argument("--score-threshold", type=float, default=None, help="keep scores >= this (default: the weights')")
    p.add_argument("--threads", type=_int_at_least(1), default=2)
    _precision_argument(p)
    p.add_argument("--out", type=_out_dir, required=True)
    p.set_defaults(func=cmd_segment)

    p = sub.add_parser("plan", help="the SS-ARGNet cascade on a recorded RGB-D frame: ranked 7-DoF grasps")
    p.add_argument("--rgb", required=True, help="colour image (PNG/JPEG)")
    p.add_argument("--depth", required=True, help="registered depth: 16-bit PNG (units of --depth-scale) or float TIFF (m)")
    p.add_argument("--intrinsics", required=True, help="JSON {K} or {fx, fy, cx, cy}, .npy, .txt or GraspNet meta.mat")
    p.add_argument("--camera-pose", help="T_base_camera: JSON {T}, .npy or .txt (default: grasps in the camera frame)")
    p.add_argument("--table-height", type=float, help="z of the table top in the base frame (m; needs --camera-pose)")
    p.add_argument("--workspace-mask", help="image whose non-zero pixels are the workspace: they bound the network's view, and "
                        "only masks mostly inside it are targets")
    p.add_argument("--depth-scale", type=_positive_float, help="m per depth unit (default: from the .mat, else 0.001)")
    p.add_argument("--segmentation-weights", default="ssnet")
    p.add_argument("--grasp-weights", default="argnet")
    p.add_argument("--verify", action="store_true",
                   help="check the network's grasps against each target's feasible antipodal grasps (ss-argnet-verified)")
    p.add_argument("--threads", type=_int_at_least(1), default=2)
    _precision_argument(p)
    p.add_argument("--out", type=_out_dir, required=True)
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("planners", help="list registered planners")
    p.set_defaults(func=cmd_planners)

    p = sub.add_parser("bench", help="the paper's tables: Table III, Table IV, the collision ablation")
    bench_sub = p.add_subparsers(dest="bench_command", required=True)
    for name, text in (("table3", "one planner on the five Table III groups (default ss-argnet)"),
                       ("table4", "every rival and ablation on the stacked and unknown groups"),
                       ("collision-ablation", "with and without the collision-free strategy on the stacked groups")):
        q = bench_sub.add_parser(name, help=text)
        q.add_argument("--profile", choices=("quick", "paper"), default="quick",
                       help="quick: one round per group at its smallest count; paper: nine rounds per group")
        q.add_argument("--planner", action="append", help="planner(s) to run instead of the defaults (repeatable)")
        q.add_argument("--scenarios", type=Path, metavar="FILE",
                       help="a scenario file holding the groups (default: scenes/table3.toml)")
        q.add_argument("--seed-offset", type=_int_at_least(0), default=0,
                       help="shift every group's seed: 0 = the seeds the project was tuned on")
        q.add_argument("--workers", type=_int_at_least(1), default=1)
        _executor_arguments(q)
        _precision_argument(q)
        _grasp_weights_argument(q)
        if name == "table3":
            q.add_argument("--fail-below", type=_fraction, metavar="C_R",
                           help="exit with status 3 when the overall C_R (a fraction) is below this floor (CI)")
        q.add_argument("--quiet", action="store_true", help="no progress bar")
        q.add_argument("--out", type=_out_dir, required=True)
        q.set_defaults(func=cmd_bench)

    p = sub.add_parser("report", help="a static HTML report (provenance, tables, charts, attempt gallery) of run "
                                      "and bench folders")
    p.add_argument("inputs", nargs="+", metavar="RUN_OR_BENCH_DIR",
                   help="a folder of `ssargsim run` or `ssargsim bench` (repeatable)")
    p.add_argument("--max-attempts", type=_int_at_least(0), default=None,
                   help="attempt cards shown per run and group; the rest are counted (default 24)")
    p.add_argument("--out", type=_out_dir, required=True, help="folder of index.html and media/")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("compare", help="two run folders on the scenes they share: C_R and the paired difference")
    p.add_argument("a", metavar="RUN_A", help="a run folder (the --out of `ssargsim run`, or runs/<planner> of a bench)")
    p.add_argument("b", metavar="RUN_B", help="the run A is set against (e.g. ss-argnet's on the same seeds)")
    p.add_argument("--pool", nargs=2, action="append", default=[], metavar=("RUN_A2", "RUN_B2"),
                   help="two more run folders on other seeds (e.g. another --seed-offset), pooled into A and B "
                        "(repeatable)")
    p.add_argument("--out", type=_out_dir, default=None, help="also write compare.md and compare.json here")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("demo", help="quick benchmark with pictures and video")
    p.add_argument("--planner", default="ss-argnet")
    p.add_argument("--out", type=_out_dir, default="out/demo")
    p.set_defaults(func=cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    _default_gl()
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "scene" and args.replay and {args.round, args.seed, args.friction_scale} != {None}:
        parser.exit(2, "ssargsim scene: error: --replay rebuilds the recorded scene; drop --round, --seed and "
                       "--friction-scale\n")
    try:
        return args.func(args)
    except SsargsimError as error:
        print(f"ssargsim {args.command}: error: {error}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
