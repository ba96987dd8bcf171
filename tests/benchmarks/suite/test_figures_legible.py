"""Every figure of the suite's reports is readable at 100 % (issue 30, item 6).

Checked on the figure objects, drawn once with Agg at the size they are saved at:

- no text under 8 pt on a 96-dpi screen at 100 %: a text's height in pixels is its size in
  points times the figure's dpi / 72, and 8 pt at 96 dpi are 10.7 pixels;
- every panel with data has an x axis label, and a y axis label where its y ticks are numbers;
  the geometry axes name the scale (0 = random walk);
- no two tick labels of one axis overlap (no "1000012000" merged labels);
- no empty panel: a panel without data says why in a text ("not run", ...).
"""

import math

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.text import Text

from smembed.benchmarks.suite.definition import load_suite
from smembed.benchmarks.suite.leaderboard import levels_figures as lf
from smembed.benchmarks.suite.leaderboard.figures import (
    heatmap_figure,
    iqm_figure,
    profiles_figure,
    steps_figure,
)
from smembed.benchmarks.suite.leaderboard.levels import build_levels
from smembed.benchmarks.suite.leaderboard.metrics import aggregate, build
from smembed.benchmarks.suite.leaderboard.verdicts import credit_flags, judge_scopes
from smembed.benchmarks.suite.reading import level_table
from smembed.benchmarks.suite.scores import competence_table
from tests.benchmarks.suite.test_leaderboard import TINY_V1, synthetic
from tests.benchmarks.suite.test_report_levels import suite_dict, synthetic_run

#: 8 pt on a 96-dpi screen, in pixels
MIN_PIXELS = 8 * 96 / 72
#: what a panel without data may say
WHY = ("not run", "no run", "too few", "not judged", "no learner", "no ")


def _numeric(label: str) -> bool:
    text = label.replace("\u2212", "-").rstrip("k%")
    try:
        float(text)
    except ValueError:
        return False
    return True


def _overlaps(boxes) -> list[tuple[int, int]]:
    out = []
    for i, a in enumerate(boxes):
        for j in range(i + 1, len(boxes)):
            b = boxes[j]
            w = min(a.x1, b.x1) - max(a.x0, b.x0)
            h = min(a.y1, b.y1) - max(a.y0, b.y0)
            if w > 1 and h > 1:
                out.append((i, j))
    return out


def _axis_problems(ax, renderer) -> list[str]:
    out = []
    for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
        labels = [t for t in axis.get_ticklabels() if t.get_visible() and t.get_text()]
        boxes = [t.get_window_extent(renderer) for t in labels]
        for i, j in _overlaps(boxes):
            out.append(
                f"{name} tick labels {labels[i].get_text()!r} and {labels[j].get_text()!r} overlap"
            )
    has_data = bool(ax.lines or ax.collections or ax.images or ax.patches)
    title = ax.get_title() or "a panel"
    if not has_data:
        if not any(any(w in t.get_text() for w in WHY) for t in ax.texts):
            out.append(f"{title}: empty panel that does not say why")
        return out
    if ax.get_label() == "<colorbar>":
        return out
    xticks = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
    yticks = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
    if xticks and not ax.get_xlabel():
        out.append(f"{title}: no x axis label")
    if yticks and all(_numeric(t) for t in yticks) and not ax.get_ylabel():
        out.append(f"{title}: no y axis label")
    return out


def _inside(box, width, height) -> bool:
    return box.x0 >= -1 and box.y0 >= -1 and box.x1 <= width + 1 and box.y1 <= height + 1


def _layout_problems(fig, renderer) -> list[str]:
    """Titles, labels and legends cut by the figure's edge, or covering a panel or its title."""
    width, height = fig.bbox.width, fig.bbox.height
    axes = [ax for ax in fig.axes if ax.get_visible()]
    out = []
    texts = [*fig.texts, *(t for ax in axes for t in (ax.title, ax.xaxis.label, ax.yaxis.label))]
    for t in texts:
        if t.get_visible() and t.get_text().strip():
            if not _inside(t.get_window_extent(renderer), width, height):
                out.append(f"text {t.get_text()[:40]!r} is cut by the figure's edge")
    for legend in fig.legends:
        box = legend.get_window_extent(renderer)
        if not _inside(box, width, height):
            out.append("a legend is cut by the figure's edge")
        if any(_overlaps([box, ax.get_window_extent(renderer)]) for ax in axes):
            out.append("a legend covers a panel")
    for t in fig.texts:  # the suptitle
        box = t.get_window_extent(renderer)
        titles = [ax.title for ax in axes if ax.get_title()]
        if any(_overlaps([box, s.get_window_extent(renderer)]) for s in titles):
            out.append(f"the title {t.get_text()[:40]!r} covers a panel's title")
    return out


def legibility_problems(fig) -> list[str]:
    """What makes ``fig`` hard to read at 100 % (the module docstring's checks)."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    out = _layout_problems(fig, renderer)
    for t in fig.findobj(Text):
        if t.get_visible() and t.get_text().strip():
            pixels = t.get_fontsize() * fig.dpi / 72
            if pixels < MIN_PIXELS:
                out.append(f"text {t.get_text()[:40]!r}: {pixels:.1f} px < {MIN_PIXELS:.1f}")
    for ax in fig.axes:
        if ax.get_visible():
            out += _axis_problems(ax, renderer)
    return out


def _labels(fig) -> str:
    return " ".join(s for ax in fig.axes for s in (ax.get_xlabel(), ax.get_ylabel()))


@pytest.fixture(scope="module")
def levels(tmp_path_factory):
    """The synthetic levels run, with the eye's learners skipped (its panels have no data)."""
    from smembed.benchmarks.suite.definition import parse_suite

    suite = parse_suite(suite_dict())
    results, trials = synthetic_run(np.random.default_rng(5))
    learners = {"fast", "slow", "late"}
    results = [r for r in results if not (r["experiment"] == "eye/a" and r["algo"] in learners)]
    for t in trials.values():
        if t["experiment"] == "eye/a" and t["algo"] in learners:
            t["status"] = "skipped"
    reads = level_table(results, trials, suite)
    lb = build_levels(reads, trials, suite, 100)
    flags = credit_flags(lb)
    return lb, flags, judge_scopes(lb, flags), results, trials


def _levels_figures(levels):
    lb, flags, scopes, results, trials = levels
    return {
        "profiles": lf.profiles_figure(lb, flags),
        "iqm": lf.iqm_figure(lb),
        "poi": lf.poi_figure(lb, scopes),
        "curves": lf.curves_figure(lb, results, trials),
        "heatmap": lf.heatmap_figure(lb, flags),
        "steps": lf.steps_figure(lb, flags),
    }


def test_the_levels_figures_are_legible(levels):
    figures = _levels_figures(levels)
    problems = {name: legibility_problems(fig) for name, fig in figures.items()}
    assert not any(problems.values()), problems
    for name in ("profiles", "iqm", "curves", "heatmap", "steps"):
        labels = _labels(figures[name]) + " ".join(ax.get_ylabel() for ax in figures[name].axes)
        assert "0 = random" in labels, name  # the geometry scale is on the axis
    # the eye was not run: its panels say so instead of showing empty axes
    texts = [t.get_text() for ax in figures["steps"].axes for t in ax.texts]
    assert "not run" in texts
    eye = [ax for ax in figures["profiles"].axes if ax.get_title().startswith("eye")]
    assert [t.get_text() for t in eye[0].texts] == ["not run"]
    # the maze cannot credit knowledge (its pose echo): its panels say so
    titles = [ax.get_title() for ax in figures["steps"].axes]
    assert "maze/a\n(cannot credit knowledge)" in titles and "grid/a" in titles


def test_many_learners_fit(levels):
    """Eight learners, two of them skipped everywhere: legends fit, titles clear the panels."""
    from smembed.benchmarks.suite.definition import parse_suite

    suite = parse_suite(suite_dict())
    results, trials = synthetic_run(np.random.default_rng(6))
    for i in range(2):
        for base in ("fast", "slow"):
            name = f"{base}-learner-copy-{i}"
            results += [dict(r, algo=name, trial=r["trial"].replace(base, name))
                        for r in results if r["algo"] == base]  # fmt: skip
            trials.update({k.replace(base, name): dict(t, algo=name, trial=k.replace(base, name))
                           for k, t in list(trials.items()) if t["algo"] == base})  # fmt: skip
    for name in ("never-a", "never-b"):
        for e in ("grid/a", "eye/a"):
            trials[f"{e}|{name}|0"] = {"trial": f"{e}|{name}|0", "experiment": e, "algo": name,
                                       "seed": 0, "status": "skipped"}  # fmt: skip
    lb = build_levels(level_table(results, trials, suite), trials, suite, 100)
    flags = credit_flags(lb)
    figures = _levels_figures((lb, flags, judge_scopes(lb, flags), results, trials))
    problems = {name: legibility_problems(fig) for name, fig in figures.items()}
    assert not any(problems.values()), problems
    legend = [t.get_text() for leg in figures["profiles"].legends for t in leg.get_texts()]
    assert "fast-learner-copy-1" in legend and not any("never" in t for t in legend)


def test_the_checks_catch_what_they_check():
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3, 2), dpi=80)
    ax, _ = fig.subplots(1, 2)  # the second stays empty
    ax.plot([10000, 12000, 14000, 16000, 18000], [0, 1, 0, 1, 0])
    ax.set_xticks([10000, 12000, 14000, 16000, 18000])
    ax.tick_params(labelsize=7)
    problems = legibility_problems(fig)
    assert any("overlap" in p for p in problems) and any("px <" in p for p in problems)
    assert any("no x axis label" in p for p in problems)
    assert any("empty panel" in p for p in problems)
    fig = Figure(figsize=(3, 2), dpi=80)
    ax = fig.subplots()
    ax.set_title("a panel")
    fig.suptitle("a title far too long for a figure three inches wide, so it is cut", y=0.95)
    (line,) = ax.plot([0, 1], [0, 1])
    fig.legend([line], ["a legend wider than the figure it is drawn on"], loc="center")
    problems = legibility_problems(fig)
    assert any("cut by the figure's edge" in p for p in problems)
    assert any("covers a panel's title" in p for p in problems)
    assert "a legend covers a panel" in problems


def test_the_competence_format_figures_are_legible():
    rows, trials = synthetic()
    trials["grid/zigzag|skipper|0"] = {
        "trial": "grid/zigzag|skipper|0",
        "experiment": "grid/zigzag",
        "algo": "skipper",
        "seed": "0",
        "status": "skipped",
    }
    suite = load_suite(TINY_V1)
    board = build(competence_table(rows, trials, suite), trials, suite, 100)
    aggregate(board)
    for make in (iqm_figure, profiles_figure, heatmap_figure, steps_figure):
        fig = make(board)
        assert not legibility_problems(fig), (make.__name__, legibility_problems(fig))
    width, height = profiles_figure(board).get_size_inches() * 80
    assert width > 520 and height > 336  # the figure of v2 was 520 x 336 pixels
    assert "0 = random" in _labels(iqm_figure(board))
    assert math.isfinite(board.rows["fast"]["graded_error"][0])
