"""Reachability before execution, and the generator's refusal of ports the arm cannot serve."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path

import pytest

from vgp.cli.main import main
from vgp.exec.reach import UnreachableScenario, check_port_reachable, port_reach_problems
from vgp.model.port import PortScenario, generate_port


def test_the_tiny_port_is_reachable(port: PortScenario) -> None:
    assert port_reach_problems(port) == []
    check_port_reachable(port)


def test_a_ship_out_of_reach_is_named() -> None:
    # 14 columns of 0.1 m: the deck's first slot lies 0.9 m to the side of the base.
    sc = generate_port(0, depth=1, width=14, max_height=2, in_port=4, on_ship=1)
    problems = port_reach_problems(sc)
    assert problems and all("not reachable" in p for p in problems)
    assert any(p.startswith("ship slot") for p in problems)
    with pytest.raises(UnreachableScenario, match="cannot reach"):
        check_port_reachable(sc)


@pytest.mark.parametrize(("depth", "width", "height", "cell"), [
    (1, 3, 2, 0.05), (3, 5, 4, 0.1), (2, 6, 4, 0.08), (1, 8, 3, 0.1), (4, 4, 2, 0.1),
])
def test_generator_sweep_emits_only_reachable_ports_or_refuses_with_reasons(
    depth: int, width: int, height: int, cell: float, tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "g.yaml"
    for seed in (depth,):  # one seed a size: the bench sweeps hundreds
        code = main(["generate", "port", "--seed", str(seed), "--depth", str(depth),
                     "--width", str(width), "--max-height", str(height), "--cell-size",
                     str(cell), "--in-port", str(min(6, depth * width)), "-o", str(out)])
        sc = generate_port(seed, depth=depth, width=width, max_height=height,
                           in_port=min(6, depth * width), cell_size=cell)
        problems = port_reach_problems(sc)
        if code == 0:
            assert problems == [] and out.exists()
        else:
            assert code == 2 and problems
            assert "cannot reach" in capsys.readouterr().err
        out.unlink(missing_ok=True)
