"""Whole-process wall time of ``vgp solve`` beside Fast Downward lama-first and pyperplan, in
one run: each command is a fresh process (interpreter, imports, reading, planning,
validation, writing), the commands taken in turns so that the machine's load falls on all
alike; the median and the fastest of N runs are reported.

    python bench/startup.py [--runs 7] [--before /work/wt-benchbase/.venv/bin/vgp]

Rows: vgp of this tree (rule files' cache warm, and off: ``VGP_CACHE_DIR=off``), vgp
``--validate up`` (unified-planning's import and validator, as every solve paid before), the
``--before`` package where given (the old start-up), Fast Downward lama-first (the binary
and driver up-fast-downward ships, run directly: no unified-planning import) and pyperplan
(GBFS + hFF) on hanoi, Fast Downward on tiny.yaml's exported PDDL too. Problems: hanoi with
3 discs (7 moves), tiny.yaml, a port with ``--time-limit 1`` (refused up front before this
work). CPU seconds (user + system) are
given beside, as wall time on a shared machine says much about the neighbours. Bytecode is
written and reused, as in any installation (``PYTHONDONTWRITEBYTECODE`` is dropped for the
children); the warm-up run of each command writes it."""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PY = Path(sys.executable)
VGP = PY.parent / "vgp"
HANOI = (ROOT / "benchmarks/ipc/hanoi/domain.pddl", ROOT / "benchmarks/ipc/hanoi/pfile3.pddl")
TINY = ROOT / "problems/mixed_pieces/tiny.yaml"
PORT = ROOT / "problems/port/small.yaml"


@dataclass
class Case:
    problem: str
    planner: str
    argv: list[str]
    env: dict[str, str] = field(default_factory=dict)
    walls: list[float] = field(default_factory=list)
    cpus: list[float] = field(default_factory=list)
    codes: list[int] = field(default_factory=list)
    cwd: Path | None = None


def _fd_driver() -> Path | None:
    try:
        import up_fast_downward
    except ImportError:
        return None
    driver = Path(up_fast_downward.__file__).parent / "downward" / "fast-downward.py"
    return driver if driver.is_file() else None


def cases(before: Path | None, work: Path) -> list[Case]:
    here = {"PYTHONPATH": str(ROOT)}
    off = {**here, "VGP_CACHE_DIR": "off"}
    out: list[Case] = []
    inputs: list[tuple[str, list[str]]] = [
        ("hanoi-3", [str(p) for p in HANOI]),
        ("tiny.yaml", [str(TINY)]),
        ("port small --time-limit 1", [str(PORT), "--time-limit", "1"]),
    ]
    for name, args in inputs:
        out.append(Case(name, "vgp", [str(VGP), "solve", *args], here))
        out.append(Case(name, "vgp, no rules cache", [str(VGP), "solve", *args], off))
        out.append(Case(name, "vgp --validate up", [str(VGP), "solve", *args, "--validate",
                                                     "up"], here))
        if before is not None:
            # The old package's own tree and interpreter: its start-up as it was.
            out.append(Case(name, "vgp before", [str(before), "solve", *args],
                            {"PYTHONPATH": ""}))
    driver = _fd_driver()
    if driver is not None:
        tiny_pddl = work / "tiny.pddl"  # tiny.yaml's problem as vgp export-pddl writes it
        subprocess.run([str(VGP), "export-pddl", str(TINY), "-o", str(tiny_pddl)], env={
            **os.environ, **here}, check=True, stdout=subprocess.DEVNULL)
        for name, pair in (("hanoi-3", HANOI),
                           ("tiny.yaml", (ROOT / "domains/mixed_pieces.pddl", tiny_pddl))):
            out.append(Case(name, "fd lama-first", [str(PY), str(driver), "--alias",
                                                    "lama-first", *map(str, pair)],
                            cwd=work / f"fd-{name}"))
    pyperplan = shutil.which("pyperplan", path=str(PY.parent))
    if pyperplan is not None:  # it writes PROBLEM.soln beside the problem: copies in work/
        for p in HANOI:
            shutil.copy(p, work / p.name)
        out.append(Case("hanoi-3", "pyperplan gbf hff", [pyperplan, "-H", "hff", "-s", "gbf",
                                                         str(work / HANOI[0].name),
                                                         str(work / HANOI[1].name)]))
    return out


def run_once(case: Case) -> None:
    env = {**os.environ, **case.env}
    # What a user's installation does: modules compiled once to __pycache__, not at every
    # start (a shell with PYTHONDONTWRITEBYTECODE=1 recompiles vgp's 45 modules each time,
    # 0.2-0.3 s; the installed libraries ship their bytecode either way).
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    if case.cwd is not None:
        case.cwd.mkdir(parents=True, exist_ok=True)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(case.argv, env=env, cwd=case.cwd, stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL, timeout=300, check=False)
    case.walls.append(time.perf_counter() - t0)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    case.cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    case.codes.append(proc.returncode)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=7, help="runs of every command (default 7)")
    ap.add_argument("--before", type=Path, default=None,
                    help="an older vgp executable to measure beside (default: none)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="vgp-startup-") as tmp:
        work = Path(tmp)
        all_cases = cases(args.before, work)
        for c in all_cases:  # one warm-up each: the rules cache and the page cache filled
            run_once(c)
            c.walls.clear()
            c.cpus.clear()
            c.codes.clear()
        for _ in range(args.runs):
            for c in all_cases:
                run_once(c)
    load = os.getloadavg()[0]
    print(f"# whole-process wall time, {args.runs} runs each in turns, load average "
          f"{load:.1f} at the end, {os.cpu_count()} cores")
    print(f"{'problem':28} {'planner':22} {'median s':>9} {'min s':>7} {'CPU s':>6} "
          f"{'exit':>5} {'vs fd':>6}")
    fd = {c.problem: statistics.median(c.walls) for c in all_cases
          if c.planner == "fd lama-first"}
    for c in sorted(all_cases, key=lambda c: c.problem):
        med = statistics.median(c.walls)
        ratio = f"{med / fd[c.problem]:.2f}" if c.problem in fd else "-"
        codes = ",".join(sorted({str(x) for x in c.codes}))
        print(f"{c.problem:28} {c.planner:22} {med:9.3f} {min(c.walls):7.3f} "
              f"{statistics.median(c.cpus):6.3f} {codes:>5} {ratio:>6}")
    print("# 'vs fd': median over Fast Downward lama-first's median on the same problem in "
          "this run (tiny.yaml: its exported PDDL); exit 0 = plan found, 1 = none (e.g. the "
          "port's 1 s ran out), 2 = refused")
    return 0


if __name__ == "__main__":
    sys.exit(main())
