"""Report figures: C_R per group and planner as a bar chart with its 95 % intervals.

Drawn with matplotlib's Agg backend (no display needed), written as PNG.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ssargsim.errors import InputError

LEGEND_INSIDE_MAX = 4
"""Up to this many planners the legend sits inside the axes; more, and it goes beside them."""


def completion_bars(results: Mapping[str, Mapping[str, Mapping[str, Any]]], path: Path, title: str,
                    paper: Mapping[str, float] | None = None) -> Path:
    """Bars of C_R (%) for planner -> group -> summary, with cluster-bootstrap 95 % intervals as
    error bars and, if given, the paper's value per group as a black tick. One colour per planner
    (tab10, or tab20 beyond ten planners; hatched beyond twenty). Returns `path`."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot

    planners = list(results)
    if not planners:
        raise InputError("completion_bars: no planner results to draw")
    groups = list(dict.fromkeys(g for rows in results.values() for g in rows))
    width = 0.8 / len(planners)
    beside = len(planners) > LEGEND_INSIDE_MAX
    colors = pyplot.get_cmap("tab10" if len(planners) <= 10 else "tab20").colors
    plot_width = max(6.0, 1.6 * len(groups) + 1.0, 0.12 * len(planners) * len(groups) + 1.0)
    figure, axes = pyplot.subplots(figsize=(plot_width + (3.6 if beside else 0.0), 4.0), dpi=120)
    x = np.arange(len(groups))
    for k, planner in enumerate(planners):
        rows = results[planner]
        rate = np.array([100 * (rows[g]["completion_rate"] or 0.0) if g in rows else np.nan for g in groups])
        low = np.array([100 * rows[g]["completion_rate_ci95"][0] if g in rows else np.nan for g in groups])
        high = np.array([100 * rows[g]["completion_rate_ci95"][1] if g in rows else np.nan for g in groups])
        axes.bar(x + (k - (len(planners) - 1) / 2) * width, rate, width, label=planner,
                 color=colors[k % len(colors)], hatch="//" if k >= len(colors) else None,
                 yerr=np.vstack([rate - low, high - rate]), capsize=3 if len(planners) <= 10 else 1.5,
                 error_kw={"linewidth": 1.0})
    if paper:
        for i, group in enumerate(groups):
            if group in paper:
                axes.plot([i - 0.42, i + 0.42], [100 * paper[group]] * 2, color="black", linewidth=1.5)
        axes.plot([], [], color="black", linewidth=1.5, label="paper (real robot)")
    axes.set_xticks(x, groups, rotation=20, ha="right")
    axes.set_ylabel("C_R = SG / (SG + FG)  [%]")
    axes.set_ylim(0, 105)
    axes.set_title(title)
    if beside:
        axes.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    else:
        axes.legend(fontsize=7, loc="lower left")
    axes.grid(axis="y", alpha=0.3)
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    pyplot.close(figure)
    return path


def ending_bars(endings: Mapping[str, Mapping[str, int]], path: Path, title: str) -> Path:
    """One horizontal bar per run of how its attempts ended (run -> ending -> count; endings in
    the order of the first run's keys), each stacked to 100 % with the counts' shares. Returns
    `path`."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot

    runs = list(endings)
    if not runs:
        raise InputError("ending_bars: no runs to draw")
    kinds = list(dict.fromkeys(k for counts in endings.values() for k in counts))
    colors = pyplot.get_cmap("tab10").colors
    figure, axes = pyplot.subplots(figsize=(9.0, max(2.2, 1.0 + 0.45 * len(runs))), dpi=120)
    left = np.zeros(len(runs))
    totals = np.array([max(1, sum(endings[r].values())) for r in runs], dtype=float)
    for k, kind in enumerate(kinds):
        share = np.array([100.0 * endings[r].get(kind, 0) for r in runs]) / totals
        axes.barh(np.arange(len(runs)), share, left=left, color=colors[k % len(colors)], label=kind)
        left += share
    axes.set_yticks(np.arange(len(runs)), runs, fontsize=8)
    axes.invert_yaxis()
    axes.set_xlim(0, 100)
    axes.set_xlabel("share of attempts [%]")
    axes.set_title(title, fontsize=9)
    axes.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, bbox_inches="tight")
    pyplot.close(figure)
    return path
