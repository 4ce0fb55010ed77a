"""Issue 15, classes 1-4 and 8: every reproducer of the fuzzing campaign as a test.

Bad input of any kind ends with exit 2 and one ``file:line:col: message`` line on stderr (the
line and column when the spot is known), never a traceback, never a hang, never reading past
the size cap, and the input file is left as it was."""

from __future__ import annotations

import hashlib
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT, write
from vgp.cli import main
from vgp.files import MAX_INPUT_BYTES, read_text
from vgp.model.yamlio import MAX_YAML_DEPTH
from vgp.pddl import MAX_PDDL_DEPTH
from vgp.rules.sexp import MAX_DEPTH as MAX_RULE_DEPTH

TINY = ROOT / "problems/mixed_pieces/tiny.yaml"
PORT = ROOT / "problems/port/small.yaml"
MP_DOMAIN = ROOT / "domains/mixed_pieces.pddl"
PORT_DOMAIN = ROOT / "domains/port.pddl"
GRIPPER = ROOT / "benchmarks/ipc/gripper"


def _digest(paths: list[Path]) -> dict[Path, str]:
    return {p: hashlib.sha256(p.read_bytes()).hexdigest() for p in paths if p.is_file()}


def refused(capsys: pytest.CaptureFixture[str], argv: list[str | Path],
            where: str | Path, *, located: bool = True) -> str:
    """Run ``vgp argv`` in-process; assert exit 2, one stderr line starting ``where:`` (with a
    line and column when ``located``), and no file of ``argv`` changed. Returns the message."""
    args = [str(a) for a in argv]
    files = [Path(a) for a in args if not a.startswith("-")]
    before = _digest(files)
    code = main(args)
    out, err = capsys.readouterr()
    assert code == 2, (code, out, err)
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    head = re.escape(str(where)) + (r":\d+:\d+: " if located else r": ")
    assert re.match(head, lines[0]), lines[0]
    assert _digest(files) == before
    return lines[0]


def _tiny_with(tmp_path: Path, old: str, new: str) -> Path:
    text = TINY.read_text(encoding="utf-8")
    assert old in text
    return write(tmp_path / "s.yaml", text.replace(old, new))


def _port_with(tmp_path: Path, old: str, new: str) -> Path:
    text = PORT.read_text(encoding="utf-8")
    assert old in text
    return write(tmp_path / "p.yaml", text.replace(old, new))


def _fifo(tmp_path: Path, name: str) -> Path:
    path = tmp_path / name
    os.mkfifo(path)
    return path


# ---- class 1: tracebacks -----------------------------------------------------------------


@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf", "1e999", "abc", "0", "1000"])
@pytest.mark.parametrize(("scenario", "old", "line"), [
    (TINY, "cell_size: 0.05", 2), (PORT, "cell_size: 0.1 ", 6)], ids=["mixed", "port"])
def test_cell_size_must_be_finite_and_in_range(
        capsys: pytest.CaptureFixture[str], tmp_path: Path, value: str, scenario: Path,
        old: str, line: int) -> None:
    text = scenario.read_text(encoding="utf-8")
    assert old in text
    s = write(tmp_path / "s.yaml", text.replace(old, f"cell_size: {value} "))
    msg = refused(capsys, ["export-pddl", s], s)
    assert msg.startswith(f"{s}:{line}:12: 'cell_size' must be a positive number of metres")


@pytest.mark.parametrize("where", ["depth: 2 ", "width: 4 ", "max_height: 3 "])
def test_port_inf_in_a_dimension(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                 where: str) -> None:
    s = _port_with(tmp_path, where, f"{where.split(':')[0]}: .inf ")
    assert "positive whole number, not inf" in refused(capsys, ["export-pddl", s], s)


def test_port_inf_in_a_cell(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    s = _port_with(tmp_path, "ship_at: [0, 1, 1]", "ship_at: [0, .inf, 1]")
    assert "a cell is [bay, tier, column]" in refused(capsys, ["export-pddl", s], s)


def test_port_unknown_key_in_a_nested_mapping(capsys: pytest.CaptureFixture[str],
                                              tmp_path: Path) -> None:
    s = _port_with(tmp_path, "  - M  ", "  - {container: M, retrieve: A}  ")
    msg = refused(capsys, ["export-pddl", s], s)
    assert msg == f"{s}:32:5: insert: unknown key 'retrieve' in " \
        "{container: NAME, at: [bay, tier, column]}"


def test_port_key_added_to_retrieve(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    s = _port_with(tmp_path, "retrieve: [D, A]", "retrieve: [D, {A: 1}]")
    assert "retrieve: expected a container name" in refused(capsys, ["export-pddl", s], s)


def test_caserta_accepts_ascii_digits_only(capsys: pytest.CaptureFixture[str],
                                           tmp_path: Path) -> None:
    dat = tmp_path / "x.dat"
    dat.write_text("1 2\n2 1 \u00b2\n", encoding="utf-8")
    msg = refused(capsys, ["import-brp", dat], dat)
    assert msg == f"{dat}:2:5: expected a whole number, not '\u00b2'"


@pytest.mark.parametrize("depth", [MAX_RULE_DEPTH + 1, 500])
def test_rule_file_nesting_is_bounded(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                      depth: int) -> None:
    rules = write(tmp_path / "deep.rules", "(" * depth + ")" * depth + "\n")
    msg = refused(capsys, ["solve", TINY, "--rules", rules], rules)
    assert msg == f"{rules}:1:{MAX_RULE_DEPTH + 1}: parentheses nested deeper than " \
        f"{MAX_RULE_DEPTH} levels"


def test_rule_file_nesting_within_the_limit_reaches_the_compiler(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    depth = MAX_RULE_DEPTH
    rules = write(tmp_path / "deep.rules", "(" * depth + ")" * depth + "\n")
    assert "nested deeper" not in refused(capsys, ["solve", TINY, "--rules", rules], rules)


@pytest.mark.parametrize("depth", [MAX_YAML_DEPTH + 1, 500])
def test_yaml_nesting_is_bounded(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                 depth: int) -> None:
    s = write(tmp_path / "s.yaml", "domain: " + "[" * depth + "]" * depth + "\n")
    msg = refused(capsys, ["solve", s], s)
    assert msg == f"{s}:1:{9 + MAX_YAML_DEPTH - 1}: malformed YAML: nested deeper than " \
        f"{MAX_YAML_DEPTH} levels"


def test_validate_refuses_dev_zero_as_plan(capsys: pytest.CaptureFixture[str],
                                           tmp_path: Path) -> None:
    problem = GRIPPER / "prob01.pddl"
    msg = refused(capsys, ["validate", GRIPPER / "domain.pddl", problem, "/dev/zero"],
                  "/dev/zero", located=False)
    assert msg == "/dev/zero: is a character device, not a regular file"


# ---- class 2: hangs and unbounded reads ----------------------------------------------------


def test_fifo_is_refused_without_blocking_for_every_file_argument(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """No writer ever opens these FIFOs: an open() of one would block the test forever."""
    plan = write(tmp_path / "p.plan", "(pick a c-0-0)\n")
    cases: list[tuple[list[str | Path], str]] = [
        (["solve", "SC"], "SC"),
        (["export-pddl", "SC"], "SC"),
        (["observe", "SC"], "SC"),
        (["run", "--symbolic", "SC"], "SC"),
        (["execute", "SC"], "SC"),
        (["execute", TINY, "--plan", "PLAN"], "PLAN"),
        (["import-brp", "DAT"], "DAT"),
        (["solve", TINY, "--rules", "RULES"], "RULES"),
        (["solve", "DOM", GRIPPER / "prob01.pddl"], "DOM"),
        (["solve", GRIPPER / "domain.pddl", "PROB"], "PROB"),
        (["validate", GRIPPER / "domain.pddl", GRIPPER / "prob01.pddl", "PLAN"], "PLAN"),
        (["validate", GRIPPER / "domain.pddl", "PROB", plan], "PROB"),
    ]
    for i, (argv, role) in enumerate(cases):
        fifo = _fifo(tmp_path, f"{role.lower()}{i}")
        args = [fifo if a == role else a for a in argv]
        msg = refused(capsys, args, fifo, located=False)
        assert msg == f"{fifo}: is a FIFO (named pipe), not a regular file"


@pytest.mark.parametrize("special", ["/dev/zero", "/dev/null", "/dev/urandom"])
def test_devices_are_refused(capsys: pytest.CaptureFixture[str], special: str) -> None:
    msg = refused(capsys, ["solve", special], special, located=False)
    assert msg == f"{special}: is a character device, not a regular file"


def test_directory_is_refused(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert refused(capsys, ["import-brp", tmp_path], tmp_path, located=False) \
        == f"{tmp_path}: is a directory, not a file"


def test_size_cap_names_the_size_and_the_cap(capsys: pytest.CaptureFixture[str],
                                             tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    with big.open("wb") as f:  # sparse: no disk or memory spent
        f.truncate(MAX_INPUT_BYTES + 1)
    msg = refused(capsys, ["solve", big], big, located=False)
    assert msg == f"{big}: file too large: {MAX_INPUT_BYTES + 1} bytes " \
        f"(the limit is {MAX_INPUT_BYTES} bytes)"


def test_the_cap_fits_every_shipped_input() -> None:
    shipped = [p for pattern in ("**/*.yaml", "**/*.pddl", "**/*.rules", "**/*.dat")
               for p in ROOT.glob(pattern) if ".git" not in p.parts]
    assert shipped and max(p.stat().st_size for p in shipped) * 100 < MAX_INPUT_BYTES


def test_undecodable_utf8_is_located(capsys: pytest.CaptureFixture[str],
                                     tmp_path: Path) -> None:
    s = tmp_path / "s.yaml"
    s.write_bytes(TINY.read_bytes().replace(b"arm: [0, 0]", b"arm: [0, \xe90]"))
    msg = refused(capsys, ["solve", s], s)
    assert msg.startswith(f"{s}:3:10: not valid UTF-8: byte 0xe9")


def test_read_text_reads_a_regular_file(tmp_path: Path) -> None:
    f = write(tmp_path / "a.txt", "h\u00e9llo\n")
    assert read_text(f) == "h\u00e9llo\n"


# ---- class 3: one located line -------------------------------------------------------------


def test_yaml_control_character_is_one_located_line(capsys: pytest.CaptureFixture[str],
                                                    tmp_path: Path) -> None:
    s = _tiny_with(tmp_path, "arm: [0, 0]", "arm: [0, \x010]")
    assert refused(capsys, ["solve", s], s) == \
        f"{s}:3:10: malformed YAML: character 0x0001 is not allowed"


def test_deep_pddl_is_refused_before_the_reader(capsys: pytest.CaptureFixture[str],
                                                tmp_path: Path) -> None:
    text = (GRIPPER / "prob01.pddl").read_text(encoding="utf-8")
    goal = "(and " * 60 + "(at ball1 roomb)" + ")" * 60
    prob = write(tmp_path / "p.pddl", text[: text.index("(:goal") + 6] + goal + "))\n")
    msg = refused(capsys, ["solve", GRIPPER / "domain.pddl", prob], prob)
    assert re.fullmatch(rf"{re.escape(str(prob))}:\d+:\d+: parentheses nested deeper than "
                        rf"{MAX_PDDL_DEPTH} levels", msg)


def test_undeclared_object_is_not_a_cut_message(capsys: pytest.CaptureFixture[str],
                                                tmp_path: Path) -> None:
    text = (GRIPPER / "prob01.pddl").read_text(encoding="utf-8")
    prob = write(tmp_path / "p.pddl", text.replace("ball3 ball2 ball1", "ball3 ball1"))
    msg = refused(capsys, ["solve", GRIPPER / "domain.pddl", prob], prob)
    assert msg.endswith(":8:17: undeclared object 'ball2' in the initial state")


def test_ill_typed_domain_says_so_in_our_words(capsys: pytest.CaptureFixture[str],
                                               tmp_path: Path) -> None:
    text = PORT_DOMAIN.read_text(encoding="utf-8")
    assert "    slot - cell\n" in text
    dom = write(tmp_path / "d.pddl", text.replace("    slot - cell\n", "    slot - not\n"))
    scenario_pddl = tmp_path / "p.pddl"
    assert main(["export-pddl", str(PORT), "-o", str(scenario_pddl)]) == 0
    msg = refused(capsys, ["solve", dom, scenario_pddl], dom)
    assert "an argument's type does not fit in" in msg
    assert "UPTypeError" not in msg and "not well-formed" not in msg


def test_swapped_domain_and_problem_get_a_hint(capsys: pytest.CaptureFixture[str]) -> None:
    prob = GRIPPER / "prob01.pddl"
    msg = refused(capsys, ["solve", prob, GRIPPER / "domain.pddl"], prob)
    assert msg.endswith("this is a PDDL problem, not a domain: give the domain file first, "
                        "then the problem file")


def test_problem_for_another_domain_is_refused(capsys: pytest.CaptureFixture[str],
                                               tmp_path: Path) -> None:
    text = (GRIPPER / "prob01.pddl").read_text(encoding="utf-8")
    prob = write(tmp_path / "p.pddl", text.replace("(:domain gripper-strips)", "(:domain blocks)"))
    msg = refused(capsys, ["solve", GRIPPER / "domain.pddl", prob], prob)
    assert "the problem is for domain 'blocks', but" in msg and "'gripper-strips'" in msg


def test_pddl_given_as_a_scenario_says_so(capsys: pytest.CaptureFixture[str]) -> None:
    msg = refused(capsys, ["solve", MP_DOMAIN], MP_DOMAIN)
    assert "this is a PDDL file, not a YAML scenario" in msg


# ---- class 4: silent acceptance ------------------------------------------------------------


def test_duplicate_top_level_key_names_both_lines(capsys: pytest.CaptureFixture[str],
                                                  tmp_path: Path) -> None:
    s = write(tmp_path / "s.yaml", TINY.read_text(encoding="utf-8") + "cell_size: 7\n")
    assert refused(capsys, ["solve", s], s) == \
        f"{s}:10:1: duplicate key 'cell_size' (first on line 2)"


def test_duplicate_nested_key_names_both_lines(capsys: pytest.CaptureFixture[str],
                                               tmp_path: Path) -> None:
    s = _port_with(tmp_path, "  B: small\n", "  B: small\n  A: large\n")
    assert refused(capsys, ["export-pddl", s], s) == \
        f"{s}:15:3: duplicate key 'A' (first on line 13)"


# ---- class 8: a closed stdout --------------------------------------------------------------


@pytest.mark.parametrize(("argv", "code"), [
    (["stats", "--db", "DB"], 141), (["export-pddl", str(TINY)], 141), (["--help"], 0)])
def test_closed_stdout_ends_quietly(tmp_path: Path, argv: list[str], code: int) -> None:
    from vgp.replan.planbase import PlanBase

    db = tmp_path / "base.sqlite"
    with PlanBase(db):  # an empty plan base: stats still prints its summary line
        pass
    argv = [str(db) if a == "DB" else a for a in argv]
    read_end, write_end = os.pipe()
    os.close(read_end)  # every write to the pipe fails at once: no race with a reader
    try:
        proc = subprocess.run(
            [sys.executable, "-c", "import sys; from vgp.cli import main; sys.exit(main())",
             *argv], stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=120,
            env={**os.environ, "PYTHONPATH": str(ROOT)})
    finally:
        os.close(write_end)
    assert proc.stderr == ""
    assert proc.returncode == code  # 141: what a shell reports for a tool ended by SIGPIPE


def _mixed_pair(tmp_path: Path, domain: tuple[str, str] = ("", ""),
                problem: tuple[str, str] = ("", "")) -> tuple[Path, Path]:
    """The mixed-pieces domain and tiny.yaml's problem, each with one replacement."""
    prob = tmp_path / "p.pddl"
    assert main(["export-pddl", str(TINY), "-o", str(prob)]) == 0
    texts = [MP_DOMAIN.read_text(encoding="utf-8"), prob.read_text(encoding="utf-8")]
    for i, (old, new) in enumerate((domain, problem)):
        assert old in texts[i]
        texts[i] = texts[i].replace(old, new)
    return write(tmp_path / "d.pddl", texts[0]), write(prob, texts[1])


@pytest.mark.parametrize(("domain", "problem", "blame", "says"), [
    (("", ""), ("(:metric minimize (total-cost))", "(:metric minimize total-cost)"), 1,
     "only '(:metric minimize (total-cost))' is in the PDDL subset"),
    (("(:types cell letter)", "(:types cell - letter letter - cell)"), ("", ""), 0,
     "the types form a cycle"),
    (("", ""), ("- letter", "- lettr"), 1, "undeclared type 'lettr'"),
    (("(not (= ?from ?to))", "(not (= ?from))"), ("", ""), 0,
     "wrong number of arguments: '=' takes 2, got 1"),
])
def test_reader_internals_do_not_leak(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                      domain: tuple[str, str], problem: tuple[str, str],
                                      blame: int, says: str) -> None:
    """Inputs where unified-planning's reader failed inside itself ('str' object has no
    attribute 'value', a KeyError, a RecursionError on cyclic types): vgp's reader gives a
    located line in our words naming the file."""
    pair = _mixed_pair(tmp_path, domain, problem)
    msg = refused(capsys, ["solve", *pair], pair[blame])
    assert says in msg and "object has no attribute" not in msg and "recursion" not in msg


@pytest.mark.parametrize("kind", ["mixed-pieces", "port"])
@pytest.mark.parametrize("value", ["nan", "inf", "200"])
def test_generate_writes_only_cell_sizes_its_loader_reads(
        capsys: pytest.CaptureFixture[str], kind: str, value: str) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["generate", kind, "--cell-size", value])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and len(err.splitlines()) == 1 and "--cell-size" in err


@pytest.mark.parametrize("command", [["stats"], ["run", "--symbolic", str(TINY)]])
def test_plan_base_that_is_a_fifo_is_refused_without_blocking(
        capsys: pytest.CaptureFixture[str], tmp_path: Path, command: list[str]) -> None:
    fifo = _fifo(tmp_path, "base.sqlite")
    msg = refused(capsys, [*command, "--db", fifo], f"vgp: error: {fifo}", located=False)
    assert msg.endswith("is a FIFO (named pipe), not a regular file")


def _limited_memory() -> None:
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, 3 * 2**30))


@pytest.mark.parametrize(("argv", "says"), [
    (["port", "--in-port", "999999999"], "do not fit"),
    (["port", "--width", "99999999999"], "bytes to write"),
    (["port", "--max-height", "100000000"], "bytes to write"),
    (["port", "--depth", "0"], "at least 1"),
    (["mixed-pieces", "--rows", "100000", "--cols", "100000", "--blocks", "0"], "bytes to write"),
    (["mixed-pieces", "--rows", "1", "--cols", "99999999999", "--blocks", "0"], "bytes to write"),
])
def test_generate_refuses_what_it_could_not_write_before_building_it(
        argv: list[str], says: str) -> None:
    # a child with 3 GB of address space: building first (the fuzz campaign's MemoryError)
    # would fail there instead of taking the machine's memory
    done = subprocess.run([sys.executable, "-m", "vgp.cli", "generate", *argv],
                          capture_output=True, text=True, timeout=120,
                          preexec_fn=_limited_memory)
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.splitlines()) == 1 and says in done.stderr, done.stderr
    assert done.stdout == ""


@pytest.mark.parametrize("char", ["\x0c", "\r", "\x0b", "\x1c", "\x85", "\u2028"])
def test_a_message_quoting_a_line_break_stays_one_line(
        capsys: pytest.CaptureFixture[str], tmp_path: Path, char: str) -> None:
    # the fuzz campaign's pddl-problem 3003808: a form feed inside an atom the reader quoted
    problem = (GRIPPER / "prob01.pddl").read_text(encoding="utf-8")
    bad = write(tmp_path / "bad.pddl",
                problem.replace("(:init", f"(:init (tru{char}ck x)", 1))
    message = refused(capsys, ["solve", GRIPPER / "domain.pddl", bad], bad)
    assert "'tru'" in message


@pytest.mark.parametrize("char", ["\x0c", "\r", "\n", "\x85", "\u2028", "\x00"])
def test_a_message_escapes_what_would_break_its_line(char: str) -> None:
    from vgp.errors import InputError

    line = InputError(f"bad name 'a{char}b'", "f.pddl", 3, 4).location_message()
    assert line == f"f.pddl:3:4: bad name 'a{ascii(char)[1:-1]}b'" and len(line.splitlines()) == 1


@pytest.mark.parametrize("number", ["1e309", "1" + "0" * 400, "-2e16"])
def test_a_pddl_number_too_large_is_refused_where_it_stands(
        capsys: pytest.CaptureFixture[str], tmp_path: Path, number: str) -> None:
    # the fuzz campaign's pddl-problem 4000010: 1e309 as a move cost was an OverflowError
    problem = write(tmp_path / "p.pddl", _port_problem_with_cost(number))
    message = refused(capsys, ["solve", PORT_DOMAIN, problem], problem)
    assert "is too large" in message


def _port_problem_with_cost(number: str) -> str:
    text = _exported(PORT)
    return re.sub(r"\(= \(ship-cost (\S+)\) \d+\)", rf"(= (ship-cost \1) {number})", text, count=1)


def _exported(scenario: Path) -> str:
    done = subprocess.run([sys.executable, "-m", "vgp.cli", "export-pddl", str(scenario)],
                          capture_output=True, text=True, check=True)
    return done.stdout


def test_libyaml_reads_every_shipped_scenario_as_pyyaml_does() -> None:
    """The scenario reader parses with libyaml (C; a 200x200 board 60x faster) under PyYAML's
    composer: the same data and positions as PyYAML's pure-Python loader."""
    import yaml

    from vgp.model import yamlio

    if not yaml.__with_libyaml__:
        pytest.skip("this PyYAML is built without libyaml")
    files = sorted(ROOT.glob("problems/**/*.yaml"))
    assert len(files) >= 5
    for path in files:
        doc = yamlio.load_yaml(path)
        pure = yaml.SafeLoader(path.read_text(encoding="utf-8"))
        node = pure.get_single_node()
        assert doc.data == pure.construct_document(node), path
        for key, value in node.value:
            assert doc.position(key.value) == (value.start_mark.line + 1,
                                               value.start_mark.column + 1), (path, key.value)
