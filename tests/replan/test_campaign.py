"""Campaigns: replicates in sequence or as Ray tasks (vgp.replan.campaign), their merge and
their confidence intervals."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from vgp.cli import main
from vgp.replan.campaign import NO_RAY, mean_ci95, run_tasks

ROOT = Path(__file__).resolve().parents[2]
# Short symbolic episodes on both domains: the Ray run splits them into seed x domain tasks.
TINY = ["experiment", "--symbolic", "--episodes", "2", "--scenarios", "1", "--rows", "3",
        "--cols", "3", "--blocks", "3", "--labels", "2", "--policies", "replan,learned,oracle",
        "--events", "0.3", "--seed", "5", "--json", "-q"]


def _no_wall(x: Any) -> Any:
    """The JSON without its wall-time fields, the only ones allowed to differ between runs."""
    if isinstance(x, dict):
        return {k: _no_wall(v) for k, v in x.items() if "wall" not in k}
    if isinstance(x, list):
        return [_no_wall(v) for v in x]
    return x


def _experiment(capsys: pytest.CaptureFixture[str], *extra: str) -> dict[str, Any]:
    assert main([*TINY, *extra]) == 0
    out: dict[str, Any] = json.loads(capsys.readouterr().out)
    return out


def test_sequential_runner_keeps_order_and_never_imports_ray() -> None:
    code = ("import sys\n"
            "from vgp.replan.campaign import run_tasks\n"
            "seen = []\n"
            "out = run_tasks(lambda x: -x, [3, 1, 2], 1, None, lambda i, r: seen.append(i))\n"
            "assert out == [-3, -1, -2] and seen == [0, 1, 2], (out, seen)\n"
            "from vgp.cli import main\n"
            f"assert main({[*TINY, '--replicates', '2', '--domain', 'mixed']!r}) == 0\n"
            "assert 'ray' not in sys.modules\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["replan"]["replicates"]["seeds"] == [5, 6]


def test_mean_ci95_is_students_t() -> None:
    stats = pytest.importorskip("scipy.stats")
    values = [3.0, 5.0, 4.0, 8.0]
    m, lo, hi = mean_ci95(values)
    want = stats.t.interval(0.95, len(values) - 1, loc=5.0, scale=stats.sem(values))
    assert m == 5.0 and lo == pytest.approx(want[0], abs=1e-3)
    assert hi == pytest.approx(want[1], abs=1e-3)
    assert mean_ci95([2.0]) == (2.0, 2.0, 2.0)
    assert mean_ci95([0.0, 0.0, 0.0, 1.0], (0.0, 1.0))[1] == 0.0  # a ratio stays in 0..1


def test_replicates_merge_and_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    three = _experiment(capsys, "--replicates", "3", "--domain", "mixed",
                        "--report", str(tmp_path / "rep"))
    singles = [_experiment(capsys, "--domain", "mixed", "--seed", str(s)) for s in (5, 6, 7)]
    for policy, entry in three.items():
        r = entry["replicates"]
        assert r["seeds"] == [5, 6, 7]
        # Each replicate is the single run of its seed; the totals are their sums.
        assert r["cost_per_episode"] == pytest.approx(  # both rounded to 0.1
            [s[policy]["total_cost"] / 2 for s in singles], abs=0.1)
        assert entry["episodes"] == 6
        assert entry["successes"] == sum(s[policy]["successes"] for s in singles)
        lo, hi = r["cost_per_episode_ci95"]
        assert 0 <= lo <= r["cost_per_episode_mean"] <= hi  # a cost is never below 0
    page = (tmp_path / "rep" / "index.html").read_text(encoding="utf-8")
    assert "<h2>Replicates</h2>" in page and 'src="replicates.png"' in page
    assert "<h1>vgp experiment: 2 episodes, 3 replicates, seeds 5..7, " in page
    assert f"<td>{three['replan']['replicates']['cost_per_episode_mean']:.0f}</td>" in page
    assert (tmp_path / "rep" / "replicates.png").stat().st_size > 5000


def test_ray_campaign_equals_sequential(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("ray")
    seq = _experiment(capsys, "--replicates", "2")
    # 2 seeds x 2 domains = 4 tasks on a local Ray of 2 workers, merged by seed.
    par = _experiment(capsys, "--replicates", "2", "--workers", "2")
    assert _no_wall(par) == _no_wall(seq)
    assert par["learned"]["replicates"]["seeds"] == [5, 6]
    assert set(par["learned"]["by_domain"]) == {"mixed_pieces", "port"}
    assert run_tasks(abs, [-3, 1, -2], 2) == [3, 1, 2]  # in order, not by completion


def test_ray_workers_run_at_the_campaigns_priority() -> None:
    """Ray's default (nice 15) starved the tasks beside any other load: 100x slower, and a
    port's 10 s planner clock bound in a replicate that plans in 0.2 s."""
    pytest.importorskip("ray")
    import os

    # a lambda: Ray ships it by value (a test module's function cannot be imported there)
    assert run_tasks(lambda _: __import__("os").nice(0), [0, 1], 2) == [os.nice(0)] * 2


def test_without_ray_parallel_is_one_line(monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # as if not installed
    assert main([*TINY, "--workers", "2"]) == 2
    err = capsys.readouterr().err
    assert err == NO_RAY + "\n"
    assert main([*TINY, "--ray-address", "auto"]) == 2
    assert capsys.readouterr().err == NO_RAY + "\n"


def test_db_takes_one_sequential_replicate(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*TINY, "--replicates", "2", "--db", str(tmp_path / "b.sqlite")]) == 2
    assert "--db keeps one campaign's plan base" in capsys.readouterr().err


def test_replicate_report_draws_in_chromium(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    from tests.replan.test_report import _browse, _check_images

    folder = tmp_path / "campaign"
    _experiment(capsys, "--replicates", "2", "--domain", "mixed", "--report", str(folder))
    seen = _browse(folder / "index.html", tmp_path / "page.png")
    _check_images(seen, folder, 2)  # the learning plot and the replicates' error bars
    assert any(src == "replicates.png" for src, *_ in seen["images"])  # type: ignore[attr-defined]


def test_an_address_nothing_listens_on_is_one_line_not_minutes_of_retries(
        capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("ray")
    import socket

    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    assert main([*TINY, "--ray-address", f"127.0.0.1:{port}"]) == 2
    err = capsys.readouterr().err
    assert err == f"--ray-address 127.0.0.1:{port}: cannot connect to 127.0.0.1:{port} " \
        "(Connection refused)\n"
