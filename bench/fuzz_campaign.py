"""The long fuzz campaign: N cases over every input kind (tests/fuzz/cases.py, the suite's own
generators), each run by a fork server (vgp imported once, a child per case with a wall
timeout and an address-space limit), so hangs and memory blow-ups are caught and counted.

    python bench/fuzz_campaign.py --cases 10000 --seed 0 --jobs 1 --out fuzz-out

Writes ``table.txt`` (per kind: cases, exit 0/1/2, tracebacks, hangs, memory-outs, bad stderr,
slowest case), ``classes.txt`` (failures grouped by defect signature, one reproducer each),
``cases.jsonl`` (every case) and ``fail/<kind>-<seed>/`` for every failing case: its input
files, ``argv.txt`` and ``stderr.txt``; ``python bench/fuzz_campaign.py --replay KIND SEED``
runs one case again. Case i is kind ``KINDS[i % len(KINDS)]`` with seed ``S * 10**6 + i``;
``--budget-s`` stops starting cases after that long (the table counts the cases that ran).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.fuzz import cases, runner  # noqa: E402


def signature(kind: str, problems: list[str], stderr: str) -> str:
    """A failure's defect class: what broke and the last line said, numbers and paths out."""
    lines = [ln for ln in stderr.strip().splitlines() if ln.strip()]
    last = lines[-1] if lines else ""
    if "traceback" in problems or "memory-out" in problems:
        m = re.search(r"^(\w+(?:Error|Exception|Exit)\w*)", last)
        last = m.group(1) if m else last
    last = re.sub(r"\d+", "N", re.sub(r"\S*/", "", last))[:90]
    return f"{kind}: {problems[0].split(':')[0]}: {last}"


def worker(indices: list[int], seed: int, out: Path, log: Path, until: float) -> None:
    """Run the cases ``indices`` one after another, until the monotonic time ``until``; one
    JSON line each into ``log``."""
    with log.open("a", encoding="utf-8") as f:
        for i in indices:
            if time.monotonic() > until:
                break
            kind = cases.ALL_KINDS[i % len(cases.ALL_KINDS)]
            case_seed = seed * 10**6 + i
            case = cases.make(kind, case_seed)
            o = cases.execute(case, out)
            problems = o.problems()
            row: dict[str, Any] = {"i": i, "kind": kind, "seed": case_seed,
                                   "mutation": case.mutation, "argv": case.argv, "code": o.code,
                                   "seconds": round(o.seconds, 3), "problems": problems}
            if problems:
                row["signature"] = signature(kind, problems, o.stderr)
                keep(case, o, out / "fail" / f"{kind}-{case_seed}")
            f.write(json.dumps(row) + "\n")
            f.flush()


def keep(case: cases.Case, o: runner.Outcome, where: Path) -> None:
    """The failing case's reproducer: its files (specials described), argv, stderr."""
    where.mkdir(parents=True, exist_ok=True)
    for name, content in case.files.items():
        if isinstance(content, bytes):
            (where / name).write_bytes(content)
        else:
            (where / f"{name}.special").write_text(f"{content}\n", encoding="utf-8")
    (where / "argv.txt").write_text(" ".join(case.argv) + "\n", encoding="utf-8")
    (where / "stderr.txt").write_text(o.stderr[-20_000:], encoding="utf-8")


def table(rows: list[dict[str, Any]]) -> str:
    head = (f"{'kind':14} {'cases':>6} {'exit0':>6} {'exit1':>6} {'exit2':>6} {'trace':>6} "
            f"{'hang':>5} {'mem':>5} {'stderr':>6} {'other':>5}  slowest")
    out = [head]
    by_kind: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        by_kind[r["kind"]].append(r)
    for kind in [*cases.ALL_KINDS, "total"]:
        rs = rows if kind == "total" else by_kind.get(kind, [])
        if not rs:
            continue
        codes = Counter(r["code"] for r in rs)
        probs = Counter(p.split(":")[0].split(" ")[0] for r in rs for p in r["problems"])
        lines = sum(any("stderr lines" in p for p in r["problems"]) for r in rs)
        other = probs["exit"] - lines  # exit codes outside 0/1/2 that are no traceback
        slow = max(rs, key=lambda r: r["seconds"])
        out.append(
            f"{kind:14} {len(rs):6} {codes[0]:6} {codes[1]:6} {codes[2]:6} "
            f"{probs['traceback']:6} {probs['hang']:5} {probs['memory-out']:5} {lines:6} "
            f"{other:5}  {slow['seconds']:.1f} s ({slow['kind']} {slow['seed']} {slow['mutation']})"
        )
    return "\n".join(out) + "\n"


def classes(rows: list[dict[str, Any]]) -> str:
    groups: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        if r["problems"]:
            groups[r["signature"]].append(r)
    out = []
    for sig, rs in sorted(groups.items(), key=lambda kv: -len(kv[1])):
        r = rs[0]
        out.append(f"{len(rs):5}  {sig}\n       e.g. fail/{r['kind']}-{r['seed']}: "
                   f"({r['mutation']}) vgp {' '.join(r['argv'])}")
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("fuzz-out"))
    ap.add_argument("--budget-s", type=float, default=float("inf"),
                    help="start no case after this many seconds")
    ap.add_argument("--replay", nargs=2, metavar=("KIND", "SEED"), help="run one case again")
    args = ap.parse_args()
    runner.preload()
    if args.replay:
        case = cases.make(args.replay[0], int(args.replay[1]))
        o = cases.execute(case)
        print(case.describe())
        print(f"exit {o.code} in {o.seconds:.2f} s; problems: {o.problems()}\n{o.stderr}")
        return
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    logs = [out / f"cases-{j}.jsonl" for j in range(args.jobs)]
    for log in logs:
        log.unlink(missing_ok=True)
    pids = []
    for j in range(args.jobs):  # a fork server per job, each its share of the cases
        pid = os.fork()
        if pid == 0:
            try:
                worker(list(range(j, args.cases, args.jobs)), args.seed, out, logs[j],
                       start + args.budget_s)
            finally:
                os._exit(0)
        pids.append(pid)
    for pid in pids:
        os.waitpid(pid, 0)
    rows = sorted((json.loads(line) for log in logs for line in log.read_text().splitlines()),
                  key=lambda r: r["i"])
    (out / "cases.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    for log in logs:
        log.unlink()
    text = table(rows)
    (out / "table.txt").write_text(text, encoding="utf-8")
    (out / "classes.txt").write_text(classes(rows), encoding="utf-8")
    print(text + f"{len(rows)} cases in {time.monotonic() - start:.0f} s; classes: "
          f"{out / 'classes.txt'}")


if __name__ == "__main__":
    main()
