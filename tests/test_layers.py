"""The import arrows of vgp's layers, read from the source (every import, lazy or for typing):

    model <- gps (the engine) <- rules <- planning <- {replan, cli, up_engine}
    model <- world (geometry) <- {exec, vision} <- replan <- cli

exec and vision never import each other; nothing but the command line parses arguments."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

VGP = Path(__file__).resolve().parents[1] / "vgp"

BASE = {"vgp.errors", "vgp.files", "vgp.model", "vgp.pddl"}
ENGINE = BASE | {"vgp.gps"}
RULES = ENGINE | {"vgp.rules"}
PLANNING = RULES | {"vgp.planning"}
WORLD = BASE | {"vgp.world"}
# What each part may import of vgp (a part imports itself freely).
ALLOWED: dict[str, set[str]] = {
    "vgp.errors": set(),
    "vgp.files": {"vgp.errors"},
    "vgp.up_registration": set(),
    "vgp": {"vgp.errors", "vgp.up_registration"},
    "vgp.model": {"vgp.errors", "vgp.files", "vgp.model"},
    "vgp.pddl": {"vgp.errors", "vgp.files"},
    "vgp.gps": ENGINE,
    "vgp.rules": RULES,
    "vgp.planning": PLANNING,
    "vgp.world": WORLD,
    "vgp.exec": WORLD | {"vgp.exec"},
    "vgp.vision": WORLD | {"vgp.vision"},
    "vgp.replan": PLANNING | WORLD | {"vgp.exec", "vgp.vision", "vgp.replan"},
    "vgp.up_engine": PLANNING | {"vgp.up_engine"},
    "vgp.cli": {"*"},
}


def _part(module: str) -> str:
    """The layer a module belongs to: ``vgp.gps.search`` -> ``vgp.gps``."""
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 else "vgp"


def _module_of(path: Path) -> str:
    rel = path.relative_to(VGP.parent).with_suffix("")
    names = list(rel.parts)
    if names[-1] == "__init__":
        names.pop()
    return ".".join(names)


def _imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    found: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.lineno, node.module))
            if node.module == "vgp":  # from vgp import cli: the names are modules
                found += [(node.lineno, f"vgp.{a.name}") for a in node.names]
    return found


SOURCES = sorted(VGP.rglob("*.py"))


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(VGP.parent)))
def test_imports_follow_the_layers(path: Path) -> None:
    module = _module_of(path)
    part = _part(module)
    allowed = ALLOWED[part]
    wrong = [f"{path.relative_to(VGP.parent)}:{line}: {part} imports {name}"
             for line, name in _imports(path)
             if name.startswith("vgp") and "*" not in allowed
             and _part(name) != part and _part(name) not in allowed
             and not (name == "vgp" and "vgp" in allowed)]
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(VGP.parent)))
def test_only_the_command_line_parses_arguments(path: Path) -> None:
    if _part(_module_of(path)) == "vgp.cli":
        return
    assert "argparse" not in {name for _, name in _imports(path)}


def test_every_part_has_its_arrows() -> None:
    parts = {_part(_module_of(p)) for p in SOURCES}
    assert parts <= set(ALLOWED), parts - set(ALLOWED)
