"""Checked rule files kept on disk, keyed by content: reading and checking ``port.rules``
takes 0.3-0.5 s, unpickling what it gave 20 ms (``vgp solve --time-limit 1`` on a port).

The key hashes the rule file's text and path, the domain's text, and the source of the code
that reads both (a changed reader never meets an old entry). Entries live in the user's cache
directory (``$VGP_CACHE_DIR``, else ``$XDG_CACHE_HOME/vgp``, else ``~/.cache/vgp``), never
in the repository; ``VGP_CACHE_DIR=off`` turns the cache off. A missing, unreadable or stale
entry is rebuilt; a failure to write one costs only the next run's speed. Only a rule file
that read without error is stored, so every error is still reported from the file itself."""

from __future__ import annotations

import functools
import hashlib
import os
import pickle
import tempfile
from collections.abc import Callable
from pathlib import Path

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
    except Exception:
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
