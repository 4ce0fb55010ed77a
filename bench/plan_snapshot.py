"""Deterministic plan snapshot: what ``vgp`` plans for a fixed list of inputs, through the
command line only, so that two versions of the code can be compared plan for plan.

    .venv/bin/python bench/plan_snapshot.py --vgp .venv/bin/vgp -o /tmp/plans.jsonl
    .venv/bin/python bench/plan_snapshot.py --diff before.jsonl after.jsonl [--ignore nodes]
    .venv/bin/python bench/plan_snapshot.py --summary plans.jsonl

It needs nothing from the ``vgp`` package (only the standard library and the ``vgp``
executable given by ``--vgp``: the ``vgp`` of any version, before or after a restructuring),
and reads its inputs from the repository it lives in (``--root`` to take them elsewhere).

Inputs (``id`` in the records; fixed, see :func:`inputs`):

- every ``problems/**/*.yaml`` and ``tests/data/port/*.yaml``;
- ``caserta/TxS/dataT-S-k`` for k = 1, 2, 3 of every class under ``benchmarks/caserta/``,
  converted by ``vgp import-brp F.dat -o X.yaml`` into a temporary folder;
- ``gen/mixed/RxC-bB-lL-sS``: ``vgp generate mixed-pieces --rows R --cols C --blocks B
  --labels L --seed S``, six boards from 4x4 to 10x10;
- ``gen/port/...``: ``vgp generate port --seed S ...``, six ports (the id spells the options);
- ``ipc/DOMAIN/PROBLEM``: the two smallest problems of each domain under ``benchmarks/ipc/``.

Configurations (``config`` in the records), each with ``--time-limit 120`` (``--time-limit``)
so that no result depends on the clock unless the limit is reached:

- ``default``: ``vgp solve X --json`` (every input);
- ``no-rules``: ``vgp solve X --no-rules --json`` (scenarios);
- ``lifted``: ``vgp solve X --strategy lifted --json`` (scenarios: all of them have rules);
- ``anytime50``: ``vgp solve X --anytime --anytime-budget 50 --json`` (scenarios);
- ``fd``: ``vgp solve X --planner fd --json`` (the three smallest scenarios of each kind);
- ``execute``: ``vgp execute X --json`` with ``MUJOCO_GL=egl`` (mixed-pieces boards up to 5x5
  and ``problems/port/small.yaml``; it plans on its own): planned cost and plan length;
- ``run``: ``vgp run X --symbolic --seed 1 --json --db FRESH.sqlite`` (``problems/``
  scenarios; a fresh plan base each): success, steps, travel, replans.

One JSON line per (input, configuration), in a fixed order: ``id``, ``kind``, ``config``,
``input_sha1`` (the scenario or problem file's text, so that a changed generator or importer
shows as such), ``exit`` (the exit code), ``status``, ``cost``, ``plan_length``,
``plan_sha1`` (sha1 of the plan's actions, one per line, as ``--json`` spells them; the plan
texts go to ``--plans-dir``, one file per sha1), ``nodes``, every other numeric, boolean or
short string field of the ``--json`` object that is not a time (``decisions``,
``rule_firings``, ``first_cost``, ``generated``, ``strategy``, ``validated_by``, ...; a key
ending in ``_s`` or naming a time, a wall or a date is left out, and so is ``message``), and
``limit_hit``: true where the run reached its time limit (status ``timeout``, or a planning
time, as the JSON reports it, of at least 90% of the limit, or killed): such a result
depends on the machine's load, and the summary and ``--diff`` flag it. No time is written
to the records; the wall time of every run, the commit, ``uptime`` before and after and the
runs that hit the limit go to ``OUT.meta.json`` beside it (``OUT.partial``: the records
so far, while it runs; ``--resume`` takes up a stopped snapshot from there).

Comparing two snapshots: ``--diff A.jsonl B.jsonl`` prints every record that differs
(``-`` A's, ``+`` B's, then the fields that changed), every record found in one only, and
exits 1 if there is any difference (0 otherwise); ``--ignore F1,F2`` leaves fields out of
the comparison (say ``nodes,decisions,generated`` where a restructuring may legitimately
search differently but must plan the same). A record flagged ``limit_hit`` on either side is
marked ``[load-dependent]``: its difference may be the machine's, not the code's.

Whether a result follows string hashing rather than the code: two snapshots of the same
code with ``--hash-seed 1`` and ``--hash-seed 2`` (``--only``/``--configs`` to keep it short),
then ``--diff``.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import hashlib
import json
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

TIME_LIMIT = 120.0
LIMIT_FRACTION = 0.9  # a run whose wall time reaches this share of the limit is flagged

# Generated mixed-pieces boards: rows, cols, blocks, labels, seed.
MIXED = [(4, 4, 6, 3, 1), (5, 5, 10, 3, 2), (6, 6, 14, 4, 3), (7, 7, 20, 5, 4),
         (8, 8, 30, 6, 5), (10, 10, 45, 6, 6)]
# Generated ports: seed, then ``vgp generate port`` options.
PORTS: list[tuple[int, list[str]]] = [
    (1, []),
    (2, ["--cost", "relocations"]),
    (3, ["--depth", "1", "--width", "5", "--max-height", "3", "--in-port", "7",
         "--on-ship", "2", "--restricted"]),
    (4, ["--depth", "2", "--width", "5", "--max-height", "4", "--in-port", "12",
         "--on-ship", "2", "--large", "2", "--retrievals", "3"]),
    (5, ["--depth", "1", "--width", "6", "--max-height", "5", "--in-port", "16",
         "--on-ship", "0", "--large", "0", "--returns", "0", "--retrievals", "6",
         "--cost", "relocations", "--restricted"]),
    (6, ["--depth", "3", "--width", "6", "--max-height", "4", "--in-port", "20",
         "--on-ship", "3", "--large", "3", "--returns", "2", "--retrievals", "4"]),
]
CASERTA_FIRST = 3
# The two smallest problems (by file size) of each IPC domain.
IPC = {"blocks": ["probBLOCKS-4-0", "probBLOCKS-4-1"], "depot": ["pfile1", "pfile2"],
       "gripper": ["prob01", "prob02"], "logistics00": ["problogistics-4-0", "problogistics-5-0"]}
# Fast Downward on the three smallest scenarios of each kind.
FD_INPUTS = {
    "problems/mixed_pieces/tiny.yaml", "problems/mixed_pieces/demo.yaml", "gen/mixed/4x4-b6-l3-s1",
    "tests/data/port/return_below_retrieval.yaml", "tests/data/port/return_makes_room.yaml",
    "tests/data/port/large_leaving_makes_room.yaml",
    "caserta/3x3/data3-3-1", "caserta/3x3/data3-3-2", "caserta/3x3/data3-3-3",
}
# vgp execute: mixed-pieces boards up to 5x5 and the small port.
EXECUTE_INPUTS = {
    "problems/mixed_pieces/tiny.yaml", "problems/mixed_pieces/demo.yaml",
    "problems/mixed_pieces/demo_run.yaml", "gen/mixed/4x4-b6-l3-s1", "gen/mixed/5x5-b10-l3-s2",
    "problems/port/small.yaml",
}

CONFIGS = ["default", "no-rules", "lifted", "anytime50", "fd", "execute", "run"]
SOLVE_ARGS = {"default": [], "no-rules": ["--no-rules"], "lifted": ["--strategy", "lifted"],
              "anytime50": ["--anytime", "--anytime-budget", "50"], "fd": ["--planner", "fd"]}

_TIME_KEY = re.compile(r"(_s$|(^|_)(time|wall|date|seconds|ms)(_|$))", re.IGNORECASE)
_SKIP_KEYS = {"plan", "message", "rules", "db", "scenario", "video", "png", "steps",
              "final_state", "planner"}
_MAX_STRING = 40  # longer strings are messages, not labels


@dataclass
class Input:
    id: str
    kind: str  # mixed | port | brp | pddl
    files: list[Path] = field(default_factory=list)  # what vgp solve gets
    make: list[str] | None = None  # vgp arguments that write files[0] (-o appended)

    @property
    def scenario(self) -> bool:
        return self.kind != "pddl"

    def configs(self) -> list[str]:
        out = ["default"]
        if self.scenario:
            out += ["no-rules", "lifted", "anytime50"]
        if self.id in FD_INPUTS:
            out.append("fd")
        if self.id in EXECUTE_INPUTS:
            out.append("execute")
        if self.id.startswith("problems/"):
            out.append("run")
        return out


def _natural(name: str) -> list[Any]:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def inputs(root: Path, tmp: Path) -> list[Input]:
    """The fixed list of inputs; generated and imported ones are written under ``tmp``."""
    out: list[Input] = []
    for p in sorted((root / "problems").rglob("*.yaml")):
        rel = p.relative_to(root).as_posix()
        out.append(Input(rel, "mixed" if "mixed_pieces" in rel else "port", [p]))
    for p in sorted((root / "tests" / "data" / "port").glob("*.yaml")):
        out.append(Input(p.relative_to(root).as_posix(), "port", [p]))
    caserta = root / "benchmarks" / "caserta"
    for cls in sorted((d for d in caserta.iterdir() if d.is_dir()), key=lambda d: _natural(d.name)):
        for dat in sorted(cls.glob("*.dat"), key=lambda f: _natural(f.name))[:CASERTA_FIRST]:
            iid = f"caserta/{cls.name}/{dat.stem}"
            out.append(Input(iid, "brp", [tmp / f"{iid}.yaml"],
                             ["import-brp", str(dat)]))
    for r, c, b, lab, s in MIXED:
        iid = f"gen/mixed/{r}x{c}-b{b}-l{lab}-s{s}"
        out.append(Input(iid, "mixed", [tmp / f"{iid}.yaml"],
                         ["generate", "mixed-pieces", "--rows", str(r), "--cols", str(c),
                          "--blocks", str(b), "--labels", str(lab), "--seed", str(s)]))
    for s, opts in PORTS:
        spelled = "".join(o.lstrip("-")[0] if o.startswith("--") else o for o in opts)
        iid = f"gen/port/s{s}" + (f"-{spelled}" if spelled else "")
        out.append(Input(iid, "port", [tmp / f"{iid}.yaml"],
                         ["generate", "port", "--seed", str(s), *opts]))
    for dom, probs in IPC.items():
        d = root / "benchmarks" / "ipc" / dom
        for prob in probs:
            out.append(Input(f"ipc/{dom}/{prob}", "pddl",
                             [d / "domain.pddl", d / f"{prob}.pddl"]))
    return out


@dataclass
class Run:
    inp: Input
    config: str
    argv: list[str]  # after the vgp executable
    shown: str  # the command as recorded (stable paths)
    limit: float
    extra_env: dict[str, str] = field(default_factory=dict)


def _shown(argv: list[str], inp: Input, root: Path) -> str:
    files = {str(f): ("{input}" if i == 0 and inp.make else
                      f.relative_to(root).as_posix() if f.is_relative_to(root) else str(f))
             for i, f in enumerate(inp.files)}
    words = [files.get(a, a) for a in argv]
    words = [re.sub(r".*/run-[^/]*\.sqlite$", "{fresh.sqlite}", w) for w in words]
    return "vgp " + shlex.join(words)


def runs_for(inp: Input, configs: list[str], root: Path, tmp: Path, limit: float) -> list[Run]:
    out = []
    files = [str(f) for f in inp.files]
    lim = ["--time-limit", f"{limit:g}"]
    for cfg in inp.configs():
        if cfg not in configs:
            continue
        env: dict[str, str] = {}
        if cfg in SOLVE_ARGS:
            argv = ["solve", *files, *SOLVE_ARGS[cfg], "--json", *lim]
        elif cfg == "execute":
            argv = ["execute", files[0], "--json", *lim]
            env["MUJOCO_GL"] = "egl"
        else:  # run
            db = tmp / "db" / f"run-{inp.id.replace('/', '_')}.sqlite"
            argv = ["run", files[0], "--symbolic", "--seed", "1", "--json", "--db", str(db),
                    *lim]
        out.append(Run(inp, cfg, argv, _shown(argv, inp, root), limit, env))
    return out


def _sha1(text: str) -> str:
    return hashlib.sha1(text.encode("utf-8")).hexdigest()


def _plain(value: Any) -> Any:
    """Numbers rounded so that a float's last digit does not make a difference."""
    if isinstance(value, float):
        return round(value, 6)
    return value


def _fields(data: dict[str, Any]) -> dict[str, Any]:
    """The non-time scalar fields of a ``--json`` object."""
    out: dict[str, Any] = {}
    for key in sorted(data):
        v = data[key]
        if key in _SKIP_KEYS or _TIME_KEY.search(key):
            continue
        if isinstance(v, bool | int | float) or v is None:
            out[key] = _plain(v)
        elif isinstance(v, str):  # a label as it is; of a message or a path, that it is there
            out[key] = v if len(v) <= _MAX_STRING and "/" not in v else "<text>"
        elif isinstance(v, dict) and all(isinstance(x, int | float) for x in v.values()):
            # counts by name (decisions, rule_firings): the non-zero ones
            out[key] = {k: _plain(x) for k, x in sorted(v.items())
                        if x and not _TIME_KEY.search(k)}
    return out


def _planning_s(run: Run, data: dict[str, Any] | None) -> float | None:
    """The planner's own time as the JSON reports it (the process's start-up left out)."""
    if data is None:
        return None
    if run.config == "execute":
        t = (data.get("planner") or {}).get("time_s")
    elif run.config == "run":
        t = data.get("planning_wall_s", data.get("planning_time_s"))
    else:
        t = data.get("time_s")
    return float(t) if isinstance(t, int | float) else None


@dataclass
class Result:
    record: dict[str, Any]
    wall_s: float
    stderr_tail: str
    plan_text: str | None


def execute(run: Run, vgp: str, root: Path, env: dict[str, str]) -> Result:
    inp = run.inp
    rec: dict[str, Any] = {"id": inp.id, "kind": inp.kind, "config": run.config,
                           "cmd": run.shown,
                           "input_sha1": _sha1("".join(f.read_text(encoding="utf-8")
                                                       for f in inp.files))}
    t0 = time.monotonic()
    killed = False
    try:
        proc = subprocess.run([vgp, *run.argv], cwd=root, env={**env, **run.extra_env},
                              capture_output=True, text=True, timeout=2 * run.limit + 120)
        code, stdout, stderr = proc.returncode, proc.stdout, proc.stderr
    except subprocess.TimeoutExpired as e:
        killed = True
        code = None
        stdout = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        stderr = e.stderr.decode() if isinstance(e.stderr, bytes) else (e.stderr or "")
    wall = time.monotonic() - t0
    rec["exit"] = code
    data: dict[str, Any] | None = None
    for line in reversed(stdout.strip().splitlines()):
        try:
            parsed = json.loads(line)
        except ValueError:
            continue
        if isinstance(parsed, dict):
            data = parsed
            break
    plan_text = None
    if code is not None and code < 0:  # a signal from outside: no result, to be re-run
        rec["status"] = "killed"
        rec["signal"] = -code
    elif data is None:
        rec["status"] = "killed" if killed else "error"
    elif run.config in SOLVE_ARGS:
        plan = [str(a) for a in data.get("plan") or []]
        rec["status"] = data.get("status")
        rec["cost"] = _plain(data.get("cost"))
        rec["plan_length"] = len(plan)
        plan_text = "".join(a + "\n" for a in plan)
        rec["plan_sha1"] = _sha1(plan_text) if plan else None
        rec["nodes"] = data.get("nodes")
        rec["planner"] = data.get("planner")
        rec.update({k: v for k, v in _fields(data).items() if k not in rec})
    elif run.config == "execute":
        planner = data.get("planner") or {}
        rec["status"] = planner.get("status", planner.get("source"))
        rec["planned_cost"] = _plain(data.get("planned_cost"))
        rec["plan_length"] = data.get("plan_length")
        rec["goal_reached"] = data.get("goal_reached")
        steps = data.get("steps")
        rec["executed_steps"] = len(steps) if isinstance(steps, list) else steps
    else:  # run
        rec["status"] = "success" if data.get("success") else "failed"
        for key in ("success", "reason", "steps", "travel_mm", "initial_travel_mm", "replans"):
            if key in data:
                v = data[key]
                rec[key] = round(v, 1) if isinstance(v, float) else v
        rec.update({k: v for k, v in _fields(data).items()
                    if k not in rec and k not in ("threshold", "total_cost", "plan_stability")})
    # The limit is per planner call: a run is flagged where the planner's time (or, where the
    # JSON gives none, the process's wall time) reached 90% of it.
    spent = _planning_s(run, data)
    rec["limit_hit"] = bool(killed or rec.get("status") == "timeout"
                            or (spent if spent is not None else wall)
                            >= LIMIT_FRACTION * run.limit)
    tail = "\n".join(stderr.strip().splitlines()[-5:])
    return Result(rec, wall, tail, plan_text)


def prepare(inp: Input, vgp: str, root: Path, env: dict[str, str]) -> str | None:
    """Write a generated or imported input; the error text where vgp failed."""
    if inp.make is None:
        return None
    inp.files[0].parent.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run([vgp, *inp.make, "-o", str(inp.files[0])], cwd=root, env=env,
                          capture_output=True, text=True, timeout=300)
    if proc.returncode != 0 or not inp.files[0].exists():
        return (proc.stderr or proc.stdout).strip()[-500:] or f"exit {proc.returncode}"
    return None


def _uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return ""


def _commit(root: Path) -> str:
    try:
        return subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty",
                               "--abbrev=40"], capture_output=True, text=True
                              ).stdout.strip()
    except OSError:
        return ""


def snapshot(args: argparse.Namespace) -> int:
    root = Path(args.root).resolve()
    vgp = str(Path(args.vgp).resolve()) if os.sep in args.vgp else args.vgp
    out_path = Path(args.output)
    plans_dir = Path(args.plans_dir) if args.plans_dir else out_path.with_suffix(".plans")
    configs = args.configs.split(",") if args.configs else CONFIGS
    unknown = set(configs) - set(CONFIGS)
    if unknown:
        sys.exit(f"unknown configurations: {', '.join(sorted(unknown))}")
    meta: dict[str, Any] = {
        "vgp": vgp, "root": str(root), "commit": _commit(root), "time_limit": args.time_limit,
        "jobs": args.jobs, "hash_seed": args.hash_seed,
        "started": time.strftime("%Y-%m-%d %H:%M:%S %z"),
        "uptime_before": _uptime(), "argv": sys.argv,
    }
    with tempfile.TemporaryDirectory(prefix="vgp-snapshot-") as tmpname:
        tmp = Path(tmpname)
        env = dict(os.environ)
        env["VGP_DATA_DIR"] = str(tmp / "data")  # nothing learned leaks in from the user's
        env.setdefault("MUJOCO_GL", "egl")
        if args.hash_seed is not None:
            env["PYTHONHASHSEED"] = str(args.hash_seed)
        (tmp / "db").mkdir()
        t_start = time.monotonic()
        todo = [i for i in inputs(root, tmp) if not args.only or re.search(args.only, i.id)]
        records: list[dict[str, Any]] = []
        runs: list[Run] = []
        for inp in todo:
            err = prepare(inp, vgp, root, env)
            if err is not None:
                records.append({"id": inp.id, "kind": inp.kind, "config": "prepare",
                                "status": "error", "cmd": "vgp " + shlex.join(inp.make or []),
                                "limit_hit": False})
                print(f"{inp.id}: could not be made: {err}", file=sys.stderr)
                continue
            runs += runs_for(inp, configs, root, tmp, args.time_limit)
        out_path.parent.mkdir(parents=True, exist_ok=True)
        partial = Path(str(out_path) + ".partial")
        done: dict[tuple[str, str], dict[str, Any]] = {}
        if args.resume and partial.exists():  # what a stopped snapshot had, but no failures
            for line in partial.read_text(encoding="utf-8").splitlines():
                rec = json.loads(line) if line.strip() else None
                if rec and rec.get("status") not in ("error", "killed"):
                    done[(rec["id"], rec["config"])] = rec
        kept = [r for r in runs if (r.inp.id, r.config) not in done]
        resumed = {(r.inp.id, r.config): done[(r.inp.id, r.config)] for r in runs
                   if (r.inp.id, r.config) in done}
        meta["resumed"] = len(resumed)
        partial.write_text("".join(json.dumps(r) + "\n" for r in [*records, *resumed.values()]),
                           encoding="utf-8")
        order = {(r.inp.id, r.config): n for n, r in enumerate(runs)}
        runs = kept
        walls: dict[str, float] = {}
        tails: dict[str, str] = {}
        plans: dict[str, str] = {}
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = [pool.submit(execute, r, vgp, root, env) for r in runs]
            for n, (r, fut) in enumerate(zip(runs, futures, strict=True), 1):
                res = fut.result()
                key = f"{r.inp.id} {r.config}"
                walls[key] = round(res.wall_s, 2)
                if res.record["status"] in ("error", "killed") or res.record["exit"] not in (0,):
                    tails[key] = res.stderr_tail
                if res.plan_text and res.record.get("plan_sha1"):
                    plans[res.record["plan_sha1"]] = res.plan_text
                records.append(res.record)
                with partial.open("a", encoding="utf-8") as f:  # a long run's work survives
                    f.write(json.dumps(res.record) + "\n")
                if not args.quiet:
                    rec = res.record
                    print(f"[{n}/{len(runs)}] {key}: {rec['status']} "
                          f"cost={rec.get('cost', rec.get('planned_cost'))} "
                          f"len={rec.get('plan_length', rec.get('steps'))} {res.wall_s:.1f} s"
                          + (" LIMIT HIT" if rec["limit_hit"] else ""),
                          file=sys.stderr, flush=True)
        records += resumed.values()
        records.sort(key=lambda r: order.get((r["id"], r["config"]), -1))
        meta["wall_s"] = round(time.monotonic() - t_start, 1)
    meta["uptime_after"] = _uptime()
    meta["finished"] = time.strftime("%Y-%m-%d %H:%M:%S %z")
    meta["runs"] = len(runs)
    meta["limit_hits"] = [f"{r['id']} {r['config']}" for r in records if r.get("limit_hit")]
    meta["wall_per_run_s"] = walls
    meta["stderr_of_failed_runs"] = tails
    with out_path.open("w", encoding="utf-8") as f:
        for rec in records:
            f.write(json.dumps(rec) + "\n")
    partial.unlink()
    Path(str(out_path) + ".meta.json").write_text(json.dumps(meta, indent=1) + "\n",
                                                  encoding="utf-8")
    plans_dir.mkdir(parents=True, exist_ok=True)
    for sha, text in plans.items():
        (plans_dir / f"{sha}.plan").write_text(text, encoding="utf-8")
    print(summary(records))
    print(f"\n{len(records)} records -> {out_path}; meta -> {out_path}.meta.json; "
          f"plans -> {plans_dir}/; {meta['wall_s']} s; limit hit: "
          f"{', '.join(meta['limit_hits']) or 'none'}")
    return 0


# ---- summary and diff ---------------------------------------------------------------------


def load(path: str) -> list[dict[str, Any]]:
    with open(path, encoding="utf-8") as f:
        return [json.loads(line) for line in f if line.strip()]


def _cell(rec: dict[str, Any] | None) -> str:
    if rec is None:
        return ""
    flag = "!" if rec.get("limit_hit") else ""
    if rec["config"] == "run":
        if rec.get("status") not in ("success", "failed"):
            return rec.get("status", "?") + flag
        rp = rec.get("replans") or {}
        rps = "+".join(f"{k[:3]}{v}" for k, v in rp.items() if v) if isinstance(rp, dict) else ""
        ok = "ok" if rec.get("success") else "FAIL"
        return f"{ok} {rec.get('steps')}st {rec.get('travel_mm')}mm {rps}".strip() + flag
    if rec["config"] == "execute":
        if rec.get("planned_cost") is None:
            return f"{rec.get('status')}{flag}"
        goal = "" if rec.get("goal_reached") else " NOT REACHED"
        return f"{rec['planned_cost']:g}/{rec.get('plan_length')}{goal}{flag}"
    if rec.get("status") == "solved":
        return f"{rec.get('cost'):g}/{rec.get('plan_length')}{flag}"
    return f"{rec.get('status')}{flag}"


def summary(records: list[dict[str, Any]]) -> str:
    """One row per input: cost/plan length per configuration (! : the time limit was hit)."""
    by: dict[str, dict[str, dict[str, Any]]] = {}
    kinds: dict[str, str] = {}
    for rec in records:
        by.setdefault(rec["id"], {})[rec["config"]] = rec
        kinds[rec["id"]] = rec.get("kind", "")
    cols = [c for c in ["prepare", *CONFIGS] if any(c in v for v in by.values())]
    rows = [["input", "kind", *cols]]
    for iid, cfgs in by.items():
        rows.append([iid, kinds[iid], *(_cell(cfgs.get(c)) for c in cols)])
    widths = [max(len(r[i]) for r in rows) for i in range(len(cols) + 2)]
    lines = ["| " + " | ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) + " |"
             for r in rows]
    lines.insert(1, "|" + "|".join("-" * (w + 2) for w in widths) + "|")
    solved = {c: sum(1 for v in by.values() if v.get(c, {}).get("status") in ("solved",
                                                                               "success"))
              for c in cols}
    total = {c: sum(1 for v in by.values() if c in v) for c in cols}
    foot = ", ".join(f"{c} {solved[c]}/{total[c]}" for c in cols)
    hits = [f"{r['id']} {r['config']}" for r in records if r.get("limit_hit")]
    legend = ("cells: cost/plan length (solve, execute: planned cost/length), status otherwise;"
              " run: ok|FAIL, steps, travel mm, replans by kind; ! = time limit hit "
              "(load-dependent)")
    return "\n".join([*lines, "", f"solved or succeeded: {foot}",
                      f"time limit hit: {', '.join(hits) or 'none'}", legend])


def diff(a_path: str, b_path: str, ignore: set[str]) -> int:
    a = {(r["id"], r["config"]): r for r in load(a_path)}
    b = {(r["id"], r["config"]): r for r in load(b_path)}
    differing = 0
    for key in [*a, *(k for k in b if k not in a)]:
        ra, rb = a.get(key), b.get(key)
        if ra is None or rb is None:
            differing += 1
            side, rec = ("only in B", rb) if ra is None else ("only in A", ra)
            print(f"{key[0]} {key[1]}: {side}: {json.dumps(rec)}")
            continue
        fields = [f for f in dict.fromkeys([*ra, *rb]) if f not in ignore
                  and ra.get(f, "<absent>") != rb.get(f, "<absent>")]
        if not fields:
            continue
        differing += 1
        load_dep = " [load-dependent]" if ra.get("limit_hit") or rb.get("limit_hit") else ""
        print(f"{key[0]} {key[1]}{load_dep}:")
        print(f"- {json.dumps(ra)}")
        print(f"+ {json.dumps(rb)}")
        for f in fields:
            print(f"    {f}: {ra.get(f, '<absent>')} -> {rb.get(f, '<absent>')}")
    print(f"{differing} of {len(set(a) | set(b))} records differ"
          + (f" (ignoring {', '.join(sorted(ignore))})" if ignore else ""))
    return 1 if differing else 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--vgp", default=str(ROOT / ".venv" / "bin" / "vgp"),
                   help="the vgp executable (default: the repository's .venv/bin/vgp)")
    p.add_argument("-o", "--output", default="plans.jsonl", help="snapshot file (JSON lines)")
    p.add_argument("--plans-dir", help="plan texts, one file per sha1 (default: OUT.plans/)")
    p.add_argument("--root", default=str(ROOT), help="where the inputs are (default: this repo)")
    p.add_argument("--time-limit", type=float, default=TIME_LIMIT, help="per run (default 120)")
    p.add_argument("--jobs", type=int, default=1, help="runs at once (default 1)")
    p.add_argument("--only", metavar="REGEX", help="only the inputs whose id matches")
    p.add_argument("--configs", help=f"comma-separated subset of {','.join(CONFIGS)}")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--resume", action="store_true",
                   help="keep the records of OUT.partial (a stopped snapshot's) that have a "
                   "result, and run only the others")
    p.add_argument("--hash-seed", type=int, metavar="N",
                   help="PYTHONHASHSEED for every vgp run (default: Python's own, a new one "
                   "per run): two snapshots with different N show whether a plan follows "
                   "string hashing")
    p.add_argument("--diff", nargs=2, metavar=("A.jsonl", "B.jsonl"),
                   help="compare two snapshots: print what differs, exit 1 if anything does")
    p.add_argument("--ignore", default="", help="with --diff: fields to leave out, f1,f2")
    p.add_argument("--summary", metavar="SNAPSHOT.jsonl", help="print a snapshot's table")
    args = p.parse_args(argv)
    if args.diff:
        return diff(*args.diff, {f for f in args.ignore.split(",") if f})
    if args.summary:
        print(summary(load(args.summary)))
        return 0
    return snapshot(args)


if __name__ == "__main__":
    sys.exit(main())
