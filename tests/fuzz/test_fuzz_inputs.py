"""The fuzz suite: generated and mutated inputs of every kind, and every subcommand's options.

The property (tests/fuzz/runner.py, Outcome.problems): exit 0, 1 or 2; no traceback; exactly
one stderr line for exit 2; an answer within the time limit plus start-up slack (a generous
wall timeout, only a safety net: a case that reaches it is a hang). Each case runs in a forked
child of this process (vgp imported once), so it costs milliseconds of start-up.

Hypothesis draws the cases' seeds, derandomized, without shrinking (a seed does not shrink)
and with a fixed number of examples per test: the suite does the same cases on every machine.
A failing case is replayed with ``python bench/fuzz_campaign.py --replay KIND SEED``.
"""

from __future__ import annotations

import os
import random
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from tests.fuzz import cases, runner

EXAMPLES = 2  # per (kind, family); with the specials and options ~120 cases (~0.4 s CPU each)
SETTINGS = settings(
    max_examples=EXAMPLES, derandomize=True, deadline=None, database=None,
    phases=[Phase.explicit, Phase.generate], suppress_health_check=list(HealthCheck),
)

@pytest.fixture(scope="module", autouse=True)
def _warm() -> None:
    runner.preload()


def test_seeds_are_valid() -> None:
    """Unmutated, the seed files are accepted: mutations start from valid inputs."""
    plan = ["validate", str(cases.ROOT / "domains/mixed_pieces.pddl"),
            str(cases.EXPORTED[cases.TINY]), str(cases.PLANS[cases.TINY])]
    assert runner.run(plan, 60).code == 0
    for scenario in (cases.TINY, cases.PORT_TINY):
        out = runner.run(["export-pddl", str(scenario)], 60)
        assert out.code == 0 and out.stdout.encode() == cases.exported(scenario)


def check(case: cases.Case) -> None:
    o = cases.execute(case)
    assert not o.problems(), (
        f"{case.describe()}\n{o.problems()} (exit {o.code}, {o.seconds:.1f} s)\n"
        f"stderr: {o.stderr[-1500:]}"
    )


def _params() -> list[object]:
    return [pytest.param(kind, family, id=f"{kind}-{family}")
            for kind, families in sorted(cases.FAMILIES.items()) for family in sorted(families)]


@pytest.mark.parametrize(("kind", "family"), _params())
@SETTINGS
@given(seed=st.integers(0, 2**31 - 1))
def test_mutated_inputs(kind: str, family: str, seed: int) -> None:
    check(cases.make(kind, seed, {family: cases.FAMILIES[kind][family]}))


@settings(SETTINGS, max_examples=10)
@given(seed=st.integers(0, 2**31 - 1))
def test_command_line_options(seed: int) -> None:
    check(cases.make("cli", seed))


# Every file argument for the specials that block or blow up a reader, four for the others.
SPECIAL_WHERE = {"fifo": sorted(cases.FILE_ARGS), "dev-zero": sorted(cases.FILE_ARGS)}
SOME_WHERE = ["import-brp", "solve-rules", "solve-scenario", "validate-plan"]


def _special_params() -> list[object]:
    out = []
    for which in sorted(cases.SPECIALS):
        for where in SPECIAL_WHERE.get(which, SOME_WHERE):
            out.append(pytest.param(which, where, id=f"{which}@{where}"))
    return out


@pytest.mark.parametrize(("which", "where"), _special_params())
def test_special_files(which: str, where: str) -> None:
    case = cases.special(random.Random(0), which, where)
    check(case)  # a blocked FIFO read is seen by its wait channel, at once


def test_the_property_catches_what_it_must(tmp_path: Path) -> None:
    """The runner sees a traceback, a hang and a multi-line exit 2 (the suite can fail)."""
    assert runner.Outcome(97, "", "Traceback (most recent call last):\n", 0.1).problems()
    assert runner.Outcome(None, "", "", 9.0, hang=True).problems()
    assert runner.Outcome(2, "", "a\nb\n", 0.1).problems()
    assert not runner.Outcome(2, "", "f.yaml:1:2: bad\n", 0.1).problems()
    os.mkfifo(tmp_path / "fifo")
    blocked = runner.run(["export-pddl", "fifo"], 1.0, cwd=tmp_path)
    # blocked today; refused at once when only regular files are read: either way, an answer
    assert blocked.hang or blocked.code == 2
    assert blocked.seconds < 30  # the child was killed, not waited for


# One reproducer per defect class the campaign (bench/fuzz_campaign.py --seed 1 and 2) found,
# by kind and seed, with what it did before it was fixed.
CAMPAIGN = [
    ("yaml-port", 1000129, "YAML control characters: two stderr lines, no line:col"),
    ("yaml-mixed", 1000110, "deep YAML nesting: RecursionError"),
    ("yaml-port", 1000012, "deep YAML nesting: RecursionError"),
    ("rules", 1000697, "a 5000-deep rule file: RecursionError in rules/sexp.py"),
    ("yaml-mixed", 1000605, "cell_size .nan: cannot convert float NaN to integer"),
    ("caserta", 1000824, "'²' passes str.isdigit: a traceback"),
    ("pddl-problem", 1000028, "a 5000-deep PDDL problem: a hang"),
    ("cli", 1000080, "import-brp --max-height 999999999: a hang writing 10^9 tiers"),
    ("cli", 1000125, "vgp observe --png 1e309 (no image extension): cv2.error traceback"),
    ("cli", 1000161, "vgp observe --seed -1: numpy ValueError traceback"),
]


@pytest.mark.parametrize(("kind", "seed"), [pytest.param(k, s, id=f"{k}-{s}")
                                            for k, s, _ in CAMPAIGN])
def test_campaign_reproducers(kind: str, seed: int) -> None:
    check(cases.make(kind, seed))
