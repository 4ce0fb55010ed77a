"""Which rule file goes with a domain: asked by every solve, so kept apart from the rule
compiler (a solve without a rule file does not import it)."""

from __future__ import annotations

from pathlib import Path


def rules_for_domain(domain_path: str | Path) -> Path | None:
    """The rule file that goes with a domain: ``<file stem>.rules`` beside it, else
    ``<domain name>.rules`` beside it; None when there is neither."""
    d = Path(domain_path)
    candidate = d.with_suffix(".rules")
    if candidate.is_file():
        return candidate
    from vgp.pddl import read_pddl

    named = d.parent / f"{read_pddl(d, 'domain')[1]}.rules"
    return named if named.is_file() else None
