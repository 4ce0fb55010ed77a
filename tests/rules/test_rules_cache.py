"""The on-disk caches of vgp.rules.cache: checked rule files keyed by content (a changed or
damaged entry is never used) and the rules' compiled join code."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import write
from vgp.rules import RuleSet, cache, load_rules

ROOT = Path(__file__).resolve().parents[2]
RULES = ROOT / "domains/mixed_pieces.rules"
DOMAIN = ROOT / "domains/mixed_pieces.pddl"


@pytest.fixture
def folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("VGP_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_a_rule_file_is_read_once_then_unpickled(folder: Path, tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    rules = write(tmp_path / "m.rules", RULES.read_text(encoding="utf-8"))
    first = load_rules(rules, DOMAIN)
    entries = sorted(folder.glob("rules-*.pickle"))
    assert len(entries) == 1
    built: list[int] = []
    real = cache.cached_rules

    def counting(parts: list[bytes], build: Callable[[], RuleSet]) -> RuleSet:
        def wrapped() -> RuleSet:
            built.append(1)
            return build()
        return real(parts, wrapped)

    monkeypatch.setattr(cache, "cached_rules", counting)
    assert load_rules(rules, DOMAIN) == first and built == []  # from the entry
    entries[0].write_bytes(b"not a pickle")
    assert load_rules(rules, DOMAIN) == first and built == [1]  # damaged: read again
    write(rules, rules.read_text(encoding="utf-8") + "\n; a comment\n")
    load_rules(rules, DOMAIN)
    assert built == [1, 1] and len(list(folder.glob("rules-*.pickle"))) == 2  # new text


def test_a_bad_rule_file_is_not_cached(folder: Path, tmp_path: Path) -> None:
    bad = write(tmp_path / "bad.rules", "(define (rules r) (:rule x :when (nope) :select "
                "goal (g)))")
    with pytest.raises(Exception, match=r"bad\.rules"):
        load_rules(bad, DOMAIN)
    assert not list(folder.glob("rules-*.pickle"))


def test_off_writes_nothing(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("VGP_CACHE_DIR", "off")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache.cache_dir() is None
    load_rules(RULES, DOMAIN)
    assert not list(tmp_path.rglob("*"))


def test_join_code_comes_back_from_the_file(folder: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cache, "_CODE", None)
    monkeypatch.setattr(cache, "_DIRTY", False)
    source = "def join(env, view):\n    return env + view\n"
    code = cache.compiled(source, "<rule t>")
    assert code == compile(source, "<rule t>", "exec")
    cache._save_code()
    monkeypatch.setattr(cache, "_CODE", None)
    again = cache.compiled(source, "<rule t>")
    assert cache._CODE is not None and again in cache._CODE.values()
    scope: dict[str, Any] = {}
    exec(again, scope)
    assert scope["join"](2, 3) == 5
    with pytest.raises(SyntaxError):
        cache.compiled("def (:", "<rule bad>")
