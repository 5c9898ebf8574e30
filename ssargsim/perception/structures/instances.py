"""Object instances of one image: masks, boxes, scores and optional labels, N of each."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ssargsim.errors import InputError
from ssargsim.perception.structures.boxes import Boxes
from ssargsim.perception.structures.masks import BitMasks


@dataclass(frozen=True)
class Instances:
    """N instances of one H x W image (pixels): masks (N, H, W), boxes (N, 4) xyxy, scores (N,) in
    [0, 1] (1 for ground truth) and optionally integer labels (N,). Arrays are read-only copies."""

    masks: BitMasks
    boxes: Boxes
    scores: np.ndarray
    labels: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.masks, BitMasks) or not isinstance(self.boxes, Boxes):
            raise InputError(f"Instances: expected BitMasks and Boxes, got {type(self.masks).__name__} and "
                             f"{type(self.boxes).__name__}")
        n = len(self.masks)
        scores = np.array(self.scores, dtype=float).reshape(-1)
        if len(self.boxes) != n or scores.shape != (n,):
            raise InputError(f"Instances: {n} masks, {len(self.boxes)} boxes and {scores.size} scores; give one "
                             f"of each per instance")
        if not np.all(np.isfinite(scores)):
            raise InputError("Instances: scores must be finite")
        scores.flags.writeable = False
        object.__setattr__(self, "scores", scores)
        if self.labels is not None:
            labels = np.array(self.labels).reshape(-1)
            if labels.shape != (n,) or not (np.issubdtype(labels.dtype, np.integer) or labels.size == 0):
                raise InputError(f"Instances: labels must be {n} integers, got {np.shape(self.labels)} "
                                 f"{labels.dtype}")
            labels = labels.astype(np.int64)
            labels.flags.writeable = False
            object.__setattr__(self, "labels", labels)

    @classmethod
    def empty(cls, height: int, width: int) -> Instances:
        """No instances in an H x W image."""
        return cls(BitMasks(np.zeros((0, height, width), bool)), Boxes(np.zeros((0, 4))), np.zeros(0))

    @property
    def image_size(self) -> tuple[int, int]:
        """(H, W) px."""
        return self.masks.image_size

    def __len__(self) -> int:
        return len(self.masks)

    def __getitem__(self, index: int | slice | np.ndarray) -> Instances:
        """The instances selected by an int (kept as one instance), a slice, an index or a boolean array."""
        rows = np.atleast_1d(index) if isinstance(index, int) else index
        labels = None if self.labels is None else self.labels[rows]
        return Instances(self.masks[rows], self.boxes[rows], self.scores[rows], labels)

    def sorted(self) -> Instances:
        """The instances by descending score (ties keep their order)."""
        return self[np.argsort(-self.scores, kind="stable")]
