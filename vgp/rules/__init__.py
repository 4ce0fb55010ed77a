"""Search-control rules: a PDDL-style language for steering the means-ends engine.

A rule file (``domains/<domain>.rules``) holds PRODIGY-style rules that select, reject or
prefer the engine's candidates at its four choice points (goal, operator, bindings,
apply-or-subgoal), with conditions over the state, the goals, the statics and the domain's
numeric functions. ``load_rules`` reads and checks a file against its domain; ``RulePolicy``
plugs it into the engine; ``vgp.rules.testing`` tests one rule on a hand-built state. The
language and its semantics are described in ``vgp/rules/README.md``.
"""

from vgp.rules.ast import Choice, Rule, RuleSet
from vgp.rules.decide import Fired
from vgp.rules.load import (
    Signature,
    domain_signature,
    load_rules,
    load_rules_text,
    rules_for_domain,
)
from vgp.rules.policy import Decision, RulePolicy, format_trace, load_policy

__all__ = [
    "Choice", "Decision", "Fired", "Rule", "RulePolicy", "RuleSet", "Signature",
    "domain_signature", "format_trace", "load_policy", "load_rules", "load_rules_text",
    "rules_for_domain",
]
