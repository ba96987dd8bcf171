import numpy as np
import pytest
from PIL import Image

from smembed.embedding.figures import embedding_figure, render_rgb, save_figure


def test_palette_png_is_smaller_and_looks_the_same(tmp_path):
    rng = np.random.default_rng(0)
    poses = rng.random((60, 2)) * 10
    fig = embedding_figure(poses, poses + rng.normal(0, 0.3, poses.shape), title="t")
    rgb_path = save_figure(fig, tmp_path / "rgb.png")
    pal_path = save_figure(fig, tmp_path / "pal.png", palette=True)
    assert Image.open(pal_path).mode == "P" and Image.open(rgb_path).mode == "RGB"
    assert pal_path.stat().st_size < rgb_path.stat().st_size
    a = np.asarray(Image.open(rgb_path).convert("RGB"), dtype=float)
    b = np.asarray(Image.open(pal_path).convert("RGB"), dtype=float)
    assert a.shape == b.shape == render_rgb(fig).shape
    assert np.abs(a - b).mean() < 2.0  # the plot's few colours survive the palette


def test_embedding_figure_shape_mismatch():
    with pytest.raises(ValueError, match="poses and aligned must have the same shape"):
        embedding_figure(np.zeros((3, 2)), np.zeros((4, 2)))


def test_draw_embedding_links_each_point_to_its_pose_in_the_chosen_columns():
    from matplotlib.figure import Figure

    from smembed.embedding.figures import draw_embedding

    ax = Figure().add_subplot()
    poses, aligned = np.array([[0.0, 1.0], [2.0, 3.0]]), np.array([[0.5, 1.5], [2.5, 3.5]])
    draw_embedding(ax, poses, aligned, columns=(1, 0))
    (segments,) = ax.collections[:1]
    np.testing.assert_array_equal(segments.get_segments()[1], [[3.0, 2.0], [3.5, 2.5]])
    assert [c.get_label() for c in ax.collections[1:]] == ["ground truth", "embedding"]
    with pytest.raises(ValueError, match="same shape"):
        draw_embedding(ax, poses, aligned[:1])


def test_grouped_bars_draw_mean_and_sd_per_group_and_series():
    from matplotlib.figure import Figure

    from smembed.embedding.figures import grouped_bars

    ax = Figure().add_subplot()
    grouped_bars(ax, ["a", "b"], {"x": [[1.0, 3.0], [2.0]], "y": [[4.0], [5.0, 7.0]]})
    heights = [bar.get_height() for bar in ax.patches]
    assert heights == [2.0, 2.0, 4.0, 6.0]  # series x over groups a, b; then series y
    assert [t.get_text() for t in ax.get_xticklabels()] == ["a", "b"]
    assert ax.patches[0].get_x() < ax.patches[2].get_x()  # series side by side in a group


def test_the_error_vs_quality_image_shows_both_errors_and_coverage_with_a_title():
    """TensorBoard's ``figures/error_vs_quality`` (issue 30): drawn by the figure worker."""
    from smembed.embedding.figure_worker import FigureJob, draw_checkpoint
    from smembed.embedding.figures import error_quality_figure

    fig = error_quality_figure([0, 1, 2], [0.9, 0.5, 0.2], [0.1, 0.6, 1.0], quality_name="SPL",
                               graded=[0.8, 0.4, 0.1], coverage=[0.2, 0.7, 1.0])  # fmt: skip
    labels = {t.get_text() for legend in fig.legends for t in legend.get_texts()}
    assert labels == {"paper's error", "graded error", "SPL", "coverage"}
    assert fig.get_suptitle() == "Errors and coverage against SPL"
    with pytest.raises(ValueError, match="graded, coverage when given"):
        error_quality_figure([0, 1], [0.9, 0.5], [0.1, 0.6], coverage=[0.2])
    rng = np.random.default_rng(0)
    poses = rng.random((10, 2))
    job = FigureJob(3, poses, poses, np.array([0.7, 0.3]), "dtw", 0.2, [0, 3], [0.9, 0.2],
                    [0.1, 1.0], "optimality", None, [0.8, None], [0.1, 1.0])  # fmt: skip
    with_all = draw_checkpoint(job)["error_vs_quality"]
    job.history_graded, job.history_coverage = [], []  # not recorded: drawn without them
    without = draw_checkpoint(job)["error_vs_quality"]
    assert with_all.shape == without.shape and (with_all != without).any()
