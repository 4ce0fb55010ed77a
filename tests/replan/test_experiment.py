"""``vgp experiment``, ``vgp run --symbolic`` and ``vgp stats`` from the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from vgp.cli import main

ROOT = Path(__file__).resolve().parents[2]
SMALL = ["--rows", "4", "--cols", "4", "--blocks", "5", "--labels", "2"]


def test_experiment_json_and_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db, png = tmp_path / "x.sqlite", tmp_path / "x.png"
    code = main(["experiment", "--episodes", "2", "--symbolic", "--domain", "mixed",
                 "--events", "0.2", "--seed", "1", "--db", str(db), "--plot", str(png),
                 "--json", *SMALL])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"replan", "repair", "paper", "learned", "oracle"}
    for entry in out.values():
        assert entry["episodes"] == 2
        assert {"success_ratio", "total_cost", "travel_mm", "planning_time_s",
                "plan_stability", "replans", "by_domain"} <= set(entry)
        assert set(entry["by_domain"]) == {"mixed_pieces"}
    assert out["oracle"]["success_ratio"] == 1.0
    assert out["replan"]["replans"]["repair"] == 0
    assert out["learned"]["threshold"]["mixed_pieces"] is not None
    import cv2

    img = cv2.imread(str(png))
    assert img is not None and img.shape[0] > 300
    # The learned values are in the base, with their history.
    assert main(["stats", "--db", str(db), "--json"]) == 0
    stats = json.loads(capsys.readouterr().out)
    assert "mixed_pieces.thr" in stats["params"] and "paper.mixed_pieces.thr" in stats["params"]
    assert len(stats["history"]["mixed_pieces.thr"]) >= 1
    assert stats["outcomes"] > 0
    assert main(["stats", "--db", str(db)]) == 0
    text = capsys.readouterr().out
    assert "mixed_pieces (learned policy): thr = " in text and "replan" in text
    assert "extra travel" in text and "mm x dm" in text and "thr: the discrepancy" in text


def test_run_symbolic_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = (ROOT / "problems/mixed_pieces/demo.yaml").read_text(encoding="utf-8")
    scenario = tmp_path / "s.yaml"
    scenario.write_text(text + "events:\n  - {at_step: 3, mix: 4}\n", encoding="utf-8")
    db = tmp_path / "r.sqlite"
    assert main(["run", str(scenario), "--symbolic", "--json", "--db", str(db)]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert {"success", "steps", "travel_mm", "planning_time_s", "replans",
            "final_state_matches_goal"} <= set(out)
    assert out["success"] and out["final_state_matches_goal"]
    assert sum(out["replans"].values()) >= 1
    # one line per step, counted from 1: the mix before the 4th step is on step 4's line
    mixed = [line for line in captured.err.splitlines() if "mixed" in line]
    assert len(mixed) == 1 and mixed[0].startswith("step   4 "), captured.err
    # A second run learns on from the first one's values.
    assert main(["run", str(scenario), "--symbolic", "--db", str(db)]) == 0
    assert "success" in capsys.readouterr().out
    assert main(["stats", "--db", str(db), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["params"]["mixed_pieces.episodes"] == 2.0


def test_bad_input_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = (ROOT / "problems/mixed_pieces/demo.yaml").read_text(encoding="utf-8")
    scenario = tmp_path / "bad.yaml"
    scenario.write_text(text + "events:\n  - {at_step: 3, mix: many}\n", encoding="utf-8")
    assert main(["run", str(scenario), "--symbolic", "--db", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err
    assert f"{scenario}:{text.count(chr(10)) + 2}:" in err and "Traceback" not in err
    assert main(["run", str(scenario), "--symbolic", "--video", "x.mp4"]) == 2
    assert "--video" in capsys.readouterr().err
    with pytest.raises(SystemExit) as ex:
        main(["experiment", "--events", "2"])
    assert ex.value.code == 2
    assert main(["experiment", "--symbolic", "--policies", "replan,nope"]) == 2
    assert main(["stats", "--db", str(tmp_path / "none.sqlite")]) == 2
    foreign = tmp_path / "f.sqlite"
    foreign.write_text("not a database", encoding="utf-8")
    assert main(["stats", "--db", str(foreign)]) == 2
    assert "not a vgp plan base" in capsys.readouterr().err
