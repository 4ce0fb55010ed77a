"""Mixed pieces: the rules' first plan and the anytime mode against the optimum, the paper's
greedy, a lower bound and Fast Downward; with versus without rules.

    .venv/bin/python bench/rules_mixed_pieces.py optima   # once: FD-opt optima -> TSV (slow)
    .venv/bin/python bench/rules_mixed_pieces.py small    # 4a: anytime vs the optimum, 1 s
    .venv/bin/python bench/rules_mixed_pieces.py large    # 4b: 8x8, anytime vs greedy, LB, FD
    .venv/bin/python bench/rules_mixed_pieces.py rules    # 4e: with versus without rules
    .venv/bin/python bench/rules_mixed_pieces.py first [--seeds N] [--bare-limit S]

Every vgp plan is validated by unified-planning (``vgp.planning.plan``); the cost reported is
the validator's. Times are wall clock of the engine (grounding, search, improvement), not of
validation. Not a test.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from statistics import mean, median

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the test oracle lives in tests/

from tests.rules.greedy_reference import paper_greedy, state_greedy  # noqa: E402
from vgp.gps import ground  # noqa: E402
from vgp.gps.engine import plan as search  # noqa: E402
from vgp.gps.search import dfs  # noqa: E402
from vgp.gps.status import Status  # noqa: E402
from vgp.model.mixed_pieces import (  # noqa: E402
    MixedPiecesScenario,
    generate,
    grid_cells,
)
from vgp.planning import (  # noqa: E402
    Outcome,
    PlanOptions,
    Problem,
    domain_file,
    plan,
    task_from_data,
)
from vgp.rules import RulePolicy, RuleSet, load_rules, rules_for_domain  # noqa: E402
from vgp.vision.compare import assignment  # noqa: E402

OPTIMA = ROOT / "bench/data/mixed_small_optima.tsv"
OPTIMA_COMMAND = ("vgp solve X --planner fd-opt --time-limit 120 "
                  "(bench/rules_mixed_pieces.py optima)")
SMALL_SIZES = ((3, 3), (3, 4), (4, 4))
SMALL_BLOCKS = (4, 5, 6, 3, 5, 6, 4, 6, 5)


def small_set() -> list[tuple[int, int, int, int, int]]:
    """(rows, cols, blocks, letters, seed) of the 4a instances: 3x3, 3x4 and 4x4 boards with
    3-6 blocks; a third with one duplicate letter, a third with more, a third with none."""
    out = []
    for i in range(27):
        rows, cols = SMALL_SIZES[i % 3]
        blocks = SMALL_BLOCKS[i // 3]
        kind = (i // 3) % 3
        letters = blocks - 1 if kind == 0 else max(2, blocks - 2) if kind == 1 else blocks
        out.append((rows, cols, blocks, letters, 100 + i))
    return out


def scenario_problem(sc: MixedPiecesScenario) -> Problem:
    domain = domain_file("mixed_pieces")
    data = sc.problem()
    return Problem(domain, task_from_data(domain, data), data, sc)


def cmd_optima(args: argparse.Namespace) -> None:
    """FD-opt (A* with LM-cut) on every small instance, one at a time, into the TSV."""
    lines = [f"# {OPTIMA_COMMAND}; generator: vgp.model.mixed_pieces.generate(rows, cols, "
             "blocks, letters, seed); optimum '-' = not proven within the limit",
             "rows\tcols\tblocks\tletters\tseed\toptimum\tfd_opt_s"]
    for rows, cols, blocks, letters, seed in small_set():
        sc = generate(rows, cols, blocks, letters, seed)
        out = plan(scenario_problem(sc), PlanOptions(planner="fd-opt", time_limit=args.limit))
        cost = str(out.cost) if out.status == "solved" and out.valid else "-"
        lines.append(f"{rows}\t{cols}\t{blocks}\t{letters}\t{seed}\t{cost}\t{out.time_s:.1f}")
        print(lines[-1], flush=True)
        OPTIMA.parent.mkdir(parents=True, exist_ok=True)
        OPTIMA.write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_optima() -> list[tuple[int, int, int, int, int, int]]:
    """The proven rows of the optima table: (rows, cols, blocks, letters, seed, optimum)."""
    out = []
    for line in OPTIMA.read_text(encoding="utf-8").splitlines():
        if line.startswith("#") or line.startswith("rows"):
            continue
        f = line.split("\t")
        if f[5] != "-":
            rows, cols, blocks, letters, seed, opt = (int(x) for x in f[:6])
            out.append((rows, cols, blocks, letters, seed, opt))
    return out


def mixed_rules() -> RuleSet:
    domain = domain_file("mixed_pieces")
    path = rules_for_domain(domain)
    assert path is not None
    return load_rules(path, domain)


def run_vgp(sc: MixedPiecesScenario, rules: RuleSet | None, limit: float, anytime: bool
            ) -> Outcome:
    """``vgp solve`` as the CLI runs it: the domain's rules with dfs, else gbfs."""
    return plan(scenario_problem(sc), PlanOptions(rules=rules, time_limit=limit, anytime=anytime))


def lower_bound(sc: MixedPiecesScenario) -> int:
    """Issue 3's bound: per letter, the minimum-cost assignment of blocks to its goal cells
    (a block may stay), plus the arm's way to the nearest block that must move, plus one cell
    pitch for every further block that must move."""
    board = dict(grid_cells(sc.initial))
    goal = dict(grid_cells(sc.goal))
    total = 0
    for letter in sorted(set(board.values())):
        blocks = sorted(c for c, x in board.items() if x == letter)
        cells = sorted(c for c, x in goal.items() if x == letter)
        assert len(blocks) == len(cells), "the generator keeps the letters' counts"
        cost = np.array([[0.0 if b == g else sc.move_cost(b, g) for g in cells]
                         for b in blocks])
        col = assignment(cost)
        total += int(sum(cost[i, col[i]] for i in range(len(blocks))))
    moving = [c for c, x in board.items() if goal.get(c) != x]
    if moving:
        total += min(0 if c == sc.arm else sc.move_cost(sc.arm, c) for c in moving)
        total += round(1000 * sc.cell_size) * (len(moving) - 1)
    return total


def load_note() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def cmd_small(args: argparse.Namespace) -> None:
    """4a: the anytime mode with the rules against FD-opt's optimum and the paper's greedy."""
    rules = mixed_rules()
    print(f"4a: {args.limit} s anytime, rules + dfs; optima from {OPTIMA.name} "
          f"({OPTIMA_COMMAND}); {load_note()}")
    print(f"{'board':>6} {'blk':>3} {'let':>3} {'seed':>4} {'opt':>5} {'greedy':>6} "
          f"{'first':>5} {'vgp':>5} {'vgp/opt':>7} {'time':>5}")
    ratios, greedy_ratios, first_ratios = [], [], []
    for rows, cols, blocks, letters, seed, opt in read_optima():
        sc = generate(rows, cols, blocks, letters, seed)
        out = run_vgp(sc, rules, args.limit, anytime=True)
        assert out.valid and out.cost is not None, out.message
        _, greedy = paper_greedy(sc)
        first = out.extra["first_cost"]
        ratios.append(out.cost / opt)
        greedy_ratios.append(greedy / opt)
        first_ratios.append(first / opt)
        print(f"{rows}x{cols:<4} {blocks:>3} {letters:>3} {seed:>4} {opt:>5} {greedy:>6} "
              f"{first:>5} {out.cost:>5} {out.cost / opt:>7.3f} {out.time_s:>5.2f}")
    print(f"mean over {len(ratios)}: vgp/opt {mean(ratios):.4f}  first plan/opt "
          f"{mean(first_ratios):.4f}  paper greedy/opt {mean(greedy_ratios):.4f}  "
          f"optimal {sum(r == 1 for r in ratios)}/{len(ratios)}; {load_note()}")


LARGE = tuple((20 + 5 * (i % 5), (3, 6, 9, 12)[i % 4], 200 + i) for i in range(10))


def cmd_large(args: argparse.Namespace) -> None:
    """4b: 8x8 boards, anytime with the rules against the paper's greedy, the lower bound
    and Fast Downward lama-first."""
    rules = mixed_rules()
    print(f"4b: 8x8, {args.limit} s anytime, rules + dfs; FD lama-first "
          f"{'off' if args.no_fd else f'{args.fd_limit} s'}; {load_note()}")
    print(f"{'blk':>3} {'let':>3} {'seed':>4} {'LB':>6} {'greedy':>6} {'first':>6} "
          f"{'vgp':>6} {'fd':>6} {'vgp/gr':>6} {'vgp/LB':>6} {'gr/LB':>6} {'fd/LB':>6} "
          f"{'1st s':>5} {'gr 1st':>6} {'time':>5}")
    rows: list[tuple[float, float, float, float | None]] = []
    firsts: list[float] = []
    for blocks, letters, seed in LARGE[:args.instances]:
        sc = generate(8, 8, blocks, letters, seed)
        lb = lower_bound(sc)
        _, greedy = paper_greedy(sc)
        out = run_vgp(sc, rules, args.limit, anytime=True)
        assert out.valid and out.cost is not None, out.message
        first = run_vgp(sc, rules, args.limit, anytime=False)
        fd_cost: int | None = None
        if not args.no_fd:
            fd = plan(scenario_problem(sc), PlanOptions(planner="fd", time_limit=args.fd_limit))
            fd_cost = fd.cost if fd.status == "solved" and fd.valid else None
        rows.append((out.cost / greedy, out.cost / lb, greedy / lb,
                     None if fd_cost is None else fd_cost / lb))
        print(f"{blocks:>3} {letters:>3} {seed:>4} {lb:>6} {greedy:>6} "
              f"{out.extra['first_cost']:>6} {out.cost:>6} {fd_cost or '-':>6} "
              f"{rows[-1][0]:>6.3f} {rows[-1][1]:>6.3f} {rows[-1][2]:>6.3f} "
              f"{'-' if rows[-1][3] is None else f'{rows[-1][3]:.3f}':>6} "
              f"{out.extra['first_plan_wall_s']:>5.3f} {first.time_s:>6.3f} {out.time_s:>5.2f}")
        firsts.append(out.extra["first_plan_wall_s"])
    fds = [r[3] for r in rows if r[3] is not None]
    print(f"first plan of the anytime run ('1st s'; 'gr 1st': the ground first plan without "
          f"--anytime): median {median(firsts):.3f} s, max {max(firsts):.3f} s")
    print(f"mean over {len(rows)}: vgp/greedy {mean(r[0] for r in rows):.4f}  vgp/LB "
          f"{mean(r[1] for r in rows):.4f}  greedy/LB {mean(r[2] for r in rows):.4f}  "
          f"fd/LB {mean(fds) if fds else float('nan'):.4f}; {load_note()}")


def cmd_rules(args: argparse.Namespace) -> None:
    """4e: the same instances with and without the rules: first plan (no improvement) and
    anytime, cost, nodes and time."""
    rules = mixed_rules()
    sets = [("small", [(r, c, b, n, s) for r, c, b, n, s, _ in read_optima()]),
            ("8x8", [(8, 8, b, n, s) for b, n, s in LARGE[:args.instances]])]
    print(f"4e: with versus without rules (no rules: gbfs, the default; first plan "
          f"limit {args.bare_limit} s; anytime {args.limit} s); {load_note()}")
    print(f"{'set':6} {'configuration':24} {'solved':>7} {'cost':>8} {'cost/ra':>9} "
          f"{'nodes':>8} {'time [s]':>9}")
    for name, instances in sets:
        table: dict[str, list[tuple[int | None, int, float]]] = {}
        for rows, cols, blocks, letters, seed in instances:
            sc = generate(rows, cols, blocks, letters, seed)
            task = scenario_problem(sc).task
            for label, rset in (("rules", rules), ("no rules", None)):
                policy = RulePolicy(rset) if rset is not None else None
                strategy = "dfs" if rset is not None else "gbfs"
                res = search(task, strategy, args.bare_limit, policy=policy, improve=False)
                table.setdefault(f"{label}, first plan", []).append(
                    (res.cost if res.status is Status.SOLVED else None, res.nodes, res.time_s))
                res = search(task, strategy, args.limit, policy=policy, anytime=True)
                table.setdefault(f"{label}, anytime", []).append(
                    (res.cost if res.status is Status.SOLVED else None, res.nodes, res.time_s))
        ref = table["rules, anytime"]
        for conf, got in table.items():
            solved = [k for k, r in enumerate(got) if r[0] is not None]
            avg = mean(got[k][0] or 0 for k in solved) if solved else float("nan")
            ratio = (mean((got[k][0] or 0) / (ref[k][0] or 1) for k in solved)
                     if solved else float("nan"))
            print(f"{name:6} {conf:24} {len(solved):>3}/{len(got):<3} {avg:>8.0f} "
                  f"{ratio:>9.3f} {mean(r[1] for r in got):>8.0f} "
                  f"{mean(r[2] for r in got):>9.3f}")
    print(f"(cost: mean over the instances the configuration solved; cost/ra: its mean ratio "
          f"to rules + anytime on those; nodes: first-plan search, all instances; "
          f"{load_note()})")


def cmd_first(args: argparse.Namespace) -> None:
    """The rules' first plan on 8x8 boards against the bare engine and the paper's greedy."""
    domain = domain_file("mixed_pieces")
    rules_path = rules_for_domain(domain)
    assert rules_path is not None
    rules = load_rules(rules_path, domain)
    rows: dict[str, list[tuple[int | None, int, float]]] = {}

    def record(name: str, cost: int | None, nodes: int, secs: float) -> None:
        rows.setdefault(name, []).append((cost, nodes, secs))

    for seed in range(args.seeds):
        sc = generate(args.rows, args.rows, args.blocks, args.labels, seed)
        task = task_from_data(domain, sc.problem())
        for strategy in ("dfs", "gbfs"):
            res = search(task, strategy, time_limit=args.bare_limit, policy=RulePolicy(rules),
                       improve=False)
            record(f"rules + {strategy}", res.cost, res.nodes, res.time_s)
        start = time.monotonic()
        gt = ground(task)
        res = dfs(gt, RulePolicy(rules), use_estimate=False)
        record("rules + dfs, no estimate", res.cost, res.nodes, time.monotonic() - start)
        for strategy in ("dfs", "gbfs"):
            res = search(task, strategy, time_limit=args.bare_limit, improve=False)
            record(f"no rules, {strategy}", res.cost if res.status is Status.SOLVED else None,
                   res.nodes, res.time_s)
        for name, algorithm in (("paper greedy (Python)", paper_greedy),
                                ("state greedy (Python)", state_greedy)):
            start = time.monotonic()
            _, cost = algorithm(sc)
            record(name, cost, 0, time.monotonic() - start)
    print(f"{args.rows}x{args.rows}, {args.blocks} blocks, {args.labels} letters, "
          f"{args.seeds} seeds")
    print(f"{'configuration':28} {'solved':>7} {'cost':>9} {'nodes':>8} {'time [s]':>9}")
    for name, rs in rows.items():
        solved = [r for r in rs if r[0] is not None]
        avg = mean(r[0] for r in solved if r[0] is not None) if solved else float("nan")
        print(f"{name:28} {len(solved):>3}/{len(rs):<3} {avg:>9.0f} "
              f"{mean(r[1] for r in rs):>8.0f} {mean(r[2] for r in rs):>9.3f}")


def main() -> None:
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    o = sub.add_parser("optima", help="FD-opt optima of the small set into bench/data")
    o.add_argument("--limit", type=float, default=120.0)
    o.set_defaults(func=cmd_optima)
    f = sub.add_parser("first", help="first plans on 8x8 boards, with and without rules")
    f.add_argument("--seeds", type=int, default=10)
    f.add_argument("--bare-limit", type=float, default=60.0)
    f.add_argument("--rows", type=int, default=8)
    f.add_argument("--blocks", type=int, default=30)
    f.add_argument("--labels", type=int, default=6)
    f.set_defaults(func=cmd_first)
    sm = sub.add_parser("small", help="4a: anytime against the cached optima")
    sm.add_argument("--limit", type=float, default=1.0)
    sm.set_defaults(func=cmd_small)
    la = sub.add_parser("large", help="4b: 8x8 anytime against greedy, lower bound, FD")
    la.add_argument("--limit", type=float, default=2.0)
    la.add_argument("--fd-limit", type=float, default=120.0)
    la.add_argument("--no-fd", action="store_true")
    la.add_argument("--instances", type=int, default=len(LARGE))
    la.set_defaults(func=cmd_large)
    ru = sub.add_parser("rules", help="4e: with versus without rules")
    ru.add_argument("--limit", type=float, default=2.0)
    ru.add_argument("--bare-limit", type=float, default=60.0)
    ru.add_argument("--instances", type=int, default=5)
    ru.set_defaults(func=cmd_rules)
    args = ap.parse_args()
    args.func(args)


if __name__ == "__main__":
    main()
