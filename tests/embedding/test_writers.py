"""Each writer of the embedding callback on its own: given a checkpoint, what it writes."""

import csv
import os
import warnings

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.logger import configure

from smembed import envs  # noqa: F401  (registers the ids)
from smembed.embedding import evaluate
from smembed.embedding.callback import _row
from smembed.embedding.figure_worker import FigureJob, FigureWorker, draw_checkpoint
from smembed.embedding.writers import (
    LEGEND,
    Checkpoint,
    ConsoleWriter,
    CsvWriter,
    FigureWriter,
    MeaninglessMeasurementWarning,
    TensorBoardWriter,
    summary_line,
)
from tests.embedding.helpers import GreedyPolicy

# A world made up for these tests.
LAYOUT = ["....#", ".#...", "...#G", "....."]


class _Stuck:
    def predict(self, obs, state=None, episode_start=None, deterministic=False):
        return np.zeros(len(obs), dtype=np.int64), None


def _checkpoint(policy_cls=GreedyPolicy, index=0, step=0, history=None):
    env = gym.make("GridWorld-v0", layout=LAYOUT)
    policy = policy_cls(env) if policy_cls is GreedyPolicy else policy_cls()
    report = evaluate(policy, env, seed=0)
    row = _row(report, index, step, 0.01, list(report.warnings))
    return Checkpoint(row, report, list(report.warnings), [*(history or []), row])


def test_csv_writer_appends_and_a_replacing_row_rewrites_the_file(tmp_path):
    path = tmp_path / "run" / "embedding.csv"
    w = CsvWriter(path)
    first, second = _checkpoint(), _checkpoint(_Stuck, 1, 5)
    w.write(first)
    w.write(Checkpoint(second.row, second.report, second.notes, [first.row, second.row]))
    with open(path) as f:
        rows = list(csv.DictReader(f))
    assert [r["timesteps"] for r in rows] == ["0", "5"]
    assert float(rows[1]["procrustes_error"]) == second.row["procrustes_error"]
    again = _checkpoint(GreedyPolicy, 1, 5)
    w.write(Checkpoint(again.row, again.report, [], [first.row, again.row], replaces=True))
    with open(path) as f:
        rows = list(csv.DictReader(f))
    assert [r["timesteps"] for r in rows] == ["0", "5"]
    assert float(rows[1]["procrustes_error"]) == pytest.approx(again.row["procrustes_error"])
    assert float(rows[1]["procrustes_error"]) != pytest.approx(second.row["procrustes_error"])


def test_console_writer_prints_both_errors_with_coverage_and_says_which_is_which(capsys):
    cp = _checkpoint()
    ConsoleWriter(verbose=1).write(cp)
    out = capsys.readouterr().out.splitlines()
    assert out[0] == LEGEND and "graded" in out[1] and "coverage" in out[1]
    cells = out[2].split()
    row = cp.row
    expected = [row["procrustes_error"], row["graded_error"], row["coverage"]]
    assert [float(c) for c in cells[2:5]] == pytest.approx(expected, abs=5e-4)


@pytest.mark.parametrize("verbose", [0, 1])
def test_a_meaningless_number_reaches_the_console_whatever_the_verbosity(verbose):
    cp = _checkpoint(_Stuck)
    assert "all trajectories identical" in cp.row["warnings"]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ConsoleWriter(verbose=verbose).write(cp)
    found = [w for w in caught if issubclass(w.category, MeaninglessMeasurementWarning)]
    assert len(found) == 1 and "all trajectories identical" in str(found[0].message)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ConsoleWriter(verbose=verbose).write(_checkpoint())  # a good checkpoint: no warning
    assert not [w for w in caught if issubclass(w.category, MeaninglessMeasurementWarning)]


def test_summary_line_puts_coverage_beside_each_error():
    first, last = _checkpoint(_Stuck), _checkpoint()
    line = summary_line([first.row, {**last.row, "checkpoint": 1}])
    for row in (first.row, last.row):
        assert f"error {row['procrustes_error']:.3f}" in line
        assert f"graded {row['graded_error']:.3f} at coverage {row['coverage']:.3f}" in line


def _events(folder):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out = {}
    for run in sorted({p.parent for p in folder.rglob("events.out.tfevents.*")}):
        acc = EventAccumulator(str(run), size_guidance={"scalars": 0, "tensors": 0, "images": 0})
        acc.Reload()
        out[str(run.relative_to(folder))] = acc
    return out


def test_tensorboard_writer_alone_scalars_chart_and_the_warning_as_text(tmp_path):
    logger = configure(str(tmp_path), ["tensorboard"])
    w = TensorBoardWriter(logger=logger)
    good, bad = _checkpoint(), _checkpoint(_Stuck, 1, 3)
    w.write(good)
    w.write(bad)
    logger.close()
    runs = _events(tmp_path)
    main = runs["."]
    errors = [(e.step, e.value) for e in main.Scalars("embedding/procrustes_error")]
    assert errors == [(0, pytest.approx(good.row["procrustes_error"])), (3, 1.0)]
    graded = [e.value for e in main.Scalars("embedding/graded_error")]
    assert graded == pytest.approx([good.row["graded_error"], bad.row["graded_error"]])
    assert [e.value for e in main.Scalars("embedding/meaningless")] == [0.0, 1.0]
    text = main.Tensors("embedding/warnings/text_summary")
    assert [t.step for t in text] == [3]
    assert b"all trajectories identical" in text[0].tensor_proto.string_val[0]
    lines = {"chart_paper_error", "chart_graded_error", "chart_coverage", "chart_quality"}
    assert lines <= set(runs)
    coverage = [e.value for e in runs["chart_coverage"].Scalars("chart")]
    assert coverage == pytest.approx([good.row["coverage"], bad.row["coverage"]])


@pytest.mark.parametrize("background", [True, False], ids=["worker", "in-line"])
def test_figure_writer_alone_draws_every_freq_th_and_the_last(tmp_path, background):
    logger = configure(str(tmp_path / "tb"), ["tensorboard"])
    w = FigureWriter(tmp_path / "figures", freq=2, background=background, logger=logger)
    history = []
    for i in range(4):
        cp = _checkpoint(GreedyPolicy, i, 10 * i, history)
        history = cp.history
        w.write(cp)
    w.close()
    logger.close()
    drawn = sorted(int(p.stem.split("_")[1]) for p in (tmp_path / "figures").glob("embedding_*"))
    assert drawn == [0, 20, 30] == sorted(w.drawn)  # 0 and 2 by freq, 3 as the last
    names = {p.name for p in (tmp_path / "figures").iterdir()}
    assert {"embedding.png", "scree.png", "error_vs_quality.png"} <= names
    images = _events(tmp_path / "tb")["."].Images("figures/embedding")
    assert sorted(i.step for i in images) == [0, 20, 30]


def test_the_worker_draws_the_same_pixels_in_its_own_session(tmp_path):
    report = _checkpoint().report
    job = FigureJob(
        7, report.poses, report.aligned_points, report.weights, report.method,
        report.procrustes_error, [0, 7], [0.9, report.procrustes_error], [0.1, 1.0],
        "optimality", str(tmp_path),
    )  # fmt: skip
    worker = FigureWorker()
    try:
        # Ctrl-C goes to the terminal's process group: the worker is not in it.
        assert os.getpgid(worker._proc.pid) != os.getpgrp()
        worker.submit(job)
    finally:
        results = worker.close()
    inline = draw_checkpoint(job)
    assert [step for step, _ in results] == [7]
    for key, rgb in results[0][1].items():
        np.testing.assert_array_equal(rgb, inline[key])
    assert (tmp_path / "embedding_000000007.png").exists()
