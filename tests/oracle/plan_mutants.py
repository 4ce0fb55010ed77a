"""Plans to check validators against each other: vgp's own plan, random walks over the ground
actions (valid where they happen to reach the goal) and mutants of the plan (a step dropped,
repeated or swapped, an argument replaced by a random object, a name no operator has), every
choice drawn from a seeded ``random.Random``. Shared by tests/oracle/test_validators.py and
bench/validate_differential.py."""

from __future__ import annotations

import random
import re
from dataclasses import dataclass

from vgp.gps.ground import GroundTask, ground
from vgp.gps.replay import replay
from vgp.model.plan import Action
from vgp.planning import PlanOptions, Problem, plan
from vgp.planning.validate import to_up_plan, validate


def walk(gt: GroundTask, rng: random.Random, length: int) -> list[Action]:
    state = gt.init
    out: list[Action] = []
    for _ in range(length):
        ok = [i for i in range(len(gt.actions)) if gt.applicable(state, i)]
        if not ok:
            break
        i = rng.choice(ok)
        state = gt.apply(state, i)
        out.append(Action(gt.actions[i].name, gt.actions[i].args))
    return out


def mutate(steps: list[Action], objects: list[str], rng: random.Random) -> list[Action]:
    s = list(steps)
    if not s:
        return s
    k = rng.randrange(len(s))
    kind = rng.randrange(6)
    if kind == 0:
        del s[k]
    elif kind == 1:
        s.insert(k, s[k])
    elif kind == 2 and len(s) > 1:
        j = rng.randrange(len(s))
        s[k], s[j] = s[j], s[k]
    elif kind == 3 and s[k].args:
        args = list(s[k].args)
        args[rng.randrange(len(args))] = rng.choice(objects)
        s[k] = Action(s[k].name, tuple(args))
    elif kind == 4:
        s[k] = Action(s[k].name + "-x", s[k].args)
    else:
        s = s[: k + 1]
    return s


def plans(problem: Problem, seed: int, count: int) -> list[list[Action]]:
    """``count`` plans for ``problem``: its solution, walks and mutants of both."""
    rng = random.Random(seed)
    solution = plan(problem, PlanOptions(time_limit=60.0)).plan
    gt = ground(problem.task)
    objects = sorted(problem.task.objects)
    out = [solution]
    while len(out) < count:
        r = rng.random()
        if r < 0.3:
            out.append(walk(gt, rng, rng.randint(0, 2 * len(solution) + 2)))
        elif r < 0.45:
            out.append(list(solution))  # the solution itself, its cost counted again
        else:
            base = solution if rng.random() < 0.7 else walk(gt, rng, len(solution))
            for _ in range(rng.randint(1, 3)):
                base = mutate(base, objects, rng)
            out.append(base)
    return out


@dataclass(frozen=True)
class Comparison:
    plan: list[Action]
    ours: tuple[bool, int | None, str]
    theirs: tuple[bool, int | None, int | None]  # valid, cost, failing step

    @property
    def agree(self) -> bool:
        ok, cost, why = self.ours
        valid, their_cost, step = self.theirs
        if ok != valid:
            return False
        if ok:
            return cost == their_cost
        m = re.match(r"step (\d+):", why)
        our_step = int(m[1]) if m else None
        # unified-planning does not always say which step failed: compare where both do.
        return our_step is None or step is None or our_step == step


def compare(problem: Problem, steps: list[Action]) -> Comparison:
    """vgp's replay and unified-planning's validator (through vgp's adapter) on one plan. A
    step that names no action or object is refused by the adapter before the validator runs,
    at the first such step: there only the verdicts are compared, not the step."""
    up = problem.up_problem()
    verdict = validate(up, steps)
    step = None if to_up_plan(up, steps)[1] is not None else verdict.failing_step
    return Comparison(steps, replay(problem.task, steps), (verdict.valid, verdict.cost, step))
