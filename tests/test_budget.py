"""Time and memory bounded by ``--time-limit`` (issue 15, class 5): what cannot fit is refused
up front with the size it needs (exit 2, one line), validation fits in the limit, ``time_s``
covers loading, and export-pddl writes large boards as fast text. The assertions are on sizes
and budgets; clocks only as generous safety nets."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from tests.conftest import ROOT, write
from vgp.cli import main
from vgp.errors import InputError
from vgp.model.mixed_pieces import CellDistances
from vgp.model.problem import _fact
from vgp.pddl import parse_problem
from vgp.planning import PlanOptions, budget, load, load_scenario, plan

TINY = ROOT / "problems/mixed_pieces/tiny.yaml"
PORT = ROOT / "problems/port/small.yaml"
MP_DOMAIN = ROOT / "domains/mixed_pieces.pddl"


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def port(tmp_path: Path, max_height: int) -> Path:
    text = PORT.read_text(encoding="utf-8").replace("max_height: 3 ",
                                                    f"max_height: {max_height} ")
    assert f"max_height: {max_height} " in text
    return write(tmp_path / f"port{max_height}.yaml", text)


def board(tmp_path: Path, rows: int, cols: int) -> Path:
    grid = "\n".join("  " + " ".join("." * cols) for _ in range(rows))
    return write(tmp_path / f"b{rows}x{cols}.yaml",
                 f"domain: mixed_pieces\ncell_size: 0.05\narm: [0, 0]\ninitial: |\n{grid}\n"
                 f"goal: |\n{grid}\n")


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


@pytest.mark.parametrize("limit", ["1", "60"])
def test_a_huge_port_is_refused_with_the_memory_it_needs(
        capsys: pytest.CaptureFixture[str], tmp_path: Path, limit: str) -> None:
    path = port(tmp_path, 100_000_000)
    t0 = time.monotonic()
    code, out, err = run(capsys, "solve", "--time-limit", limit, str(path))
    assert time.monotonic() - t0 < 30  # safety net: it used to take 1.1 GB and time out
    line = one_line(err)
    assert code == 2 and out == ""
    assert line.startswith(f"{path}: a port of 2 bays x 100000000 tiers x 4 columns has "
                           "800,000,000 slots")
    assert "GB of memory; the cap is 4 GB" in line


def test_a_port_that_cannot_load_in_the_limit_is_refused_and_fits_a_longer_one(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = port(tmp_path, 100)  # 800 slots: 640,000 move costs
    sc = load_scenario(path)
    _, seconds, _ = budget.scenario_size(sc)
    assert seconds == pytest.approx(640_000 * budget.PORT_ENTRY_S)
    seconds += (ROOT / "domains/port.pddl").stat().st_size * budget.PDDL_READ_S_PER_BYTE
    code, _, err = run(capsys, "solve", "--time-limit", "1", str(path))
    assert code == 2
    assert (f"move-cost table of 6.4e+05 entries: it needs about {seconds:.3g} s to load; the "
            "time limit is 1 s") in one_line(err)
    budget.check_scenario(sc, 60.0)  # no refusal where it fits


def test_a_board_file_too_large_to_read_in_the_limit_is_refused_before_reading(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = board(tmp_path, 500, 500)
    size = path.stat().st_size
    for command in (["solve"], ["export-pddl"]):
        code, _, err = run(capsys, *command, "--time-limit", "0.1", str(path))
        assert code == 2
        assert one_line(err) == (f"{path}: a scenario of {size:,} bytes needs about "
                                 f"{size * budget.YAML_S_PER_BYTE:.3g} s to read; the time "
                                 "limit is 0.1 s")


def test_a_rule_file_that_cannot_be_read_in_what_loading_leaves_is_refused(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from vgp.errors import InputError
    from vgp.planning import PlanningSession
    from vgp.planning.plan import check_fits

    problem = load([str(TINY)])
    session = PlanningSession()
    monkeypatch.setattr(budget, "RULES_READ_S_PER_BYTE", 1.0)  # seconds a byte
    with pytest.raises(InputError, match=r"reading the rule file needs about .* s; loading "
                       r"took .* s of the 1 s time limit"):
        check_fits(problem, PlanOptions(time_limit=1.0), time.monotonic(), session)
    check_fits(problem, PlanOptions(time_limit=1.0, rules=None), time.monotonic(), session)


def test_pddl_files_too_large_to_read_in_the_limit_are_refused(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    text = (ROOT / "benchmarks/ipc/blocks/probBLOCKS-4-0.pddl").read_text(encoding="utf-8")
    big = write(tmp_path / "p.pddl", text + ";" * 1_000_000 + "\n")  # 1 MB: about 4 s
    domain = ROOT / "benchmarks/ipc/blocks/domain.pddl"
    code, _, err = run(capsys, "solve", "--time-limit", "1", str(domain), str(big))
    assert code == 2
    total = big.stat().st_size + domain.stat().st_size
    assert one_line(err) == (f"{big}: {total:,} bytes of PDDL: it needs about "
                             f"{total * budget.PDDL_READ_S_PER_BYTE:.3g} s to load; the time "
                             "limit is 1 s")


def test_export_of_a_huge_board_is_refused_with_its_size(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = board(tmp_path, 300, 300)
    t0 = time.monotonic()
    code, out, err = run(capsys, "export-pddl", str(path), "-o", str(tmp_path / "o.pddl"))
    assert time.monotonic() - t0 < 60  # safety net: it did not finish in 30 s
    assert code == 2 and out == ""
    line = one_line(err)
    assert "a 300x300 board has 90,000 cells: its PDDL problem has 8,099,910,000 function " \
           "values, about" in line and "GB of text; the cap is 1 GB (--max-bytes)" in line
    assert not (tmp_path / "o.pddl").exists()


def test_export_refuses_what_it_cannot_write_in_the_limit(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = board(tmp_path, 1, 5000)  # 25 million distances, 0.8 GB
    code, _, err = run(capsys, "export-pddl", "--time-limit", "1", str(path))
    assert code == 2
    assert "its PDDL problem has 24,995,000 function values" in one_line(err)
    assert "s to write;" in err


def test_export_writes_a_large_board_as_its_estimate_says_and_unified_planning_reads_it(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, _ = run(capsys, "generate", "mixed-pieces", "--rows", "20", "--cols", "20",
                     "--blocks", "40", "-o", str(tmp_path / "b.yaml"))
    assert code == 0
    data = load_scenario(tmp_path / "b.yaml").problem()
    out = tmp_path / "b.pddl"
    assert run(capsys, "export-pddl", str(tmp_path / "b.yaml"), "-o", str(out))[0] == 0
    size = out.stat().st_size
    assert size == pytest.approx(data.pddl_bytes(), rel=0.1)
    # the fast distance lines are the generic ones, entry by entry
    table = data.functions
    assert isinstance(table, CellDistances)
    assert "".join(table.pddl_lines()) == "".join(_fact(k, v) for k, v in table.items())
    small = tmp_path / "tiny.pddl"
    assert run(capsys, "export-pddl", str(TINY), "-o", str(small))[0] == 0
    up = parse_problem(MP_DOMAIN, small)
    tiny = load([str(TINY)])
    assert len(up.all_objects) == len(tiny.task.objects)
    assert len(up.explicit_initial_values) >= len(tiny.task.init)
    assert len(up.goals) == 1


def test_time_s_covers_loading(capsys: pytest.CaptureFixture[str],
                               monkeypatch: pytest.MonkeyPatch) -> None:
    import vgp.planning

    real = vgp.planning.load

    def slow_load(*args: object, **kw: object) -> object:
        time.sleep(0.3)
        return real(*args, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(vgp.planning, "load", slow_load)
    code, out, _ = run(capsys, "solve", "--json", str(TINY))
    assert code == 0 and json.loads(out)["time_s"] >= 0.3


def test_validation_that_cannot_fit_is_the_replay_and_says_so(
        monkeypatch: pytest.MonkeyPatch) -> None:
    problem = load([str(TINY)])
    checked = plan(problem, PlanOptions(time_limit=60.0, validator="up"))
    assert checked.extra["validated_by"] == "unified-planning"
    monkeypatch.setattr(budget, "VALIDATE_S_PER_STEP", 1e6)  # no limit leaves room for it
    out = plan(load([str(TINY)]), PlanOptions(time_limit=60.0, validator="up"))
    assert out.solved and out.valid and out.extra["validated_by"] == "vgp replay"
    assert out.extra["validation"].startswith("unified-planning's estimated ")
    assert out.cost == checked.cost and out.plan == checked.plan


def test_the_validation_reserve_is_its_estimate_where_it_fits_its_share() -> None:
    assert budget.validation_reserve(0.2, 1.0) == 0.2
    assert budget.validation_reserve(0.6, 1.0) == 0.0  # the replay will check instead
    assert budget.validation_reserve(5.0, None) == 0.0
    assert budget.validation_s(1000, 10, 10) == pytest.approx(
        1000 * budget.VALIDATE_S_PER_DOMAIN_BYTE + 10 * budget.VALIDATE_S_PER_ELEMENT
        + 10 * budget.VALIDATE_S_PER_STEP)


def test_experiment_stops_at_the_whole_command_limit(capsys: pytest.CaptureFixture[str],
                                                     tmp_path: Path) -> None:
    # 40 episodes x 2 domains x 5 policies take minutes on any machine; the limit ends it
    code, out, err = run(capsys, "experiment", "--symbolic", "--episodes", "40",
                         "--time-limit", "0.5", "--db", str(tmp_path / "p.sqlite"), "--json")
    assert code == 1
    assert "time limit reached after" in err and "of 400 episode runs" in err
    assert isinstance(json.loads(out), dict)


def test_execute_starts_no_step_after_the_whole_command_limit(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    demo = str(ROOT / "problems/mixed_pieces/demo.yaml")
    code, plan_text, _ = run(capsys, "solve", demo)
    assert code == 0
    plan_file = write(tmp_path / "plan.txt", plan_text)
    # 30-odd simulated pick-and-places cannot run in 0.2 s (about 100x real time here)
    code, out, _ = run(capsys, "execute", demo, "--plan", str(plan_file),
                       "--time-limit", "0.2", "--json")
    data = json.loads(out)
    assert code == 1 and not data["goal_reached"]
    assert len(data["steps"]) < data["plan_length"]
    assert data["stopped"] == (f"time limit reached after {len(data['steps'])} of "
                               f"{data['plan_length']} steps")


def test_run_honours_the_whole_command_limit_and_refuses_improve_beyond_it(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    db = str(tmp_path / "p.sqlite")
    code, _, err = run(capsys, "run", "--symbolic", str(TINY), "--db", db,
                       "--time-limit", "1", "--improve", "2")
    assert code == 2 and one_line(err).endswith("--improve 2 does not fit in --time-limit 1")
    code, out, _ = run(capsys, "run", "--symbolic", str(TINY), "--db", db,
                       "--time-limit", "60", "--plan-time-limit", "5", "--json")
    assert code == 0 and json.loads(out)["success"]


def test_run_prepares_within_the_planner_cap_and_the_command_limit(
        capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from vgp.replan.domain import Adapter

    asked: list[float | None] = []
    monkeypatch.setattr(Adapter, "prepare", lambda self, limit=None: asked.append(limit))
    db = str(tmp_path / "p.sqlite")
    assert run(capsys, "run", "--symbolic", str(TINY), "--db", db)[0] == 0
    assert run(capsys, "run", "--symbolic", str(TINY), "--db", db, "--time-limit", "30")[0] == 0
    # the default per-call cap (10 s), then the same cut to what 30 s leave
    assert asked[0] == 10.0 and asked[1] is not None and asked[1] <= 10.0
    assert run(capsys, "run", "--symbolic", str(TINY), "--db", db, "--time-limit", "5",
               "--plan-time-limit", "60")[0] == 0
    assert asked[2] is not None and asked[2] <= 5.0


# What each command needs before its clock starts: imported then, it is start-up (the same
# for every input), not part of the time limit.
_AT_CLOCK = """
import sys
import vgp.planning.budget as budget
from vgp.cli import main

def clock(up=False):
    print(" ".join(sorted(sys.modules)))
    raise SystemExit(0)

budget.start_clock = clock
main(sys.argv[1:])
"""


@pytest.mark.parametrize("argv, needed", [
    (["experiment", "--symbolic", "--episodes", "1"], ["vgp.replan.planbase", "numpy"]),
    (["experiment", "--episodes", "1"], ["vgp.replan.sim_world", "mujoco"]),
    (["run", "problems/mixed_pieces/tiny.yaml"], ["vgp.replan.sim_world", "mujoco"]),
    (["run", "--symbolic", "problems/mixed_pieces/tiny.yaml"], ["vgp.replan.symbolic"]),
    (["execute", "problems/mixed_pieces/tiny.yaml"], ["vgp.exec.executor", "mujoco"]),
    (["export-pddl", "problems/mixed_pieces/tiny.yaml"], ["vgp.planning"]),
])
def test_a_command_imports_what_it_needs_before_its_clock_starts(argv: list[str],
                                                                 needed: list[str]) -> None:
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", _AT_CLOCK, *argv], cwd=ROOT, text=True,
                         capture_output=True, timeout=120)
    assert out.returncode == 0, out.stderr
    at_clock = set(out.stdout.split())
    assert [m for m in needed if m not in at_clock] == []


def test_exit_at_clock_stops_a_command_where_its_clock_would_start(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    db = tmp_path / "plans.sqlite"
    out = subprocess.run([sys.executable, "-m", "vgp.cli", "run", "--symbolic", "--db", str(db),
                          "problems/mixed_pieces/tiny.yaml"], cwd=ROOT, text=True,
                         capture_output=True, timeout=120,
                         env={**os.environ, budget.EXIT_AT_CLOCK: "1"})
    assert (out.returncode, out.stdout, out.stderr) == (0, "", "")
    assert not db.exists()  # nothing of the run's own work was done


def test_a_board_whose_blocks_cannot_be_set_up_in_the_limit_is_refused(tmp_path: Path) -> None:
    """A 200x200 board with 10,000 blocks: its cells alone fit a 1 s estimate, its blocks'
    set-up (the lifted planner's indexes) does not; an empty one of that size still loads."""
    from vgp.model.mixed_pieces import generate

    sc = generate(200, 200, 10_000, 12, seed=1)
    what, seconds, _ = budget.scenario_size(sc)
    assert what == "a 200x200 board has 40,000 cells and 10,000 blocks"
    assert seconds == pytest.approx(40_000 * budget.BOARD_CELL_S + 10_000 * budget.BOARD_BLOCK_S)
    with pytest.raises(InputError, match=r"10,000 blocks: it needs about 1.3 s to load; the "
                                         r"time limit is 1 s"):
        budget.check_scenario(sc, 1.0)
    budget.check_scenario(sc, 10.0)
