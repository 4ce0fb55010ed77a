"""Search-control rules: a PDDL-style language for steering the means-ends engine.

A rule file (``domains/<domain>.rules``) holds PRODIGY-style rules that select, reject or
prefer the engine's candidates at its four choice points (goal, operator, bindings,
apply-or-subgoal), with conditions over the state, the goals, the statics and the domain's
numeric functions. ``load_rules`` reads and checks a file against its domain; ``RulePolicy``
plugs it into the engine; ``vgp.rules.testing`` tests one rule on a hand-built state. The
language and its semantics are described in ``vgp/rules/README.md``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from vgp.rules.ast import Choice, Rule, RuleSet
    from vgp.rules.decide import Fired
    from vgp.rules.files import rules_for_domain
    from vgp.rules.load import (
        Signature,
        domain_signature,
        load_rules,
        load_rules_text,
    )
    from vgp.rules.policy import Decision, RulePolicy, format_trace, load_policy

# name -> its module, imported when first asked for: a solve without a rule file (an IPC
# problem) loads neither the rule compiler nor the policy (start-up).
_WHERE = {"Choice": "ast", "Rule": "ast", "RuleSet": "ast", "Fired": "decide",
          "Signature": "load", "domain_signature": "load", "load_rules": "load",
          "load_rules_text": "load", "rules_for_domain": "files", "Decision": "policy",
          "RulePolicy": "policy", "format_trace": "policy", "load_policy": "policy"}


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'vgp.rules' has no attribute {name!r}")
    return getattr(importlib.import_module(f"vgp.rules.{module}"), name)


__all__ = [
    "Choice", "Decision", "Fired", "Rule", "RulePolicy", "RuleSet", "Signature",
    "domain_signature", "format_trace", "load_policy", "load_rules", "load_rules_text",
    "rules_for_domain",
]
