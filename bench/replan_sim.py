"""Full simulated episodes of the monitoring loop: MuJoCo, the top camera, the letter network.

Each episode is ``vgp run`` without the command line: a random scenario (mixed pieces:
``generate(rows, cols, blocks, labels, seed)``; port: ``generate_port(seed)`` on the default
2 bays x 4 columns x 3 tiers), random disturbances before every step with probability
``--events`` (:class:`vgp.replan.disturb.Schedule`, seeded per episode), the learned policy
with one learner and one plan base (a temporary SQLite file) across the episodes, and
:class:`vgp.replan.sim_world.SimWorld` as the world. An episode succeeds when the loop reaches
the goal as vision sees it *and* the goal holds in the simulator (``truth``); every
observation is also compared with the simulator's ground truth (``vision errors``: steps at
which what vision returned was not the true state).

Per episode: steps, disturbances, replans per alternative, vision errors, unread cells (see
the SimWorld docstring), wall time; then the success ratio, wall time per episode and the mean
per-step wall time of simulation (the step's IK and physics), rendering and vision, with the
load average (the machine is shared).

    .venv/bin/python bench/replan_sim.py [--episodes 20] [--domain mixed|port|both]
        [--events 0.15] [--seed 0] [--rows 4 --cols 4 --blocks 6 --labels 4]
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import statistics
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vgp.model.mixed_pieces import generate
from vgp.model.plan import Action
from vgp.model.port import generate_port
from vgp.replan.disturb import Schedule
from vgp.replan.domain import adapter_for
from vgp.replan.learning import Learner
from vgp.replan.loop import run_episode
from vgp.replan.planbase import PlanBase
from vgp.replan.replanner import Replanner
from vgp.replan.sim_world import SimWorld
from vgp.replan.world import State, StepReport


@dataclass
class Checked:
    """Passes calls to the simulated world; counts observations that are not the truth."""

    world: SimWorld
    events: int = 0
    wrong: list[int] = field(default_factory=list)
    n: int = 0

    def disturb(self, index: int, action: Action) -> list[str]:
        notes = self.world.disturb(index, action)
        self.events += sum("skipped" not in n for n in notes)
        return notes

    def execute(self, index: int, action: Action) -> StepReport:
        return self.world.execute(index, action)

    def observe(self) -> State:
        obs = self.world.observe()
        if obs != self.world.truth():
            self.wrong.append(self.n)
        self.n += 1
        return obs

    def close(self) -> None:
        self.world.close()


def _load() -> str:
    return "load {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def _scenario(domain: str, seed: int, args: argparse.Namespace) -> Any:
    if domain == "port":
        return generate_port(seed)
    return generate(args.rows, args.cols, args.blocks, args.labels, seed)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--episodes", type=int, default=20, help="per domain")
    ap.add_argument("--domain", choices=("mixed", "port", "both"), default="mixed")
    ap.add_argument("--events", type=float, default=0.15, help="disturbance probability/step")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rows", type=int, default=4)
    ap.add_argument("--cols", type=int, default=4)
    ap.add_argument("--blocks", type=int, default=6)
    ap.add_argument("--labels", type=int, default=4)
    ap.add_argument("--time-limit", type=float, default=10.0, help="per planner call [s]")
    args = ap.parse_args()
    domains = ["mixed_pieces", "port"] if args.domain == "both" else (
        ["port"] if args.domain == "port" else ["mixed_pieces"])
    print(f"start: {_load()}, {os.cpu_count()} cpus; events {args.events}/step, seed {args.seed}")
    with tempfile.TemporaryDirectory() as tmp:
        base = PlanBase(Path(tmp) / "plans.sqlite")
        for domain in domains:
            learner = Learner.fresh(domain, args.seed)
            ok = truth_ok = 0
            walls: list[float] = []
            sim_ms: list[float] = []
            render_ms: list[float] = []
            vision_ms: list[float] = []
            print(f"\n{domain}:")
            print(f"{'ep':>3} {'seed':>5} {'ok':>3} {'truth':>5} {'steps':>5} {'events':>6} "
                  f"{'repair':>6} {'replan':>6} {'pbase':>5} {'vis.err':>7} {'unread':>6} "
                  f"{'wall s':>7}")
            for k in range(args.episodes):
                seed = args.seed + k
                sc = _scenario(domain, seed, args)
                adapter = adapter_for(sc)
                schedule = Schedule(adapter.domain, (), args.events, seed)
                t0 = time.perf_counter()
                world = Checked(SimWorld(sc, (), seed, args.events, None, schedule=schedule))
                replanner = Replanner(adapter, "learned", base, learner,
                                      time_limit=args.time_limit, episode=k)
                try:
                    rep = run_episode(adapter, world, replanner)
                    truth = world.world.goal_reached()
                finally:
                    world.close()
                learner.end_episode()
                wall = time.perf_counter() - t0
                walls.append(wall)
                timings = world.world.timings
                steps = [t for t in timings if t.index >= 0]
                sim_ms += [1000 * t.sim_s for t in steps]
                render_ms += [1000 * t.render_s for t in timings]
                vision_ms += [1000 * t.vision_s for t in timings]
                unread = sum(len(t.guessed) for t in timings)
                ok += rep.success and truth
                truth_ok += truth
                r = rep.replans
                print(f"{k:>3} {seed:>5} {'yes' if rep.success else 'NO':>3} "
                      f"{'yes' if truth else 'NO':>5} {rep.steps:>5} {world.events:>6} "
                      f"{r.get('repair', 0):>6} {r.get('replan', 0):>6} "
                      f"{r.get('planbase', 0):>5} {len(world.wrong):>7} {unread:>6} "
                      f"{wall:>7.1f}" + ("" if rep.success else f"  {rep.reason}"))
            n = args.episodes
            print(f"{domain}: success {ok}/{n} = {ok / n:.0%} (goal true in the simulator "
                  f"{truth_ok}/{n}); wall per episode mean {statistics.mean(walls):.1f} s, "
                  f"max {max(walls):.1f} s; per step sim {statistics.mean(sim_ms):.1f} ms, "
                  f"render {statistics.mean(render_ms):.1f} ms, vision "
                  f"{statistics.mean(vision_ms):.1f} ms; thr {learner.thr:.2f}; {_load()}")
        base.close()


if __name__ == "__main__":
    main()
