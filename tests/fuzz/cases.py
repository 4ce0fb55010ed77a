"""Fuzz cases for every input kind: a seed (``random.Random``) gives one :class:`Case`, the files
it needs and the ``vgp`` command line that reads them. Shared by tests/fuzz (hypothesis draws the
seeds, derandomized) and bench/fuzz_campaign.py (a seeded sweep), so a failing case of either is
replayed by its kind and seed alone.

Inputs start from the shipped files (problems/, domains/, benchmarks/, tests/data/) and are
mutated: byte and line edits, edge numbers, deep nesting, duplicated keys, wrong encodings,
special files (FIFO, /dev/zero, a directory, empty, huge). Each case names its mutation, so a
defect class is one mutation family.
"""

from __future__ import annotations

import os
import random
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from tests.fuzz import runner

ROOT = Path(__file__).resolve().parent.parent.parent
TIME_LIMIT = 1  # --time-limit of every planning case; the answer is due within it plus slack

# Special contents a case's file may have instead of bytes (made by materialize()).
FIFO, DIRECTORY, HUGE = "<fifo>", "<directory>", "<huge>"
HUGE_SIZE = 3 << 30  # a sparse file: reading it whole would pass the children's memory limit


@dataclass
class Case:
    kind: str
    mutation: str
    argv: list[str]  # relative names are files of ``files``, written in the case's directory
    files: dict[str, bytes | str] = field(default_factory=dict)
    time_limit: float = TIME_LIMIT
    # Start-up, loading and validation; generous, a safety net: the CPU limit (the time limit
    # plus this) catches a busy hang, the FIFO watch a blocked one, whatever the machine's load.
    slack: float = 30

    def describe(self) -> str:
        return f"{self.kind}/{self.mutation}: vgp {' '.join(self.argv)}"


def materialize(case: Case, where: Path) -> None:
    """Write the case's files into ``where`` (FIFOs, directories and huge files included)."""
    for name, content in case.files.items():
        path = where / name
        if content == FIFO:
            os.mkfifo(path)
        elif content == DIRECTORY:
            path.mkdir()
        elif content == HUGE:
            with path.open("wb") as f:
                f.truncate(HUGE_SIZE)
        else:
            assert isinstance(content, bytes)
            path.write_bytes(content)


# ---- seeds -------------------------------------------------------------------------------

def _shipped(pattern: str) -> list[Path]:
    return sorted(ROOT.glob(pattern))


MIXED = [*_shipped("problems/mixed_pieces/*.yaml")]
PORT = [*_shipped("problems/port/*.yaml"), *_shipped("tests/data/port/*.yaml")]
CASERTA = [*_shipped("benchmarks/caserta/3x3/*.dat")[:6],
           *_shipped("benchmarks/caserta/4x4/*.dat")[:3]]
RULES = [ROOT / "domains/mixed_pieces.rules", ROOT / "domains/port.rules"]
TINY = ROOT / "problems/mixed_pieces/tiny.yaml"
PORT_TINY = ROOT / "tests/data/fuzz/port_tiny.yaml"  # 1x3x2: its PDDL parses in ms
IPC = [
    (ROOT / "benchmarks/ipc/blocks/domain.pddl",
     ROOT / "benchmarks/ipc/blocks/probBLOCKS-4-0.pddl"),
    (ROOT / "benchmarks/ipc/gripper/domain.pddl", ROOT / "benchmarks/ipc/gripper/prob01.pddl"),
    (ROOT / "benchmarks/ipc/depot/domain.pddl", ROOT / "benchmarks/ipc/depot/pfile1.pddl"),
]


# What vgp makes of the seed scenarios, kept as seed files (tests/data/fuzz) so that a session
# starts without planning; test_seeds_are_valid checks they still are.
DATA = ROOT / "tests/data/fuzz"
EXPORTED = {TINY: DATA / "tiny.pddl", PORT_TINY: DATA / "port_tiny.pddl"}
PLANS = {TINY: DATA / "tiny.plan"}


def exported(scenario: Path) -> bytes:
    """The scenario's PDDL problem, as ``vgp export-pddl`` writes it."""
    return EXPORTED[scenario].read_bytes()


def plan_of(scenario: Path) -> bytes:
    """A valid plan for the scenario, as ``vgp solve -o`` writes it."""
    return PLANS[scenario].read_bytes()


def pddl_pairs() -> list[tuple[Path, bytes, bytes]]:
    """(domain path, domain text, problem text): vgp's domains on exported problems, and IPC."""
    pairs = [(ROOT / "domains/mixed_pieces.pddl", exported(TINY)),
             (ROOT / "domains/port.pddl", exported(PORT_TINY))]
    pairs += [(d, p.read_bytes()) for d, p in IPC]
    return [(d, d.read_bytes(), p) for d, p in pairs]


# ---- mutations ---------------------------------------------------------------------------
# Each takes the text and the generator and returns new bytes. Families (the dict keys below)
# are what the suite marks and the campaign counts.

EDGE_NUMBERS = ["0", "-1", "-0", "1e309", "-1e309", ".nan", ".inf", "-.inf", "nan", "inf",
                "99999999999999999999", "4294967297", "1.5", "0x10", "1_000", "²", "١", "",
                "true", "null", "~", "[]", "{}", "'3'"]
JUNK = ["(", ")", "((", "))", ":", "- ", "?", ";", "#", "\t", "\x00", "\x07", "\x1b", "\ufeff",
        "\u00e9", "\u00b2", "\u202e", "'", '"', "|", ">", "&a", "*a", "!!python/object:os.system",
        "{", "}", "[", "]", ",", "\r", "\r\n", "\\", "%", "@", "---", "...", "=", "*"]


def _span(rng: random.Random, n: int) -> tuple[int, int]:
    a = rng.randrange(n + 1)
    return a, min(n, a + rng.choice([1, 2, 5, 20, 100]))


def m_bytes(text: bytes, rng: random.Random) -> bytes:
    """Random byte edits: flip, delete, duplicate or insert junk, a few times."""
    b = bytearray(text)
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(4)
        a, z = _span(rng, len(b))
        if op == 0 and b:
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
        elif op == 1:
            del b[a:z]
        elif op == 2:
            b[a:a] = b[a:z]
        else:
            b[a:a] = rng.choice(JUNK).encode()
    return bytes(b)


def m_lines(text: bytes, rng: random.Random) -> bytes:
    """Line edits: delete, duplicate, swap or truncate."""
    lines = text.split(b"\n")
    op = rng.randrange(4)
    i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
    if op == 0:
        del lines[i]
    elif op == 1:
        lines.insert(j, lines[i])
    elif op == 2:
        lines[i], lines[j] = lines[j], lines[i]
    else:
        return text[: rng.randrange(len(text) + 1)]
    return b"\n".join(lines)


_NUMBER = re.compile(rb"(?<![A-Za-z_-])-?\d+(\.\d+)?")


def m_numbers(text: bytes, rng: random.Random) -> bytes:
    """A number replaced by an edge value: NaN, infinities, huge, negative, Unicode digits."""
    found = list(_NUMBER.finditer(text))
    if not found:
        return text + rng.choice(EDGE_NUMBERS).encode()
    m = rng.choice(found)
    return text[: m.start()] + rng.choice(EDGE_NUMBERS).encode() + text[m.end():]


def m_nesting(text: bytes, rng: random.Random, opener: str = "(", closer: str = ")") -> bytes:
    """A token wrapped in N brackets: recursion limits."""
    depth = rng.choice([30, 200, 500, 5000])
    i = rng.randrange(len(text) + 1)
    return text[:i] + (opener * depth + closer * depth).encode() + text[i:]


def m_encoding(text: bytes, rng: random.Random) -> bytes:
    """Not UTF-8, or UTF-8 with what a reader may choke on: BOM, NUL, UTF-16, Latin-1."""
    op = rng.randrange(4)
    if op == 0:
        return b"\xef\xbb\xbf" + text
    if op == 1:
        return text.decode("utf-8", "replace").encode("utf-16")
    if op == 2:
        return text.replace(b"a", b"\xe9", 1)
    i = rng.randrange(len(text) + 1)
    return text[:i] + b"\x00" + text[i:]


def m_yaml_keys(text: bytes, rng: random.Random) -> bytes:
    """A top-level key appended again (duplicate), or a known key given another YAML type."""
    keys = re.findall(rb"^([a-z_]+):", text, re.M)
    key = rng.choice(keys) if keys else b"domain"
    value = rng.choice([b"7", b"[1, 2]", b"{a: 1}", b"null", b"|\n  x\n", b"'text'", b"-1"])
    return text.rstrip(b"\n") + b"\n" + key + b": " + value + b"\n"


def m_yaml_nesting(text: bytes, rng: random.Random) -> bytes:
    key = rng.choice(re.findall(rb"^([a-z_]+):", text, re.M) or [b"domain"])
    depth = rng.choice([30, 200, 500])
    return text + b"\n" + key + b": " + b"[" * depth + b"]" * depth + b"\n"


Mutation = Callable[[bytes, random.Random], bytes]
GENERIC: dict[str, Mutation] = {"bytes": m_bytes, "lines": m_lines, "encoding": m_encoding}
NUMBERS: dict[str, Mutation] = {"numbers": m_numbers}
YAML_EXTRA: dict[str, Mutation] = {"yaml-keys": m_yaml_keys, "yaml-nesting": m_yaml_nesting}
SEXP_EXTRA: dict[str, Mutation] = {"nesting": m_nesting}


def mutate(text: bytes, rng: random.Random, families: dict[str, Mutation]) -> tuple[str, bytes]:
    name = rng.choice(sorted(families))
    return name, families[name](text, rng)


# ---- kinds -------------------------------------------------------------------------------

def _solve(*files: str) -> list[str]:
    return ["solve", "--time-limit", str(TIME_LIMIT), *files]


def pddl_domain(rng: random.Random, families: dict[str, Mutation]) -> Case:
    _, dom, prob = rng.choice(pddl_pairs())
    name, text = mutate(dom, rng, families)
    argv = _solve("d.pddl", "p.pddl") if rng.random() < 0.7 else ["validate", "d.pddl", "p.pddl",
                                                                   "plan.txt"]
    return Case("pddl-domain", name, argv, {"d.pddl": text, "p.pddl": prob, "plan.txt": b"\n"})


def pddl_problem(rng: random.Random, families: dict[str, Mutation]) -> Case:
    _, dom, prob = rng.choice(pddl_pairs())
    name, text = mutate(prob, rng, families)
    return Case("pddl-problem", name, _solve("d.pddl", "p.pddl"), {"d.pddl": dom, "p.pddl": text})


def _scenario_argv(rng: random.Random) -> list[str]:
    return rng.choice([_solve("s.yaml"), _solve("s.yaml"), ["export-pddl", "s.yaml"],
                       ["run", "--symbolic", "--time-limit", str(TIME_LIMIT), "--db", "db.sqlite",
                        "s.yaml"]])


def yaml_mixed(rng: random.Random, families: dict[str, Mutation]) -> Case:
    name, text = mutate(rng.choice(MIXED).read_bytes(), rng, families)
    return Case("yaml-mixed", name, _scenario_argv(rng), {"s.yaml": text})


def yaml_port(rng: random.Random, families: dict[str, Mutation]) -> Case:
    name, text = mutate(rng.choice(PORT).read_bytes(), rng, families)
    return Case("yaml-port", name, _scenario_argv(rng), {"s.yaml": text})


def rules(rng: random.Random, families: dict[str, Mutation]) -> Case:
    # Each domain's rules on its smallest scenario.
    k = rng.randrange(len(RULES))
    name, text = mutate(RULES[k].read_bytes(), rng, families)
    return Case("rules", name, [*_solve(str((TINY, PORT_TINY)[k])), "--rules", "r.rules"],
                {"r.rules": text})


def caserta(rng: random.Random, families: dict[str, Mutation]) -> Case:
    name, text = mutate(rng.choice(CASERTA).read_bytes(), rng, families)
    argv = ["import-brp", "f.dat"]
    if rng.random() < 0.3:
        argv += ["--max-height", rng.choice(["1", "3", "0", "-2", "x", "99"])]
    return Case("caserta", name, argv, {"f.dat": text})


def plan_file(rng: random.Random, families: dict[str, Mutation]) -> Case:
    name, text = mutate(plan_of(TINY), rng, families)
    return Case("plan", name, ["validate", str(ROOT / "domains/mixed_pieces.pddl"), "p.pddl",
                               "plan.txt"], {"p.pddl": exported(TINY), "plan.txt": text})


# Where each command reads a file, and a valid value for it (relative: written by the case).
FILE_ARGS: dict[str, tuple[list[str], int, dict[str, bytes]]] = {
    "solve-scenario": (_solve("X"), -1, {}),
    "solve-domain": (_solve("X", "p.pddl"), -2, {"p.pddl": b""}),
    "solve-problem": (_solve(str(ROOT / "domains/mixed_pieces.pddl"), "X"), -1, {}),
    "solve-rules": ([*_solve(str(TINY)), "--rules", "X"], -1, {}),
    "validate-plan": (["validate", str(ROOT / "domains/mixed_pieces.pddl"), "p.pddl", "X"], -1, {}),
    "export-scenario": (["export-pddl", "X"], -1, {}),
    "import-brp": (["import-brp", "X"], -1, {}),
    "stats-db": (["stats", "--db", "X"], -1, {}),
}
SPECIALS: dict[str, bytes | str | None] = {
    "fifo": FIFO, "directory": DIRECTORY, "empty": b"", "huge": HUGE, "dev-zero": None,
    "missing": b"", "binary": bytes(range(256)) * 16,
}


def special(rng: random.Random, which: str | None = None, where: str | None = None) -> Case:
    which = which or rng.choice(sorted(SPECIALS))
    where = where or rng.choice(sorted(FILE_ARGS))
    argv, index, files = FILE_ARGS[where]
    argv, files = list(argv), dict(files)
    if "p.pddl" in files:
        files["p.pddl"] = exported(TINY)
    content = SPECIALS[which]
    if which == "dev-zero":
        argv[index] = "/dev/zero"
    elif which == "missing":
        argv[index] = "no-such-file"
    else:
        argv[index] = "x.in"
        assert content is not None
        files["x.in"] = content
    return Case("special", f"{which}@{where}", argv, files)


def _subcommands() -> dict[str, list[tuple[list[str], int | None, list[str] | None]]]:
    """Every subcommand's options: (option strings, nargs 0 or not, choices)."""
    import argparse

    from vgp.cli.main import build_parser

    found: dict[str, list[tuple[list[str], int | None, list[str] | None]]] = {}

    def walk(p: argparse.ArgumentParser, prefix: list[str]) -> None:
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for name, sub in a.choices.items():
                    walk(sub, [*prefix, name])
        if prefix and not any(isinstance(a, argparse._SubParsersAction) for a in p._actions):
            found[" ".join(prefix)] = [
                (list(a.option_strings), a.nargs if a.nargs == 0 else None,
                 [str(c) for c in a.choices] if a.choices else None)
                for a in p._actions if a.option_strings and "-h" not in a.option_strings
            ]

    walk(build_parser(), [])
    return found


# Positional arguments that make each subcommand run (on the smallest inputs).
POSITIONALS = {
    "solve": [str(TINY)], "validate": [str(ROOT / "domains/mixed_pieces.pddl"), "p.pddl",
                                       "plan.txt"],
    "export-pddl": [str(TINY)], "import-brp": [str(CASERTA[0])], "execute": [str(TINY)],
    "observe": [str(TINY)], "run": [str(TINY)],
}
OPTION_VALUES = ["0", "1", "2", "-1", "0.5", "1e-9", "nan", "inf", "-inf", "1e309", "x", "",
                 "999999999", "3", "10", "out.txt", "/dev/null", "a,b", "replan,learned", "4x4",
                 "move=0.5", "knock=2", "=", "--json"]
# Commands that run long whatever their options (simulation, training): only options that
# must be refused before any work are drawn for them, so a case stays within its time.
HEAVY = {"execute", "observe", "run", "experiment", "vision train"}
HEAVY_BAD_VALUES = ["-1", "nan", "inf", "x", "", "1e309", "-inf"]


def cli_options(rng: random.Random, families: dict[str, Mutation] | None = None) -> Case:
    subs = _subcommands()
    command = rng.choice(sorted(subs))
    argv = command.split()
    options = subs[command]
    heavy = command in HEAVY
    picked = rng.sample(options, k=min(len(options), rng.randint(1, 4)))
    for flags, nargs, choices in picked:
        flag = rng.choice(flags)
        if nargs == 0:
            argv.append(flag)
            continue
        if heavy:
            value = rng.choice(HEAVY_BAD_VALUES)
        elif choices and rng.random() < 0.7:
            value = rng.choice(choices)
        else:
            value = rng.choice(OPTION_VALUES)
        argv += [flag, value] if rng.random() < 0.8 else [f"{flag}={value}"]
    timed = any("--time-limit" in f for f, _, _ in options)
    if heavy and timed:
        # keep a heavy command from starting its work: argparse still converts every drawn
        # value first (a string option such as --db takes "inf", so drawn values alone don't)
        argv += ["--time-limit", "nan"]
    elif timed and not _within_limit(argv):
        argv += ["--time-limit", str(TIME_LIMIT)]  # the default (60 s) is not a hang
    if command == "stats" and "--db" not in argv:
        argv += ["--db", "db.sqlite"]  # never the user's plan base
    if command in ("run", "experiment") and "--db" not in argv:
        argv += ["--db", "db.sqlite"]
    if command == "vision train" and "-o" not in argv and "--out" not in argv:
        argv += ["-o", "model.npz"]  # never the shipped model
    if command == "vision train":  # it has no time limit and trains for minutes by design:
        argv += ["--per-class", "x"]  # its options are fuzzed up to their parsing only
    argv += POSITIONALS.get(argv[0], [])
    if rng.random() < 0.1:
        argv.insert(rng.randrange(1, len(argv) + 1), rng.choice(["--bogus", "-", "--", "-x"]))
    files = {"p.pddl": exported(TINY), "plan.txt": plan_of(TINY)} if argv[0] == "validate" else {}
    return Case("cli", "options", argv, files)


def _within_limit(argv: list[str]) -> bool:
    """Whether the ``--time-limit`` argparse would take from ``argv`` (the last one) is not a
    number above :data:`TIME_LIMIT` (a bad value is refused before any work)."""
    values = []
    for i, a in enumerate(argv):
        if a == "--time-limit" and i + 1 < len(argv):
            values.append(argv[i + 1])
        elif a.startswith("--time-limit="):
            values.append(a.split("=", 1)[1])
    if not values:
        return False
    try:
        return not float(values[-1]) > TIME_LIMIT
    except ValueError:
        return True


KINDS: dict[str, Callable[[random.Random, dict[str, Mutation]], Case]] = {
    "pddl-domain": pddl_domain, "pddl-problem": pddl_problem, "yaml-mixed": yaml_mixed,
    "yaml-port": yaml_port, "rules": rules, "caserta": caserta, "plan": plan_file,
}
# The mutation families each kind draws from (a campaign and the suite's default).
FAMILIES: dict[str, dict[str, Mutation]] = {
    "pddl-domain": {**GENERIC, **NUMBERS, **SEXP_EXTRA},
    "pddl-problem": {**GENERIC, **NUMBERS, **SEXP_EXTRA},
    "yaml-mixed": {**GENERIC, **NUMBERS, **YAML_EXTRA},
    "yaml-port": {**GENERIC, **NUMBERS, **YAML_EXTRA},
    "rules": {**GENERIC, **NUMBERS, **SEXP_EXTRA},
    "caserta": {**GENERIC, **NUMBERS},
    "plan": {**GENERIC, **NUMBERS, **SEXP_EXTRA},
}
ALL_KINDS = [*KINDS, "special", "cli"]


def make(kind: str, seed: int, families: dict[str, Mutation] | None = None) -> Case:
    """The case of ``kind`` drawn from ``seed``: the same seed, the same case."""
    rng = random.Random(f"{kind}:{seed}")
    if kind == "special":
        return special(rng)
    if kind == "cli":
        return cli_options(rng)
    return KINDS[kind](rng, FAMILIES[kind] if families is None else families)


def timeout(case: Case) -> float:
    """The wall time after which a case counts as a hang: its time limit plus start-up slack
    (loading, validation) on a loaded machine."""
    return case.time_limit + case.slack


def execute(case: Case, base: Path | None = None) -> runner.Outcome:
    """Run the case in a fresh directory (under ``base``) in a forked child."""
    import tempfile

    with tempfile.TemporaryDirectory(dir=base) as tmp:
        materialize(case, Path(tmp))
        fifo = FIFO in case.files.values()
        return runner.run(case.argv, 4 * timeout(case), cwd=tmp, cpu=timeout(case),
                          watch_fifo=fifo)
