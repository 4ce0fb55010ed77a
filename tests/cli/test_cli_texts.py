"""What the commands say: one spelling of each domain, vision train's refusal of the shipped
model, observe's verdict, execute's check of a plan file, the port's letters, the rule file."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from tests.conftest import ROOT
from vgp.cli import build_parser, main
from vgp.cli.labels import label_mapping
from vgp.cli.observe import _verdict
from vgp.cli.vision import SHIPPED_MODEL
from vgp.planning import load_scenario
from vgp.vision.compare import Comparison, Difference

TINY = str(ROOT / "problems/mixed_pieces/tiny.yaml")


def test_mixed_pieces_is_spelled_as_in_the_yaml_and_the_old_names_are_accepted(
        capsys: pytest.CaptureFixture[str]) -> None:
    outs = []
    for name in ("mixed_pieces", "mixed-pieces"):
        assert main(["generate", name, "--seed", "4"]) == 0
        outs.append(capsys.readouterr().out)
    assert outs[0] == outs[1] and "domain: mixed_pieces" in outs[0]
    parser = build_parser()
    for name in ("mixed_pieces", "mixed-pieces", "mixed"):
        assert parser.parse_args(["experiment", "--domain", name]).domain == "mixed_pieces"
    with pytest.raises(SystemExit):
        main(["experiment", "--help"])
    assert "--domain {mixed_pieces,port,both}" in capsys.readouterr().out


def test_vision_train_never_replaces_the_shipped_model_unasked(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    before = SHIPPED_MODEL.stat().st_mtime_ns
    tiny = ["--per-class", "15", "--test-boards", "1"]
    assert main(["vision", "train", "-o", str(SHIPPED_MODEL), *tiny]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" in err and str(SHIPPED_MODEL) in err
    assert SHIPPED_MODEL.stat().st_mtime_ns == before
    # By default: the user's data directory, and the command says where.
    monkeypatch.setenv("VGP_DATA_DIR", str(tmp_path / "data"))
    assert main(["vision", "train", *tiny]) == 0
    model = tmp_path / "data" / "letters_mlp.npz"
    assert model.is_file() and capsys.readouterr().out.splitlines()[-1] == f"model: {model}"
    assert SHIPPED_MODEL.stat().st_mtime_ns == before


def test_observe_verdict_says_whether_the_reading_matches() -> None:
    same = Comparison(0.0, [], [], [])
    assert _verdict(same.to_json()).startswith("matches the ground truth")
    moved = Comparison(1.0, [("on", "a", "c-0-1")], [("on", "a", "c-0-0")],
                       [Difference("moved", "A", "c-0-0", "c-0-1", 1.0)])
    text = _verdict(moved.to_json())
    assert text.startswith("DIFFERS") and "dm 1" in text and "moved A c-0-0 -> c-0-1" in text


def test_observe_of_a_simulated_scene_prints_the_verdict(
        capsys: pytest.CaptureFixture[str]) -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    assert main(["observe", TINY]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[-1] == "matches the ground truth (read back from the simulator)"


def test_execute_checks_a_plan_file_before_the_arm_moves(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.plan"
    bad.write_text("(pick a c-0-0)\n(move-arm c-0-0 c-0-3)\n(place a c-0-3)\n"
                   "; the arm is at c-0-3\n(pick x c-0-2)\n", encoding="utf-8")
    assert main(["execute", TINY, "--plan", str(bad)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert captured.err.startswith(f"{bad}:5:1: not a valid plan") and "step 4" in captured.err
    os.environ.setdefault("MUJOCO_GL", "egl")
    assert main(["execute", TINY, "--plan", str(bad), "--unchecked"]) == 1  # runs, and fails
    assert "step   4/4" in capsys.readouterr().out
    short = tmp_path / "short.plan"  # every step runs, the goal is not reached: run, warned
    short.write_text("(pick a c-0-0)\n", encoding="utf-8")
    assert main(["execute", TINY, "--plan", str(short)]) == 1
    captured = capsys.readouterr()
    assert "warning: the plan does not reach the goal" in captured.err
    assert "goal NOT reached" in captured.out


def test_port_renders_name_the_letters_containers_wear() -> None:
    port = load_scenario(ROOT / "problems/port/small.yaml")
    text = label_mapping(port)
    assert text is not None and "B wears X" in text and "vision reads 12 letters" in text
    assert label_mapping(load_scenario(TINY)) is None


def test_plain_solve_names_its_rule_file(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", TINY]) == 0
    err = capsys.readouterr().err
    assert f"rules {ROOT / 'domains' / 'mixed_pieces.rules'}" in err
