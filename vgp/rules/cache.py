"""Checked rule files and the rules' compiled join code kept on disk, keyed by content:
reading and checking ``port.rules`` takes 0.3-0.5 s, unpickling what it gave 20 ms
(``vgp solve --time-limit 1`` on a port).

The key hashes the rule file's text and path, the domain's text, and the source of the code
that reads both (a changed reader never meets an old entry). Entries live in the user's cache
directory (``$VGP_CACHE_DIR``, else ``$XDG_CACHE_HOME/vgp``, else ``~/.cache/vgp``), never
in the repository; ``VGP_CACHE_DIR=off`` turns the cache off. A missing, unreadable or stale
entry is rebuilt; a failure to write one costs only the next run's speed. Only a rule file
that read without error is stored, so every error is still reported from the file itself."""

from __future__ import annotations

import atexit
import functools
import hashlib
import marshal
import os
import pickle
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from types import CodeType

from vgp.rules.ast import RuleSet

_READERS = ("rules/ast.py", "rules/load.py", "rules/sexp.py", "rules/simplify.py",
            "rules/cache.py", "pddl/__init__.py", "pddl/reader.py", "gps/from_pddl.py",
            "gps/task.py")


def cache_dir() -> Path | None:
    """Where entries live; None when the cache is off."""
    explicit = os.environ.get("VGP_CACHE_DIR")
    if explicit is not None:
        return None if explicit.strip().lower() in ("", "off", "0", "none") else Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "vgp"


@functools.cache
def _code_hash() -> bytes:
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for rel in _READERS:
        h.update(rel.encode() + b"\0" + (root / rel).read_bytes() + b"\0")
    return h.digest()


def cached_rules(parts: list[bytes], build: Callable[[], RuleSet]) -> RuleSet:
    """``build()``'s rule set, from the cache when an entry for ``parts`` is there."""
    folder = cache_dir()
    if folder is None:
        return build()
    h = hashlib.sha256(_code_hash())
    for p in parts:
        h.update(len(p).to_bytes(8, "little") + p)
    entry = folder / f"rules-{h.hexdigest()[:32]}.pickle"
    try:
        got = pickle.loads(entry.read_bytes())
        if isinstance(got, RuleSet):
            return got
    except Exception:  # absent, unreadable or stale: read the file instead
        pass
    rules = build()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".rules-", suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            f.write(pickle.dumps(rules, protocol=pickle.HIGHEST_PROTOCOL))
        os.replace(tmp, entry)  # atomic: a concurrent reader sees all of it or nothing
    except OSError:
        pass
    return rules


# ---- the rules' generated join code ------------------------------------------------------------
# Compiling it is a tenth of a port's first plan (455 functions, 0.36 s) and of tiny.yaml's
# (0.06 s): the code objects of earlier runs are kept in one marshal file per Python version,
# read once per process and written back at exit when new ones were compiled.

_CODE: dict[str, CodeType] | None = None
_DIRTY = False  # compiled something the file does not hold: written at exit
_CODE_CAP = 50_000  # entries kept on disk: a few rule files' worth many times over


def _code_file() -> Path | None:
    folder = cache_dir()
    if folder is None:
        return None
    tag = f"{sys.implementation.cache_tag}-{_code_hash().hex()[:16]}"
    return folder / f"joins-{tag}.marshal"


def _read_code(path: Path | None) -> dict[str, CodeType]:
    if path is None:
        return {}
    try:
        got = marshal.loads(path.read_bytes())
    except Exception:  # absent, unreadable or stale: compile afresh
        return {}
    return got if isinstance(got, dict) else {}


def _save_code() -> None:
    path = _code_file()
    if path is None or _CODE is None:
        return
    merged = {**_read_code(path), **_CODE}  # what another process wrote meanwhile, kept
    if len(merged) > _CODE_CAP:
        merged = dict(list(merged.items())[-_CODE_CAP:])
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".joins-", suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            f.write(marshal.dumps(merged))
        os.replace(tmp, path)
    except OSError:
        pass


def compiled(source: str, filename: str) -> CodeType:
    """``compile(source, filename, "exec")``, from the cache when compiled before (a
    SyntaxError is raised as compile raises it, and never cached)."""
    global _CODE, _DIRTY
    if _CODE is None:
        _CODE = _read_code(_code_file())
    key = hashlib.sha256(f"{filename}\0{source}".encode()).hexdigest()[:32]
    code = _CODE.get(key)
    if code is None:
        code = compile(source, filename, "exec")
        _CODE[key] = code
        if not _DIRTY:
            _DIRTY = True
            atexit.register(_save_code)
    return code
