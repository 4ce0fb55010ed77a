"""IPC coverage side by side: `vgp solve` and pyperplan (GBFS + hFF) as whole processes on
every problem under benchmarks/ipc/, each killed at the same wall-clock limit.

    python bench/ipc_coverage.py [--time-limit 30] [--domains blocks,rovers] [--max-per-domain N]

A problem counts as solved by a planner when its process printed a plan within the limit
(start-up included) and that plan is valid. Every plan, vgp's and pyperplan's, is checked by
unified-planning's validator in this process (independent of vgp's replay, which
`vgp solve` already used); where unified-planning cannot read the PDDL (tyreworld's domain
names problem objects) vgp's replay is the check and the row says so. Per domain it prints
problems, solved by each, and the median whole-process time by each over all the domain's
problems (an unsolved problem counts at the limit), then the totals and the domains where vgp
loses.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from planners import IPC, run_pyperplan  # noqa: E402

from vgp.errors import VgpError  # noqa: E402
from vgp.model.plan import parse_plan_lines  # noqa: E402


@dataclass
class Run:
    solved: bool
    time_s: float
    length: int | None
    note: str = ""


def natural(p: Path) -> list[int | str]:
    return [int(x) if x.isdigit() else x for x in re.split(r"(\d+)", p.name)]


def problems(domains: list[str] | None, most: int | None) -> list[tuple[str, Path, Path]]:
    items = []
    for dom in sorted(d for d in IPC.iterdir() if d.is_dir()):
        if domains and dom.name not in domains:
            continue
        probs = sorted((p for p in dom.glob("*.pddl") if p.name != "domain.pddl"), key=natural)
        items += [(dom.name, dom / "domain.pddl", p) for p in probs[:most]]
    return items


def run_vgp(domain: Path, problem: Path, limit: float) -> tuple[Run, list[str]]:
    exe = shutil.which("vgp") or str(Path(sys.executable).parent / "vgp")
    start = time.monotonic()
    try:
        proc = subprocess.run([exe, "solve", str(domain), str(problem), "--time-limit",
                               str(limit), "--json"], capture_output=True, text=True,
                              timeout=limit)
    except subprocess.TimeoutExpired:
        return Run(False, limit, None, "killed at the limit"), []
    elapsed = time.monotonic() - start
    try:
        out = json.loads(proc.stdout.strip().splitlines()[-1])
    except (json.JSONDecodeError, IndexError):
        return Run(False, elapsed, None, f"exit {proc.returncode}: "
                   + (proc.stderr.strip().splitlines() or [""])[-1][:70]), []
    if out.get("status") != "solved":
        return Run(False, elapsed, None, f"{out.get('status')}: {out.get('message', '')}"[:70]), []
    return Run(True, elapsed, len(out["plan"])), list(out["plan"])


def check(domain: Path, problem: Path, steps: list[str], run: Run) -> None:
    """Unified-planning's verdict on the plan (vgp's replay where it cannot read the PDDL)."""
    from vgp.pddl import parse_problem
    from vgp.planning.inputs import load
    from vgp.planning.plan import replay_verdict
    from vgp.planning.validate import validate

    plan = parse_plan_lines(steps)
    try:
        verdict = validate(parse_problem(domain, problem), plan)
    except VgpError:
        verdict = replay_verdict(load([domain, problem]).task, plan)
        run.note = "checked by vgp replay (unified-planning cannot read it)"
    if not verdict.valid:
        run.solved, run.note = False, f"INVALID: {verdict.describe()}"[:70]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--time-limit", type=float, default=30.0,
                    help="wall-clock seconds per planner process (default 30)")
    ap.add_argument("--domains", help="comma-separated folders of benchmarks/ipc (default all)")
    ap.add_argument("--max-per-domain", type=int, default=None,
                    help="the first N problems of each domain (default all)")
    ap.add_argument("--summarise", metavar="LOG",
                    help="only print the summary of the rows of an earlier run's output "
                    "(a run stopped before the end: the domains it finished)")
    args = ap.parse_args()
    limit = args.time_limit
    if args.summarise:
        summarise(rows_of(Path(args.summarise), limit), limit)
        return
    rows: dict[str, list[tuple[Run, Run]]] = {}
    print(f"{'problem':44} {'vgp':>7} {'len':>4} {'pyperplan':>9} {'len':>4}  note")
    for dom_name, domain, problem in problems(
            args.domains.split(",") if args.domains else None, args.max_per_domain):
        vgp, steps = run_vgp(domain, problem, limit)
        if vgp.solved:
            check(domain, problem, steps, vgp)
        pr = run_pyperplan(domain, problem, limit)
        peer = Run(pr.solved, pr.time_s, pr.cost)
        if peer.solved and pr.steps is not None:
            check(domain, problem, pr.steps, peer)
        rows.setdefault(dom_name, []).append((vgp, peer))
        notes = "; ".join(f"{who}: {r.note}" for who, r in (("vgp", vgp), ("pyperplan", peer))
                          if r.note)
        print(f"{dom_name + '/' + problem.stem:44} {_cell(vgp):>7} {_len(vgp):>4} "
              f"{_cell(peer):>9} {_len(peer):>4}  {notes}", flush=True)
    summarise(rows, limit)


def rows_of(log: Path, limit: float) -> dict[str, list[tuple[Run, Run]]]:
    """The rows a run printed (time or '-', length or '-' for each planner); a domain whose
    last problem is not there is dropped: its median would be of a part."""
    rows: dict[str, list[tuple[Run, Run]]] = {}
    for line in log.read_text(encoding="utf-8").splitlines():
        cells = line.split()
        if len(cells) < 5 or "/" not in cells[0] or line.startswith("problem"):
            continue
        runs = [Run(t != "-", float(t) if t != "-" else limit, None if n == "-" else int(n))
                for t, n in (cells[1:3], cells[3:5])]
        rows.setdefault(cells[0].split("/", 1)[0], []).append((runs[0], runs[1]))
    done = {d for d, pairs in rows.items()
            if len(pairs) == len(problems([d], None))}
    return {d: pairs for d, pairs in rows.items() if d in done}


def _cell(r: Run) -> str:
    return f"{r.time_s:.2f}" if r.solved else "-"


def _len(r: Run) -> str:
    return str(r.length) if r.solved and r.length is not None else "-"


def _median(runs: list[Run], limit: float) -> float:
    return statistics.median(r.time_s if r.solved else limit for r in runs)


def summarise(rows: dict[str, list[tuple[Run, Run]]], limit: float) -> None:
    print(f"\nper domain at {limit:g} s (whole process; median over all problems, an unsolved "
          "one at the limit)")
    print(f"{'domain':26} {'probs':>5} {'vgp':>4} {'pyp':>4} {'vgp med':>8} {'pyp med':>8}")
    losses = []
    for name, pairs in rows.items():
        mine, peer = [a for a, _ in pairs], [b for _, b in pairs]
        sv, sp = sum(r.solved for r in mine), sum(r.solved for r in peer)
        mv, mp = _median(mine, limit), _median(peer, limit)
        print(f"{name:26} {len(pairs):5} {sv:4} {sp:4} {mv:8.2f} {mp:8.2f}")
        if sv < sp or mv > mp:
            losses.append(f"{name} (solved {sv} vs {sp}, median {mv:.2f} vs {mp:.2f} s)")
    every = [p for pairs in rows.values() for p in pairs]
    mine, peer = [a for a, _ in every], [b for _, b in every]
    print(f"{'total':26} {len(every):5} {sum(r.solved for r in mine):4} "
          f"{sum(r.solved for r in peer):4} {_median(mine, limit):8.2f} "
          f"{_median(peer, limit):8.2f}")
    print("vgp loses on: " + ("; ".join(losses) if losses else "no domain"))


if __name__ == "__main__":
    main()
