import numpy as np
import pytest
from scipy.spatial.distance import pdist, squareform
from sklearn.decomposition import PCA
from sklearn.manifold import ClassicalMDS as SklearnClassicalMDS

from smembed.embedding.mds import ClassicalMDS, classical_mds, double_centre
from smembed.embedding.procrustes import procrustes


def _euclidean(n, d, seed=0):
    x = np.random.default_rng(seed).normal(size=(n, d))
    return x, squareform(pdist(x))


def _manhattan(n, seed=0):
    # L1 distances of random points in the plane: not Euclidean (negative eigenvalues).
    x = np.random.default_rng(seed).uniform(0, 10, size=(n, 2))
    return squareform(pdist(x, "cityblock"))


@pytest.mark.parametrize("solver", ["eigh", "eigsh"])
def test_recovers_a_euclidean_configuration_exactly(solver):
    x, d = _euclidean(150, 2)
    y = classical_mds(d, 2, solver=solver)
    assert procrustes(x, y).error < 1e-12
    np.testing.assert_allclose(squareform(pdist(y)), d, atol=1e-9)


def test_equals_pca_up_to_sign():
    x, d = _euclidean(60, 5, seed=1)
    y = classical_mds(d, 3)
    p = PCA(n_components=3).fit_transform(x)
    signs = np.sign(np.sum(y * p, axis=0))
    np.testing.assert_allclose(y, p * signs, atol=1e-9)


@pytest.mark.parametrize("solver", ["eigh", "eigsh"])
@pytest.mark.parametrize("k", [1, 2, 3])
def test_equals_sklearn_classical_mds(solver, k):
    d = _manhattan(150)
    ours = ClassicalMDS(k, solver=solver).fit(d)
    ref = SklearnClassicalMDS(n_components=k, metric="precomputed").fit(d)
    np.testing.assert_allclose(ours.eigenvalues_, ref.eigenvalues_, rtol=1e-10)
    # Same sign convention (svd_flip), so equal, not only up to sign.
    np.testing.assert_allclose(ours.embedding_, ref.embedding_, atol=1e-8)


def test_spectrum_of_both_solvers_agree_and_negative_end_is_found():
    d = _manhattan(300, seed=3)
    a = ClassicalMDS(2, solver="eigh").fit(d)
    b = ClassicalMDS(2, solver="eigsh").fit(d)
    full = np.linalg.eigvalsh(double_centre(d))
    np.testing.assert_allclose(a.spectrum_, full[::-1][:10], rtol=1e-9)
    np.testing.assert_allclose(a.bottom_spectrum_, full[:10], rtol=1e-9)
    np.testing.assert_allclose(b.spectrum_, a.spectrum_, rtol=1e-9)
    np.testing.assert_allclose(b.bottom_spectrum_, a.bottom_spectrum_, rtol=1e-9)
    assert a.negative_share_ == pytest.approx(b.negative_share_, rel=1e-9)
    assert 0 < a.negative_share_ < 1


def test_negative_share_is_the_full_spectrum_share_when_n_is_small():
    d = _manhattan(15, seed=4)  # n <= 2 * n_spectrum: both ends are the whole spectrum
    w = np.linalg.eigvalsh(double_centre(d))
    mds = ClassicalMDS(2).fit(d)
    assert w.min() < -1e-6  # the premise: not Euclidean
    assert mds.negative_share_ == pytest.approx(-w[w < 0].sum() / np.abs(w).sum(), rel=1e-10)


def test_euclidean_matrix_has_no_negative_share_and_weights_sum_to_one():
    _, d = _euclidean(200, 3, seed=2)
    mds = ClassicalMDS(2, solver="eigsh").fit(d)
    assert mds.negative_share_ < 1e-10
    assert mds.weights_.shape == (10,)
    assert mds.weights_.sum() == pytest.approx(1.0)
    assert np.all(np.diff(mds.weights_) <= 1e-15)
    # Three real dimensions: the weights after the third are ~0.
    assert mds.weights_[3:].max() < 1e-10 and mds.weights_[2] > 0.05


def test_negative_top_eigenvalues_are_clipped_not_nan():
    # Star graph K_{1,3} geodesics: centre at 1 from every leaf, leaves 2 apart. Not Euclidean.
    d = np.array([[0, 1, 1, 1], [1, 0, 2, 2], [1, 2, 0, 2], [1, 2, 2, 0]], dtype=float)
    w = np.linalg.eigvalsh(double_centre(d))[::-1]
    assert w[2] < 0  # the premise: the third-largest eigenvalue is negative
    mds = ClassicalMDS(3).fit(d)
    assert mds.n_clipped_ == 1
    assert np.all(np.isfinite(mds.embedding_))
    np.testing.assert_array_equal(mds.embedding_[:, 2], 0.0)
    np.testing.assert_allclose(mds.eigenvalues_, w[:3], atol=1e-12)


def test_signs_are_deterministic():
    d = _manhattan(250, seed=5)
    a = ClassicalMDS(3).fit_transform(d)
    b = ClassicalMDS(3).fit_transform(d.copy())
    np.testing.assert_array_equal(a, b)
    col_max = a[np.argmax(np.abs(a), axis=0), np.arange(3)]
    assert np.all(col_max > 0)


def test_all_zero_distances_give_zero_points_and_weights():
    mds = ClassicalMDS(2).fit(np.zeros((5, 5)))
    np.testing.assert_array_equal(mds.embedding_, 0.0)
    np.testing.assert_array_equal(mds.weights_, 0.0)
    assert mds.negative_share_ == 0.0 and mds.n_clipped_ == 2


@pytest.mark.parametrize(
    ("d", "match"),
    [
        (np.zeros((3, 4)), r"square matrix of shape \(n, n\); got shape \(3, 4\)"),
        (np.zeros(3), "square matrix"),
        (np.zeros((0, 0)), "no trajectories"),
        (np.zeros((1, 1)), "one point only"),
        (np.array([[0, np.nan, 1], [np.nan, 0, 1], [1, 1, 0]]), "finite; got 2 NaN or inf"),
        (np.array([[0, np.inf, 1], [np.inf, 0, 1], [1, 1, 0]]), "finite"),
        (np.array([[0, -1, 1], [-1, 0, 1], [1, 1, 0]]), "non-negative"),
        (np.array([[0, 1, 1], [2, 0, 1], [1, 1, 0]]), "symmetric"),
        (np.array([[1, 1, 1], [1, 0, 1], [1, 1, 0]]), "zero diagonal"),
    ],
)
def test_bad_distance_matrices_raise(d, match):
    with pytest.raises(ValueError, match=match):
        ClassicalMDS(1).fit(d)


def test_bad_parameters_raise():
    _, d = _euclidean(5, 2)
    with pytest.raises(ValueError, match=r"n_components must be an int in \[1, n - 1\] = \[1, 4\]"):
        ClassicalMDS(5).fit(d)
    with pytest.raises(ValueError, match="n_components"):
        ClassicalMDS(0).fit(d)
    with pytest.raises(ValueError, match="solver must be one of"):
        ClassicalMDS(2, solver="lm").fit(d)
    with pytest.raises(ValueError, match="n_spectrum must be an int >= 1 or None"):
        ClassicalMDS(2, n_spectrum=0).fit(d)
