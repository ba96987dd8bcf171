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
