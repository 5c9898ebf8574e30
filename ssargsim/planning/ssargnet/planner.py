"""The cascade as benchmark planners: the masks' source and the ablations, each a registered name.

  ss-argnet                SS-Net masks, ARG-Net, the collision-free strategy, 7-DoF grasps
  ss-argnet-no-cf          the same without the strategy: the global quality maximum over all
                           targets (the paper's ablation, Sec. V-D)
  ss-argnet-4dof           top-down grasps only (no normal alignment)
  ss-argnet-fixed-width    the gripper fully open instead of the predicted width
  ss-argnet-oracle-masks   ground-truth masks instead of SS-Net (privileged: the segmentation
                           stage's ceiling)
  ss-argnet-maskrcnn       the Mask R-CNN rival's masks instead of SS-Net's (same ARG-Net and strategy)
  ss-argnet-object-view    ARG-Net trained on, and fed, a square around each target instead of the
                           paper's view of the whole workspace (`argnet_object` weights)
  ss-argnet-rgbd           SS-Net trained on RGB-D (`ssnet_rgbd` weights) instead of the default RGB one
  ss-argnet-centroid       ARG-Net's quality weighted towards the centre of each target's mask
                           (`DecodeConfig.centroid_prior` = 3 RMS radii, chosen on the grasp data's
                           validation objects; a variant, not the paper's)
  ss-argnet-mask-input     ARG-Net fed the target's mask as a second channel beside Algorithm 1's
                           map (`argnet_mask_tools5k` weights; not the paper's input: Algorithm 1
                           flattens the parts of a target below its mean depth, where most grasps
                           of a tool lie)
  ss-argnet-contact        the fingertips kept off the table only down to where they meet the target
                           (`PoseConfig.contact_slack` = 1 cm, as in `ss-argnet-plus`; a variant)
  ss-argnet-tilt-floor     the normal's tilt reduced until the table backs the fingertips off at most
                           5 mm more than a top-down grasp there (`PoseConfig.tilt_floor_slack`; a
                           variant: a tilted grasp near the table otherwise closes above low targets)
  ss-argnet-above-table    the grasp's centre sought only among the mask's pixels 6 mm or more above
                           the table (`CascadeConfig.mask_above_table`; a variant: a mask spilling
                           onto the table otherwise puts grasps beside the object)
  ss-argnet-placement      the three at once: `ss-argnet-contact`, `-tilt-floor` and `-above-table`
  ss-argnet-retry          on a target already failed on, the grasp sought 3 cm or more from the
                           failed grasps (`CascadeConfig.retry_radius`; a variant, not the paper's)
  ss-argnet-verified       ARG-Net's peaks checked against each target's feasible antipodal grasps
                           in the observed depth, the verified ones first (a variant, not the
                           paper's: `ssargsim.planning.ssargnet.verification`)
  ss-argnet-verified-4dof  the same, top-down (the feasible grasps are top-down grasps)
  ss-argnet-verified-4dof-rgbd  the same on the RGB-D SS-Net's masks
  ss-argnet-uncovered      when SS-Net's masks give no grasp, the above-table regions no mask covers
                           become the targets (objects too small for SS-Net, e.g. the 17 mm dice;
                           a variant: `ssargsim.planning.ssargnet.uncovered`)
  ss-argnet-verified-4dof-uncovered  the verified top-down variant with the same fallback
  ss-argnet-plus           the same, the fingertips kept off the table only down to where they meet
                           the target (`PoseConfig.contact_slack`), and the view moved onto a target
                           pushed out of it or to its edge (`CascadeConfig.follow_target`,
                           `follow_margin`), no target pushed off the workspace (`workspace_margin`),
                           and a second check with the fingers 2 mm beside the target where the
                           first finds no grasp (`VerifyConfig.relaxed`), and a third with the pads
                           over a taper for a target already failed on (`after_miss`): every
                           measured change at once
  ss-argnet-plus-balanced  `ss-argnet-plus` with the feasible grasps whose centre lies within 2 cm of the
                           target's centroid across the jaws first (`VerifyConfig.balance_m`)
  ss-argnet-plus-support   `ss-argnet-plus` with the fingertips kept 2 mm above what the depth shows
                           under the fingers' paths beyond 6 mm of the target's mask (the object it
                           rests on, a neighbour: `PoseConfig.support_clearance`, `support_margin`)
  ss-argnet-plus-support-masks  the same, with only the other masks' pixels counted as what the fingers
                           must stay above (SS-Net's neighbours: `CascadeConfig.support_on_masks`)
  ss-argnet-plus-nms       `ss-argnet-plus` without the masks lying more than half inside better-scoring
                           ones (`CascadeConfig.mask_overlap`: duplicates and fragments of one object)
  ss-argnet-plus-no-cf     `ss-argnet-plus` without the collision-free strategy (its ablation)
  ss-argnet-plus-oracle-masks  `ss-argnet-plus` on ground-truth masks (privileged: its segmentation
                           stage's ceiling)
  ss-argnet-plus-rgbd      `ss-argnet-plus` on the RGB-D SS-Net's masks (`ssnet_rgbd` weights)
  ss-argnet-plus-retry     `ss-argnet-plus` with the retry of `ss-argnet-retry`
  ss-argnet-plus-unverified  `ss-argnet-plus` without the check of the peaks against the feasible
                           antipodal grasps (its ablation: the network's peaks as they come)
  ss-argnet-oracle-masks-retry  `ss-argnet-retry` on ground-truth masks (privileged)
The shipped SS-Net and ARG-Net weights are used unless a planner is built with others. torch is imported
when a cascade planner is built, not when the registry loads (listing planners stays light).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from ssargsim.grasp import Grasp
from ssargsim.perception.grasping.antipodal import AntipodalConfig
from ssargsim.planning.config import CascadeConfig, PoseConfig, UncoveredConfig, VerifyConfig
from ssargsim.planning.context import PlannerContext
from ssargsim.planning.observation import Feedback, Observation, Privilege
from ssargsim.planning.pose import Fingers
from ssargsim.planning.registry import register_planner
from ssargsim.planning.strategy import failed_surface_point

if TYPE_CHECKING:
    from ssargsim.perception.grasping.weights import GraspNetwork
    from ssargsim.planning.ssargnet.cascade import Frame


class Segmenter(Protocol):
    """One boolean mask per object of an observation: (K, H, W) on its pixel grid."""

    def masks(self, observation: Observation) -> np.ndarray:
        ...


class GroundTruthSegmenter:
    """The ground-truth masks of the objects still in play (needs Privilege.GROUND_TRUTH)."""

    def masks(self, observation: Observation) -> np.ndarray:
        truth = observation.ground_truth
        return np.stack([truth.segmentation == k for k in truth.object_ids]) if truth.object_ids else \
            np.zeros((0, *observation.depth.shape), bool)


class SSNetSegmenter:
    """A segmentation network's masks of an observation (SS-Net, or the Mask R-CNN rival with
    `weights="maskrcnn"`; RGB, plus the robust depth for an RGB-D network), the detections scoring
    at least `score_threshold` (0–1), run at `precision` (float32 or bfloat16)."""

    def __init__(self, weights: str | Path = "ssnet", score_threshold: float = 0.5, precision: str = "float32") -> None:
        from ssargsim.perception.segmentation.weights import load_segmentation_network, resolve_segmentation_weights

        self.network = load_segmentation_network(resolve_segmentation_weights(str(weights)), precision)
        self.score_threshold = score_threshold

    @property
    def weights(self) -> dict[str, Path]:
        """The segmentation network's file (the harness records its digest)."""
        return {"segmentation": self.network.path} if self.network.path is not None else {}

    def masks(self, observation: Observation) -> np.ndarray:
        return self.network.segment(observation.rgb, observation.depth,
                                    score_threshold=self.score_threshold).masks.masks


def observation_frame(observation: Observation) -> "Frame":
    """The cascade's frame of a benchmark observation (the workspace known)."""
    from ssargsim.planning.ssargnet.cascade import Frame

    return Frame(observation.rgb, observation.depth, observation.K, observation.T_base_camera,
                 observation.workspace_center, observation.workspace_half_extents)


class CascadePlanner:
    """SS-ARGNet's planning cycle on a segmenter's masks and a grasp network."""

    privileges: frozenset[Privilege] = frozenset()

    def __init__(self, segmenter: Segmenter, context: PlannerContext | None = None,
                 config: CascadeConfig = CascadeConfig(), grasp_weights: str | Path = "argnet",
                 network: "GraspNetwork | None" = None) -> None:
        from ssargsim.perception.grasping.weights import load_grasp_network, resolve_weights

        self.context = context or PlannerContext()
        self.config = config
        self.segmenter = segmenter
        chosen = resolve_weights(self.context.chosen_grasp_weights(grasp_weights))
        self.network = network or load_grasp_network(chosen, self.context.precision)
        self._fingers = Fingers.of(self.context)
        self._misses: list[np.ndarray] = []

    @property
    def weights(self) -> dict[str, Path]:
        """The files of the networks it runs, by role (the harness records their digests)."""
        grasp = {"grasp": self.network.path} if self.network.path is not None else {}
        return {**getattr(self.segmenter, "weights", {}), **grasp}

    def feedback(self, feedback: Feedback) -> None:
        """Harness hook: remembers where (base frame) an executed grasp failed, so that a target
        failed on `config.give_up_after` times goes to the back of the order."""
        if (point := failed_surface_point(feedback)) is not None:
            self._misses.append(point)

    def plan(self, observation: Observation) -> Iterator[Grasp]:
        """Ranked 7-DoF grasps, each computed when drawn (`iter_cascade`), carrying `info["timing"]`
        (seconds per stage to it, `response`). The masks are made at the call."""
        from ssargsim.planning.ssargnet.cascade import iter_cascade

        start = time.perf_counter()
        masks = self.segmenter.masks(observation)
        segmentation_s = time.perf_counter() - start
        return iter_cascade(observation_frame(observation), masks, self.network, self.config, self._fingers,
                            segmentation_s, self._misses)


def _ss_argnet(config: CascadeConfig, segmentation: str = "ssnet", grasp: str = "argnet") -> type[CascadePlanner]:
    """A cascade planner class on the masks of the `segmentation` weights and the grasps of the
    `grasp` weights (shipped names or files), with `config` as its default configuration."""

    class SSARGNet(CascadePlanner):
        dof = 7 if config.pose.align_normal else 4

        def __init__(self, context: PlannerContext | None = None, config: CascadeConfig = config,
                     grasp_weights: str | Path = grasp, segmentation_weights: str | Path = segmentation,
                     network: "GraspNetwork | None" = None) -> None:
            context = context or PlannerContext()
            super().__init__(SSNetSegmenter(segmentation_weights, config.score_threshold, context.precision),
                             context, config, grasp_weights, network)

    return SSARGNet


SSARGNetPlanner = register_planner("ss-argnet")(_ss_argnet(CascadeConfig()))
NoCollisionFreePlanner = register_planner("ss-argnet-no-cf")(_ss_argnet(CascadeConfig(collision_free=False)))
TopDownPlanner = register_planner("ss-argnet-4dof")(_ss_argnet(CascadeConfig(pose=PoseConfig(align_normal=False))))
FixedWidthPlanner = register_planner("ss-argnet-fixed-width")(_ss_argnet(CascadeConfig(fixed_width=True)))
MaskRCNNMasksPlanner = register_planner("ss-argnet-maskrcnn")(_ss_argnet(CascadeConfig(), segmentation="maskrcnn"))
ObjectViewPlanner = register_planner("ss-argnet-object-view")(_ss_argnet(CascadeConfig(), grasp="argnet_object"))
RGBDMasksPlanner = register_planner("ss-argnet-rgbd")(_ss_argnet(CascadeConfig(), segmentation="ssnet_rgbd"))
CentroidPlanner = register_planner("ss-argnet-centroid")(_ss_argnet(CascadeConfig(
    decode=replace(CascadeConfig().decode, centroid_prior=3.0))))
MaskInputPlanner = register_planner("ss-argnet-mask-input")(_ss_argnet(CascadeConfig(), grasp="argnet_mask_tools5k"))
CONTACT_SLACK = 0.01
"""m: the fingertips clear the table down to the predicted width less this (set before measuring)."""
ContactPlanner = register_planner("ss-argnet-contact")(
    _ss_argnet(CascadeConfig(pose=PoseConfig(contact_slack=CONTACT_SLACK))))
TILT_FLOOR_SLACK = 0.005
"""m: the depth along the approach a tilt may cost at the table beyond a top-down grasp's (a fifth
of the 25 mm grasp depth; set before any run, not tuned)."""
TiltFloorPlanner = register_planner("ss-argnet-tilt-floor")(
    _ss_argnet(CascadeConfig(pose=PoseConfig(tilt_floor_slack=TILT_FLOOR_SLACK))))
MASK_ABOVE_TABLE = UncoveredConfig.min_height
"""m: the uncovered fallback's height above the table, set there from the bare table's robust depth
(within 1.8 mm at the 99.9th percentile; not tuned here)."""
AboveTablePlanner = register_planner("ss-argnet-above-table")(
    _ss_argnet(CascadeConfig(mask_above_table=MASK_ABOVE_TABLE)))
PlacementPlanner = register_planner("ss-argnet-placement")(_ss_argnet(CascadeConfig(
    mask_above_table=MASK_ABOVE_TABLE, pose=PoseConfig(contact_slack=CONTACT_SLACK, tilt_floor_slack=TILT_FLOOR_SLACK))))
RETRY_RADIUS = 0.03
"""m: wider than the 2F-85's 22 mm pads, so a retry's pads do not land where the failed ones did
(set before any run, not tuned)."""
RetryPlanner = register_planner("ss-argnet-retry")(_ss_argnet(CascadeConfig(retry_radius=RETRY_RADIUS)))
VerifiedPlanner = register_planner("ss-argnet-verified")(_ss_argnet(CascadeConfig(verify=VerifyConfig())))
_VERIFIED_TOP_DOWN = CascadeConfig(verify=VerifyConfig(), pose=PoseConfig(align_normal=False))
VerifiedTopDownPlanner = register_planner("ss-argnet-verified-4dof")(_ss_argnet(_VERIFIED_TOP_DOWN))
VerifiedTopDownRGBDPlanner = register_planner("ss-argnet-verified-4dof-rgbd")(
    _ss_argnet(_VERIFIED_TOP_DOWN, segmentation="ssnet_rgbd"))
UncoveredPlanner = register_planner("ss-argnet-uncovered")(_ss_argnet(CascadeConfig(uncovered=UncoveredConfig())))
VerifiedTopDownUncoveredPlanner = register_planner("ss-argnet-verified-4dof-uncovered")(
    _ss_argnet(replace(_VERIFIED_TOP_DOWN, uncovered=UncoveredConfig())))
_PLUS = replace(_VERIFIED_TOP_DOWN, verify=VerifyConfig(relaxed=AntipodalConfig(opening_margin=0.002),
                                                        after_miss=AntipodalConfig(opening_margin=0.002, parallel=0.5)),
               uncovered=UncoveredConfig(),
               pose=PoseConfig(align_normal=False, contact_slack=CONTACT_SLACK), follow_target=True,
               follow_margin=0.055, workspace_margin=0.05)
PlusPlanner = register_planner("ss-argnet-plus")(_ss_argnet(_PLUS))
PlusBalancedPlanner = register_planner("ss-argnet-plus-balanced")(
    _ss_argnet(replace(_PLUS, verify=replace(_PLUS.verify, balance_m=0.02))))
_PLUS_SUPPORT = replace(_PLUS, pose=replace(_PLUS.pose, support_clearance=0.002, support_margin=0.006))
PlusSupportPlanner = register_planner("ss-argnet-plus-support")(_ss_argnet(_PLUS_SUPPORT))
PlusSupportMasksPlanner = register_planner("ss-argnet-plus-support-masks")(
    _ss_argnet(replace(_PLUS_SUPPORT, support_on_masks=True)))
PlusDistinctMasksPlanner = register_planner("ss-argnet-plus-nms")(_ss_argnet(replace(_PLUS, mask_overlap=0.5)))
PlusNoCollisionFreePlanner = register_planner("ss-argnet-plus-no-cf")(_ss_argnet(replace(_PLUS, collision_free=False)))
PlusRGBDPlanner = register_planner("ss-argnet-plus-rgbd")(_ss_argnet(_PLUS, segmentation="ssnet_rgbd"))
PlusUnverifiedPlanner = register_planner("ss-argnet-plus-unverified")(_ss_argnet(replace(_PLUS, verify=None)))
PlusRetryPlanner = register_planner("ss-argnet-plus-retry")(_ss_argnet(replace(_PLUS, retry_radius=RETRY_RADIUS)))


def _oracle_masks(config: CascadeConfig) -> type[CascadePlanner]:
    """A cascade planner class on ground-truth masks (privileged: the ceiling of the segmentation
    stage) with `config` as its default configuration."""

    class OracleMasks(CascadePlanner):
        privileges = frozenset({Privilege.GROUND_TRUTH})
        dof = 7 if config.pose.align_normal else 4

        def __init__(self, context: PlannerContext | None = None, config: CascadeConfig = config,
                     grasp_weights: str | Path = "argnet", network: "GraspNetwork | None" = None) -> None:
            super().__init__(GroundTruthSegmenter(), context, config, grasp_weights, network)

    return OracleMasks


OracleMasksPlanner = register_planner("ss-argnet-oracle-masks")(_oracle_masks(CascadeConfig()))
PlusOracleMasksPlanner = register_planner("ss-argnet-plus-oracle-masks")(_oracle_masks(_PLUS))
RetryOracleMasksPlanner = register_planner("ss-argnet-oracle-masks-retry")(
    _oracle_masks(CascadeConfig(retry_radius=RETRY_RADIUS)))
