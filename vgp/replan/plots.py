"""The figures of ``vgp experiment --plot`` and of the run reports, drawn with matplotlib.

Every axis says what it shows and in which unit, every line is in a legend, every title names
what is drawn. matplotlib loads when a figure is made (the command line's start-up stays
light), through its object API: no pyplot, no GUI backend, nothing global.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vgp.errors import InputError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from vgp.replan.experiment import Result

# One colour per alternative wherever it is drawn.
COLOURS = {"planbase": "tab:green", "repair": "tab:orange", "replan": "tab:blue",
           "thr": "tab:purple"}
COST_NOTE = ("extra cost = the new plan's travel minus what the old plan had left, plus "
             "planning time x weight; below 0: the new plan is shorter")


FORMATS = (".png", ".svg", ".pdf")


def check_path(path: str) -> None:
    """Refuse, before any work, a figure path that cannot be written."""
    p = Path(path)
    if p.suffix.lower() not in FORMATS:
        raise InputError(f"a figure is written as {', '.join(FORMATS)}, not "
                         f"'{p.suffix or p.name}'", path)
    if not p.parent.is_dir():
        raise InputError(f"cannot write the plot: no folder {p.parent}", path)


def save(fig: Figure, path: str | Path) -> str:
    """Write ``fig`` (the format from the suffix: .png, .svg, .pdf); returns the path."""
    try:
        fig.savefig(str(path), dpi=100)
    except (OSError, ValueError) as e:
        why = getattr(e, "strerror", None) or str(e)
        raise InputError(f"cannot write the plot: {why}", str(path)) from None
    return str(path)


def _figure(width: float, height: float) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def _episode_axis(ax: Axes, episodes: int) -> None:
    from matplotlib.ticker import MaxNLocator

    ax.set_xlabel("episode")
    ax.set_xlim(0.5, max(episodes, 1) + 0.5)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.grid(True, alpha=0.3)


def experiment_figure(result: Result) -> Figure:
    """The learned threshold (top) and each alternative's mean decision cost (bottom) over
    episodes; one column per learning policy and domain."""
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    from vgp.replan.learning import ALTERNATIVES

    cfg = result.config
    keys = list(result.curves) or ["(no learning policy)"]
    fig = _figure(5.0 * len(keys), 7.0)
    axes = fig.subplots(2, len(keys), squeeze=False)
    fig.suptitle(f"vgp experiment: learning policies over {cfg.episodes} episodes "
                 f"(seed {cfg.seed}, disturbance rate {cfg.events:g} per step)")
    for k, key in enumerate(keys):
        policy, domain = ("paper", key[len("paper."):]) if key.startswith("paper.") else (
            "learned", key)
        points = result.curves.get(key, [])
        episodes = range(1, len(points) + 1)
        top, bottom = axes[0][k], axes[1][k]
        top.plot(list(episodes), [p["thr"] for p in points], marker="o",
                 color=COLOURS["thr"], label="thr after the episode")
        top.set_title(f"{policy} policy, {domain}: threshold")
        top.set_ylabel("threshold thr [dm, discrepancy]")
        top.legend(loc="best", fontsize="small")
        _episode_axis(top, cfg.episodes)
        drawn = 0
        for alt in ALTERNATIVES:
            xs = [x for x, p in zip(episodes, points, strict=True) if p[alt] is not None]
            ys = [p[alt] for p in points if p[alt] is not None]
            if xs:
                bottom.plot(xs, ys, marker="o", color=COLOURS[alt], label=alt)
                drawn += 1
        bottom.axhline(0.0, color="grey", linewidth=0.8)
        bottom.set_title(f"{policy} policy, {domain}: cost of a decision")
        bottom.set_ylabel(f"mean extra cost [mm] ({cfg.time_weight:g} mm/s x planning s)")
        if drawn:
            bottom.legend(loc="best", fontsize="small", title="alternative taken")
        else:
            bottom.text(0.5, 0.5, "no decision in any episode", ha="center",
                        transform=bottom.transAxes)
        _episode_axis(bottom, cfg.episodes)
    fig.text(0.5, 0.0, COST_NOTE, ha="center", va="bottom", fontsize="small")
    engine = fig.get_layout_engine()
    if isinstance(engine, ConstrainedLayoutEngine):  # room for the note under the axes
        engine.set(rect=(0, 0.03, 1, 0.97))
    return fig


def line_figure(title: str, xlabel: str, ylabel: str,
                series: Sequence[tuple[str, Sequence[float], Sequence[float | None]]],
                *, steps: bool = False, width: float = 7.0,
                xrange: tuple[float, float] | None = None) -> Figure:
    """One axes of labelled lines (``(label, xs, ys)``, None: no point); ``steps`` draws a
    staircase (values per step); x ticks are whole numbers, over ``xrange`` if given."""
    from matplotlib.ticker import MaxNLocator

    fig = _figure(width, 3.6)
    ax = fig.subplots()
    for label, xs, ys in series:
        pts = [(x, y) for x, y in zip(xs, ys, strict=True) if y is not None]
        if not pts:
            continue
        colour = COLOURS.get(label)  # None: matplotlib's next colour
        xs_, ys_ = [x for x, _ in pts], [y for _, y in pts]
        if steps:
            ax.step(xs_, ys_, where="mid", label=label, marker="o", markersize=3, color=colour)
        else:
            ax.plot(xs_, ys_, label=label, marker="o", markersize=3, color=colour)
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if xrange is not None:
        ax.set_xlim(*xrange)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize="small")
    else:
        ax.text(0.5, 0.5, "nothing to draw", ha="center", transform=ax.transAxes)
    return fig


def replicates_figure(table: dict[str, dict[str, Any]]) -> Figure:
    """Each policy's cost per episode over the replicates: the mean as a bar with its 95%
    confidence interval as an error bar, and every replicate as a dot."""
    stats = {p: e["replicates"] for p, e in table.items() if "replicates" in e}
    fig = _figure(max(4.0, 1.3 * len(stats) + 2.0), 4.0)
    ax = fig.subplots()
    names = list(stats)
    means = [stats[p]["cost_per_episode_mean"] for p in names]
    err = [[m - stats[p]["cost_per_episode_ci95"][0] for p, m in zip(names, means, strict=True)],
           [stats[p]["cost_per_episode_ci95"][1] - m for p, m in zip(names, means, strict=True)]]
    xs = list(range(len(names)))
    ax.bar(xs, means, yerr=err, capsize=6, color="tab:blue", alpha=0.6,
           label="mean, 95% confidence interval")
    for x, p in zip(xs, names, strict=True):
        ys = stats[p]["cost_per_episode"]
        ax.plot([x] * len(ys), ys, "o", color="black", markersize=3,
                label="one replicate" if x == 0 else None)
    n = len(stats[names[0]]["seeds"]) if names else 0
    ax.set_xticks(xs, names)
    ax.set_xlabel("policy")
    ax.set_ylabel("total cost per episode [mm]")
    ax.set_title(f"cost per episode over {n} replicates (seeds)")
    ax.grid(True, axis="y", alpha=0.3)
    if names:
        ax.legend(loc="best", fontsize="small")
    return fig
