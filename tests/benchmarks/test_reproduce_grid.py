"""``smembed reproduce``: the GridWorld experiments (figure1, figure2, beyond-grid), the harness.

Each experiment runs once, ``--quick --seeds 1``, through the command line; the test then checks
its files, their columns and what the numbers must say.
"""

import csv
import importlib
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.stats import spearmanr

from smembed.benchmarks.cli import main as cli
from smembed.benchmarks.cli.readme import update_readme
from smembed.benchmarks.common.machine import versions
from smembed.benchmarks.reproduce import ReproduceConfig, run_experiment
from smembed.benchmarks.reproduce._grid import LAYOUTS_COMPARED, carry_forward, layout_rows


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path) as f:
        return list(csv.DictReader(f))


def _columns(path: Path) -> list[str]:
    with open(path) as f:
        return next(csv.reader(f))


def _quick(name: str, tmp_path: Path) -> Path:
    argv = ["reproduce", name, "--quick", "--seeds", "1", "--output", str(tmp_path)]
    assert cli([*argv, "--no-progress"]) == 0
    out = tmp_path / name
    summary = (out / "summary.md").read_text()
    # The harness's part: claim, verdict, the exact command, seeds and versions.
    assert "*Claim (paper):*" in summary and "**Here:**" in summary
    assert f"`smembed reproduce {name} --seeds 1 --quick --output {tmp_path}`" in summary
    assert "seeds 0..0" in summary
    for package, version in versions().items():
        assert f"{package} {version}" in summary
    assert (out / "command.txt").read_text().strip().startswith(f"smembed reproduce {name}")
    return out


def _png(path: Path) -> None:
    image = cv2.imread(str(path))
    assert image is not None and image.ndim == 3 and min(image.shape[:2]) > 100


@pytest.mark.slow
def test_figure1_quick(tmp_path):
    out = _quick("figure1", tmp_path)
    _png(out / "figure1.png")
    rows = _rows(out / "figure1.csv")
    assert _columns(out / "figure1.csv") == [
        "seed", "iteration", "procrustes_error", "coverage", "error_reached", "aliased_share",
        "graded_error", "optimality", "success_rate", "mean_length", "negative_share", "measured",
    ]  # fmt: skip
    # One trajectory per start: coverage is the success rate.
    assert all(r["coverage"] == r["success_rate"] for r in _rows(out / "figure1.csv"))
    errors = [float(r["procrustes_error"]) for r in rows]
    iterations = [int(r["iteration"]) for r in rows]
    assert iterations == list(range(len(rows))) and len(rows) >= 3
    assert rows[0]["measured"] == "True"
    # The paper's claim on the default layout: the last iteration beats the first.
    assert errors[-1] < errors[0]
    assert float(rows[-1]["optimality"]) == 1.0 and float(rows[0]["optimality"]) < 1.0
    means = _rows(out / "figure1_mean.csv")
    assert [float(r["procrustes_error_mean"]) for r in means] == pytest.approx(errors)
    refs = _rows(out / "figure1_references.csv")
    assert sorted(r["method"] for r in refs) == ["embodied Isomap 2-D", "random walk"]
    summary = (out / "summary.md").read_text()
    verdict = summary.split("**Here:** ", 1)[1].split("\n", 1)[0]
    assert verdict.startswith("held: the error at the last iteration is below the first for 1/1")
    assert f"{errors[0]:.3f} -> {errors[-1]:.3f}" in verdict
    # the tie-break range is the ties experiment's (2 per seed with --quick), with its count
    assert "Against the 2 optimal policies with random tie-breaks of `smembed reproduce ties " \
        "--seeds 1` on this layout (2 per seed, seeds 0..0" in summary  # fmt: skip


@pytest.mark.slow
def test_figure2_quick(tmp_path):
    out = _quick("figure2", tmp_path)
    _png(out / "figure2.png")
    rows = _rows(out / "figure2.csv")
    assert _columns(out / "figure2.csv")[:4] == ["layout", "seed", "method", "procrustes_error"]
    methods = ("sensorimotor 2-D", "Isomap 2-D", "Isomap 3-D")
    assert [(r["layout"], r["method"]) for r in rows] == [
        (name, m) for name in LAYOUTS_COMPARED for m in methods
    ]
    assert {"barrier", "four-rooms", "u-maze"} <= {r["layout"] for r in rows}
    # The plotted points: one per start and method, 3 coordinates for the 3-D map.
    points = _rows(out / "figure2_points.csv")
    for r in rows:
        mine = [p for p in points if p["layout"] == r["layout"] and p["method"] == r["method"]]
        assert len(mine) == int(r["n_points"])
        assert all((p["aligned_2"] != "") == (r["method"] == "Isomap 3-D") for p in mine)
    # Residual variance for 1-6 dimensions, per layout, seed and method.
    rv = _rows(out / "figure2_residual_variance.csv")
    assert len(rv) == len(LAYOUTS_COMPARED) * 2 * 6
    for name in LAYOUTS_COMPARED:
        iso = [float(r["residual_variance"]) for r in rv if r["layout"] == name
               and r["method"] == "Isomap 2-D"]  # fmt: skip
        assert all(0.0 <= v <= 1.0 for v in iso) and iso[-1] < iso[0]  # 6 dims fit better
    # ARE: the first layout (quick), the open grid, unfolded nearly exactly
    (are,) = _rows(out / "figure2_are.csv")
    assert are["layout"] == "open" and float(are["procrustes_error"]) < 0.05
    summary = (out / "summary.md").read_text()
    assert "By residual variance (the Isomap paper's test)" in summary
    # The verdict names exactly the walled layouts where sensorimotor beats both Isomaps.
    error = {(r["layout"], r["method"]): float(r["procrustes_error"]) for r in rows}
    walled = [
        x for x in LAYOUTS_COMPARED if any("#" in row for row in layout_rows(LAYOUTS_COMPARED[x]))
    ]
    wins = [x for x in walled if all(error[x, methods[0]] < error[x, m] for m in methods[1:])]
    verdict = (out / "summary.md").read_text().split("**Here:** ", 1)[1].split("\n", 1)[0]
    if wins and len(wins) < len(walled):
        assert f"held on {len(wins)} of the {len(walled)} layouts with walls" in verdict
        assert f"({', '.join(wins)})" in verdict
    else:
        assert ("did not hold" if not wins else "held on all") in verdict


@pytest.mark.slow
def test_beyond_grid_quick(tmp_path):
    out = _quick("beyond-grid", tmp_path)
    _png(out / "beyond-grid.png")
    _png(out / "beyond-grid_distances.png")
    checkpoints = _rows(out / "beyond-grid_checkpoints.csv")
    assert _columns(out / "beyond-grid_checkpoints.csv") == [
        "algo", "seed", "checkpoint", "timesteps", "procrustes_error", "optimality",
        "success_rate", "mean_length",
    ]  # fmt: skip
    assert {r["algo"] for r in checkpoints} == {"dqn", "ppo"}
    spearman = _rows(out / "beyond-grid_spearman.csv")
    assert [r["algo"] for r in spearman] == ["dqn", "ppo"]
    for row in spearman:
        mine = [r for r in checkpoints if r["algo"] == row["algo"]]
        assert int(row["n_checkpoints"]) == len(mine) >= 3
        steps = [int(r["timesteps"]) for r in mine]
        assert steps == sorted(steps) and steps[0] == 0
        q = [float(r["optimality"]) for r in mine]
        e = [float(r["procrustes_error"]) for r in mine]
        if row["spearman_rho"]:
            assert float(row["spearman_rho"]) == pytest.approx(spearmanr(q, e).statistic)
        assert float(row["final_error"]) == pytest.approx(e[-1])
    distances = _rows(out / "beyond-grid_distances.csv")
    assert {r["distance"] for r in distances} == {"dtw", "dtw-remaining", "goal-aligned"}
    policies = {r["policy"] for r in distances}
    assert {"random walk", "DQN (final)", "PPO (final)", "LSPI (barrier)"} <= policies
    assert len(distances) == 3 * len(policies)
    # A deterministic optimal policy gives the same optimality whatever the distance.
    lspi = [float(r["optimality"]) for r in distances if r["policy"] == "LSPI (open)"]
    assert lspi == [1.0, 1.0, 1.0]


def test_beyond_grid_takes_its_world_from_layout(tmp_path):
    """A made-up maze: DQN, PPO, LSPI and the random walk all run on it, and only on it."""
    maze = tmp_path / "zigzag.txt"
    maze.write_text("G..#....\n##.#.##.\n...#..#.\n.####.#.\n......#.\n")
    argv = ["reproduce", "beyond-grid", "--quick", "--seeds", "1", "--layout", str(maze)]
    assert cli([*argv, "--output", str(tmp_path / "r"), "--no-progress"]) == 0
    out = tmp_path / "r" / "beyond-grid--zigzag"
    distances = _rows(out / "beyond-grid_distances.csv")
    assert {r["layout"] for r in distances} == {"zigzag"}
    assert {r["policy"] for r in distances} == {
        "LSPI (zigzag)", "DQN (final)", "PPO (final)", "random walk"
    }  # fmt: skip
    assert "(GridWorld-v0, zigzag)" in (out / "summary.md").read_text()


# -- the harness ---------------------------------------------------------------------------------
def test_unknown_name_errors(tmp_path):
    with pytest.raises(SystemExit):
        cli(["reproduce", "figure9", "--output", str(tmp_path)])
    with pytest.raises(ValueError, match=r"name must be one of \['figure1'.*got 'figure9'"):
        run_experiment("figure9", ReproduceConfig(output=tmp_path, progress=False))
    assert not (tmp_path / "figure9").exists()


def test_bad_seeds_error(tmp_path, capsys):
    with pytest.raises(ValueError, match="seeds must be an int >= 1; got 0"):
        ReproduceConfig(seeds=0)
    assert cli(["reproduce", "figure1", "--seeds", "0", "--output", str(tmp_path)]) == 2
    assert "smembed: error: seeds must be an int >= 1" in capsys.readouterr().err


def test_readme_rebuilt_between_markers(tmp_path, capsys):
    results = tmp_path / "results"
    summaries = (
        ("figure2", "### second\n\n**Here:** held twice. More.\n\nB"),
        ("figure1", "### first"),
        ("figure1--mine", "### first, on mine\n\n**Here:** not held."),
        ("table1-flower", "### table on a flower\n\n**Here:** held."),
    )
    for name, text in summaries:
        (results / name).mkdir(parents=True)
        (results / name / "summary.md").write_text(text + "\n")
    (results / "main-job.txt").write_text("checkpoint error\n0 0.5\n")
    blocks = "".join(
        f"<!-- {b}:start (generated) -->\nold {b}\n<!-- {b}:end -->\n\n"
        for b in ("main-job", "results", "leaderboard", "performance")
    )
    readme = tmp_path / "README.md"
    readme.write_text(f"# Title\n\nintro\n\n{blocks}## After\n")
    argv = ["reproduce", "readme", "--output", str(results), "--readme", str(readme)]
    assert cli(argv) == 0
    assert "rebuilt from 4 summaries" in capsys.readouterr().out
    text = readme.read_text()
    assert "old " not in text
    assert text.startswith("# Title\n\nintro\n\n") and text.endswith(
        "<!-- performance:end -->\n\n## After\n"
    )
    assert "_Not recorded: run `smembed bench scale`" in text  # no results/bench/ yet
    body = text.split("<!-- results:start (generated) -->", 1)[1].split("<!-- results:end -->", 1)[
        0
    ]
    assert body.index("**first**: no verdict") < body.index("**second**: held twice (")
    assert "[summary](results/figure2/summary.md)" in body
    # held-out worlds: one line of links after the default worlds' claims
    assert body.strip().splitlines()[-1] == (
        "- **The same on held-out worlds**: [figure1 on mine](results/figure1--mine/summary.md), "
        "[table1 on flower](results/table1-flower/summary.md)"
    )
    assert "not held" not in body
    assert "```text\ncheckpoint error\n0 0.5\n```" in text
    page = (tmp_path / "docs" / "results.md").read_text()
    assert page.index("## first") < page.index("## second") and "More." in page
    assert cli(argv) == 0 and readme.read_text() == text  # idempotent
    (results / "suite").mkdir()
    (results / "suite" / "leaderboard.md").write_text("| algo | IQM |\n|---|---|\n| ppo | 0.1 |\n")
    assert cli(argv) == 0 and "| ppo | 0.1 |" in readme.read_text()
    readme.write_text("# no markers\n")
    with pytest.raises(ValueError, match="has no main-job markers"):
        update_readme(results, readme)
    assert readme.read_text() == "# no markers\n"


def test_carry_forward_repeats_the_fixed_point():
    values, measured = carry_forward([[3.0, 2.0], [5.0, 4.0, 1.0]])
    np.testing.assert_array_equal(values, [[3.0, 2.0, 2.0], [5.0, 4.0, 1.0]])
    np.testing.assert_array_equal(measured, [[True, True, False], [True, True, True]])


def test_every_compared_layout_is_a_valid_gridworld():
    from smembed.envs import GridWorldEnv

    for name, layout in LAYOUTS_COMPARED.items():
        env = GridWorldEnv(layout=list(layout_rows(layout)))
        assert env.n_states > 50, name
    moved = importlib.import_module("smembed.benchmarks.reproduce._grid")._move_goal(
        "barrier", (9, 0)
    )
    assert moved[9][0] == "G" and "G" not in "".join(moved[:9]) and moved[4] == "########.."


def test_dimension_is_the_first_k_after_which_the_gain_is_small():
    from smembed.benchmarks.reproduce.figure2 import dimension

    assert dimension([0.5, 0.3, 0.05, 0.04, 0.04, 0.04]) == 3
    assert dimension([0.2, 0.19, 0.0, 0.0, 0.0, 0.0]) == 1  # declared rule: the first flat step
    assert dimension([0.9, 0.7, 0.5, 0.3, 0.1, 0.0]) == 6
