"""Configuration of the built-in planners (frozen; metres, radians)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ssargsim.errors import ConfigError
from ssargsim.perception.grasping.antipodal import AntipodalConfig
from ssargsim.perception.grasping.config import DecodeConfig
from ssargsim.sim.robot import GRIPPER_MAX_WIDTH


@dataclass(frozen=True)
class OracleConfig:
    """Geometry of the antipodal search (metres, radians)."""

    stride: int = 2
    """Pixel stride when back-projecting the depth image."""
    min_points: int = 30
    normal_radius: float = 0.02
    max_tilt: float = np.deg2rad(30.0)
    """Largest angle between the approach and straight down."""
    low_object_height: float = 0.035
    """Objects whose top is below this (m) are approached straight down."""
    n_angles: int = 18
    """Closing directions tried in [0, pi)."""
    pad_half_width: float = 0.011
    """Half width of a finger pad across the closing direction."""
    pad_height: float = 0.035
    """Length of a finger pad along the approach (m)."""
    finger_thickness: float = 0.012
    width_clearance: float = 0.004
    """Added to the measured object width to give the grasp width."""
    max_width: float = GRIPPER_MAX_WIDTH - 0.006
    """Widest object the oracle grasps (the opening is then clipped to the stroke)."""
    grasp_depths: tuple[float, ...] = (0.025, 0.045, 0.07)
    """How far below the top surface the TCP may go (along the approach)."""
    table_clearance: float = 0.0015
    """Fingertips stay this far above the table."""
    max_candidates: int = 8
    """Grasps `oracle-geometric` returns per cycle."""
    candidates_per_object: int = 3
    """Grasps per object in `oracle-geometric`'s list, and per object and turn in `oracle`'s."""
    rollouts: int = 16
    """Candidates `oracle` rolls out per cycle, at most (also the most it computes per object)."""
    centre_offsets: tuple[float, ...] = (0.0, -0.2, 0.2, -0.35, 0.35)
    """Grasp centres along the object's long axis, as fractions of its length."""
    comfortable_width: float = 0.07
    near_stroke_penalty: float = 0.5
    """Quality lost, linearly from `comfortable_width` to the full stroke (a fraction)."""
    offset_weight: float = 0.3
    """Quality lost by a grasp at the object's rim rather than over its centre."""
    give_up_after: int = 2
    """Failed attempts on an object before it is tried only when nothing else is left."""

    def __post_init__(self) -> None:
        for name in ("stride", "min_points", "n_angles", "max_candidates", "candidates_per_object", "rollouts", "give_up_after"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"OracleConfig.{name} = {value!r}; it must be an integer >= 1")
        for name in ("normal_radius", "pad_half_width", "pad_height", "finger_thickness", "max_width", "comfortable_width"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"OracleConfig.{name} = {getattr(self, name)!r}; it must be > 0 m")
        if not 0.0 <= self.max_tilt <= np.pi / 2:
            raise ConfigError(f"OracleConfig.max_tilt = {self.max_tilt}; it must be in [0, pi/2] rad")
        if not self.grasp_depths or min(self.grasp_depths) <= 0.0:
            raise ConfigError(f"OracleConfig.grasp_depths = {self.grasp_depths}; give depths > 0 m")
        if self.max_width > GRIPPER_MAX_WIDTH:
            raise ConfigError(f"OracleConfig.max_width = {self.max_width}; the 2F-85 opens {GRIPPER_MAX_WIDTH} m at most")


@dataclass(frozen=True)
class PoseConfig:
    """The conversion of an image grasp to a 7-DoF grasp (`ssargsim.planning.pose`; metres, radians)."""

    align_normal: bool = True
    """Approach along the surface normal (Eq. 13–14); False gives top-down (4-DoF) grasps."""
    normal_radius: float = 0.03
    """Points within this distance of the grasp point fit the normal."""
    normal_window: int = 48
    """Half size (px) of the frame patch around the centre whose points may fit the normal."""
    depth_window: int = 2
    """Half size (px) of the window whose median valid depth is the centre's depth."""
    max_tilt: float = np.deg2rad(30.0)
    """Largest angle between the approach and straight down."""
    min_width: float = 0.0
    """The narrowest opening (m) a grasp is given; a predicted width below it is raised to it.
    0 (none) by default: a 6 cm floor gave 33.3 against 32.7 % on 20 tuning rounds (offset 0)."""
    grasp_depth: float = 0.025
    """How far the TCP goes beyond the grasp point along the approach (m)."""
    table_clearance: float = 0.002
    """Fingertips stay this far above the table."""
    contact_slack: float | None = None
    """None: the fingertips clear the table over the whole closing motion, down to closed. A
    value (m; a variant, not the paper's): only down to the predicted width less this, where the
    fingers meet the target (how the oracle places its grasps); they may touch the table if it is
    narrower still."""
    table_height: float | None = 0.0
    """The table top's z in the base frame (m; the cell's is 0); None: no table is known (a frame
    planned in the camera's frame), the fingertips are not kept off one."""
    tilt_floor_slack: float | None = None
    """None: the normal's tilt is kept whatever the table costs (as the paper). A value (m; a
    variant, not the paper's): a tilted approach whose fingertips the table backs off more than
    this further than a top-down one at the same point is tilted back towards straight down
    until it is not (a tilt turns the fingers' lateral offset into height, and the backed-off
    grasp then closes above a low target)."""
    support_clearance: float | None = None
    """With the target's mask (a variant, not the paper's): the fingertips also stay this far (m)
    above the highest surface outside the mask under the fingers' paths, the two strips one pad
    wide from the open fingers' outer faces to where they meet the target (the width less
    `contact_slack`, or closed); a neighbour, or the object the target rests on, then stops the
    fingers instead of being pinched with it. None: only the table (as the paper)."""
    support_pinch: float = 0.01
    """With `support_clearance`: surfaces less than this (m) below the grasp point are taken for
    the target itself (a mask short of its edge), not for a support, so the fingertips always
    reach at least this far below it."""
    support_margin: float = 0.0
    """With `support_clearance`: pixels within this distance (m) of the target's mask are not
    counted (the target's own sides beyond a mask short of its edge)."""
    pad_width: float = AntipodalConfig.pad_width
    """The fingers' width across the closing direction (m; the labeller's, `AntipodalConfig`)."""
    finger_thickness: float = AntipodalConfig.finger_thickness
    """A finger's thickness along the closing direction, outside its pad (m)."""

    def __post_init__(self) -> None:
        if self.table_height is not None and not isinstance(self.table_height, (int, float)):
            raise ConfigError(f"PoseConfig.table_height = {self.table_height!r}; give metres or None")
        if not isinstance(self.align_normal, bool):
            raise ConfigError(f"PoseConfig.align_normal = {self.align_normal!r}; it must be True or False")
        for name in ("normal_window", "depth_window"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f"PoseConfig.{name} = {value!r}; it must be an integer >= 0 px")
        if not 0.0 <= self.min_width <= GRIPPER_MAX_WIDTH:
            raise ConfigError(f"PoseConfig.min_width = {self.min_width!r}; it must be in [0, {GRIPPER_MAX_WIDTH}] m")
        for name in ("contact_slack", "tilt_floor_slack"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0.0):
                raise ConfigError(f"PoseConfig.{name} = {value!r}; give metres >= 0 or None")
        if not self.normal_radius > 0.0 or self.grasp_depth < 0.0 or self.table_clearance < 0.0:
            raise ConfigError(f"PoseConfig: normal_radius > 0 and grasp_depth, table_clearance >= 0 m; got {self}")
        if self.support_clearance is not None and not (
                isinstance(self.support_clearance, (int, float)) and self.support_clearance >= 0.0):
            raise ConfigError(f"PoseConfig.support_clearance = {self.support_clearance!r}; give metres >= 0 or None")
        if not (self.pad_width > 0.0 and self.finger_thickness > 0.0 and self.support_pinch >= 0.0
                and self.support_margin >= 0.0):
            raise ConfigError(f"PoseConfig: pad_width, finger_thickness > 0 and support_pinch, support_margin >= 0 m; got {self}")
        if not 0.0 <= self.max_tilt <= np.pi / 2:
            raise ConfigError(f"PoseConfig.max_tilt = {self.max_tilt}; it must be in [0, pi/2] rad")


@dataclass(frozen=True)
class VerifyConfig:
    """How the verified variant (`ssargsim.planning.ssargnet.verification`) checks the network's
    peaks against the target's feasible antipodal grasps (view pixels, radians)."""

    antipodal: AntipodalConfig = field(default_factory=AntipodalConfig)
    match_px: float = 6.0
    """A peak matches a feasible grasp whose centre lies within this many view pixels."""
    match_angle: float = np.deg2rad(20.0)
    """...and whose closing direction differs by less than this (rad)."""
    min_distance: int = 10
    """Feasible grasps ranked by quality are kept at least this far apart (view px)."""
    relaxed: AntipodalConfig | None = None
    """Where no grasp of a target is feasible with `antipodal`, the analysis is repeated with these
    looser settings before the network's unverified peaks are taken: e.g. the open fingers 2 mm
    beside the target (`opening_margin`) for a target nearly as wide as the stroke (the 79 mm
    sponge for the 2F-85's 85 mm). None: no second pass."""
    after_miss: AntipodalConfig | None = None
    """For a target a grasp has already failed near in this episode (`CascadeConfig.miss_radius`),
    where neither pass above finds a grasp, a third pass with these settings: e.g. pads over a
    tapering part (`parallel` = 0.5), which gives off-centre chords of a disc wider than the
    stroke (the 85.6 mm tuna can) but, taken at the first attempt, worse grasps of flat tools
    than the network's own peaks. None: no third pass."""
    balance_m: float | None = None
    """Feasible grasps whose centre lies within this distance (m) of the target's centroid across
    the jaws (the lever arm of the target's weight about the closing axis, seen from above) come
    before the others, each group ranked as below: a slender tool held near an end swings out of
    the pads when lifted. None: no preference."""

    def __post_init__(self) -> None:
        if not (self.match_px > 0 and 0 < self.match_angle <= np.pi / 2 and self.min_distance >= 1):
            raise ConfigError(f"VerifyConfig: match_px > 0, match_angle in (0, pi/2], min_distance >= 1; got {self}")
        if self.balance_m is not None and not self.balance_m > 0:
            raise ConfigError(f"VerifyConfig.balance_m = {self.balance_m!r}; give a distance > 0 m or None")
        for name in ("relaxed", "after_miss"):
            if getattr(self, name) is not None and not isinstance(getattr(self, name), AntipodalConfig):
                raise ConfigError(f"VerifyConfig.{name} = {getattr(self, name)!r}; give an AntipodalConfig or None")


@dataclass(frozen=True)
class UncoveredConfig:
    """Targets from the depth where segmentation found none (`ssargsim.planning.ssargnet.uncovered`):
    the above-table regions of the workspace no mask covers (metres in the base frame, whose
    z = 0 is the table top; frame pixels)."""

    min_height: float = 0.006
    """A point is above the table when higher than this; the robust depth of the bare table lies
    within 1.8 mm of z = 0 at the 99.9th percentile (two Table III scenes)."""
    workspace_margin: float = 0.05
    """The search covers the pile region grown by this much on each side (objects pushed off
    the pile stay in reach; the bin stays out)."""
    mask_margin_px: int = 7
    """Pixels this close to a mask belong to it (its border is not a target of its own)."""
    min_pixels: int = 200
    """Regions with fewer pixels are noise or slivers (the 17 mm dice covers about 420)."""

    def __post_init__(self) -> None:
        if not (self.min_height > 0.0 and self.workspace_margin >= 0.0):
            raise ConfigError(f"UncoveredConfig: min_height > 0 m and workspace_margin >= 0 m; got {self}")
        for name in ("mask_margin_px", "min_pixels"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < (0 if name == "mask_margin_px" else 1):
                raise ConfigError(f"UncoveredConfig.{name} = {value!r}; it must be an integer "
                                  f"{'>= 0' if name == 'mask_margin_px' else '>= 1'}")


@dataclass(frozen=True)
class CascadeConfig:
    """The SS-ARGNet cascade (`ssargsim.planning.ssargnet.cascade`) and its ablations."""

    collision_free: bool = True
    """The collision-free strategy: targets in height order, the highest first (Sec. V-D). False:
    every target at once and the global maximum of quality (the paper's ablation)."""
    height_band: float | None = None
    """With the strategy, height traded against grasp quality (a variant, not the paper's): the
    targets within this height (m) below the highest one left form its layer (`strategy.
    height_layers`); every target of a layer goes to the network and the layer's grasps are ranked
    by quality, before any grasp of the next layer. None: strictly the highest target first, as
    the paper; a band taller than the pile leaves only the given-up targets' order, as the ablation."""
    support_on_masks: bool = False
    """With `pose.support_clearance`: only the other masks' pixels count as what the fingers must
    stay above (the segmented neighbours and the object the target rests on), not every pixel
    outside the target's mask (a variant, not the paper's)."""
    fixed_width: bool = False
    """Open the gripper fully instead of to the predicted width (ablation)."""
    mask_above_table: float | None = None
    """None: the grasp's centre may be any pixel of the target's mask (as the paper). A height (m;
    a variant): only the mask's pixels whose points stand at least this high above the table
    (`pose.table_height`) are searched for the peak, the whole mask if none is left, so a mask
    spilling onto the table does not put the grasp beside the object."""
    pose: PoseConfig = field(default_factory=PoseConfig)
    """`PoseConfig(align_normal=False)` gives the top-down (4-DoF) ablation."""
    normal_on_target: bool = True
    """Fit the surface normal (Eq. 13–14) to the target's own masked points; False: to every
    point near the grasp centre, neighbours and table included."""
    decode: DecodeConfig = field(default_factory=lambda: DecodeConfig(max_grasps=3, threshold=0.05))
    """Peaks per target and the lowest quality kept."""
    verify: VerifyConfig | None = None
    """Check the peaks against the target's feasible antipodal grasps in the observed depth
    (`ssargsim.planning.ssargnet.verification`; a variant, not the paper's); None: as the paper."""
    follow_target: bool = False
    """A target not inside the network's view of the workspace with `follow_margin` to spare
    (pushed off the pile, or at the view's edge) is fed in the square of the same side moved onto
    it (`view.following_view`; a variant, not the paper's); False: as the paper (the part outside
    the view is never grasped)."""
    follow_margin: float = 0.0
    """Room (m, at the target's depth) the view must hold around a target before `follow_target`
    leaves it in place: 0.055, the 2F-85's half stroke and a finger, keeps the open fingers in the
    view, where the network and the check see them."""
    workspace_margin: float | None = None
    """Targets whose points' median lies farther than this outside the workspace (m, base frame)
    are not grasped: pushed off the pile region, the benchmark counts them lost (5 cm beyond it).
    Needs the frame's workspace. None: every target, as the paper."""
    uncovered: UncoveredConfig | None = None
    """When the masks give no grasp, plan on the above-table regions no mask covers (objects the
    segmentation network missed; a variant, not the paper's); None: as the paper (no grasp)."""
    max_targets: int = 6
    """Targets given to the grasp network per cycle, at most (in strategy order)."""
    max_grasps: int = 3
    """Grasps offered per cycle, best first (the executor draws them until one is reachable).
    With the strategy each is computed only when drawn (`iter_cascade`): a target gives about one
    peak, so each further grasp costs about one forward pass, spent only if the ones before were
    unreachable. In the paper-profile Table III at 8 (1105 attempts) the executor never went past
    the third candidate, and on the portable piles (1116 attempts) past the first three times."""
    give_up_after: int | None = 2
    """Failed grasps near a target (this episode) after which it goes to the back of the order,
    tried only when nothing else is left (with or without the strategy); None: no memory, as in
    the paper. The robot knows where it grasped and whether it holds something, not which
    object it touched: a failure counts for the targets within `miss_radius` of its surface point.
    Before it, a target missed five times or more was taken 5 % of the time (307 attempts of
    Table III's 1105). Tuning seeds (offset 0, paper profile): C_R 27.2 % without, 27.9 % with it."""
    miss_radius: float = 0.02
    """How near (m) a failed grasp's surface point lies to a target's points to count as its failure."""
    retry_radius: float | None = None
    """On a target failed on: its mask's pixels whose points lie within this distance (m, base
    frame) of a failed grasp's surface point are left out of the peak search, so the retry is a
    new grasp, not the one that failed (a variant, not the paper's); where that leaves no peak,
    the whole mask. None: as the paper, the best peak again."""
    min_mask_pixels: int = 150
    """Masks with fewer valid-depth pixels are dropped (frame pixels)."""
    mask_overlap: float | None = None
    """A mask of which more than this fraction lies inside masks before it in the segmenter's
    order (SS-Net's: best score first) is dropped: duplicates and fragments of one object, which
    the strategy would otherwise take as targets of their own (a variant, not the paper's).
    None: every mask, as the paper."""
    height_stride: int = 2
    """Pixel stride of the point cloud that measures the objects' heights."""
    score_threshold: float = 0.2
    """Segmentation detections kept at or above this score (0–1). Thin and flat objects (forks,
    markers, plates) score 0.1–0.25 with the shipped SS-Net; at 0.5 they were never segmented and
    the round spent its budget on empty cycles. Chosen on the quick profile's tuning seeds (offset
    0): C_R 23.9 % at 0.5, 26.5 % at 0.2, 26.1 % at 0.1 (one round per group)."""

    def __post_init__(self) -> None:
        if isinstance(self.score_threshold, bool) or not 0.0 <= self.score_threshold <= 1.0:
            raise ConfigError(f"CascadeConfig.score_threshold = {self.score_threshold!r}; it must be in [0, 1]")
        for name in ("collision_free", "fixed_width", "normal_on_target", "follow_target", "support_on_masks"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"CascadeConfig.{name} = {getattr(self, name)!r}; it must be True or False")
        if self.give_up_after is not None and (isinstance(self.give_up_after, bool) or not isinstance(self.give_up_after, int)
                                               or self.give_up_after < 1):
            raise ConfigError(f"CascadeConfig.give_up_after = {self.give_up_after!r}; give an integer >= 1 or None")
        for name in ("retry_radius", "mask_above_table"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0.0):
                raise ConfigError(f"CascadeConfig.{name} = {value!r}; give metres > 0 or None")
        if not self.miss_radius > 0.0:
            raise ConfigError(f"CascadeConfig.miss_radius = {self.miss_radius!r}; it must be > 0 m")
        if not (isinstance(self.follow_margin, (int, float)) and self.follow_margin >= 0.0):
            raise ConfigError(f"CascadeConfig.follow_margin = {self.follow_margin!r}; give metres >= 0")
        if self.workspace_margin is not None and not (
                isinstance(self.workspace_margin, (int, float)) and self.workspace_margin >= 0.0):
            raise ConfigError(f"CascadeConfig.workspace_margin = {self.workspace_margin!r}; give metres >= 0 or None")
        if self.height_band is not None and not (
                isinstance(self.height_band, (int, float)) and not isinstance(self.height_band, bool)
                and self.height_band >= 0.0):
            raise ConfigError(f"CascadeConfig.height_band = {self.height_band!r}; give metres >= 0 or None")
        if self.height_band is not None and not self.collision_free:
            raise ConfigError("CascadeConfig.height_band needs collision_free=True (it groups the strategy's "
                              "height order); set height_band=None for the ablation")
        if self.mask_overlap is not None and not 0.0 < self.mask_overlap < 1.0:
            raise ConfigError(f"CascadeConfig.mask_overlap = {self.mask_overlap!r}; give a fraction in (0, 1) or None")
        for name in ("max_targets", "max_grasps", "min_mask_pixels", "height_stride"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"CascadeConfig.{name} = {value!r}; it must be an integer >= 1")
