"""Registering vgp's engine with unified-planning, lazily.

unified-planning has no entry points: engines are added to its factory. Importing the factory
costs about two seconds, so ``import vgp`` only installs an import hook that adds vgp to the
factory's default engines when unified-planning itself loads it.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from types import ModuleType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # importlib.abc and .util cost 30-100 ms of every vgp command's start-up
    import importlib.machinery

_ENTRY = ("vgp.up_engine", "VgpEngine")
_FACTORY = "unified_planning.engines.factory"


def _add_to(factory_module: Any) -> None:
    factory_module.DEFAULT_ENGINES.setdefault("vgp", _ENTRY)


class _RegisterWhenLoaded:
    """Adds vgp to unified-planning's default engines as its factory module is executed (a
    meta path finder by its ``find_spec``; no importlib.abc base, see above)."""

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname != _FACTORY:
            return None
        import importlib.util

        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        loader = spec.loader
        original = loader.exec_module

        def exec_module(module: ModuleType) -> None:
            original(module)
            _add_to(module)

        loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


def arrange_registration() -> None:
    """Make ``OneshotPlanner(name="vgp")`` work, without importing unified-planning now."""
    factory = sys.modules.get(_FACTORY)
    if factory is None:
        if not any(isinstance(f, _RegisterWhenLoaded) for f in sys.meta_path):
            sys.meta_path.insert(0, _RegisterWhenLoaded())
        return
    _add_to(factory)
    env = sys.modules.get("unified_planning.environment")
    if env is not None and getattr(env, "GLOBAL_ENVIRONMENT", None) is not None:
        engines = env.GLOBAL_ENVIRONMENT.factory.engines
        if "vgp" not in engines:
            env.GLOBAL_ENVIRONMENT.factory.add_engine("vgp", *_ENTRY)

