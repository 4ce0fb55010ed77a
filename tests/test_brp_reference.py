"""The hand-written yardsticks of bench/brp.py count real plans: never below the optimum,
the pilot never above the min-max it pilots."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from bench.brp_reference import beam, completion, pilot
from vgp.model.brp import min_max_relocations, parse_caserta

ROOT = Path(__file__).resolve().parent.parent
CASERTA = ROOT / "benchmarks" / "caserta"


def optima() -> dict[str, int]:
    with open(CASERTA / "optima.tsv", encoding="utf-8") as f:
        return {name: int(v) for name, v in list(csv.reader(f, delimiter="\t"))[1:]}


@pytest.mark.parametrize("cls", ["3x3", "4x4", "5x4"])
def test_yardsticks_between_optimum_and_min_max(cls: str) -> None:
    best = optima()
    gains = 0
    for k in range(1, 11):
        path = CASERTA / cls / f"data{cls.replace('x', '-')}-{k}.dat"
        stacks = parse_caserta(path.read_text(encoding="utf-8"), path)
        h = max(map(len, stacks)) + 2
        mm = min_max_relocations(stacks, h)
        assert completion(stacks, 1, h) == mm
        p, b = pilot(stacks, h), beam(stacks, h, 5)
        assert best[path.name] <= p <= mm
        assert best[path.name] <= b
        gains += mm - min(p, b)
    assert gains > 0  # on ten bays of a class the search finds something min-max misses


def test_small_bays_by_hand() -> None:
    # [[1, 3], [2], [4]]: 3 blocks 1 and must move; onto 4 it blocks nobody (one move).
    assert beam([[1, 3], [2], [4]], 4, 1) == pilot([[1, 3], [2], [4]], 4) == 1
    assert beam([[1, 4], [2], [5, 3, 6]], 3, 3) == 3
