"""``make demo`` is reproducible: it learns in its own plan base in build/, removed before every
run, and says where its video (and report) went. The Makefile is read, not run: the recipe's
``vgp run`` line is what is checked and then replayed (symbolically: the video needs MuJoCo,
which tests/replan/test_sim_run.py films)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from vgp.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _variables(text: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for name, value in re.findall(r"^([A-Z_]+) \?= (.*)$", text, re.M):
        out[name] = _expand(value.strip(), out)
    return out


def _expand(text: str, variables: dict[str, str]) -> str:
    return re.sub(r"\$\(([A-Z_]+)\)", lambda m: variables.get(m[1], m[0]), text)


def _recipe(target: str) -> list[str]:
    text = (ROOT / "Makefile").read_text(encoding="utf-8")
    block = re.search(rf"^{target}:.*\n((?:\t.*\n)+)", text, re.M)
    assert block, f"no {target} target"
    variables = _variables(text)
    joined = block[1].replace("\\\n", " ")  # continued lines
    return [_expand(" ".join(line.split()), variables) for line in joined.splitlines()]


def test_demo_recipe_starts_its_own_base_in_build_fresh() -> None:
    lines = _recipe("demo")
    at = next(i for i, line in enumerate(lines) if " run " in line)
    run = shlex.split(lines[at])
    db = run[run.index("--db") + 1]
    assert db.startswith("build/"), db
    removed = next(i for i, line in enumerate(lines) if line.startswith("rm -f"))
    assert removed < at  # before the run, every time
    assert {db, f"{db}-wal", f"{db}-shm"} <= set(shlex.split(lines[removed])[2:])
    assert run[run.index("--video") + 1].startswith("build/")
    assert run[run.index("--report") + 1].startswith("build/")


def test_demo_twice_from_a_fresh_base_prints_the_same(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(ROOT)
    run = next(shlex.split(line) for line in _recipe("demo") if " run " in line)
    argv = run[1:]
    for option in ("--video", "--report"):  # the video needs MuJoCo; nothing into build/
        i = argv.index(option)
        del argv[i : i + 2]
    argv[argv.index("--db") + 1] = str(tmp_path / "demo-plans.sqlite")
    outputs = []
    for _ in range(2):
        for suffix in ("", "-wal", "-shm"):  # what the recipe's rm does
            Path(f"{tmp_path / 'demo-plans.sqlite'}{suffix}").unlink(missing_ok=True)
        assert main([*argv, "--symbolic"]) == 0
        outputs.append(capsys.readouterr())
    assert outputs[0] == outputs[1]
    assert "replan" in outputs[0].err and f"plan base: {tmp_path}" in outputs[0].out
    # Without the fresh start the second run learns on: it is not the same run.
    assert main([*argv, "--symbolic"]) == 0
    assert capsys.readouterr() != outputs[0]
