"""Soundness sweep: generated scenarios of both domains, the plan ``vgp solve --json`` reports
replayed by an oracle written apart from the planner (tests/oracle/replay_checker.py, which reads
the YAML itself) and by unified-planning's validator on the exported PDDL; the cost is
recomputed by both. Any disagreement (validity or cost) is a bug and is kept with its scenario.

    python bench/soundness.py [--mixed 200] [--port 200] [--seed 0] [--time-limit 20]
                              [--size small|large] [--out DIR]

Port scenarios cycle over both cost models x restricted/free relocations. Each command runs in
a forked child (tests/fuzz/runner.py) with a wall timeout; a scenario without a plan is
counted, its "unsolvable" checked by Fast Downward (a plan found there is a disagreement).
``--recheck FILE...`` judges saved scenarios again.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
import warnings
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.fuzz import runner  # noqa: E402
from tests.oracle.replay_checker import Rejected, check  # noqa: E402

PORT_VARIANTS = [(cost, restricted) for cost in ("travel", "relocations")
                 for restricted in (False, True)]


# the largest board and port sides drawn: --large goes past the small default ones
SIZES = {"small": {"side": 5, "depth": 2, "width": 3, "height": 3},
         "large": {"side": 8, "depth": 3, "width": 6, "height": 5}}
SIZE = dict(SIZES["small"])  # the sizes in use; main() sets them


def mixed_argv(rng: random.Random, seed: int) -> list[str]:
    rows, cols = rng.randint(1, SIZE["side"]), rng.randint(2, SIZE["side"])
    blocks = rng.randint(1, rows * cols - 1)
    return ["generate", "mixed-pieces", "--rows", str(rows), "--cols", str(cols),
            "--blocks", str(blocks), "--labels", str(rng.randint(1, min(6, blocks))),
            "--cell-size", rng.choice(["0.05", "0.03", "0.1", "0.077"]), "--seed", str(seed)]


def port_argv(rng: random.Random, seed: int, variant: int) -> list[str]:
    cost, restricted = PORT_VARIANTS[variant % len(PORT_VARIANTS)]
    depth, width = rng.randint(1, SIZE["depth"]), rng.randint(2, SIZE["width"])
    height = rng.randint(2, SIZE["height"])
    in_port = rng.randint(1, max(1, depth * width * height // 2))
    on_ship = rng.randint(0, 2)
    argv = ["generate", "port", "--seed", str(seed), "--depth", str(depth), "--width",
            str(width), "--max-height", str(height), "--in-port", str(in_port),
            "--on-ship", str(on_ship), "--large", str(rng.randint(0, min(2, in_port + on_ship))),
            "--returns", str(rng.randint(0, min(2, in_port))),
            "--retrievals", str(rng.randint(1, min(3, in_port))), "--cost", cost,
            "--cell-size", rng.choice(["0.1", "0.05", "0.25"])]
    return [*argv, "--restricted"] if restricted else argv


def up_verdict(domain: Path, problem_pddl: str, plan: list[str]) -> tuple[bool, int | None, str]:
    """unified-planning's own reading of the exported problem and its validator's verdict."""
    import unified_planning.shortcuts as up
    from unified_planning.io import PDDLReader
    from unified_planning.plans import ActionInstance, SequentialPlan

    up.get_environment().credits_stream = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        problem = PDDLReader().parse_problem_string(domain.read_text(), problem_pddl)
        steps = []
        for line in plan:
            name, *args = line.strip()[1:-1].split()
            steps.append(ActionInstance(problem.action(name),
                                        tuple(problem.object(a) for a in args)))
        with up.PlanValidator(name="sequential_plan_validator") as v:
            res = v.validate(problem, SequentialPlan(steps))
    if res.status.name != "VALID":
        return False, None, " ".join(m.message for m in res.log_messages or [])[:300]
    values = list((res.metric_evaluations or {}).values())
    if not values:
        return True, None, ""
    value = values[0].constant_value() if hasattr(values[0], "constant_value") else values[0]
    return True, round(float(value)), ""


@dataclass
class Sweep:
    counts: Counter[str] = field(default_factory=Counter)
    disagreements: list[dict[str, Any]] = field(default_factory=list)
    rows: list[dict[str, Any]] = field(default_factory=list)


def judge(kind: str, gen: list[str], out: Path, time_limit: float, sweep: Sweep,
          saved: Path | None = None) -> bool:
    """Generate one scenario (or take ``saved``), solve it, replay the plan both ways, record
    any disagreement. False when ``vgp generate`` refuses the options (too many containers...)."""
    if saved is None:
        made = runner.run(gen, 60)
        if made.code != 0:
            sweep.counts[f"{kind} generate refused"] += 1
            return False
        scenario, text = out / f"{kind}-{len(sweep.rows):03d}.yaml", made.stdout
        scenario.write_text(text, encoding="utf-8")
    else:
        scenario, text = saved, saved.read_text(encoding="utf-8")
    solved = runner.run(["solve", "--json", "--time-limit", str(time_limit), str(scenario)],
                        time_limit + 60)
    row: dict[str, Any] = {"kind": kind, "scenario": scenario.name, "generate": gen,
                           "exit": solved.code, "seconds": round(solved.seconds, 2)}
    sweep.rows.append(row)
    if solved.code == 1:
        # No plan: a claim of unsolvability is checked by Fast Downward (a generated port can
        # be unsolvable: a large container with nowhere to go); a timeout is only counted.
        status = json.loads(solved.stdout).get("status", "?")
        row["status"] = status
        if status == "unsolvable":
            fd = runner.run(["solve", "--json", "--planner", "fd", "--time-limit",
                             str(time_limit), str(scenario)], time_limit + 60)
            row["fd_exit"] = fd.code
            status += " (fd agrees)" if fd.code == 1 else f" (fd: exit {fd.code})"
            if fd.code == 0:
                sweep.disagreements.append(row)
        sweep.counts[f"{kind} no plan: {status}"] += 1
        return True
    if solved.code != 0:
        status = "hang" if solved.hang else f"exit {solved.code}"
        sweep.counts[f"{kind} {status}"] += 1
        row["stderr"] = solved.stderr[-500:]
        sweep.disagreements.append(row)
        return True
    report = json.loads(solved.stdout)
    plan, cost = report["plan"], report["cost"]
    try:
        oracle_cost: int | None = check(text, plan)
        oracle_why = ""
    except Rejected as e:
        oracle_cost, oracle_why = None, str(e)
    exported = runner.run(["export-pddl", str(scenario)], 60)
    domain = ROOT / "domains" / ("port.pddl" if kind.startswith("port") else "mixed_pieces.pddl")
    up_valid, up_cost, up_why = up_verdict(domain, exported.stdout, plan)
    row.update(cost=cost, steps=len(plan), oracle_cost=oracle_cost, up_cost=up_cost,
               valid=report.get("valid"))
    agree = oracle_cost is not None and up_valid and oracle_cost == cost == up_cost
    sweep.counts[f"{kind} solved"] += 1
    if not agree:
        row.update(oracle=oracle_why, up=up_why, plan=plan)
        sweep.disagreements.append(row)
        sweep.counts[f"{kind} DISAGREE"] += 1
    return True


def sweep(n_mixed: int, n_port: int, seed: int, time_limit: float, out: Path,
          log: Any = None) -> Sweep:
    out.mkdir(parents=True, exist_ok=True)
    runner.preload()
    rng = random.Random(seed)
    result = Sweep()
    tried = 0  # generator seeds used, refused ones included: a refusal draws new options
    progress = out / "rows.jsonl"  # a row per scenario as it is judged: a stopped sweep keeps them
    progress.unlink(missing_ok=True)

    def logged(line: str) -> None:
        with progress.open("a", encoding="utf-8") as f:
            f.write(json.dumps(result.rows[-1]) + "\n")
        if log:
            log(line)

    for i in range(n_mixed):
        while not judge("mixed", mixed_argv(rng, seed * 100_000 + tried), out, time_limit,
                        result):
            tried += 1
        tried += 1
        logged(f"mixed {i + 1}/{n_mixed} {dict(result.counts)}")
    for i in range(n_port):
        cost, restricted = PORT_VARIANTS[i % len(PORT_VARIANTS)]
        kind = f"port-{cost}-{'restricted' if restricted else 'free'}"
        while not judge(kind, port_argv(rng, seed * 100_000 + tried, i), out, time_limit,
                        result):
            tried += 1
        tried += 1
        logged(f"port {i + 1}/{n_port} {dict(result.counts)}")
    (out / "rows.json").write_text(json.dumps(result.rows, indent=1), encoding="utf-8")
    (out / "disagreements.json").write_text(json.dumps(result.disagreements, indent=1),
                                            encoding="utf-8")
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mixed", type=int, default=200)
    ap.add_argument("--port", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=20)
    ap.add_argument("--size", choices=SIZES, default="small",
                    help="small: boards up to 5x5, ports up to 2 bays x 3 columns x 3 tiers; "
                    "large: boards up to 8x8, ports up to 3 x 6 x 5")
    ap.add_argument("--out", type=Path, default=Path("soundness-out"))
    ap.add_argument("--recheck", nargs="+", type=Path, metavar="FILE",
                    help="judge these saved scenarios (kind from the file name) instead")
    args = ap.parse_args()
    SIZE.update(SIZES[args.size])
    start = time.monotonic()
    if args.recheck:
        runner.preload()
        result = Sweep()
        for path in args.recheck:
            kind = path.name.rsplit("-", 1)[0]
            judge(kind, [], args.out, args.time_limit, result, saved=path)
        print(dict(result.counts), json.dumps(result.disagreements, indent=1))
        return
    result = sweep(args.mixed, args.port, args.seed, args.time_limit, args.out,
                   log=lambda s: print(s, file=sys.stderr, flush=True))
    print(f"{'outcome':40} {'scenarios':>9}")
    for key, n in sorted(result.counts.items()):
        print(f"{key:40} {n:9}")
    print(f"disagreements: {len(result.disagreements)} (in {args.out}/disagreements.json); "
          f"{time.monotonic() - start:.0f} s")


if __name__ == "__main__":
    main()
