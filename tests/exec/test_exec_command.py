"""``vgp execute`` through the CLI's ``main``: exit codes, output, JSON, video, snapshots."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import json
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import cv2
import pytest

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "problems" / "mixed_pieces" / "tiny.yaml"
MIXED = """\
domain: mixed_pieces
cell_size: 0.05
arm: [0, 0]
initial: |
  A . X
goal: |
  . X A
"""
MIXED_PLAN = """\
; X first, then A
(move-arm c-0-0 c-0-2)
(pick x c-0-2)
(move-arm c-0-2 c-0-1)
(place x c-0-1)
(move-arm c-0-1 c-0-0)
(pick a c-0-0)
(move-arm c-0-0 c-0-2)
(place a c-0-2)
; cost = 200
"""


def _main() -> Callable[[Sequence[str]], int]:
    from vgp.cli import main

    return main


def run(argv: Sequence[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = _main()(["execute", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def mixed(tmp_path: Path) -> tuple[Path, Path]:
    sc, plan = tmp_path / "mixed.yaml", tmp_path / "mixed.plan"
    sc.write_text(MIXED, encoding="utf-8")
    plan.write_text(MIXED_PLAN, encoding="utf-8")
    return sc, plan


def test_plans_and_executes_when_no_plan_is_given(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run([str(TINY)], capsys)
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("step   1/") and ": ok, travel" in lines[0]
    assert "final state (read back from the simulator):" in out
    assert lines[-1].startswith("goal reached: ")


def test_json_report_of_a_plan_file(
    mixed: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = run([str(mixed[0]), "--plan", str(mixed[1]), "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    assert d["goal_reached"] is True and d["planned_cost"] == 200
    assert len(d["steps"]) == 8 and all(s["ok"] for s in d["steps"])
    assert d["final_state"] == ". X A\n"
    assert d["measured_travel_mm"] > 200 and d["wall_s"] > 0
    assert d["planner"] == {"source": str(mixed[1])}


def test_goal_not_reached_exits_1(
    mixed: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    short = tmp_path / "short.plan"
    short.write_text("\n".join(MIXED_PLAN.splitlines()[:5]) + "\n", encoding="utf-8")
    code, out, _ = run([str(mixed[0]), "--plan", str(short)], capsys)
    assert code == 1
    assert "  NOT c-0-2: goal A, found ." in out
    assert "goal NOT reached" in out.splitlines()[-1]


def test_a_failing_step_exits_1(
    mixed: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = run([str(mixed[0]), "--plan", str(mixed[1]), "--events", "remove=1",
                        "--seed", "3"], capsys)
    assert code == 1
    assert "event before step 1: remove:" in out
    assert "FAILED (nothing-to-pick)" in out and "stopped after step" in out


@pytest.mark.parametrize(
    ("plan_text", "where", "message"),
    [
        ("(move-arm c-0-0 c-0-2)\npick x c-0-2\n", ":2:1:", "expected '(action arg ...)'"),
        ("; x\n(move-arm c-0-0 c-0-2)\n(jump x c-0-2)\n", ":3:1:", "unknown mixed-pieces"),
        ("(move-arm c-0-0 c-5-2)\n", ":1:1:", "c-5-2 is not on the 1x3 board"),
    ],
)
def test_bad_plan_file_is_one_located_line(
    mixed: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str],
    plan_text: str, where: str, message: str,
) -> None:
    bad = tmp_path / "bad.plan"
    bad.write_text(plan_text, encoding="utf-8")
    code, out, err = run([str(mixed[0]), "--plan", str(bad)], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"{bad}{where}") and message in err


def test_bad_inputs_exit_2(mixed: tuple[Path, Path], tmp_path: Path,
                           capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run([str(tmp_path / "missing.yaml")], capsys)
    assert code == 2 and "missing.yaml" in err
    code, _, err = run([str(mixed[0]), "--plan", str(mixed[1]), "--events", "knock=1"], capsys)
    assert code == 2 and "--events: expected NAME=VALUE" in err
    code, _, err = run([str(mixed[0]), "--plan", str(mixed[1]), "--video", "x.avi"], capsys)
    assert code == 2 and "must be an .mp4 file" in err


def test_unreachable_plan_exits_2_naming_step_target_and_residual(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sc = tmp_path / "long.yaml"
    rows = "\n".join(["  ."] * 11 + ["  A"])
    sc.write_text(f"domain: mixed_pieces\ncell_size: 0.08\narm: [11, 0]\ninitial: |\n{rows}\n"
                  f"goal: |\n  A\n" + "\n".join(["  ."] * 11) + "\n", encoding="utf-8")
    plan = tmp_path / "long.plan"
    plan.write_text("(pick a c-11-0)\n(move-arm c-11-0 c-0-0)\n(place a c-0-0)\n",
                    encoding="utf-8")
    code, out, err = run([str(sc), "--plan", str(plan)], capsys)
    assert code == 2 and out == ""
    assert err.startswith("vgp: error: step 1 (move-arm c-11-0 c-0-0) (above c-0-0): IK failed")
    assert "best residual" in err and err.count("\n") == 1


def test_port_scenario_with_a_large_container(
    port_files: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    sc, plan = port_files
    code, out, err = run([str(sc), "--plan", str(plan), "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert d["goal_reached"] and d["domain"] == "port" and d["ship_arrivals"] == ["A"]
    assert d["final_state"] == "# bay 1\n. . S .\n. B L L\n\n# ship: A\n"
    code, out, _ = run([str(sc), "--plan", str(plan)], capsys)
    assert code == 0
    assert "  ok  retrieve A in this order (arrived: A)" in out
    assert "  ok  insert S at b1t2c3 (at b1t2c3)" in out


def test_port_planned_by_gps(
    port_files: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = run([str(port_files[0]), "--json", "--time-limit", "600"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert d["planner"]["source"] == "gps" and d["planner"]["status"] == "solved"
    assert d["goal_reached"] and isinstance(d["planned_cost"], int | float)


def test_video_and_snapshots(
    mixed: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    video, pngs = tmp_path / "run.mp4", tmp_path / "png"
    code, out, err = run([str(mixed[0]), "--plan", str(mixed[1]), "--video", str(video),
                          "--png-dir", str(pngs), "--frame-size", "96x64", "--fps", "4",
                          "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    files = sorted(p.name for p in pngs.iterdir())
    assert files[0] == "step-000-start.png" and files[-1] == "step-008.png" and len(files) == 9
    snap = cv2.imread(str(pngs / "step-008.png"))
    # perspective and top side by side, under a 16 px label strip
    assert snap is not None and snap.shape == (64 + 16, 192, 3)
    cap = cv2.VideoCapture(str(video))
    assert cap.isOpened()
    assert int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)) == 192
    n = 0
    while cap.read()[0]:
        n += 1
    assert n == d["video_frames"] and n > 8 * 2


def test_command_module_stays_import_light() -> None:
    code = ("import sys, vgp.cli.execute, vgp.cli; vgp.cli.build_parser(); "
            "heavy = [m for m in ('mujoco', 'pinocchio', 'cv2', 'numpy') if m in sys.modules]; "
            "print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == ""


def test_same_seed_same_final_poses_from_the_command(
    mixed: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [str(mixed[0]), "--plan", str(mixed[1]), "--json", "--events",
            "move=0.4,swap=0.4,drift=0.0002,offset=0.005"]
    runs = []
    for seed in ("11", "11", "12"):
        code, out, _ = run([*argv, "--seed", seed], capsys)
        d = json.loads(out)
        assert code == (0 if d["goal_reached"] else 1)
        assert set(d["final_poses"]) == {"block_00_A", "block_01_X"}
        runs.append((d["final_poses"], d["events"], d["final_state"]))
    assert runs[0] == runs[1]
    assert runs[0][0] != runs[2][0]
