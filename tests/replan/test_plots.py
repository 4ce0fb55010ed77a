"""``vgp experiment --plot``: matplotlib figures whose axes say what and in which unit, with
integer episode ticks, legends, titles naming the policy and domain drawn, and the path of the
written file printed."""

from __future__ import annotations

from pathlib import Path

import pytest

from vgp.cli import main
from vgp.replan.experiment import Config, Result, run_experiment
from vgp.replan.planbase import PlanBase
from vgp.replan.plots import experiment_figure, line_figure

SMALL = ["--rows", "4", "--cols", "4", "--blocks", "5", "--labels", "2"]


@pytest.fixture(scope="module")
def result(tmp_path_factory: pytest.TempPathFactory) -> Result:
    cfg = Config(episodes=3, domains=["mixed_pieces"], seed=1, events=0.3,
                 policies=["paper", "learned"], rows=4, cols=4, blocks=5, labels=2,
                 improve_s=0.0)
    with PlanBase(tmp_path_factory.mktemp("plots") / "p.sqlite") as base:
        return run_experiment(cfg, base)


def test_experiment_figure_axes_are_labelled_with_units(result: Result) -> None:
    fig = experiment_figure(result)
    axes = fig.get_axes()
    assert len(axes) == 4  # threshold and cost for paper and learned
    titles = [ax.get_title() for ax in axes]
    # Each column's titles name the curve drawn in it, in the curves' order.
    for k, key in enumerate(result.curves):
        policy = "paper" if key.startswith("paper.") else "learned"
        domain = key.removeprefix("paper.")
        column = [t for t in titles if t.startswith(f"{policy} policy, {domain}:")]
        assert len(column) == 2, (key, titles)
        thr_axes = axes[k]  # subplots are row-major: the top row holds the thresholds
        ys = list(thr_axes.get_lines()[0].get_ydata())
        assert ys == pytest.approx([p["thr"] for p in result.curves[key]])
    for ax in axes:
        assert ax.get_xlabel() == "episode"
        assert "[" in ax.get_ylabel() and "]" in ax.get_ylabel()  # a unit
        ticks = [t for t in ax.get_xticks() if 1 <= t <= 3]
        assert ticks == [1, 2, 3]  # whole episodes
        legend = ax.get_legend()
        assert legend is not None or any(t.get_text().startswith("no decision")
                                         for t in ax.texts)
    assert "3 episodes" in fig.get_suptitle() and "seed 1" in fig.get_suptitle()
    assert any("below 0" in t.get_text() for t in fig.texts)  # negative costs explained


def test_line_figure_skips_missing_points_and_labels_everything() -> None:
    fig = line_figure("dm per step", "step", "dm [discrepancy]",
                      [("dm", [1, 2, 3], [0.0, None, 2.0])], steps=True)
    (ax,) = fig.get_axes()
    assert list(ax.get_lines()[0].get_xdata()) == [1, 3]
    assert ax.get_legend() is not None and ax.get_title() == "dm per step"


def test_cli_prints_where_the_plot_went(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                        ) -> None:
    png = tmp_path / "x.png"
    argv = ["experiment", "--episodes", "1", "--symbolic", "--domain", "mixed",
            "--policies", "learned", "--improve", "0", "--plot", str(png), *SMALL]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[-1] == f"plot: {png}" and png.read_bytes()[:4] == b"\x89PNG"
    assert main([*argv, "--json"]) == 0  # stdout keeps its one JSON object
    captured = capsys.readouterr()
    assert captured.out.count("\n") == 1 and f"plot: {png}" in captured.err
    bad = tmp_path / "missing" / "x.png"
    assert main([*argv[:-len(SMALL) - 2], "--plot", str(bad), *SMALL]) == 2
    err = capsys.readouterr().err
    # refused before the first episode, in one line
    assert err.startswith(f"{bad}") and "cannot write the plot" in err and err.count("\n") == 1
    assert main([*argv[:-len(SMALL) - 2], "--plot", str(tmp_path / "x.gif"), *SMALL]) == 2
    assert "x.gif: a figure is written as .png" in capsys.readouterr().err
