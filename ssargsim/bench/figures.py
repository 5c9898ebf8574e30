"""Report figures: C_R per group and planner as a bar chart with its 95 % intervals.

Drawn with matplotlib's Agg backend (no display needed), written as PNG.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ssargsim.errors import InputError


def completion_bars(results: Mapping[str, Mapping[str, Mapping[str, Any]]], path: Path, title: str,
                    paper: Mapping[str, float] | None = None) -> Path:
    """Bars of C_R (%) for planner -> group -> summary, with cluster-bootstrap 95 % intervals as
    error bars and, if given, the paper's value per group as a black tick. Returns `path`."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot

    planners = list(results)
    if not planners:
        raise InputError("completion_bars: no planner results to draw")
    groups = list(dict.fromkeys(g for rows in results.values() for g in rows))
    width = 0.8 / len(planners)
    figure, axes = pyplot.subplots(figsize=(max(6.0, 1.6 * len(groups) + 1.0), 4.0), dpi=120)
    x = np.arange(len(groups))
    for k, planner in enumerate(planners):
        rows = results[planner]
        rate = np.array([100 * (rows[g]["completion_rate"] or 0.0) if g in rows else np.nan for g in groups])
        low = np.array([100 * rows[g]["completion_rate_ci95"][0] if g in rows else np.nan for g in groups])
        high = np.array([100 * rows[g]["completion_rate_ci95"][1] if g in rows else np.nan for g in groups])
        axes.bar(x + (k - (len(planners) - 1) / 2) * width, rate, width, label=planner,
                 yerr=np.vstack([rate - low, high - rate]), capsize=3)
    if paper:
        for i, group in enumerate(groups):
            if group in paper:
                axes.plot([i - 0.42, i + 0.42], [100 * paper[group]] * 2, color="black", linewidth=1.5)
        axes.plot([], [], color="black", linewidth=1.5, label="paper (real robot)")
    axes.set_xticks(x, groups, rotation=20, ha="right")
    axes.set_ylabel("C_R = SG / (SG + FG)  [%]")
    axes.set_ylim(0, 105)
    axes.set_title(title)
    axes.legend(fontsize=7, loc="lower left")
    axes.grid(axis="y", alpha=0.3)
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    pyplot.close(figure)
    return path
