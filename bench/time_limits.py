"""`vgp` commands with ``--time-limit 1`` on large and awkward inputs (issue 15, class 5):
every case should return within the limit plus start-up.

    .venv/bin/python bench/time_limits.py [--limit S] [--only NAME,...] [--keep DIR]

Per case: the exit code, the wall time of the whole process, the start-up (the same command
run with ``VGP_EXIT_AT_CLOCK=1``: it exits where its clock starts, after the interpreter, its
imports and its arguments; run just before the case, so that it sees the same load), the overrun
beyond the limit (wall - start-up - limit), the same three in CPU seconds of the child (less
sensitive to the machine's load than wall time, which a shared machine makes noisy), and the line
the command printed (stderr's last line; for ``--json`` the status, time_s and validator).
The inputs are generated with fixed seeds into a temporary directory. Load averages are
printed before and after: the machine is shared, and a loaded one overruns where an idle one
does not. Not a test.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VGP = [sys.executable, "-m", "vgp.cli"]


def _board(path: Path, rows: int, cols: int) -> Path:
    grid = "\n".join("  " + " ".join("." * cols) for _ in range(rows))
    path.write_text(f"domain: mixed_pieces\ncell_size: 0.05\narm: [0, 0]\ninitial: |\n{grid}\n"
                    f"goal: |\n{grid}\n", encoding="utf-8")
    return path


def _port(path: Path, max_height: int) -> Path:
    text = (ROOT / "problems/port/small.yaml").read_text(encoding="utf-8")
    path.write_text(text.replace("max_height: 3 ", f"max_height: {max_height} "),
                    encoding="utf-8")
    return path


def _run(argv: list[str], timeout: float, startup: bool = False
         ) -> tuple[int, float, float, str, str]:
    """(exit code, wall seconds, CPU seconds of the child, stdout, stderr); ``startup``: the
    command stops where its clock would start."""
    t0 = time.monotonic()
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        p = subprocess.Popen(argv, stdout=out, stderr=err, text=True,
                             env={**os.environ, "PYTHONPATH": str(ROOT),
                                  **({"VGP_EXIT_AT_CLOCK": "1"} if startup else {})})
        while True:
            pid, status, usage = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() - t0 > timeout:
                p.kill()
                pid, status, usage = os.wait4(p.pid, 0)
                return -9, time.monotonic() - t0, usage.ru_utime + usage.ru_stime, "", \
                    f"killed after {timeout:g} s"
            time.sleep(0.01)
        p.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return (p.returncode, time.monotonic() - t0, usage.ru_utime + usage.ru_stime,
                out.read(), err.read())


def _line(stdout: str, stderr: str) -> str:
    if stdout.startswith("{"):
        try:
            d = json.loads(stdout.splitlines()[0])
            if "reason" in d:  # vgp run
                return f"success={d['success']}: {d['reason']}"
            if "goal_reached" in d:  # vgp execute
                return (f"goal_reached={d['goal_reached']} "
                        f"{d.get('stopped') or d.get('message') or ''}")
            return (f"{d.get('status')} time_s={d.get('time_s')} cost={d.get('cost')} "
                    f"by={d.get('validated_by')}")
        except ValueError:
            pass
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    return (lines[-1] if lines else stdout[:80]).strip()[:150]


def cases(tmp: Path, limit: str) -> list[tuple[str, list[str]]]:
    """(name, vgp arguments)."""
    gen = [*VGP, "generate", "mixed-pieces"]
    for rows, cols, blocks, name in ((8, 8, 20, "b8"), (30, 30, 100, "b30"),
                                     (200, 200, 10000, "b200")):
        subprocess.run([*gen, "--rows", str(rows), "--cols", str(cols), "--blocks",
                        str(blocks), "--seed", "1", "-o", str(tmp / f"{name}.yaml")],
                       check=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    caserta = tmp / "caserta.yaml"
    subprocess.run([*VGP, "import-brp", str(ROOT / "benchmarks/caserta/10x10/data10-10-1.dat"),
                    "-o", str(caserta)], check=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    e100, e300 = _board(tmp / "e100.yaml", 100, 100), _board(tmp / "e300.yaml", 300, 300)
    e500, e1x5000 = _board(tmp / "e500.yaml", 500, 500), _board(tmp / "e1x5000.yaml", 1, 5000)
    ipc = ROOT / "benchmarks/ipc"
    solve = ["solve", "--json", "--time-limit", limit]
    export = ["export-pddl", "--time-limit", limit, "-o", str(tmp / "out.pddl")]
    out: list[tuple[str, list[str]]] = [
        ("tiny", [*solve, str(ROOT / "problems/mixed_pieces/tiny.yaml")]),
        ("tiny --anytime", [*solve, "--anytime", str(ROOT / "problems/mixed_pieces/tiny.yaml")]),
        ("8x8 --anytime", [*solve, "--anytime", str(tmp / "b8.yaml")]),
        ("port small", [*solve, str(ROOT / "problems/port/small.yaml")]),
        ("port small --anytime", [*solve, "--anytime", str(ROOT / "problems/port/small.yaml")]),
        ("port max_height 100", [*solve, str(_port(tmp / "ph100.yaml", 100))]),
        ("port max_height 1e8", [*solve, str(_port(tmp / "ph1e8.yaml", 100_000_000))]),
        ("caserta 10x10", [*solve, str(caserta)]),
        ("empty 100x100", [*solve, str(e100)]),
        ("empty 300x300", [*solve, str(e300)]),
        ("empty 500x500", [*solve, str(e500)]),
        ("empty 1x5000", [*solve, str(e1x5000)]),
        ("200x200 10000 blocks", [*solve, str(tmp / "b200.yaml")]),
        ("ipc blocks-15", [*solve, str(ipc / "blocks/domain.pddl"),
                           str(ipc / "blocks/probBLOCKS-15-0.pddl")]),
        ("ipc logistics-12", [*solve, str(ipc / "logistics00/domain.pddl"),
                              str(ipc / "logistics00/problogistics-12-0.pddl")]),
        ("ipc depot 5", [*solve, str(ipc / "depot/domain.pddl"), str(ipc / "depot/pfile5.pddl")]),
        ("ipc gripper 20", [*solve, "--anytime", str(ipc / "gripper/domain.pddl"),
                            str(ipc / "gripper/prob20.pddl")]),
        ("export 30x30", [*export, str(tmp / "b30.yaml")]),
        ("export 100x100", [*export, str(e100)]),
        ("export 300x300", [*export, str(e300)]),
        ("export 500x500", [*export, str(e500)]),
        ("export 1x5000", [*export, str(e1x5000)]),
        ("export port 1e8", [*export, str(tmp / "ph1e8.yaml")]),
        ("run --symbolic 30x30", ["run", "--symbolic", "--json", "--time-limit", limit,
                                  "--db", str(tmp / "run.sqlite"), str(tmp / "b30.yaml")]),
        ("run --symbolic port", ["run", "--symbolic", "--json", "--time-limit", limit,
                                 "--db", str(tmp / "runp.sqlite"),
                                 str(ROOT / "problems/port/small.yaml")]),
        ("experiment 20 episodes", ["experiment", "--symbolic", "--episodes", "20",
                                    "--time-limit", limit, "--db", str(tmp / "exp.sqlite")]),
        ("execute demo (MuJoCo)", ["execute", "--json", "--time-limit", limit,
                                   str(ROOT / "problems/mixed_pieces/demo.yaml")]),
    ]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limit", default="1")
    ap.add_argument("--only", default="", help="comma-separated case names")
    ap.add_argument("--keep", metavar="DIR", help="write the inputs here and keep them")
    args = ap.parse_args()
    print(f"load average before: {os.getloadavg()}")
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(args.keep or t)
        tmp.mkdir(parents=True, exist_ok=True)
        chosen = [c for c in cases(tmp, args.limit)
                  if not args.only or c[0] in args.only.split(",")]
        limit = float(args.limit)
        print(f"{'case':22} {'exit':>4} {'wall':>6} {'start':>6} {'over':>6} {'cpu':>5} "
              f"{'cstart':>6} {'cover':>6}  line")
        worst = cworst = -math.inf
        for name, argv in chosen:
            _, base, cbase, _, _ = _run([*VGP, *argv], 120, startup=True)
            code, wall, cpu, stdout, stderr = _run([*VGP, *argv], 120)
            over, cover = wall - base - limit, cpu - cbase - limit
            worst, cworst = max(worst, over), max(cworst, cover)
            print(f"{name:22} {code:>4} {wall:6.2f} {base:6.2f} {over:+6.2f} {cpu:5.2f} "
                  f"{cbase:6.2f} {cover:+6.2f}  {_line(stdout, stderr)}", flush=True)
    print(f"worst overrun beyond limit + start-up: wall {worst:+.2f} s, CPU {cworst:+.2f} s")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
