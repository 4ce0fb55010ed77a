"""The lifted engine: same decisions as the ground one on small boards, plans that replay,
nearest-first search that agrees with a full scan, and the CLI's honest validation note."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from vgp.cli import main
from vgp.gps.engine import plan
from vgp.gps.ground import ground
from vgp.gps.grounding_size import ground_size, possible_operators, prefer_lifted
from vgp.gps.replay import replay
from vgp.model.mixed_pieces import CellDistances, cell_name, generate
from vgp.model.plan import Action
from vgp.planning import domain_file, load, task_from_data
from vgp.rules import RulePolicy, ast, load_rules
from vgp.rules.ast import RuleSet
from vgp.rules.lifted import LiftedPlanner, LiftedState, plan_lifted, plan_lifted_anytime
from vgp.rules.lifted.nearest import Minimiser
from vgp.rules.lifted.space import Group, Spaces

ROOT = Path(__file__).resolve().parent.parent
MIXED = ROOT / "domains/mixed_pieces.pddl"
RULES = ROOT / "domains/mixed_pieces.rules"
DEMO = str(ROOT / "problems/mixed_pieces/demo.yaml")


@pytest.fixture(scope="module")
def rules() -> RuleSet:
    return load_rules(RULES, MIXED)


def test_demo_plan_is_the_ground_engines(rules: RuleSet) -> None:
    task = load([DEMO]).task
    ground = plan(task, "dfs", None, policy=RulePolicy(rules))
    lifted = plan_lifted(task, rules)
    assert lifted.status == "solved" and lifted.valid
    assert lifted.plan == ground.plan and lifted.cost == ground.cost
    assert lifted.firings["nearest-block-first"] > 0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_8x8_plans_replay_and_cost_like_the_ground_engine(rules: RuleSet, seed: int) -> None:
    task = task_from_data(MIXED, generate(8, 8, 30, 6, seed).problem())
    ground = plan(task, "dfs", None, policy=RulePolicy(rules), improve=False)
    lifted = plan_lifted(task, rules)
    assert lifted.status == "solved" and lifted.valid
    assert replay(task, lifted.plan) == (True, lifted.cost, "")
    # Ties the rules leave are broken differently (no h_add estimate), nothing else.
    assert ground.cost is not None and lifted.cost is not None
    assert abs(lifted.cost - ground.cost) <= 0.12 * ground.cost


def test_nearest_first_agrees_with_a_full_scan(rules: RuleSet) -> None:
    task = task_from_data(MIXED, generate(12, 12, 50, 6, seed=7).problem())
    fast = LiftedPlanner(task, rules)
    slow = LiftedPlanner(task, rules)
    slow.spaces.minimiser.nearest = None  # every argmin by scanning its solutions
    a, b = fast.solve(), slow.solve()
    assert a.valid and b.valid
    assert "nearest-scans" in a.decisions and "nearest-scans" not in b.decisions
    assert a.cost == b.cost and a.plan == b.plan  # ties are broken by name either way


def test_replay_rejects_broken_plans(rules: RuleSet) -> None:
    task = load([DEMO]).task
    good = plan_lifted(task, rules).plan
    assert replay(task, good)[0]
    ok, _, why = replay(task, good[:-1])
    assert not ok and "goal" in why
    ok, _, why = replay(task, good[1:])
    assert not ok and "step 1" in why and "precondition" in why
    ok, _, why = replay(task, [Action("fly", ("c-0-0",))])
    assert not ok and "unknown action" in why


def test_state_indexes_follow_adds_and_removes() -> None:
    s = LiftedState([("on", "a", "c-0-0"), ("on", "a", "c-0-1"), ("empty", "c-0-2")])
    assert sorted(s.lookup("on", 0, "a")) == [("a", "c-0-0"), ("a", "c-0-1")]
    s.remove(("on", "a", "c-0-0"))
    s.add(("on", "x", "c-0-0"))
    assert list(s.lookup("on", 0, "a")) == [("a", "c-0-1")]
    assert list(s.lookup("on", 1, "c-0-0")) == [("x", "c-0-0")]
    assert ("on", "x", "c-0-0") in s and ("on", "a", "c-0-0") not in s
    assert list(s.by_pred["on"]) == [("a", "c-0-1"), ("x", "c-0-0")]


def test_cells_nearest_first_cover_the_board_in_distance_order() -> None:
    sc = generate(5, 7, 3, 2, seed=1)
    table = CellDistances(sc)
    origin = cell_name((1, 5))
    got = list(table.nearest("dist", origin))
    assert len(got) == 5 * 7 - 1 and origin not in {c for c, _ in got}
    values = [d for _, d in got]
    assert values == sorted(values)
    assert all(table[("dist", (origin, c))] == d for c, d in got)
    assert list(table.nearest("other", origin)) == []


def test_time_limit_stops_the_descent(rules: RuleSet) -> None:
    task = task_from_data(MIXED, generate(30, 30, 200, 12, seed=2).problem())
    res = plan_lifted(task, rules, time_limit=0.0)
    assert res.status == "timeout" and res.plan == []
    # the limit covers the planner's set-up, which a 200x200 board's 88,000 facts make long
    assert res.message == "gave up at the time limit (while setting up)"


def test_time_limit_in_the_set_up_keeps_the_anytime_incumbent(rules: RuleSet) -> None:
    task = task_from_data(MIXED, generate(8, 8, 20, 6, seed=2).problem())
    first = plan_lifted(task, rules)
    res = plan_lifted_anytime(task, rules, 0.0, incumbent=first.plan)
    assert (res.status, res.plan, res.cost, res.valid) == ("solved", first.plan, first.cost, True)
    assert plan_lifted_anytime(task, rules, 0.0).status == "timeout"


def test_objects_of_a_type_include_its_subtypes_in_declaration_order() -> None:
    from vgp.gps.task import Task

    task = Task("t", "d", (), {"a": "x", "b": "y", "c": "z", "d": None, "e": "y"},
                {"x": "object", "y": "x", "z": None}, frozenset(), ())
    assert task.objects_of("x") == ("a", "b", "e") and task.objects_of("y") == ("b", "e")
    assert task.objects_of("object") == ("a", "b", "e") and task.objects_of("z") == ("c",)
    assert task.objects_of(None) == ("a", "b", "c", "d", "e") and task.objects_of("w") == ()


def test_ground_size_picks_lifted_for_large_boards() -> None:
    small = task_from_data(MIXED, generate(8, 8, 20, 4, 1).problem())
    large = task_from_data(MIXED, generate(20, 20, 50, 4, 1).problem())
    assert ground_size(small) == 64 * 64 + 2 * 64 * 4
    assert not prefer_lifted(small) and prefer_lifted(large)
    assert math.isclose(ground_size(large), 400 * 400 + 2 * 400 * 4)
    port = load([str(ROOT / "problems/port/small.yaml")]).task
    assert not prefer_lifted(port)  # static stack geometry: grounding prunes, stays ground


def test_ground_size_counts_what_static_preconditions_fix() -> None:
    # a restricted bay of S stacks, T tiers: relocations are (container, from, to), the cell
    # over, the base and the stacks fixed by the static geometry
    from vgp.model.brp import brp_scenario

    port = domain_file("port")
    for stacks, tiers in ((3, 3), (10, 10)):
        sc = brp_scenario([list(range(k * tiers + 1, (k + 1) * tiers + 1))
                           for k in range(stacks)], "bay")
        task = task_from_data(port, sc.problem())
        n, slots = stacks * tiers, stacks * (tiers + 2)
        relocations = n * slots * slots
        assert relocations < ground_size(task) < 1.3 * relocations
        assert prefer_lifted(task) == (stacks == 10)


def test_cli_lifted_says_how_it_validated(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", DEMO, "--strategy", "lifted", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["status"] == "solved" and d["valid"] is True
    assert d["strategy"] == "lifted" and d["validated_by"] == "vgp replay"
    assert d["cost"] == 953
    assert main(["solve", DEMO, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["strategy"] == "dfs" and d["validated_by"] == "vgp replay"
    assert d["cost"] == 953
    assert main(["solve", DEMO, "--json", "--validate", "up"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["strategy"] == "dfs" and d["validated_by"] == "unified-planning"
    assert d["cost"] == 953


def test_cli_goes_lifted_on_a_large_board(capsys: pytest.CaptureFixture[str],
                                          tmp_path: Path) -> None:
    big = str(tmp_path / "big.yaml")
    assert main(["generate", "mixed-pieces", "--rows", "24", "--cols", "24", "--blocks", "60",
                 "--labels", "6", "--seed", "3", "-o", big]) == 0
    capsys.readouterr()
    assert main(["solve", big, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["strategy"] == "lifted" and d["valid"] is True and d["validated_by"] == "vgp replay"


def test_commit_mode_keeps_to_its_goal_and_replays(rules: RuleSet) -> None:
    task = task_from_data(MIXED, generate(10, 10, 40, 6, seed=4).problem())
    fresh = plan_lifted(task, rules)
    commit = plan_lifted(task, rules, commit=True)
    assert fresh.valid and commit.valid
    # Committed, the occupant of a goal cell is set down near it rather than re-planned for.
    assert commit.plan != fresh.plan
    assert commit.decisions["goal"] < fresh.decisions["goal"]


def test_the_time_limit_holds_inside_a_descent(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without rules every choice is an enumeration: on a 100x100 board the first descent
    alone runs for minutes; it stops at the limit (it used to check the clock between
    descents only)."""
    import itertools
    import types

    import vgp.rules.lifted.descent as descent
    import vgp.rules.lifted.formulas as formulas

    task = task_from_data(MIXED, generate(100, 100, 2000, 6, seed=1).problem())
    # a clock that advances one second per reading: the limit is 1000 readings on any machine
    ticks = itertools.count()
    clock = types.SimpleNamespace(monotonic=lambda: next(ticks))
    for module in (descent, formulas):  # both read the clock inside a descent
        monkeypatch.setattr(module, "time", clock)
    got = plan_lifted(task, None, time_limit=1000)
    assert got.status == "timeout" and got.steps == 0
    assert next(ticks) <= 1005  # it ended at the first reading past the limit


def test_a_bindings_select_keeps_to_its_own_operator() -> None:
    """The ground engine picks the operator, then its bindings; the lifted one decides both
    at once, so a bindings select for one operator (no retrieval out of turn) must not drop
    the other operators' instances (the relocations that free the cell)."""
    from vgp.model.port import generate_port
    from vgp.planning import domain_file

    port = domain_file("port")
    task = task_from_data(port, generate_port(2, large=2).problem())
    got = plan_lifted(task, load_rules(port.with_suffix(".rules"), port))
    assert got.status == "solved" and got.valid
    assert replay(task, got.plan) == (True, got.cost, "")


def test_state_keeps_its_off_goal_facts_and_drops_emptied_values() -> None:
    goals = frozenset({("on", "a", "c-0-0")})
    s = LiftedState([("on", "a", "c-0-0"), ("on", "b", "c-0-1")], goals)
    assert s.off_goal is not None and list(s.off_goal.by_pred["on"]) == [("b", "c-0-1")]
    s.remove(("on", "a", "c-0-0"))
    s.add(("on", "a", "c-0-2"))
    assert list(s.off_goal.by_pred["on"]) == [("b", "c-0-1"), ("a", "c-0-2")]
    assert "c-0-0" not in s.values_at("on", 1)  # its last fact went: the value goes too
    assert sorted(s.values_at("on", 1)) == ["c-0-1", "c-0-2"]


def test_a_watched_index_follows_the_facts() -> None:
    s = LiftedState([("on", "a", "c-0-0"), ("on", "b", "c-0-1"), ("on", "a", "c-1-1")])
    seen: dict[str, int] = {}

    class Multiset:
        def add(self, v: str) -> None:
            seen[v] = seen.get(v, 0) + 1

        def remove(self, v: str) -> None:
            seen[v] -= 1

    s.watch("on", 0, "a", 1, Multiset())
    assert seen == {"c-0-0": 1, "c-1-1": 1}
    s.remove(("on", "a", "c-0-0"))
    s.add(("on", "b", "c-0-0"))  # another letter: not watched
    s.add(("on", "a", "c-2-2"))
    assert {k: v for k, v in seen.items() if v} == {"c-1-1": 1, "c-2-2": 1}


def test_cell_index_yields_its_cells_outward_as_a_full_sort_would() -> None:
    import random

    sc = generate(40, 33, 3, 2, seed=1)
    table = CellDistances(sc)
    index = table.spatial_index("dist")
    assert index is not None and table.spatial_index("other") is None
    rng = random.Random(5)
    cells = [cell_name((r, c)) for r in range(40) for c in range(33)]
    held: dict[str, int] = {}
    for _ in range(600):
        c = rng.choice(cells)
        if held.get(c) and rng.random() < 0.4:
            index.remove(c)
            held[c] -= 1
        else:
            index.add(c)
            held[c] = held.get(c, 0) + 1
    live = sorted(c for c, n in held.items() if n)
    assert len(index) == len(live)
    for origin in rng.sample(cells, 25):
        got = list(index.nearest(origin))
        want = sorted((table[("dist", (origin, c))], c) for c in live if c != origin)
        assert [d for _, d in got] == [d for d, _ in want]
        assert sorted(got, key=lambda cd: (cd[1], cd[0])) == [(c, d) for d, c in want]


def test_every_nearest_search_agrees_with_brute_force(rules: RuleSet) -> None:
    """Probing outward, scanning a small pool and walking a spatial index all find what
    evaluating the formula for every object finds: the same least value, the same ties."""

    class Checked(Minimiser):
        calls = 0

        def _nearest_min(self, f, e, expr, fname, x, y, self_value, view):  # type: ignore[no-untyped-def]
            got = super()._nearest_min(f, e, expr, fname, x, y, self_value, view)
            typed = sorted(self.fs.objects(self.fs.var_types.get(y)))
            brute = self._nearest_of(e, fname, x, y, self_value,
                                     [o for o in typed if self.fs.holds(f, {**e, y: o}, view)])
            assert (got and (got[0], got[1])) == (brute and (brute[0], brute[1]))
            Checked.calls += 1
            return got

    task = task_from_data(MIXED, generate(36, 36, 330, 3, seed=3).problem())
    checked = LiftedPlanner(task, rules)
    checked.spaces.minimiser = Checked(checked.fs, task.functions)
    res = checked.solve()
    assert res.valid and Checked.calls > 500
    for path in ("nearest-probes", "nearest-scans", "nearest-indexed", "spatial-indexes"):
        assert res.decisions.get(path, 0) > 0, path
    assert res.plan == LiftedPlanner(task, rules).solve().plan


def test_lifted_plans_do_not_depend_on_string_hashing() -> None:
    """The task's facts are a frozenset, whose order changes with string hashing: neither
    the index order nor the ties may follow it (a 100x100 committed plan once did)."""
    import os
    import subprocess
    import sys

    code = ("from vgp.rules.lifted import plan_lifted\n"
            "from vgp.model.mixed_pieces import generate\n"
            "from vgp.rules import load_rules\n"
            "from vgp.planning import domain_file, task_from_data\n"
            "d = domain_file('mixed_pieces')\n"
            "t = task_from_data(d, generate(30, 30, 250, 4, 1).problem())\n"
            "r = load_rules(d.with_suffix('.rules'), d)\n"
            "print([str(a) for a in plan_lifted(t, r).plan + plan_lifted(t, r, commit=True).plan])")
    outs = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           check=True, env={**os.environ, "PYTHONHASHSEED": str(seed)}).stdout
            for seed in (1, 2)}
    assert len(outs) == 1


def test_nearest_searches_look_at_few_objects_per_step_on_a_large_board(rules: RuleSet) -> None:
    """The work of "the closest X" stays a few objects per step as the board grows: on
    100x100 (2,500 blocks) 15 per step, where outward probing alone took 35 and the far
    end of the board was scanned whole."""
    task = task_from_data(MIXED, generate(100, 100, 2500, 12, seed=1).problem())
    res = plan_lifted(task, rules)
    assert res.valid
    looked = res.decisions.get("nearest-probes", 0) + res.decisions.get("nearest-scanned", 0)
    assert looked / res.steps < 25


def _nearest_vs_brute(planner: LiftedPlanner, facts: list[tuple[str, ...]], atom: object,
                      e: dict[str, str]) -> tuple[object, object]:
    from vgp.rules.evaluate import View

    for a in facts:
        planner.state.add(a)
    f = planner.fs.conj((atom,))  # type: ignore[arg-type]
    view = View(planner.state, None, (), facts=planner.state)  # type: ignore[arg-type]
    expr = ast.Func("dist", ("?x", "?y"), frozenset({"?x", "?y"}))
    minimiser = planner.spaces.minimiser
    got = minimiser._nearest_min(f, e, expr, "dist", "c-0-0", "?y", None, view)
    typed = sorted(planner.fs.objects("cell"))
    brute = minimiser._nearest_of(e, "dist", "c-0-0", "?y", None,
                                  [o for o in typed if planner.fs.holds(f, {**e, "?y": o}, view)])
    return got, brute


def test_a_pool_narrowed_by_one_position_is_still_tested_on_the_others(rules: RuleSet) -> None:
    """A user's atom with two known positions besides y, or y twice: the pool's lookup fixes
    one position only, so its values must still be tested (they once were taken as is)."""
    task = task_from_data(MIXED, generate(8, 8, 10, 2, seed=1).problem())
    p = LiftedPlanner(task, rules)
    p.var_types["?y"] = "cell"
    tri = ast.Atom("tri", ("?k", "?t", "?y"), False, frozenset({"?k", "?t", "?y"}))
    got, brute = _nearest_vs_brute(
        p, [("tri", "a", "t1", "c-5-5"), ("tri", "a", "t2", "c-0-1"), ("tri", "b", "t1", "c-0-2")],
        tri, {"?k": "a", "?t": "t1", "?x": "c-0-0"})
    assert got == brute and brute is not None and brute[1] == [
        {"?k": "a", "?t": "t1", "?x": "c-0-0", "?y": "c-5-5"}]
    p = LiftedPlanner(task, rules)
    p.var_types["?y"] = "cell"
    pair = ast.Atom("pair", ("?y", "?y"), False, frozenset({"?y"}))
    got, brute = _nearest_vs_brute(p, [("pair", "c-0-1", "c-3-3"), ("pair", "c-4-4", "c-4-4")],
                                   pair, {"?x": "c-0-0"})
    assert got == brute and brute is not None and [t["?y"] for t in brute[1]] == ["c-4-4"]


def test_ties_over_several_origins_come_by_name(rules: RuleSet) -> None:
    from vgp.rules.evaluate import View

    task = task_from_data(MIXED, generate(8, 8, 0, 1, seed=1).problem())
    out = []
    for nearest in (True, False):
        p = LiftedPlanner(task, rules)
        if not nearest:
            p.spaces.minimiser.nearest = None  # the full scan
        p.var_types.update({"?a": "cell", "?b": "cell"})
        for a in list(p.state.by_pred.get("arm-at", {})):
            p.state.remove(("arm-at", *a))
        for a in [("arm-at", "c-5-5"), ("arm-at", "c-0-0"), ("mark", "c-5-6"),
                  ("mark", "c-0-1")]:
            p.state.add(a)
        f = p.fs.conj((ast.Atom("arm-at", ("?a",), False, frozenset({"?a"})),
                     ast.Atom("mark", ("?b",), False, frozenset({"?b"}))))
        expr = ast.Func("dist", ("?a", "?b"), frozenset({"?a", "?b"}))
        got = p.spaces.minimiser.least(f, {}, expr, View(p.state, None, (), facts=p.state))  # type: ignore[arg-type]
        assert got is not None
        out.append((got[0], [e for e, _ in got[1]]))
    assert out[0] == out[1] and out[0][1][0]["?a"] == "c-0-0"


def test_cell_index_skips_its_origin_however_spelled() -> None:
    table = CellDistances(generate(4, 4, 1, 1, seed=1))
    index = table.spatial_index("dist")
    assert index is not None
    for c in ("c-0-0", "c-0-1"):
        index.add(c)
    assert [c for c, _ in index.nearest("C-0-0")] == ["c-0-1"]


def test_static_preconditions_constrain_the_candidates_from_the_start() -> None:
    """On a block relocation bay the retrieval's rank successor is a static fact: an instance
    with a wrong one can never apply, and the descent now never proposes it (it used to
    subgoal the static fact and give up at the first retrieval)."""
    from vgp.model.brp import read_caserta
    from vgp.planning import domain_file

    port = domain_file("port")
    sc = read_caserta(ROOT / "benchmarks/caserta/3x3/data3-3-1.dat")
    task = task_from_data(port, sc.problem())
    planner = LiftedPlanner(task, load_rules(port.with_suffix(".rules"), port))
    leaf = planner._achieve((("on-ship", "c1"), True), (), set())
    assert leaf is not None
    op, binding = leaf
    statics = task.static_predicates()
    for p in op.pre:
        if p[0] in statics:
            assert tuple(binding.get(t, t) for t in p) in task.init, p


def test_a_deep_descent_is_cut_not_a_recursion_error(monkeypatch: pytest.MonkeyPatch) -> None:
    import vgp.rules.lifted.descent as lifted

    task = task_from_data(MIXED, generate(12, 12, 40, 4, seed=1).problem())
    monkeypatch.setattr(lifted, "MAX_DEPTH", 2)
    got = plan_lifted(task, None)  # no rules: goal chains go deep
    assert got.status in ("solved", "timeout", "gave-up")
    assert got.decisions.get("depth-limit", 0) > 0
    assert got.status != "gave-up" or "subgoals deep" in got.message


def test_operators_no_instance_of_can_ever_apply_are_not_counted() -> None:
    # an unrestricted port never aims at a target, so no restricted relocation applies:
    # the estimate is the grounding's size up to the instances reachability drops
    task = load([str(ROOT / "tests/data/port/ground_first_plan_is_cheaper.yaml")]).task
    names = {op.name for op in possible_operators(task)}
    assert not any(n.endswith("-restricted") or n.startswith("aim-") for n in names)
    assert {"relocate-small", "relocate-large", "retrieve-small", "insert-small"} <= names
    actual = len(ground(task).actions)
    assert actual <= ground_size(task) <= 1.25 * actual


def test_one_decisions_group_counts_are_kept_and_change_nothing(
        rules: RuleSet, monkeypatch: pytest.MonkeyPatch) -> None:
    task = task_from_data(MIXED, generate(12, 12, 50, 6, seed=3).problem())
    lp = LiftedPlanner(task, rules)
    groups, view = lp._top_groups(), lp.fs.view()
    calls: list[int] = []
    one = Spaces._count_one
    monkeypatch.setattr(Spaces, "_count_one", lambda self, g, limit, v: (
        calls.append(limit), one(self, g, limit, v))[1])
    limits = (1, 2, 3, 2, 1)
    plain = [lp.spaces.count_upto(groups, limit, view) for limit in limits]
    assert len(calls) == len(limits)
    calls.clear()
    memo: dict[int, tuple[Group, int, int]] = {}
    assert [lp.spaces.count_upto(groups, limit, view, memo) for limit in limits] == plain
    # At most counted to 1, 2 and 3: the later asks at 2 and 1 are answered by the memo.
    assert len(groups) == 1 and 1 <= len(calls) <= 3
    with_memo = plan_lifted(task, rules)
    monkeypatch.setattr(Spaces, "count_upto", lambda self, gs, limit, v, memo=None: sum(
        one(self, g, limit, v) for g in gs) if limit > 1 else int(any(
            one(self, g, 1, v) for g in gs)))
    assert plan_lifted(task, rules).plan == with_memo.plan
