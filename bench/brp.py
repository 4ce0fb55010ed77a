"""Block relocation (Caserta CVS instances) side by side: relocations and time per class.

    python bench/brp.py [--classes 3x3,3x5,...] [--instances N] [--time-limit 10]
                        [--anytime-limit 1] [--planners rules,anytime,norules,fd,fd-opt]
                        [--fd-classes 3x3,3x5,4x4]

Each instance (benchmarks/caserta, read as vgp import-brp does) is planned by:
- ``rules``: the gps engine steered by domains/port.rules (depth-first in the rules' order,
  the first plan, then the engine's shortcut pass);
- ``anytime``: the same with ``--anytime`` improvement, search and improvement bounded by
  ``--anytime-limit`` seconds after grounding;
- ``lifted``: the same rules played by the lifted engine (no grounding; its first plan is
  the ground engine's first plan, min-max);
- ``lifted-anytime``: ``lifted`` then branch and bound over the rules' choices
  (``vgp.rules.lifted.search``: limited discrepancy, cut by the rule file's lower bound),
  ``--anytime-limit`` seconds in all (``--lifted-nodes N``: N expansions instead, so that
  the result does not depend on the machine);
- ``rollout`` / ``rules-beam``: ``vgp solve --strategy rollout|beam --anytime`` (the pilot
  method / beam search over the rules' choices, vgp.rules.lifted.rollout, widened until the
  time is up), ``--wide-limit`` seconds per instance (``--wide-nodes N``: N expansions
  instead); their ``lb`` is the bound ``--json`` reports (the rule file's lower bound on the
  start state), checked against the optimum where it is known;
- ``norules``: the gps engine without rules (its default gbfs);
- ``fd`` / ``fd-opt``: Fast Downward lama-first / A* + LM-cut through unified-planning, on the
  ``--fd-classes`` only;
- ``minmax``: no planner, the min-max heuristic played on the stacks in plain Python — what
  the rules' first plan should equal move for move (tests/rules/test_port_rules.py checks it),
  and a yardstick on classes whose grounding does not finish;
- ``pilot`` / ``beam``: no planner either, the pilot method and beam search (``--beam-width``)
  over min-max completions, hand-written for this problem in plain Python
  (``bench/brp_reference.py``): what the same language reaches without rules, and how fast.
Every plan is replayed by the port model's own rules (``PortScenario.replay``, which shares no
code with the PDDL) and its relocations counted there; a plan that does not replay is an error.
Times: gps ``time`` is grounding + search (+ improvement), ``ground`` the grounding alone, both
inside the engine (the domain is parsed once; the scenario-to-task step is in ``build``); FD's
time is unified-planning's call (translation included). ``--time-limit`` bounds each run,
grounding included, so the bench ends. The last lines compare class averages with the optimum
(optima.tsv, classes 3x3..5x4) or the published ant-colony average (5x6..10x10), over the
instances each planner solved.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench.brp_reference import beam, pilot  # noqa: E402
from vgp.cli.progress import Bar  # noqa: E402
from vgp.errors import PlanningError  # noqa: E402
from vgp.gps.engine import plan as search  # noqa: E402
from vgp.gps.ground import ground  # noqa: E402
from vgp.gps.status import Status  # noqa: E402
from vgp.model.brp import min_max_relocations, parse_caserta, read_caserta  # noqa: E402
from vgp.model.port import PortScenario  # noqa: E402
from vgp.planning import PlanOptions, Problem, domain_file, plan, task_from_data  # noqa: E402
from vgp.replan.campaign import run_tasks  # noqa: E402
from vgp.rules import RulePolicy, load_rules  # noqa: E402
from vgp.rules.ast import RuleSet  # noqa: E402
from vgp.rules.lifted import plan_lifted, plan_lifted_anytime  # noqa: E402

DATA = ROOT / "benchmarks" / "caserta"
RULES = ROOT / "domains" / "port.rules"
CLASSES = ("3x3", "3x5", "4x4", "4x6", "5x4", "5x6", "5x8", "6x6", "10x10")
# Best published heuristic class averages (ant colony, Jovanovic, Tuba & Voss 2019; see
# benchmarks/caserta/README.md) for the classes without optima in optima.tsv.
ACO = {"5x6": 22.15, "5x8": 27.73, "6x6": 31.05, "10x10": 113.45}
PLANNERS = ("rules", "anytime", "lifted", "lifted-anytime", "rollout", "rules-beam", "norules",
            "fd", "fd-opt", "minmax", "pilot", "beam")


@dataclass
class Row:
    cls: str
    instance: str
    planner: str
    status: str  # solved | timeout | unsolvable | gave-up | error
    relocations: int | None
    time_s: float
    ground_s: float | None = None
    build_s: float = 0.0
    first: int | None = None  # gps: the first plan's relocations, before improvement
    nodes: int | None = None
    lower_bound: float | None = None  # the bound vgp reports with the plan


def instances(cls: str, limit: int | None) -> list[Path]:
    files = sorted((DATA / cls).glob("*.dat"), key=lambda p: int(p.stem.rsplit("-", 1)[1]))
    return files[:limit] if limit else files


def optima() -> dict[str, int]:
    with open(DATA / "optima.tsv", encoding="utf-8") as f:
        rows = list(csv.reader(f, delimiter="\t"))
    return {name: int(v) for name, v in rows[1:]}


def relocations(sc: PortScenario, steps: list[tuple[str, tuple[str, ...]]]) -> int:
    """The plan's relocations by the port model's own replay (raises if it breaks a rule)."""
    states, cost = sc.replay(steps)
    if not sc.goal_reached(states[-1]):
        raise PlanningError("the plan does not retrieve every container")
    return cost


def run_gps(sc: PortScenario, problem: Problem, rules: RuleSet | None, time_limit: float,
            anytime: float | None) -> Row:
    """Ground (timed apart), then plan; ``anytime``: the improvement budget in seconds."""
    start = time.monotonic()
    limit = anytime if anytime is not None else time_limit
    try:
        gt = ground(problem.task, deadline=start + time_limit)
    except TimeoutError:
        return Row(sc.name, "", "", "timeout", None, time.monotonic() - start)
    ground_s = time.monotonic() - start
    if rules is not None:
        policy: RulePolicy | None = RulePolicy(rules)
        strategy = "dfs"
    else:
        policy, strategy = None, "gbfs"
    res = search(problem.task, strategy, max(0.0, limit - ground_s) if anytime is None else limit,
               policy=policy, anytime=anytime is not None, grounded=gt)
    elapsed = ground_s + res.time_s
    if res.status is not Status.SOLVED:
        return Row(sc.name, "", "", res.status.value, None, elapsed, ground_s, nodes=res.nodes)
    steps = [(a.name, tuple(a.args)) for a in res.plan]
    return Row(sc.name, "", "", "solved", relocations(sc, steps), elapsed, ground_s,
               first=res.first_cost, nodes=res.nodes)


def run_lifted(sc: PortScenario, problem: Problem, rules: RuleSet, time_limit: float,
               anytime: bool, nodes: int | None) -> Row:
    if anytime:
        res = plan_lifted_anytime(problem.task, rules, time_limit, max_nodes=nodes)
    else:
        res = plan_lifted(problem.task, rules, time_limit)
    if res.status != "solved":
        return Row(sc.name, "", "", res.status, None, res.time_s)
    steps = [(a.name, tuple(a.args)) for a in res.plan]
    return Row(sc.name, "", "", "solved", relocations(sc, steps), res.time_s,
               first=res.first_cost, nodes=int(res.search.get("nodes", 0)) or None)


def run_wide(sc: PortScenario, problem: Problem, rules: RuleSet, strategy: str, width: int,
             time_limit: float, nodes: int | None) -> Row:
    """The plan and bound of ``vgp solve --strategy rollout|beam --anytime --json``."""
    out = plan(problem, PlanOptions(strategy=strategy, rules=rules, time_limit=time_limit,
                                    anytime=True, anytime_budget=nodes, rollout_k=width,
                                    beam_width=width))
    if not out.solved:
        return Row(sc.name, "", "", str(out.status), None, out.time_s)
    steps = [(a.name, tuple(a.args)) for a in out.plan]
    return Row(sc.name, "", "", "solved", relocations(sc, steps), out.time_s,
               nodes=out.nodes, lower_bound=out.extra.get("lower_bound"))


def run_reference(sc: PortScenario, path: Path, heuristic: Callable[[list[list[int]], int], int]
                  ) -> Row:
    """A hand-written heuristic on the stacks (its time includes reading the file)."""
    start = time.monotonic()
    stacks = parse_caserta(path.read_text(encoding="utf-8"), path)
    moves = heuristic(stacks, sc.max_height)
    return Row(sc.name, "", "", "solved", moves, time.monotonic() - start)


def run_fd(sc: PortScenario, problem: Problem, planner: str, time_limit: float) -> Row:
    out = plan(problem, PlanOptions(planner=planner, time_limit=time_limit, validate=False))
    if out.status != "solved":
        return Row(sc.name, "", planner, out.status, None, out.time_s, nodes=out.nodes)
    steps = [(a.name, tuple(a.args)) for a in out.plan]
    return Row(sc.name, "", planner, "solved", relocations(sc, steps), out.time_s,
               nodes=out.nodes)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--classes", default=",".join(CLASSES))
    ap.add_argument("--instances", type=int, default=None, help="the first N of each class")
    ap.add_argument("--time-limit", type=float, default=10.0, help="[s] per run, grounding in")
    ap.add_argument("--anytime-limit", type=float, default=1.0,
                    help="[s] time limit of the anytime runs (vgp solve --anytime --time-limit)")
    ap.add_argument("--lifted-nodes", type=int, default=None, metavar="N",
                    help="lifted-anytime: stop after N expansions (deterministic)")
    ap.add_argument("--beam-width", type=int, default=20, help="of the hand-written beam")
    ap.add_argument("--wide-limit", type=float, default=1.0,
                    help="[s] per instance for rollout and rules-beam (default 1)")
    ap.add_argument("--wide-nodes", type=int, default=None, metavar="N",
                    help="rollout, rules-beam: stop after N expansions (deterministic)")
    ap.add_argument("--rollout-k", type=int, default=2, help="rollout's first k (default 2)")
    ap.add_argument("--rules-width", type=int, default=4,
                    help="rules-beam's first width (default 4)")
    ap.add_argument("--planners", default=",".join(PLANNERS))
    ap.add_argument("--fd-classes", default="3x3,3x5,4x4")
    ap.add_argument("--quiet", action="store_true", help="only the summary, no progress bar")
    ap.add_argument("--workers", type=int, default=1, metavar="N",
                    help="instances as tasks on a local Ray of N CPUs (times then share the "
                    "cores; default 1: in this process)")
    args = ap.parse_args(argv)
    classes = [c for c in args.classes.split(",") if c]
    planners = [p for p in args.planners.split(",") if p]
    for p in planners:
        if p not in PLANNERS:
            ap.error(f"unknown planner {p!r} (known: {', '.join(PLANNERS)})")
    fd_classes = set(args.fd_classes.split(","))
    dpath = domain_file("port")
    rules = load_rules(RULES, dpath)
    best = optima()

    runners: dict[str, Callable[[PortScenario, Problem, Path], Row]] = {
        "rules": lambda sc, pb, _: run_gps(sc, pb, rules, args.time_limit, None),
        "anytime": lambda sc, pb, _: run_gps(sc, pb, rules, args.time_limit, args.anytime_limit),
        "lifted": lambda sc, pb, _: run_lifted(sc, pb, rules, args.time_limit, False, None),
        "lifted-anytime": lambda sc, pb, _: run_lifted(sc, pb, rules, args.anytime_limit, True,
                                                       args.lifted_nodes),
        "rollout": lambda sc, pb, _: run_wide(sc, pb, rules, "rollout", args.rollout_k,
                                              args.wide_limit, args.wide_nodes),
        "rules-beam": lambda sc, pb, _: run_wide(sc, pb, rules, "beam", args.rules_width,
                                                 args.wide_limit, args.wide_nodes),
        "norules": lambda sc, pb, _: run_gps(sc, pb, None, args.time_limit, None),
        "fd": lambda sc, pb, _: run_fd(sc, pb, "fd", args.time_limit),
        "fd-opt": lambda sc, pb, _: run_fd(sc, pb, "fd-opt", args.time_limit),
        "minmax": lambda sc, pb, path: run_reference(sc, path, min_max_relocations),
        "pilot": lambda sc, pb, path: run_reference(sc, path, pilot),
        "beam": lambda sc, pb, path: run_reference(
            sc, path, lambda st, h: beam(st, h, args.beam_width)),
    }
    def one(job: tuple[str, Path]) -> list[Row]:  # an instance under every planner
        cls, path = job
        t0 = time.monotonic()
        sc = read_caserta(path)
        data = sc.problem()
        problem = Problem(dpath, task_from_data(dpath, data), data, sc)
        build = time.monotonic() - t0
        out = []
        for p in planners:
            if p.startswith("fd") and cls not in fd_classes:
                continue
            try:
                row = runners[p](sc, problem, path)
            except PlanningError as e:
                row = Row(sc.name, "", p, "error", None, 0.0)
                print(f"{path.name} {p}: {e}", file=sys.stderr)
            row.cls, row.instance, row.planner, row.build_s = cls, path.name, p, build
            out.append(row)
        return out

    if not args.quiet:
        print(f"{'instance':<18} {'planner':<14} {'status':<9} {'reloc':>5} {'first':>5} "
              f"{'opt':>4} {'time':>8} {'ground':>8} {'build':>6}")
    jobs = [(cls, path) for cls in classes for path in instances(cls, args.instances)]
    with Bar(args, len(jobs), "instances") as bar:

        def show(_: int, done: list[Row]) -> None:
            for row in [] if args.quiet else done:
                g = f"{row.ground_s:8.3f}" if row.ground_s is not None else " " * 8
                bar.print(f"{row.instance:<18} {row.planner:<14} {row.status:<9} "
                          f"{row.relocations if row.relocations is not None else '-':>5} "
                          f"{row.first if row.first is not None else '-':>5} "
                          f"{best.get(row.instance, '-'):>4} {row.time_s:8.3f} {g} "
                          f"{row.build_s:6.3f}")
            bar.advance()

        rows = [r for rs in run_tasks(one, jobs, args.workers, None, show) for r in rs]
    summary(rows, best, classes, planners)
    return 0


def groups(rows: list[Row], classes: list[str], planners: list[str]
           ) -> Iterator[tuple[str, str, list[Row]]]:
    """The rows of each class and planner that has any, in the order asked for."""
    for cls in classes:
        for p in planners:
            mine = [r for r in rows if r.cls == cls and r.planner == p]
            if mine:
                yield cls, p, mine


def summary(rows: list[Row], best: dict[str, int], classes: list[str], planners: list[str]
            ) -> None:
    print()
    print(f"{'class':<6} {'planner':<14} {'solved':>7} {'reloc':>7} {'opt':>7} {'gap':>7} "
          f"{'ACO':>6} {'first':>7} {'mean t':>7} {'max t':>7} {'ground':>7}")
    for cls, p, mine in groups(rows, classes, planners):
        ok = [r for r in mine if r.status == "solved" and r.relocations is not None]
        line = f"{cls:<6} {p:<14} {len(ok):>3}/{len(mine):<3}"
        if ok:
            mean = statistics.fmean(r.relocations or 0 for r in ok)
            opts = [best[r.instance] for r in ok if r.instance in best]
            opt = f"{statistics.fmean(opts):7.3f}" if len(opts) == len(ok) else " " * 7
            gap = (f"{100 * (mean / statistics.fmean(opts) - 1):+6.2f}%"
                   if len(opts) == len(ok) and statistics.fmean(opts) > 0 else " " * 7)
            firsts = [r.first for r in ok if r.first is not None]
            first = f"{statistics.fmean(firsts):7.3f}" if len(firsts) == len(ok) else " " * 7
            grounds = [r.ground_s for r in ok if r.ground_s is not None]
            gr = f"{statistics.fmean(grounds):7.3f}" if grounds else " " * 7
            aco = f"{ACO[cls]:6.2f}" if cls in ACO else " " * 6
            times = [r.time_s for r in ok]
            line += (f" {mean:7.3f} {opt} {gap} {aco} {first} {statistics.fmean(times):7.3f}"
                     f" {max(times):7.3f} {gr}")
        print(line)
    bounded = [r for r in rows if r.lower_bound is not None and r.relocations is not None]
    if bounded:
        print()
        print("The bound vgp reports with the plan (--json lower_bound, gap = (cost - lb) / "
              "cost), against the optimum where known:")
        print(f"{'class':<6} {'planner':<14} {'plans':>5} {'lb':>7} {'opt':>7} {'lb>opt':>6} "
              f"{'gap':>7} {'true':>7}")
    for cls, p, mine in groups(bounded, classes, planners):
        lbs = [float(r.lower_bound or 0) for r in mine]
        gap = statistics.fmean(((r.relocations or 0) - lb) / (r.relocations or 1)
                               for r, lb in zip(mine, lbs, strict=True))
        known = [r for r in mine if r.instance in best]
        line = f"{cls:<6} {p:<14} {len(mine):>5} {statistics.fmean(lbs):7.2f}"
        if len(known) == len(mine):
            over = sum(float(r.lower_bound or 0) > best[r.instance] for r in mine)
            true = statistics.fmean(((r.relocations or 0) - best[r.instance])
                                    / (r.relocations or 1) for r in mine)
            line += (f" {statistics.fmean(best[r.instance] for r in mine):7.2f} {over:>6}"
                     f" {100 * gap:6.2f}% {100 * true:6.2f}%")
        else:
            line += f" {'':>7} {'':>6} {100 * gap:6.2f}%"
        print(line)


if __name__ == "__main__":
    raise SystemExit(main())
