"""Planners side by side in one run: vgp (gps), Fast Downward lama-first (fd) and A* + LM-cut
(fd-opt) through unified-planning, and pyperplan's GBFS + hFF on the IPC subset.

    python bench/planners.py [--suite ipc,mixed,port] [--time-limit 60] [--quick]

Every plan is validated by unified-planning; a row reports what was measured, losses included.
Pyperplan ignores action costs, so it runs on the IPC subset only (unit costs there).
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from vgp.cli.progress import Bar, add_quiet  # noqa: E402
from vgp.model import mixed_pieces as mp  # noqa: E402
from vgp.planning import PlanOptions, Problem, Scenario, load, plan, task_from_data  # noqa: E402
from vgp.replan.campaign import run_tasks  # noqa: E402

IPC = ROOT / "benchmarks" / "ipc"


@dataclass
class Row:
    suite: str
    instance: str
    planner: str
    solved: bool
    cost: int | None
    time_s: float
    nodes: int | None
    status: str = ""
    steps: list[str] | None = None  # the plan's lines, where a peer wrote them (pyperplan)


def run_pyperplan(domain: Path, problem: Path, time_limit: float) -> Row:
    exe = shutil.which("pyperplan") or str(Path(sys.executable).parent / "pyperplan")
    with tempfile.TemporaryDirectory() as tmp:
        prob = Path(tmp) / problem.name
        shutil.copy(problem, prob)  # pyperplan writes its .soln beside the problem
        start = time.monotonic()
        try:
            proc = subprocess.run([exe, "-s", "gbf", "-H", "hff", str(domain), str(prob)],
                                  capture_output=True, text=True, timeout=time_limit)
            out = proc.stdout + proc.stderr
        except subprocess.TimeoutExpired:
            return Row("ipc", problem.stem, "pyperplan", False, None, time_limit, None)
        elapsed = time.monotonic() - start
        soln = prob.with_name(prob.name + ".soln")
        m = re.search(r"(\d+) Nodes expanded", out)
        nodes = int(m.group(1)) if m else None
        if not soln.exists():
            return Row("ipc", problem.stem, "pyperplan", False, None, elapsed, nodes)
        steps = [ln for ln in soln.read_text().splitlines() if ln.strip().startswith("(")]
        return Row("ipc", problem.stem, "pyperplan", True, len(steps), elapsed, nodes,
                   steps=steps)


def run_vgp(suite: str, name: str, problem: Problem, planner: str, time_limit: float) -> Row:
    out = plan(problem, PlanOptions(planner=planner, time_limit=time_limit))
    ok = out.status == "solved" and out.valid
    return Row(suite, name, planner, ok, out.cost if ok else None, out.time_s, out.nodes,
               out.status if ok else f"{out.status}: {out.message}"[:60])


def ipc_instances(quick: bool) -> list[tuple[str, Path, Path]]:
    items = []
    for dom in sorted(IPC.iterdir()):
        if not dom.is_dir():
            continue
        probs = sorted((p for p in dom.glob("*.pddl") if p.name != "domain.pddl"),
                       key=lambda p: [int(x) if x.isdigit() else x
                                      for x in re.split(r"(\d+)", p.name)])
        if quick:
            probs = probs[:2]
        items += [(f"{dom.name}/{p.stem}", dom / "domain.pddl", p) for p in probs]
    return items


def mixed_instances(quick: bool) -> list[tuple[str, mp.MixedPiecesScenario]]:
    out = []
    n_small = 3 if quick else 10
    for seed in range(n_small):
        out.append((f"4x4-6b-s{seed}", mp.generate(4, 4, 6, 3, seed)))
    for seed in range(2 if quick else 5):
        out.append((f"8x8-30b-s{seed}", mp.generate(8, 8, 30, 6, seed)))
    return out


def port_instances(quick: bool) -> list[tuple[str, Scenario]]:
    from vgp.model.brp import read_caserta
    from vgp.model.port import CostModel, generate_port

    out: list[tuple[str, Scenario]] = []
    for seed in range(2 if quick else 5):
        out.append((f"port-travel-s{seed}", generate_port(seed)))
        out.append((f"port-reloc-s{seed}",
                    generate_port(seed, cost=CostModel.RELOCATIONS, restricted=True)))
    caserta = ROOT / "benchmarks" / "caserta"
    for cls in ("3x3", "3x5", "4x4"):
        for k in range(1, (2 if quick else 6)):
            f = caserta / cls / f"data{cls.replace('x', '-')}-{k}.dat"
            out.append((f"brp-{cls}-{k}", read_caserta(f)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--suite", default="ipc,mixed,port")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--quick", action="store_true", help="a few instances per suite")
    ap.add_argument("--planners", default="gps,fd,fd-opt,pyperplan")
    ap.add_argument("--workers", type=int, default=1, metavar="N",
                    help="instances as tasks on a local Ray of N CPUs (times then share the\n"
                    "cores; default 1: in this process)")
    add_quiet(ap)
    args = ap.parse_args()
    suites = args.suite.split(",")
    planners = args.planners.split(",")
    jobs: list[tuple[str, str, Path, Any]] = []  # suite, instance, domain, problem or scenario
    if "ipc" in suites:
        jobs += [("ipc", name, dom, prob) for name, dom, prob in ipc_instances(args.quick)]
    if "mixed" in suites:
        jobs += [("mixed", name, ROOT / "domains" / "mixed_pieces.pddl", sc)
                 for name, sc in mixed_instances(args.quick)]
    if "port" in suites:
        jobs += [("port", name, ROOT / "domains" / "port.pddl", sc)
                 for name, sc in port_instances(args.quick)]

    def one(job: tuple[str, str, Path, Any]) -> list[Row]:  # an instance under every planner
        suite, name, dom, what = job
        out = []
        if suite == "ipc":
            problem = load([str(dom), str(what)])
            for pl in planners:
                if pl == "pyperplan":
                    r = run_pyperplan(dom, what, args.time_limit)
                    r.instance = name
                    out.append(r)
                elif pl != "fd-opt":  # optimal search on IPC is not the comparison here
                    out.append(run_vgp("ipc", name, problem, pl, args.time_limit))
            return out
        data = what.problem()
        problem = Problem(dom, task_from_data(dom, data), data, what)
        for pl in planners:
            if pl == "pyperplan":
                continue
            if suite == "mixed" and pl == "fd-opt" and not name.startswith("4x4"):
                continue  # LM-cut does not prove 8x8 optima in any useful time
            out.append(run_vgp(suite, name, problem, pl, args.time_limit))
        return out

    print(f"{'suite':6} {'instance':28} {'planner':9} {'ok':3} {'cost':>8} {'time_s':>8} "
          f"{'nodes':>8}")
    with Bar(args, len(jobs), "instances") as bar:

        def emit(_: int, done: list[Row]) -> None:
            for r in done:
                cost = "-" if r.cost is None else str(r.cost)
                bar.print(f"{r.suite:6} {r.instance:28} {r.planner:9} "
                          f"{'yes' if r.solved else 'no':3} {cost:>8} {r.time_s:8.2f} "
                          f"{r.nodes if r.nodes is not None else '-':>8}"
                          f"{'' if r.solved else '  ' + r.status}")
            bar.advance()

        rows = [r for rs in run_tasks(one, jobs, args.workers, None, emit) for r in rs]
    summarise(rows)


def summarise(rows: list[Row]) -> None:
    print("\nsummary: solved / instances, mean cost ratio to fd and to fd-opt where both solved,"
          " median time")
    keys = sorted({(r.suite, r.planner) for r in rows})
    by = {(r.suite, r.instance, r.planner): r for r in rows}
    for suite, planner in keys:
        mine = [r for r in rows if r.suite == suite and r.planner == planner]
        solved = [r for r in mine if r.solved]
        ratios = {}
        for ref in ("fd", "fd-opt"):
            rs = [r.cost / by[(suite, r.instance, ref)].cost for r in solved  # type: ignore[operator]
                  if (suite, r.instance, ref) in by and by[(suite, r.instance, ref)].solved
                  and by[(suite, r.instance, ref)].cost]
            ratios[ref] = f"{statistics.mean(rs):.3f}" if rs else "-"
        med = statistics.median([r.time_s for r in mine]) if mine else 0.0
        print(f"  {suite:6} {planner:9} solved {len(solved)}/{len(mine)}  cost/fd {ratios['fd']}"
              f"  cost/fd-opt {ratios['fd-opt']}  median time {med:.2f} s")


if __name__ == "__main__":
    main()
