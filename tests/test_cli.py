"""The command line: plans, JSON shape, exit codes, one-line errors with positions."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.conftest import ROOT, write
from vgp.cli import main

DEMO = str(ROOT / "problems/mixed_pieces/demo.yaml")
MP_DOMAIN = ROOT / "domains/mixed_pieces.pddl"


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_solve_scenario_prints_ipc_plan(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "solve", DEMO)
    assert code == 0
    lines = out.strip().splitlines()
    assert lines[-1].startswith("; cost = ")
    assert all(line.startswith("(") and line.endswith(")") for line in lines[:-1])
    assert "valid" in err


def test_solve_json_keys_and_validated_cost(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "solve", DEMO, "--json")
    assert code == 0
    d = json.loads(out)
    assert {"status", "planner", "plan", "cost", "valid", "time_s", "nodes"} <= set(d)
    assert d["status"] == "solved" and d["valid"] is True and d["planner"] == "gps"
    assert isinstance(d["cost"], int) and d["cost"] > 0


def test_solve_writes_plan_that_validate_accepts(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    prob = tmp_path / "p.pddl"
    assert run(capsys, "export-pddl", DEMO, "-o", str(prob))[0] == 0
    plan = tmp_path / "plan.txt"
    assert run(capsys, "solve", str(MP_DOMAIN), str(prob), "-o", str(plan))[0] == 0
    code, out, _ = run(capsys, "validate", str(MP_DOMAIN), str(prob), str(plan))
    assert code == 0 and out.startswith("valid plan, cost ")


def test_validate_names_the_failing_step(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    prob = tmp_path / "p.pddl"
    run(capsys, "export-pddl", DEMO, "-o", str(prob))
    # c-0-2 holds an X: placing the carried A there would put two blocks in one cell.
    plan = write(tmp_path / "bad.plan",
                 "(pick a c-0-0)\n(move-arm c-0-0 c-0-2)\n(place a c-0-2)\n")
    code, out, _ = run(capsys, "validate", str(MP_DOMAIN), str(prob), str(plan), "--json")
    d = json.loads(out)
    assert code == 1 and d["valid"] is False and d["failing_step"] == 3
    assert "(empty c-0-2)" in d["reason"] and d["validated_by"] == "vgp replay"


def test_unsolvable_exits_1(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    d = write(tmp_path / "d.pddl", """(define (domain t) (:requirements :strips)
  (:predicates (a) (b)) (:action x :parameters () :precondition (b) :effect (a)))""")
    p = write(tmp_path / "p.pddl", "(define (problem p) (:domain t) (:init) (:goal (a)))")
    code, out, _ = run(capsys, "solve", str(d), str(p), "--json")
    assert code == 1 and json.loads(out)["status"] == "unsolvable"


def test_generate_is_deterministic(capsys: pytest.CaptureFixture[str]) -> None:
    args = ("generate", "mixed-pieces", "--rows", "5", "--cols", "6", "--blocks", "9",
            "--labels", "4", "--seed", "7")
    first = run(capsys, *args)
    second = run(capsys, *args)
    assert first[0] == 0 and first[1] == second[1]
    assert first[1].startswith("domain: mixed_pieces\n")


SCENARIO = """domain: mixed_pieces
cell_size: 0.05
arm: [0, 0]
initial: |
  A . X
  . V .
goal: |
  . X A
  . . V
"""

BAD_SCENARIOS = [
    (SCENARIO.replace("A . X", "A . Q"), r"bad.yaml:5: unknown letter 'Q'"),
    (SCENARIO.replace("  . V .\n", "  . V\n", 1), "bad.yaml:6: ragged 'initial'"),
    (SCENARIO.replace(". X A", ". X X"), "bad.yaml:7:7: letter counts differ"),
    (SCENARIO.replace("arm: [0, 0]", "arm: [5, 0]"), "bad.yaml:3:6: arm cell [5, 0] is outside"),
    (SCENARIO.replace("cell_size: 0.05", "cell_size: -1"), "bad.yaml:2:12: 'cell_size' must"),
    (SCENARIO.replace("arm: [0, 0]", "arm: [0, 0"), "bad.yaml:4:8: malformed YAML"),
    (SCENARIO.replace("mixed_pieces", "chess"), "bad.yaml:1:9: unknown domain 'chess'"),
    ("- a\n- b\n", "bad.yaml:1:1: expected a YAML mapping"),
]


@pytest.mark.parametrize(("text", "message"), BAD_SCENARIOS)
def test_bad_scenarios_give_one_located_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, text: str, message: str
) -> None:
    path = write(tmp_path / "bad.yaml", text)
    code, out, err = run(capsys, "solve", str(path))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(str(tmp_path / message.split(":")[0]) + ":")
    assert message.split(":", 1)[1] in err.replace(str(tmp_path) + "/", "").split(":", 1)[1]


def _domain_with(tmp_path: Path, old: str, new: str) -> Path:
    text = MP_DOMAIN.read_text()
    assert old in text
    return write(tmp_path / "d.pddl", text.replace(old, new, 1))


BAD_DOMAINS = [
    ("(hand-empty))\n  (:functions", "(hand-empty)\n  (:functions", ":14:3: Expected ')'"),
    ("(empty ?c) (not (hand-empty))", "(emptyy ?c) (not (hand-empty))",
     "undeclared predicate or function 'emptyy'"),
    ("(holding ?l) (empty ?c))", "(holding ?l ?c) (empty ?c))",
     "wrong number of arguments: 'holding' takes 1, got 2"),
    ("(?l - letter ?c - cell)\n    :precondition (and (arm-at ?c) (on",
     "(?l - lettr ?c - cell)\n    :precondition (and (arm-at ?c) (on", "undeclared type 'lettr'"),
]


@pytest.mark.parametrize(("old", "new", "message"), BAD_DOMAINS)
def test_bad_pddl_gives_file_line_col(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, old: str, new: str, message: str
) -> None:
    domain = _domain_with(tmp_path, old, new)
    prob = tmp_path / "p.pddl"
    run(capsys, "export-pddl", DEMO, "-o", str(prob))
    code, out, err = run(capsys, "solve", str(domain), str(prob))
    assert code == 2 and out == "" and "Traceback" not in err
    assert err.startswith(f"{domain}:") and message in err
    line, col = err.split(":")[1:3]
    assert line.strip().isdigit() and col.strip().isdigit()


def test_missing_files(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run(capsys, "solve", str(tmp_path / "nope.yaml"))
    assert code == 2 and err == f"{tmp_path / 'nope.yaml'}: no such file\n"
    code, _, err = run(capsys, "solve", str(MP_DOMAIN), str(tmp_path / "p.pddl"))
    assert code == 2 and err == f"{tmp_path / 'p.pddl'}: no such file\n"


def test_bad_plan_file_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    prob = tmp_path / "p.pddl"
    run(capsys, "export-pddl", DEMO, "-o", str(prob))
    plan = write(tmp_path / "x.plan", "(pick a c-0-0)\n  pick a c-0-1\n")
    code, _, err = run(capsys, "validate", str(MP_DOMAIN), str(prob), str(plan))
    assert code == 2 and err.startswith(f"{plan}:2:3: expected '(action arg ...)'")


def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        main(["solve", DEMO, "--planner", "nope"])
    assert e.value.code == 2


def test_readme_scenarios_solve(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    import re

    blocks = re.findall(r"```yaml\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert len(blocks) >= 1
    for k, text in enumerate(blocks):
        path = str(write(tmp_path / f"r{k}.yaml", text))
        assert run(capsys, "solve", path, "--time-limit", "600")[0] == 0  # a safety net


def test_domain_rules_load_by_default_and_can_be_switched_off(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = run(capsys, "solve", DEMO, "--json")
    d = json.loads(out)
    assert code == 0 and d["rules"].endswith("mixed_pieces.rules") and d["strategy"] == "dfs"
    assert sum(d["rule_firings"].values()) > 0
    code, out, _ = run(capsys, "solve", DEMO, "--json", "--no-rules")
    d = json.loads(out)
    assert code == 0 and "rules" not in d and d["strategy"] == "gbfs"


def test_trace_shows_candidates_and_fired_rules(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "solve", str(ROOT / "problems/mixed_pieces/tiny.yaml"), "--trace")
    assert code == 0
    assert "goal: (on a c-0-3) (on v c-1-2) (on x c-0-1) -> (on a c-0-3)  [nearest-block-first" \
        in err


def test_bad_rule_file_is_one_located_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    rules = write(tmp_path / "bad.rules", "(define (control-rules mixed_pieces)\n"
                  "  (:rule r :choice goal :candidate (onn ?l ?c) :prefer true))\n")
    code, out, err = run(capsys, "solve", DEMO, "--rules", str(rules))
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith(f"{rules}:2:") and "onn" in err


def test_anytime_budget_gives_the_same_plan_twice(capsys: pytest.CaptureFixture[str]) -> None:
    plans = []
    for _ in range(2):
        code, out, _ = run(capsys, "solve", DEMO, "--anytime-budget", "40", "--json")
        d = json.loads(out)
        assert code == 0 and d["valid"] and d["cost"] <= d["first_cost"]
        assert d["decisions"]["anytime-rewrites"] <= 40
        plans.append(d["plan"])
    assert plans[0] == plans[1]
    with pytest.raises(SystemExit) as bad:
        run(capsys, "solve", DEMO, "--anytime-budget", "0")
    assert bad.value.code == 2 and "--anytime-budget" in capsys.readouterr().err


def test_port_anytime_is_the_lifted_branch_and_bound(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    # port.rules declares a lower bound: --anytime takes the lifted search, which proves
    # this small bay's optimum (data3-3-9: 7 relocations; min-max takes 8)
    bay = tmp_path / "bay.yaml"
    code, _, _ = run(capsys, "import-brp", str(ROOT / "benchmarks/caserta/3x3/data3-3-9.dat"),
                     "-o", str(bay))
    assert code == 0
    code, out, _ = run(capsys, "solve", str(bay), "--anytime-budget", "500", "--json")
    d = json.loads(out)
    assert code == 0 and d["valid"] and d["strategy"] == "lifted"
    assert d["validated_by"] == "vgp replay"
    assert d["search"]["exhausted"] and (d["cost"], d["first_cost"]) == (7, 8)


def test_a_lifted_descent_that_gives_up_proves_nothing(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import vgp.gps.grounding_size as grounding_size

    port = str(ROOT / "tests/data/port/lifted_descent_gives_up.yaml")
    # the limits are safety nets: the descent gives up by itself (in about a second), the
    # ground search then plans (9 s at load 8 on 2 cores)
    code, out, _ = run(capsys, "solve", port, "--strategy", "lifted", "--json",
                       "--time-limit", "600")
    d = json.loads(out)
    assert code == 1 and d["status"] == "gave-up"  # not "unsolvable": a plan exists
    assert "no applicable action" in d["message"]
    # where vgp itself chose the lifted engine (a task it deems too large to ground), the
    # ground search takes over with the time left
    monkeypatch.setattr(grounding_size, "LIFTED_ABOVE", 0)
    code, out, _ = run(capsys, "solve", port, "--json", "--time-limit", "600")
    d = json.loads(out)
    assert code == 0 and d["status"] == "solved" and d["valid"]
    assert d["strategy"] == "dfs" and "no applicable action" in d["lifted"]
    assert d["time_s"] >= d["lifted_wall_s"] > 0


def test_port_anytime_starts_from_the_plain_plan(capsys: pytest.CaptureFixture[str]) -> None:
    # --anytime begins with the plan the plain command gives (2442 here, the ground engine's
    # after its shortcuts; the lifted search from its own first plan, 2667, does not get
    # there in seconds), so it never ends above it; a budget run is the same twice
    port = str(ROOT / "tests/data/port/ground_first_plan_is_cheaper.yaml")
    _, out, _ = run(capsys, "solve", port, "--json")
    plain = json.loads(out)
    budget = [json.loads(run(capsys, "solve", port, "--anytime-budget", "100", "--json")[1])
              for _ in range(2)]
    b = budget[0]
    assert b["valid"] and b["cost"] <= plain["cost"] and b["plan"] == budget[1]["plan"]
    assert b["first_cost"] == plain["first_cost"] and b["search"]["nodes"] > 0


def test_anytime_keeps_the_plain_plan_when_the_search_finds_none(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import vgp.planning.lifted as lifted
    from vgp.planning import Outcome, Status

    def no_plan(*args: object, **kw: object) -> Outcome:
        return Outcome(Status.TIMEOUT, "gps", [], None, False, 0.5, None,
                       message="no plan within the limit")

    bay = tmp_path / "bay.yaml"
    run(capsys, "import-brp", str(ROOT / "benchmarks/caserta/3x3/data3-3-9.dat"), "-o", str(bay))
    # safety nets (8 s at load 8 on 2 cores): the plain plan is the ground engine's, not a
    # lifted rescue from a clock that ran out
    _, out, _ = run(capsys, "solve", str(bay), "--json", "--time-limit", "600")
    plain = json.loads(out)
    monkeypatch.setattr(lifted, "branch_and_bound", no_plan)
    code, out, _ = run(capsys, "solve", str(bay), "--anytime-budget", "50", "--json",
                       "--time-limit", "600")
    d = json.loads(out)
    assert code == 0 and d["status"] == "solved" and d["valid"]
    assert (d["plan"], d["cost"], d["strategy"]) == (plain["plan"], plain["cost"], "dfs")


def test_rules_plan_where_grounding_runs_out_of_time(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # a clocked limit that grounding does not meet (a busy machine) still gives the lifted
    # descent's plan, in the time kept for it; grounding's timeout is simulated here
    from vgp.planning import PlanningSession

    def slow(self: PlanningSession, task: object, deadline: float | None = None) -> object:
        raise TimeoutError

    bay = tmp_path / "bay.yaml"
    run(capsys, "import-brp", str(ROOT / "benchmarks/caserta/3x5/data3-5-1.dat"), "-o", str(bay))
    monkeypatch.setattr(PlanningSession, "ground", slow)
    code, out, _ = run(capsys, "solve", str(bay), "--time-limit", "30", "--json")
    d = json.loads(out)
    assert code == 0 and d["valid"] and d["strategy"] == "lifted"
    assert d["ground"] == "gave up while grounding" and d["validated_by"] == "vgp replay"
    code, out, _ = run(capsys, "solve", str(bay), "--no-rules", "--time-limit", "30", "--json")
    assert code == 1 and json.loads(out)["status"] == "timeout"  # no rules: no descent


@pytest.mark.parametrize("argv", [
    ("solve", DEMO, "--time-limit", "-1"),
    ("solve", DEMO, "--time-limit", "nan"),
    ("solve", DEMO, "--time-limit", "soon"),
    ("generate", "mixed-pieces", "--cell-size", "0"),
    ("execute", DEMO, "--time-limit", "0"),
    ("run", DEMO, "--symbolic", "--improve", "-2"),
    ("experiment", "--symbolic", "--time-weight", "inf"),
    ("stats", "--history", "0"),
])
def test_a_bad_number_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], argv: tuple[str, ...]
) -> None:
    with pytest.raises(SystemExit) as bad:
        main(list(argv))
    err = capsys.readouterr().err.strip()
    assert bad.value.code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err
    assert argv[-2] in err


def test_validate_by_vgp_imports_no_unified_planning(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """``vgp validate`` replays the plan itself by default (unified-planning stays out of the
    process); ``--validate up`` asks unified-planning, and both agree, good plan or bad."""
    import subprocess
    import sys

    dom, prob = (str(ROOT / "benchmarks/ipc/hanoi" / f) for f in ("domain.pddl", "pfile3.pddl"))
    good = tmp_path / "good.plan"
    assert run(capsys, "solve", dom, prob, "-o", str(good))[0] == 0
    steps = good.read_text().splitlines()
    bad = write(tmp_path / "bad.plan", "\n".join([steps[0], steps[0], *steps[1:]]) + "\n")
    code = ("import sys, json; from vgp.cli import main; c = main(sys.argv[1:]); "
            "print(c, 'unified_planning' in sys.modules)")
    for plan, exit_code in ((good, "0"), (bad, "1")):
        verdicts = {}
        for by, up in (("vgp", False), ("up", True)):
            proc = subprocess.run(
                [sys.executable, "-c", code, "validate", dom, prob, str(plan), "--json",
                 "--validate", by], cwd=ROOT, capture_output=True, text=True, timeout=300)
            *body, tail = proc.stdout.strip().splitlines()
            assert tail == f"{exit_code} {up}", proc.stderr
            d = json.loads(body[-1])
            assert d["validated_by"] == ("vgp replay" if by == "vgp" else "unified-planning")
            verdicts[by] = (d["valid"], d["cost"], d["failing_step"])
        assert verdicts["vgp"] == verdicts["up"]
        assert verdicts["vgp"][0] is (plan == good)
