"""The fuzz suite: generated and mutated inputs of every kind, and every subcommand's options.

The property (tests/fuzz/runner.py, Outcome.problems): exit 0, 1 or 2; no traceback; exactly
one stderr line for exit 2; an answer within the time limit plus start-up slack (a generous
wall timeout, only a safety net: a case that reaches it is a hang). Each case runs in a forked
child of this process (vgp imported once), so it costs milliseconds of start-up.

Hypothesis draws the cases' seeds, derandomized, without shrinking (a seed does not shrink)
and with a fixed number of examples per test: the suite does the same cases on every machine.
A test whose family fails today because of a defect of issue 15 another change fixes is
``xfail(strict=False)``, its reason naming the defect class: flip it once that change is in.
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

# Defect classes of issue 15 (its numbering); the helper that fixes each is in brackets.
TRACEBACK = "issue 15 class 1 [inputs]: a traceback"
UNBOUNDED = "issue 15 class 2 [inputs]: a FIFO or endless file is read (hang / memory-out)"
NESTING = "issue 15 classes 1, 3 [inputs]: deep nesting: RecursionError or a parser that crawls"
YAML_LINES = "issue 15 class 3 [inputs]: YAML control characters give two lines, no line:col"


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


# (kind, family) -> the defect class that fails it today, or None: it must pass.
KNOWN: dict[tuple[str, str], str | None] = {
    (kind, family): None for kind, families in cases.FAMILIES.items() for family in families
}
# Marked where the derandomized examples fail today (the campaign finds the other families'
# defects: CAMPAIGN below keeps one reproducer of each).
KNOWN.update({
    ("caserta", "bytes"): TRACEBACK + " ('²' passes str.isdigit)",
    ("yaml-mixed", "encoding"): YAML_LINES, ("yaml-port", "encoding"): YAML_LINES,
})


def _params() -> list[object]:
    out = []
    for (kind, family), reason in sorted(KNOWN.items()):
        marks = [pytest.mark.xfail(reason=reason, strict=False)] if reason else []
        out.append(pytest.param(kind, family, marks=marks, id=f"{kind}-{family}"))
    return out


@pytest.mark.parametrize(("kind", "family"), _params())
@SETTINGS
@given(seed=st.integers(0, 2**31 - 1))
def test_mutated_inputs(kind: str, family: str, seed: int) -> None:
    check(cases.make(kind, seed, {family: cases.FAMILIES[kind][family]}))


@settings(SETTINGS, max_examples=10)
@given(seed=st.integers(0, 2**31 - 1))
def test_command_line_options(seed: int) -> None:
    check(cases.make("cli", seed))


# PDDL arguments already refuse what is not a regular file (vgp/pddl.py); the other readers
# block on a FIFO and read /dev/zero or a huge file whole (exit 98: MemoryError at the limit).
SPECIAL_KNOWN: dict[tuple[str, str], str] = {
    (which, where): UNBOUNDED
    for which in ("fifo", "dev-zero", "huge")
    for where in cases.FILE_ARGS
    if where not in ("solve-domain", "solve-problem", "validate-plan") or which == "huge"
    if (which, where) != ("dev-zero", "stats-db")
}
SPECIAL_KNOWN.pop(("huge", "validate-plan"))


# Every file argument for the specials that block or blow up a reader, four for the others.
SPECIAL_WHERE = {"fifo": sorted(cases.FILE_ARGS), "dev-zero": sorted(cases.FILE_ARGS)}
SOME_WHERE = ["import-brp", "solve-rules", "solve-scenario", "validate-plan"]


def _special_params() -> list[object]:
    out = []
    for which in sorted(cases.SPECIALS):
        for where in SPECIAL_WHERE.get(which, SOME_WHERE):
            reason = SPECIAL_KNOWN.get((which, where))
            marks = [pytest.mark.xfail(reason=reason, strict=False)] if reason else []
            out.append(pytest.param(which, where, marks=marks, id=f"{which}@{where}"))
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


# One reproducer per defect class the campaign (bench/fuzz_campaign.py --seed 1) found, by kind
# and seed; those that hang (a 5000-deep PDDL problem, `import-brp --max-height 999999999`)
# cost the full CPU limit and stay in the campaign's reproducers instead.
OBSERVE = "fuzz campaign [new, not in issue 15]: vgp observe "
CAMPAIGN = [
    ("yaml-port", 1000129, YAML_LINES),
    ("yaml-mixed", 1000110, NESTING),
    ("yaml-port", 1000012, NESTING),
    ("rules", 1000697, NESTING + " (rules/sexp.py)"),
    ("yaml-mixed", 1000605, TRACEBACK + ": cell_size .nan (cannot convert float NaN to integer)"),
    ("caserta", 1000824, TRACEBACK + " ('²' passes str.isdigit)"),
    ("cli", 1000125, OBSERVE + "--png 1e309 (no image extension): cv2.error traceback"),
    ("cli", 1000161, OBSERVE + "--seed -1: numpy ValueError traceback"),
]


@pytest.mark.parametrize(
    ("kind", "seed"),
    [pytest.param(k, s, marks=pytest.mark.xfail(reason=r, strict=False), id=f"{k}-{s}")
     for k, s, r in CAMPAIGN],
)
def test_campaign_reproducers(kind: str, seed: int) -> None:
    check(cases.make(kind, seed))
