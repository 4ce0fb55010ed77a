"""``vgp experiment``: the same seeded disturbances under each replanning policy.

Episode ``e`` of a domain runs scenario ``e mod scenarios`` (random boards or ports from the
seed; a few scenarios recur so the plan base has something to remember) with the random
disturbances of ``--events RATE`` seeded by (seed, e), once per policy. The random draws
depend only on the seed and the step number, so every policy meets a disturbance before the
same steps (what it moves depends on the state the policy has brought about).

After its first episode on a scenario, a policy that reads the plan base improves the plan
from the scenario's start offline (anytime search with the budget standing for ``improve_s``
seconds, :func:`vgp.replan.effort.improve_budget`; untimed: what a robot does between
jobs) and files it; later episodes on that scenario start from it.

The scenario is planned once before the policies run (untimed): the planner keeps its
groundings across calls, so otherwise the first policy would pay the grounding the others
reuse. Each policy files its plan base under its own namespace, so none profits from another's
experience; only the learned policy learns (threshold and cost lines, persisted in the plan
base under ``DOMAIN.`` names). Without ``--db`` the base is a temporary file, so an
experiment starts from nothing and is reproducible: planning is charged its modelled time
(:mod:`vgp.replan.effort`), so with a seed every decision, learned value and figure is the
same on every run and machine, apart from the ``*_wall_s`` / ``*_wall_ms`` fields.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vgp.errors import InputError
from vgp.planning.budget import cut_to
from vgp.replan.disturb import Schedule
from vgp.replan.domain import Adapter, MixedAdapter, PortAdapter
from vgp.replan.learning import ALTERNATIVES, TIME_WEIGHT_MM_PER_S, Learner
from vgp.replan.loop import EpisodeReport, run_episode
from vgp.replan.replanner import DECISION_BUDGET_S, POLICIES, Replanner
from vgp.replan.symbolic import SymbolicWorld
from vgp.replan.world import World

DOMAINS = {"mixed": "mixed_pieces", "port": "port"}
LEARNING = ("paper", "learned")  # the policies with a threshold and cost lines
WorldFactory = Callable[[Adapter, Schedule, int], World]


def symbolic_world(adapter: Adapter, schedule: Schedule, episode: int) -> World:
    return SymbolicWorld(adapter, schedule)


def sim_world(adapter: Adapter, schedule: Schedule, episode: int) -> World:
    """The simulated world (MuJoCo, camera, letter network) of ``vgp.replan.sim_world``."""
    try:
        from vgp.replan.sim_world import SimWorld
    except ImportError as e:
        raise InputError(f"the simulated world is not available ({e}); use --symbolic") from None
    world: World = SimWorld(adapter.scenario, schedule=schedule)
    return world


@dataclass
class Config:
    episodes: int = 10
    domains: Sequence[str] = ("mixed_pieces", "port")
    seed: int = 0
    events: float = 0.1
    policies: Sequence[str] = POLICIES
    scenarios: int = 5  # distinct scenarios per domain, cycled over the episodes
    time_limit: float = 10.0
    time_weight: float = TIME_WEIGHT_MM_PER_S
    rows: int = 5
    cols: int = 5
    blocks: int = 8
    labels: int = 3
    port: dict[str, Any] = field(default_factory=dict)  # generate_port keywords
    improve_s: float = 1.0  # offline anytime improvement per scenario and plan-base policy
    decision_budget_s: float | None = DECISION_BUDGET_S  # the learned policy's, per decision


def scenario_for(domain: str, cfg: Config, index: int) -> Adapter:
    """The ``index``-th scenario of a domain for this experiment's seed."""
    seed = cfg.seed * 1000 + index
    if domain == "mixed_pieces":
        from vgp.model.mixed_pieces import generate

        return MixedAdapter(generate(cfg.rows, cfg.cols, cfg.blocks, cfg.labels, seed))
    from vgp.model.port import generate_port

    return PortAdapter(generate_port(seed, **cfg.port))


@dataclass
class PolicyTotals:
    """One policy's results in one domain."""

    episodes: int = 0
    successes: int = 0
    travel_mm: float = 0.0
    planning_time_s: float = 0.0
    total_cost: float = 0.0
    stability: list[float] = field(default_factory=list)
    replans: dict[str, int] = field(default_factory=lambda: dict.fromkeys(ALTERNATIVES, 0))
    decision_wall_ms: list[float] = field(default_factory=list)
    planning_wall_s: float = 0.0
    failures: list[str] = field(default_factory=list)
    costs: list[float] = field(default_factory=list)  # per episode, in episode order

    def add(self, r: EpisodeReport, weight: float, label: str) -> None:
        self.episodes += 1
        self.costs.append(r.total_cost(weight))
        self.successes += r.success
        self.travel_mm += r.travel_mm
        self.planning_time_s += r.planning_time_s
        self.total_cost += r.total_cost(weight)
        self.stability.append(r.plan_stability)
        for alt, n in r.replans.items():
            self.replans[alt] = self.replans.get(alt, 0) + n
        self.decision_wall_ms += [1000 * d.decision_wall_s for d in r.decisions]
        self.planning_wall_s += r.planning_wall_s
        if not r.success:
            self.failures.append(f"{label}: {r.reason}")

    def absorb(self, t: PolicyTotals) -> None:
        """Add ``t``'s episodes (another domain's, another replicate's) to these."""
        self.episodes += t.episodes
        self.successes += t.successes
        self.travel_mm += t.travel_mm
        self.planning_time_s += t.planning_time_s
        self.total_cost += t.total_cost
        self.stability += t.stability
        self.decision_wall_ms += t.decision_wall_ms
        self.planning_wall_s += t.planning_wall_s
        self.failures += t.failures
        self.costs += t.costs
        for alt, n in t.replans.items():
            self.replans[alt] = self.replans.get(alt, 0) + n

    def to_json(self) -> dict[str, Any]:
        n = max(self.episodes, 1)
        ms = sorted(self.decision_wall_ms)
        return {
            "episodes": self.episodes,
            "successes": self.successes,
            "success_ratio": round(self.successes / n, 4),
            "total_cost": round(self.total_cost, 1),
            "travel_mm": round(self.travel_mm, 1),
            "planning_time_s": round(self.planning_time_s, 3),
            "planning_wall_s": round(self.planning_wall_s, 3),
            "plan_stability": round(statistics.fmean(self.stability), 4)
            if self.stability else None,
            "replans": dict(self.replans),
            "decisions": len(ms),
            "decision_wall_ms_median": round(statistics.median(ms), 2) if ms else None,
            "decision_wall_ms_max": round(ms[-1], 2) if ms else None,
            "failures": self.failures[:10],
        }


@dataclass
class Result:
    config: Config
    totals: dict[str, dict[str, PolicyTotals]]  # policy -> domain -> totals
    # Per learning policy and domain ("mixed_pieces", "paper.port", ...) and episode: thr
    # after it, and per alternative the mean cost of its decisions in it (None: none taken).
    curves: dict[str, list[dict[str, float | None]]]
    stopped: str | None = None  # why the campaign ended before its last episode
    # With several replicates: each seed's own result, in seed order; the totals above are
    # their sums, the curves and thresholds the first seed's.
    replicates: list[Result] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for policy, by_domain in self.totals.items():
            merged = PolicyTotals()
            for t in by_domain.values():
                merged.absorb(t)
            entry = merged.to_json()
            entry["by_domain"] = {d: t.to_json() for d, t in by_domain.items()}
            if policy in LEARNING:
                entry["threshold"] = {
                    d: c[-1]["thr"] if c else None for d in by_domain
                    for c in [self.curves.get(f"{_prefix(policy)}{d}", [])]}
            if len(self.replicates) > 1:
                entry["replicates"] = self.replicate_stats(policy)
            out[policy] = entry
        return out

    def replicate_stats(self, policy: str) -> dict[str, Any]:
        """Per seed a policy's cost per episode and success ratio, and their means with the
        95% confidence interval over the replicates."""
        from vgp.replan.campaign import mean_ci95

        costs, ratios = [], []
        for r in self.replicates:
            t = PolicyTotals()
            for part in r.totals[policy].values():
                t.absorb(part)
            costs.append(t.total_cost / max(t.episodes, 1))
            ratios.append(t.successes / max(t.episodes, 1))
        cost, ratio = mean_ci95(costs, (0.0, math.inf)), mean_ci95(ratios, (0.0, 1.0))
        return {"seeds": [r.config.seed for r in self.replicates],
                "cost_per_episode": [round(c, 1) for c in costs],
                "cost_per_episode_mean": round(cost[0], 1),
                "cost_per_episode_ci95": [round(cost[1], 1), round(cost[2], 1)],
                "success_ratio_mean": round(ratio[0], 4),
                "success_ratio_ci95": [round(ratio[1], 4), round(ratio[2], 4)]}


def run_replicate(task: tuple[Config, bool, float | None],
                  progress: Callable[[str], None] | None = None) -> Result:
    """One campaign task: ``run_experiment`` of ``(config, symbolic, stop_at)`` on a plan base
    of its own, started empty; ``stop_at`` is a ``time.time()`` (comparable across machines,
    unlike ``time.monotonic()``). A top-level function, so that Ray can ship it."""
    cfg, symbolic, stop_at = task
    deadline = None if stop_at is None else time.monotonic() + (stop_at - time.time())
    from vgp.replan.planbase import PlanBase

    with tempfile.TemporaryDirectory(prefix="vgp-exp-") as tmp, \
            PlanBase(Path(tmp) / "plans.sqlite") as base:
        return run_experiment(cfg, base, symbolic_world if symbolic else sim_world, progress,
                              deadline)


def tasks_for(cfg: Config, replicates: int, split_domains: bool) -> list[Config]:
    """The configs of seeds ``cfg.seed .. cfg.seed + replicates - 1``, one per seed or, with
    ``split_domains``, one per seed and domain (the domains share nothing: each has its own
    learners, and plan-base entries and learned values are filed by domain)."""
    out = []
    for s in range(cfg.seed, cfg.seed + replicates):
        for domains in ([[d] for d in cfg.domains] if split_domains else [list(cfg.domains)]):
            out.append(dataclasses.replace(cfg, seed=s, domains=domains))
    return out


def merge(parts: Sequence[Result], cfg: Config) -> Result:
    """One result of the tasks' (:func:`tasks_for`, in its order): the domains of a seed
    joined, and with several seeds their sums, each seed's result kept in ``replicates``."""
    seeds: dict[int, list[Result]] = {}
    for part in parts:
        seeds.setdefault(part.config.seed, []).append(part)
    per_seed = []
    for s, rs in seeds.items():
        if len(rs) == 1:
            per_seed.append(rs[0])
            continue
        totals = {p: {d: t for r in rs for d, t in r.totals[p].items()} for p in cfg.policies}
        found = {k: v for r in rs for k, v in r.curves.items()}
        curves = {k: found[k] for k in _curve_keys(cfg) if k in found}  # run_experiment's order
        stopped = next((r.stopped for r in rs if r.stopped), None)
        per_seed.append(Result(dataclasses.replace(cfg, seed=s), totals, curves, stopped))
    if len(per_seed) == 1:
        return per_seed[0]
    totals = {p: {d: PolicyTotals() for d in cfg.domains} for p in cfg.policies}
    for r in per_seed:
        for p, by_domain in r.totals.items():
            for d, t in by_domain.items():
                totals[p][d].absorb(t)
    first = per_seed[0]
    return Result(first.config, totals, first.curves,
                  next((r.stopped for r in per_seed if r.stopped), None), per_seed)


def run_experiment(
    cfg: Config, base: Any, world_factory: WorldFactory = symbolic_world,
    progress: Callable[[str], None] | None = None, deadline: float | None = None,
) -> Result:
    """Run every policy on every episode of every domain (module doc); at ``deadline``
    (``time.monotonic()``) stop, with what finished before it (``Result.stopped`` says so)."""
    for p in cfg.policies:
        if p not in POLICIES:
            raise InputError(f"unknown policy '{p}' (known: {', '.join(POLICIES)})")
    totals = {p: {d: PolicyTotals() for d in cfg.domains} for p in cfg.policies}
    improved: set[tuple[str, str, int]] = set()  # (policy, domain, scenario) done
    learners = {(p, d): Learner.load(base, d, cfg.seed, cfg.time_weight, _prefix(p),
                                     "wins" if p == "learned" else "crossing")
                for p in cfg.policies if p in LEARNING for d in cfg.domains}
    curves: dict[str, list[dict[str, float | None]]] = {k: [] for k in _curve_keys(cfg)}
    total, done = cfg.episodes * len(cfg.domains) * len(cfg.policies), 0
    for e in range(cfg.episodes):
        for domain in cfg.domains:
            if _past(deadline):
                return Result(cfg, totals, curves, _stopped(done, total))
            # Ground the scenario once, untimed: the planner keeps groundings across calls,
            # and the first policy must not pay for what the others reuse.
            warm = scenario_for(domain, cfg, e % max(1, cfg.scenarios))
            warm.plan(warm.initial(), None, cut_to(cfg.time_limit, deadline))
            for policy in cfg.policies:
                adapter = scenario_for(domain, cfg, e % max(1, cfg.scenarios))
                schedule = Schedule(domain, (), cfg.events, cfg.seed * 100_003 + e)
                learner = learners.get((policy, domain))
                replanner = Replanner(adapter, policy, base, learner,
                                      time_limit=cfg.time_limit, time_weight=cfg.time_weight,
                                      decision_budget_s=cfg.decision_budget_s,
                                      namespace=f"{policy}/", episode=e, seed=cfg.seed)
                world = world_factory(adapter, schedule, e)
                try:
                    report = run_episode(adapter, world, replanner, deadline=deadline)
                finally:
                    world.close()
                if _past(deadline):  # an episode cut short is not a result
                    return Result(cfg, totals, curves, _stopped(done, total))
                done += 1
                totals[policy][domain].add(report, cfg.time_weight, f"{domain} episode {e}")
                which = (policy, domain, e % max(1, cfg.scenarios))
                if which not in improved and replanner.uses_planbase:
                    replanner.improve(adapter.initial(), cfg.improve_s)
                    improved.add(which)
                if learner is not None:
                    learner.end_episode()
                    learner.save(base, e, f"experiment seed {cfg.seed}")
                    curves[f"{_prefix(policy)}{domain}"].append(
                        _curve_point(learner, report, cfg.time_weight))
                if progress:
                    progress(f"episode {e + 1}/{cfg.episodes} {domain:<12s} {policy:<7s} "
                             f"{'ok  ' if report.success else 'FAIL'} "
                             f"travel {report.travel_mm:7.0f} mm  planning "
                             f"{report.planning_time_s:6.3f} s  replans "
                             + " ".join(f"{a} {n}" for a, n in report.replans.items()))
    return Result(cfg, totals, curves)


def _curve_keys(cfg: Config) -> list[str]:
    return [f"{_prefix(p)}{d}" for p in cfg.policies if p in LEARNING for d in cfg.domains]


def _past(deadline: float | None) -> bool:
    return deadline is not None and time.monotonic() >= deadline


def _stopped(done: int, total: int) -> str:
    return f"time limit reached after {done} of {total} episode runs"


def _prefix(policy: str) -> str:
    """Stored names of a learning policy's values: ``DOMAIN.`` for learned, ``paper.DOMAIN.``."""
    return "" if policy == "learned" else f"{policy}."


def _curve_point(learner: Learner, r: EpisodeReport, weight: float) -> dict[str, float | None]:
    point: dict[str, float | None] = {"thr": learner.thr}
    for alt in ALTERNATIVES:
        costs = [d.cost(weight) for d in r.decisions if d.alternative == alt]
        point[alt] = statistics.fmean(costs) if costs else None
    return point


def plot(result: Result, path: str) -> str:
    """The learned thresholds and decision costs over episodes (:mod:`vgp.replan.plots`)
    written to ``path``; returns the path."""
    from vgp.replan.plots import experiment_figure, save

    return save(experiment_figure(result), path)
