"""Issue 18 part 3: the ground engine's throughput (nodes per second, microseconds per rule
decision) on fixed tasks, the same plans before and after each change.

    .venv/bin/python bench/engine_throughput.py [--repeat N] [--tasks NAME ...] [--json OUT]

Each task is grounded once (not timed), then searched ``--repeat`` times without plan
improvement; the best of the runs is reported. Times are this process's CPU seconds
(``search_s``): the machine is shared (load averages of 10 on 2 cores were seen), and wall
time there is mostly waiting; the minimum is the least disturbed. ``nodes/s`` is expanded
states per CPU second of search; ``calls/node`` the Python function calls per node, counted
under cProfile in one more run (deterministic: the figure to compare between commits when
the load moves the times); ``us/dec`` is search time per policy call (goals,
operators, bindings, apply-first: the rules' decisions on the rule-guided tasks; on the
others, the estimate's goal and operator choices). The plan's cost, length and a hash of its
actions are printed so that a speed-up can be seen to keep the plans; ``--check FILE``
compares them (and the node counts) with a ``--json`` file written earlier.

Tasks: an 8x8 mixed-pieces board (30 blocks, 12 letters, seed 1; rule-guided dfs, as
``vgp solve`` plans it), a 10x10 Caserta bay (data10-10-1; port.rules' lifted descent, as
``vgp solve`` plans it: its ground task takes minutes to ground) and three IPC problems from
benchmarks/ipc (lazy gbfs on h_FF, no rules).
"""

from __future__ import annotations

import argparse
import cProfile
import hashlib
import json
import os
import pstats
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from vgp.gps.engine import plan as search  # noqa: E402
from vgp.gps.ground import ground  # noqa: E402
from vgp.gps.policy import Context, Goal  # noqa: E402
from vgp.gps.status import Status  # noqa: E402
from vgp.gps.task import Task  # noqa: E402
from vgp.model.brp import read_caserta  # noqa: E402
from vgp.model.mixed_pieces import generate  # noqa: E402
from vgp.planning import domain_file, load, task_from_data  # noqa: E402
from vgp.rules import RulePolicy, load_rules  # noqa: E402
from vgp.rules.lifted import plan_lifted  # noqa: E402

IPC = ROOT / "benchmarks" / "ipc"


class Counting:
    """A policy that counts the calls made to the one it wraps (its decisions)."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.calls = 0

    def __getattr__(self, name: str) -> Any:  # needs_estimate, lazy_estimate, ...
        return getattr(self.inner, name)

    def goals(self, ctx: Context, candidates: list[Goal]) -> list[Goal]:
        self.calls += 1
        return self.inner.goals(ctx, candidates)  # type: ignore[no-any-return]

    def operators(self, ctx: Context, goal: Goal, candidates: list[str]) -> list[str]:
        self.calls += 1
        return self.inner.operators(ctx, goal, candidates)  # type: ignore[no-any-return]

    def bindings(self, ctx: Context, goal: Goal, operator: str, candidates: list[int]
                 ) -> list[int]:
        self.calls += 1
        return self.inner.bindings(ctx, goal, operator, candidates)  # type: ignore[no-any-return]

    def apply_first(self, ctx: Context, action: int) -> bool:
        self.calls += 1
        return self.inner.apply_first(ctx, action)  # type: ignore[no-any-return]


@dataclass
class Spec:
    name: str
    build: Callable[[], tuple[Task, Any]]  # task and policy (None: the estimate's)
    strategy: str  # dfs | gbfs (ground engine) | lifted (the rules' lifted descent)


def _mixed() -> tuple[Task, Any]:
    dpath = domain_file("mixed_pieces")
    task = task_from_data(dpath, generate(8, 8, 30, 12, 1).problem())
    return task, RulePolicy(load_rules(dpath.with_suffix(".rules"), dpath))


def _caserta() -> tuple[Task, Any]:
    dpath = domain_file("port")
    sc = read_caserta(ROOT / "benchmarks" / "caserta" / "10x10" / "data10-10-1.dat")
    task = task_from_data(dpath, sc.problem())
    return task, RulePolicy(load_rules(dpath.with_suffix(".rules"), dpath))


def _ipc(domain: str, problem: str) -> Callable[[], tuple[Task, Any]]:
    def build() -> tuple[Task, Any]:
        return load([IPC / domain / "domain.pddl", IPC / domain / problem]).task, None
    return build


SPECS = (
    Spec("mixed-8x8", _mixed, "dfs"),
    Spec("caserta-10x10", _caserta, "lifted"),
    Spec("blocks-9-0", _ipc("blocks", "probBLOCKS-9-0.pddl"), "gbfs"),
    Spec("logistics-8-0", _ipc("logistics00", "problogistics-8-0.pddl"), "gbfs"),
    Spec("depot-2", _ipc("depot", "pfile2.pddl"), "gbfs"),
)


def run(spec: Spec, repeat: int, time_limit: float) -> dict[str, Any]:
    task, inner = spec.build()
    if spec.strategy == "lifted":
        return run_lifted(spec, task, inner, repeat, time_limit)
    gt = ground(task)
    best: dict[str, Any] | None = None
    for _ in range(repeat):
        policy = Counting(inner) if inner is not None else None
        t0 = time.process_time()
        res = search(task, spec.strategy, time_limit, policy=policy, improve=False, grounded=gt)
        dt = time.process_time() - t0
        if res.status is not Status.SOLVED:
            raise SystemExit(f"{spec.name}: {res.status.value} after {res.nodes} nodes")
        calls = policy.calls if policy is not None else sum(
            res.decisions.get(k, 0) for k in ("goal", "operator"))
        text = "\n".join(f"{a.name} {' '.join(a.args)}" for a in res.plan)
        row = {"task": spec.name, "nodes": res.nodes, "generated": res.generated,
               "decisions": calls, "search_s": dt, "cost": res.cost, "length": len(res.plan),
               "hash": hashlib.sha256(text.encode()).hexdigest()[:12]}
        if best is None or dt < best["search_s"]:
            best = row
    assert best is not None
    best["calls"] = python_calls(lambda: search(task, spec.strategy, time_limit, policy=inner,
                                                improve=False, grounded=gt))
    return _rates(best)


def python_calls(fn: Callable[[], object]) -> int:
    """Python function calls ``fn()`` makes: a measure of work that the machine's load does
    not blur (CPU times on a shared machine varied by half between identical runs)."""
    prof = cProfile.Profile()
    prof.runcall(fn)
    return int(pstats.Stats(prof).total_calls)  # type: ignore[attr-defined]


def run_lifted(spec: Spec, task: Task, policy: RulePolicy, repeat: int, time_limit: float
               ) -> dict[str, Any]:
    """The lifted descent: its steps are the nodes (one descent, one action each), the rules'
    decisions those it counts (goal, operator and bindings choices)."""
    best: dict[str, Any] | None = None
    for _ in range(repeat):
        t0 = time.process_time()
        res = plan_lifted(task, policy.rules, time_limit)
        dt = time.process_time() - t0
        if res.status != "solved":
            raise SystemExit(f"{spec.name}: {res.status} after {res.steps} steps")
        text = "\n".join(f"{a.name} {' '.join(a.args)}" for a in res.plan)
        row = {"task": spec.name, "nodes": res.steps, "generated": res.steps,
               "decisions": sum(res.decisions.values()), "search_s": dt, "cost": res.cost,
               "length": len(res.plan), "hash": hashlib.sha256(text.encode()).hexdigest()[:12]}
        if best is None or dt < best["search_s"]:
            best = row
    assert best is not None
    best["calls"] = python_calls(lambda: plan_lifted(task, policy.rules, time_limit))
    return _rates(best)


def _rates(best: dict[str, Any]) -> dict[str, Any]:
    best["nodes_per_s"] = best["nodes"] / best["search_s"]
    best["us_per_decision"] = 1e6 * best["search_s"] / max(1, best["decisions"])
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="searches per task (default: 3)")
    ap.add_argument("--tasks", nargs="+", default=[s.name for s in SPECS],
                    help="tasks to run (default: all)")
    ap.add_argument("--time-limit", type=float, default=120.0,
                    help="per search, seconds (default: 120)")
    ap.add_argument("--json", type=Path, help="write the rows to this file")
    ap.add_argument("--check", type=Path, help="compare plans and nodes with this --json file")
    args = ap.parse_args()
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"{'task':<15} {'nodes':>7} {'decisions':>9} {'search_s':>9} {'nodes/s':>9} "
          f"{'us/dec':>7} {'calls/node':>10} {'cost':>5} {'len':>4} {'plan hash':<12} "
          f"{'vs before (nodes/s, calls)':>26}")
    before = {}
    if args.check:
        before = {r["task"]: r for r in json.loads(args.check.read_text())["rows"]}
    rows = []
    failed = False
    for spec in SPECS:
        if spec.name not in args.tasks:
            continue
        row = run(spec, args.repeat, args.time_limit)
        rows.append(row)
        ratio = ""
        if spec.name in before:
            b = before[spec.name]
            ratio = f"{row['nodes_per_s'] / b['nodes_per_s']:.2f}x"
            if "calls" in b:
                ratio += f" {b['calls'] / row['calls']:.2f}x fewer"
            if (row["hash"], row["cost"]) != (b["hash"], b["cost"]):
                ratio += " PLAN DIFFERS"
                failed = True
            elif row["nodes"] != b["nodes"]:
                ratio += f" nodes {b['nodes']}->{row['nodes']}"
        print(f"{row['task']:<15} {row['nodes']:>7} {row['decisions']:>9} "
              f"{row['search_s']:>9.3f} {row['nodes_per_s']:>9.0f} "
              f"{row['us_per_decision']:>7.1f} {row['calls'] / row['nodes']:>10.0f} "
              f"{row['cost']!s:>5} {row['length']:>4} "
              f"{row['hash']:<12} {ratio:>26}", flush=True)
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if args.json:
        commit = os.popen(f"git -C {ROOT} rev-parse --short HEAD").read().strip()
        args.json.write_text(json.dumps({"commit": commit, "rows": rows}, indent=1) + "\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
