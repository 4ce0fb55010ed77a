"""Run reports: one self-contained folder per ``vgp run --report DIR`` or ``vgp experiment
--report DIR``, opened as ``DIR/index.html`` in any browser, offline.

A run's page shows the video (H.264, :mod:`vgp.exec.video`), the initial, goal and final
boards as images, a step timeline (action, dm, events, decision, each alternative's estimated
and planned cost, planning time), the plots of :mod:`vgp.replan.plots` (dm per step,
cumulative travel against the first plan's, decision times) and the run's JSON. A campaign's
page shows the policy table, the learned thresholds and cost lines over episodes, and its JSON.
Every file is referenced by a relative path, so the folder can be moved or zipped.
"""

from __future__ import annotations

import html
import itertools
import json
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from vgp.errors import InputError
from vgp.model.mixed_pieces import MixedPiecesScenario
from vgp.model.port import PortScenario
from vgp.replan.domain import Adapter
from vgp.replan.loop import EpisodeReport
from vgp.replan.plots import (
    COST_NOTE,
    experiment_figure,
    line_figure,
    replicates_figure,
    save,
)
from vgp.replan.world import MixedState, State

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from vgp.replan.experiment import Result

INDEX = "index.html"
STYLE = """body{font-family:system-ui,sans-serif;margin:1.5em;max-width:1300px;color:#222}
table{border-collapse:collapse;font-size:.85em}td,th{border:1px solid #ccc;padding:2px 6px;
vertical-align:top}th{background:#eee}tr.hit td{background:#fff4e0}.boards img{height:220px}
img{max-width:100%}figure{display:inline-block;margin:.5em}pre{background:#f6f6f6;
padding:.5em;overflow:auto;max-height:30em}video{max-width:100%}"""


def make_folder(path: str | Path) -> Path:
    """The report's folder, created (refused up front where it cannot be)."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError("a report is a folder: this is a file", p)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"cannot create the report folder: {e.strerror}", p) from None
    return p


def write_run_report(folder: str | Path, adapter: Adapter, report: EpisodeReport,
                     data: dict[str, Any], video: str | None = None,
                     title: str = "vgp run", travel: str = "cell to cell") -> Path:
    """Write the run's page and its files into ``folder``; returns the page's path."""
    out = make_folder(folder)
    files: dict[str, str] = {}
    sc = adapter.scenario
    final = report.final_state if report.final_state is not None else adapter.initial()
    for name, state, caption in (("initial", adapter.initial(), "initial state"),
                                 ("goal", None, "goal"),
                                 ("final", final, "final state, as last observed")):
        files[name] = save(_board_figure(sc, state, caption), out / f"{name}.png")
    plots = _run_plots(adapter, report, travel)
    for name, fig in plots.items():
        files[name] = save(fig, out / f"{name}.png")
    (out / "run.json").write_text(json.dumps(data, indent=1), encoding="utf-8")
    video_tag = ""
    if video:
        target = out / "run.mp4"
        if Path(video).resolve() != target.resolve():
            shutil.copyfile(video, target)
        video_tag = ('<h2>Video</h2><video id="video" controls preload="auto" src="run.mp4">'
                     "</video><p>left: the scene; middle: the top camera as vision sees it; "
                     "right: what vision read, after the step it names.</p>")
    head = (f"{'success' if report.success else 'FAILED'}: {report.reason}; {report.steps} "
            f"steps, travel {report.travel_mm:.0f} mm (first plan {report.initial_travel_mm:.0f}"
            f" mm), planning {report.planning_time_s:.3f} s (modelled), replans "
            + ", ".join(f"{a} {n}" for a, n in report.replans.items()))
    body = [f"<h1>{html.escape(title)}</h1><p>{html.escape(head)}</p>", video_tag,
            '<h2>Boards</h2><div class="boards">',
            *(f'<figure><img src="{n}.png" alt="{n} board"><figcaption>{n}</figcaption>'
              "</figure>" for n in ("initial", "goal", "final")),
            "</div><h2>Plots</h2>",
            *(f'<figure><img src="{n}.png" alt="{n} plot"></figure>' for n in plots),
            "<h2>Steps</h2>", _timeline(report),
            f"<p>{html.escape(COST_NOTE)}</p>",
            '<h2>JSON</h2><p><a href="run.json">run.json</a></p>',
            f"<pre>{html.escape(json.dumps(data, indent=1))}</pre>"]
    return _page(out, title, body)


def write_experiment_report(folder: str | Path, result: Result, table: dict[str, Any],
                            text_table: str) -> Path:
    """The campaign's page: the policy table, the learning plot, the JSON."""
    out = make_folder(folder)
    save(experiment_figure(result), out / "learning.png")
    (out / "experiment.json").write_text(json.dumps(table, indent=1), encoding="utf-8")
    cfg = result.config
    seeds = (f"{len(result.replicates)} replicates, seeds {cfg.seed}.."
             f"{result.replicates[-1].config.seed}" if result.replicates else f"seed {cfg.seed}")
    title = (f"vgp experiment: {cfg.episodes} episodes, {seeds}, disturbances "
             f"{cfg.events:g} per step")
    rows = ["<tr><th>policy</th><th>domain</th><th>successes</th><th>total cost</th>"
            "<th>travel [mm]</th><th>planning [s]</th><th>stability</th>"
            "<th>replans planbase/repair/replan</th><th>thr [dm]</th></tr>"]
    for policy, entry in table.items():
        for domain, t in entry["by_domain"].items():
            r = t["replans"]
            thr = (entry.get("threshold") or {}).get(domain)
            rows.append(
                f"<tr><td>{policy}</td><td>{domain}</td><td>{t['successes']}/{t['episodes']}"
                f"</td><td>{t['total_cost']:.0f}</td><td>{t['travel_mm']:.0f}</td>"
                f"<td>{t['planning_time_s']:.2f}</td><td>{t['plan_stability'] or 0:.3f}</td>"
                f"<td>{r['planbase']}/{r['repair']}/{r['replan']}</td>"
                f"<td>{'' if thr is None else f'{thr:.3f}'}</td></tr>")
    body = [f"<h1>{html.escape(title)}</h1>", "<h2>Policies</h2>",
            f"<table>{''.join(rows)}</table>",
            f"<p>total cost = travel mm + {cfg.time_weight:g} mm/s x planning s</p>",
            *_replicates(out, table),
            "<h2>Learning</h2>",
            '<figure><img src="learning.png" alt="learned thresholds and cost lines">'
            "</figure>", f"<p>{html.escape(COST_NOTE)}</p>",
            "<h2>Table</h2>", f"<pre>{html.escape(text_table)}</pre>",
            '<h2>JSON</h2><p><a href="experiment.json">experiment.json</a></p>']
    return _page(out, title, body)


def _replicates(out: Path, table: dict[str, Any]) -> list[str]:
    """With several replicates: each policy's means with their 95% confidence intervals, as a
    table and as error bars (replicates.png)."""
    stats = {p: e["replicates"] for p, e in table.items() if "replicates" in e}
    if not stats:
        return []
    save(replicates_figure(table), out / "replicates.png")
    seeds = next(iter(stats.values()))["seeds"]
    rows = ["<tr><th>policy</th><th>cost per episode: mean</th><th>95% CI</th>"
            "<th>success ratio: mean</th><th>95% CI</th></tr>"]
    for p, r in stats.items():
        lo, hi = r["cost_per_episode_ci95"]
        slo, shi = r["success_ratio_ci95"]
        rows.append(f"<tr><td>{p}</td><td>{r['cost_per_episode_mean']:.0f}</td>"
                    f"<td>{lo:.0f} .. {hi:.0f}</td><td>{r['success_ratio_mean']:.3f}</td>"
                    f"<td>{slo:.3f} .. {shi:.3f}</td></tr>")
    return [f"<h2>Replicates</h2><p>{len(seeds)} replicates, seeds {seeds[0]}..{seeds[-1]}; "
            "the table above sums them. Mean over the replicates with its 95% confidence "
            "interval (Student's t); the learning plot below is the first seed's.</p>",
            f"<table>{''.join(rows)}</table>",
            '<figure><img src="replicates.png" alt="cost per episode by policy, with 95% '
            'confidence intervals"></figure>']


def _page(out: Path, title: str, body: Sequence[str]) -> Path:
    page = out / INDEX
    text = (f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>"
            + "\n".join(body) + "\n</body></html>\n")
    try:
        page.write_text(text, encoding="utf-8")
    except OSError as e:
        raise InputError(f"cannot write the report: {e.strerror}", page) from None
    return page


# ---- the run's pieces --------------------------------------------------------------------------


def _timeline(report: EpisodeReport) -> str:
    from vgp.replan.learning import ALTERNATIVES

    head = ("<tr><th>step</th><th>action</th><th>result</th><th>travel [mm]</th><th>dm</th>"
            "<th>events</th><th>decision</th>"
            + "".join(f"<th>{a}: estimated / planned cost</th>" for a in ALTERNATIVES)
            + "<th>planning [ms]</th><th>decision wall [ms]</th></tr>")
    rows = [head]
    for line in report.lines:
        d = line.choice
        costs = []
        for alt in ALTERNATIVES:
            est = None if d is None else d.est_costs.get(alt)
            got = None if d is None else d.considered.get(alt)
            costs.append("" if d is None else f"{_num(est)} / {_num(got)}")
        decision = (f"{line.decision} ({line.why})" if line.decision else
                    (f"failed: {line.why}" if line.dm > 0 else ""))
        rows.append(
            f"<tr class=\"{'hit' if line.dm > 0 else ''}\"><td>{line.step}</td>"
            f"<td>{html.escape(line.action)}</td>"
            f"<td>{'ok' if line.ok else html.escape('FAILED ' + line.message)}</td>"
            f"<td>{line.travel_mm:.0f}</td><td>{line.dm:.2f}</td>"
            f"<td>{html.escape('; '.join(line.events))}</td><td>{html.escape(decision)}</td>"
            + "".join(f"<td>{c}</td>" for c in costs)
            + f"<td>{1000 * line.planning_s:.0f}</td>"
            f"<td>{1000 * line.decision_wall_s:.1f}</td></tr>")
    return f"<table id=\"timeline\">{''.join(rows)}</table>"


def _num(v: float | None) -> str:
    return "-" if v is None else f"{v:.0f}"


def _run_plots(adapter: Adapter, report: EpisodeReport, travel: str) -> dict[str, Figure]:
    """dm per step, cumulative travel (the run's, measured as ``travel`` says) against the
    first plan's, and each decision's times."""
    steps = [line.step for line in report.lines]
    span = (0.5, max(len(steps), len(report.original_plan), 1) + 0.5)
    done = list(itertools.accumulate(line.travel_mm for line in report.lines))
    first = _first_plan_travel(adapter, report.original_plan)
    hits = [line for line in report.lines if line.choice is not None]
    return {
        "dm": line_figure("discrepancy dm after each step", "step", "dm [discrepancy units]",
                          [("dm", steps, [line.dm for line in report.lines])], steps=True,
                          xrange=span),
        "travel": line_figure(
            "cumulative travel: the run against its first plan", "step", "travel [mm]",
            [(f"executed ({travel})", steps, done),
             ("first plan (cell to cell)", list(range(1, len(first) + 1)), first)],
            xrange=span),
        "decisions": line_figure(
            "replanning decisions: time taken", "step of the decision", "time [ms]",
            [("planning (modelled)", [h.step for h in hits],
              [1000 * h.planning_s for h in hits]),
             ("whole decision (wall clock)", [h.step for h in hits],
              [1000 * h.decision_wall_s for h in hits])], xrange=span),
    }


def _first_plan_travel(adapter: Adapter, plan: Sequence[str]) -> list[float]:
    from vgp.model.plan import parse_action

    state, out, total = adapter.initial(), [], 0.0
    for text in plan:
        action = parse_action(text)
        total += adapter.travel_mm(state, action)
        state = adapter.apply(state, action)
        out.append(total)
    return out


def _board_figure(sc: Any, state: State | None, caption: str) -> Figure:
    """A board as a picture: mixed pieces' letters in their cells (the arm's cell framed),
    a port's stacks as text; ``state`` None draws the goal."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3.2, 3.2), layout="constrained")
    ax = fig.subplots()
    ax.set_title(caption)
    ax.set_axis_off()
    if isinstance(sc, MixedPiecesScenario):
        grid = sc.goal if state is None else (state.grid if isinstance(state, MixedState)
                                               else sc.initial)
        rows, cols = len(grid), len(grid[0]) if grid else 0
        ax.set_xlim(0, cols)
        ax.set_ylim(rows, 0)
        ax.set_aspect("equal")
        for r, row in enumerate(grid):
            for c, token in enumerate(row):
                ax.add_patch(_rect(c, r, "#d8c39a"))
                if token:
                    ax.text(c + 0.5, r + 0.5, token, ha="center", va="center",
                            fontsize=14, weight="bold")
        if isinstance(state, MixedState):
            ax.add_patch(_rect(state.arm[1], state.arm[0], "none", "tab:red", 2.5))
        ax.text(0, rows + 0.3, "cell c-R-C: row R from the top, column C"
                + ("\nred frame: the arm" if isinstance(state, MixedState) else ""),
                fontsize=7, va="top")
        return fig
    if isinstance(sc, PortScenario):
        text = sc.state_text(state) if state is not None else _port_goal(sc)  # type: ignore[arg-type]
        ax.text(0, 1, text, family="monospace", fontsize=9, va="top",
                transform=ax.transAxes)
    return fig


def _rect(x: float, y: float, face: str, edge: str = "#5a4a30", width: float = 1.0) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), 1, 1, facecolor=face, edgecolor=edge, linewidth=width)


def _port_goal(sc: PortScenario) -> str:
    lines = [f"insert {i.container}" + ("" if i.at is None else f" at {i.at}")
             for i in sc.inserts]
    lines += [f"return {n} to the ship" for n in sc.returns]
    if sc.retrievals:
        lines.append("retrieve, in order: " + ", ".join(sc.retrievals))
    return "\n".join(lines) or "(no task)"
