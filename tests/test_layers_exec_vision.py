"""Import layers, a first part: execution and vision never import each other, and the geometry
below both (``vgp.world``) imports only the model, the errors and numpy.

Imports are read from the source with ``ast``: every import statement counts, in functions and
``TYPE_CHECKING`` blocks too, relative ones resolved.
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

VGP = Path(__file__).resolve().parents[1] / "vgp"


def imported_modules(source: str, package: str) -> set[str]:
    """Every module the source of a module in ``package`` imports; ``from a import b`` counts
    as ``a`` and ``a.b`` (``b`` may be a submodule)."""
    parts = package.split(".")
    found: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = parts[: len(parts) - node.level + 1]
                base = ".".join([*parent, base] if base else parent)
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return found


def _package(path: Path) -> str:
    """The package a module file under ``VGP`` belongs to (itself for an ``__init__.py``)."""
    return ".".join(path.parent.relative_to(VGP.parent).parts)


def _within(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def _offending(layer: str, allowed: Callable[[str], bool]) -> list[str]:
    files = sorted((VGP / layer).rglob("*.py"))
    assert files, f"no modules in vgp/{layer}"
    return [f"{p.relative_to(VGP.parent)} imports {m}" for p in files
            for m in sorted(imported_modules(p.read_text(encoding="utf-8"), _package(p)))
            if not allowed(m)]


@pytest.mark.parametrize(("layer", "other"), [("exec", "vgp.vision"), ("vision", "vgp.exec")])
def test_exec_and_vision_never_import_each_other(layer: str, other: str) -> None:
    bad = _offending(layer, lambda m: not _within(m, other))
    assert not bad, "\n".join(bad)


def test_world_imports_only_the_model_the_errors_and_numpy() -> None:
    allowed = ("vgp.world", "vgp.model", "vgp.errors", "numpy")

    def ok(m: str) -> bool:
        return m.split(".")[0] in sys.stdlib_module_names or any(_within(m, a) for a in allowed)

    bad = _offending("world", ok)
    assert not bad, "\n".join(bad)


def test_the_scan_sees_every_form_of_import() -> None:
    source = ("import vgp.exec.sim\nfrom vgp import exec\nfrom ..exec import camera\n"
              "if TYPE_CHECKING:\n    from vgp.exec.physics import ArmSimulation\n"
              "def f():\n    from . import board\n")
    found = imported_modules(source, "vgp.vision")
    assert {"vgp.exec.sim", "vgp.exec", "vgp.exec.camera", "vgp.exec.physics",
            "vgp.vision.board"} <= found
