"""Classical (Torgerson) multidimensional scaling of a precomputed distance matrix.

Given distances ``D`` (n, n), classical MDS double-centres the squared distances,
``B = -1/2 J D**2 J`` with ``J = I - 11^T / n``, and embeds the points as
``X = U_k sqrt(lambda_k)`` from the ``k`` largest eigenpairs of ``B``. For Euclidean distances
``B`` is the Gram matrix of the centred points and MDS equals PCA; DTW matrices are not Euclidean,
``B`` then has negative eigenvalues (often large ones), which is why the top eigenpairs are the
*algebraically* largest (``which="LA"``/``"BE"`` in ARPACK terms, never ``"LM"``).

What this module does about the points that textbooks leave open:

- **Negative eigenvalues** among the ``k`` requested are clipped to 0 (the coordinate is then 0),
  counted in ``n_clipped_``; scikit-learn's ``np.sqrt(w) * U`` would give NaN.
- **Signs** of eigenvectors are fixed as scikit-learn's ``svd_flip`` does: in each column the entry
  of largest absolute value is positive, so results repeat and match
  ``sklearn.manifold.ClassicalMDS`` exactly.
- **Spectrum summary** (cheap, for scree plots and for judging how Euclidean ``D`` is): the
  ``n_spectrum`` (default :data:`N_SPECTRUM`, 10) largest eigenvalues
  ``lambda_1 >= ... >= lambda_m`` and the ``n_spectrum`` most negative ones
  ``mu_1 <= ... <= mu_m`` (the two ends of the spectrum, which Lanczos finds in one
  ``eigsh(which="BE")`` call; no full decomposition).

  * ``weights_[i] = max(lambda_i, 0) / sum_j max(lambda_j, 0)`` over the top ``m``: the normalised
    weights of the first ``m`` components (the paper's scree plot). All zeros if no eigenvalue is
    positive.
  * ``negative_share_ = sum_{x in E, x < 0} |x| / sum_{x in E} |x|`` over the extreme set
    ``E = {lambda_1..lambda_m, mu_1..mu_m}`` (disjoint): the share of negative eigenvalues in the
    magnitude of the ``2m`` extreme eigenvalues. 0 for a Euclidean matrix (up to rounding), near 1
    when the negative end dominates. It is not the share of all negative eigenvalues in
    ``sum |lambda|``, which would need every eigenvalue (an ``O(n**3)`` decomposition, the cost
    this module avoids); for ``n <= 2m`` the extreme set is the whole spectrum and the two
    definitions agree.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg
import scipy.linalg.blas
import scipy.sparse.linalg
from scipy.spatial.distance import pdist

from smembed.embedding._threads import one_blas_thread

__all__ = [
    "N_SPECTRUM",
    "ClassicalMDS",
    "check_distance_matrix",
    "classical_mds",
    "double_centre",
    "spectrum_summary",
]

SOLVERS = ("auto", "eigh", "eigsh")
#: ``solver="auto"`` uses dense ``eigh`` up to this many points, ``eigsh`` above.
DENSE_MAX_N = 100
#: Eigenvalues kept at each end of the spectrum by default: the scree plot's components (the
#: paper's Figure 3 shows ten), ``weights_``, and the extreme set of ``negative_share_``.
N_SPECTRUM = 10


def check_distance_matrix(
    distances: npt.ArrayLike, name: str = "distances"
) -> npt.NDArray[np.float64]:
    """Validate a distance matrix and return it as a symmetric float64 array.

    Parameters
    ----------
    distances : array-like of shape (n, n)
        Pairwise distances: finite, non-negative, symmetric (to 1e-10 relative), zero diagonal.
    name : str
        The parameter name used in error messages.

    Returns
    -------
    ndarray of shape (n, n)
        ``(D + D.T) / 2`` as float64 (``distances`` itself, not a copy, when it is a float64
        array that is exactly symmetric).

    Raises
    ------
    ValueError
        Naming what is wrong: not square, fewer than 2 points, NaN/inf, negative entries,
        asymmetric, or a non-zero diagonal.
    """
    d = np.asarray(distances, dtype=np.float64)
    if d.ndim != 2 or d.shape[0] != d.shape[1]:
        raise ValueError(f"{name} must be a square matrix of shape (n, n); got shape {d.shape}.")
    n = d.shape[0]
    if n == 0:
        raise ValueError(f"{name} is empty: there are no trajectories to embed.")
    if n == 1:
        raise ValueError(f"{name} has one point only; embedding needs at least 2 trajectories.")
    lo, hi = float(d.min()), float(d.max())  # NaN propagates; inf shows as the maximum
    if not (np.isfinite(lo) and np.isfinite(hi)):
        bad = int(np.sum(~np.isfinite(d)))
        raise ValueError(f"{name} must be finite; got {bad} NaN or inf entries.")
    if lo < 0:
        raise ValueError(f"{name} must be non-negative; got minimum {lo:.6g}.")
    scale = max(hi, 1.0)
    diag = float(np.max(np.abs(np.diag(d))))
    if diag > 1e-10 * scale:
        raise ValueError(f"{name} must have a zero diagonal; got max |D[i, i]| = {diag:.3g}.")
    if scipy.linalg.issymmetric(d):  # exact: the common case, far cheaper than |D - D.T|
        return d
    asym = float(np.max(np.abs(d - d.T)))
    if asym > 1e-10 * scale:
        raise ValueError(f"{name} must be symmetric; got max |D - D.T| = {asym:.3g}.")
    return (d + d.T) / 2.0


def double_centre(distances: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """``B = -1/2 J D**2 J``, the matrix whose top eigenpairs classical MDS embeds.

    Parameters
    ----------
    distances : ndarray of shape (n, n)
        Symmetric (its row means are used as column means too).

    Returns
    -------
    ndarray of shape (n, n)
    """
    return _centre_squared(np.square(distances))


def _centre_squared(b: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """``-1/2 J S J`` of symmetric squared distances ``S``, in place."""
    row = b.mean(axis=1)
    b -= row[:, None]
    b -= (row - row.mean())[None, :]
    b *= -0.5
    return b


def _centred_operator(sq: npt.NDArray[np.float64]) -> scipy.sparse.linalg.LinearOperator:
    """``x -> -1/2 J S J x`` without forming ``B`` (saves the centring passes over ``S``).

    The product with the symmetric ``S`` is BLAS ``dsymv``, which reads one triangle: half the
    memory traffic of a general matrix-vector product, which is what bounds Lanczos here.
    """
    # For a symmetric C-ordered S, S.T is the same matrix in Fortran order: no copy.
    symv = scipy.linalg.blas.get_blas_funcs("symv", (sq,))
    upper = sq.T

    def matvec(x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        x = np.ravel(x)
        y = symv(-0.5, upper, x - x.mean())
        y -= y.mean()
        return y

    n = sq.shape[0]
    return scipy.sparse.linalg.LinearOperator((n, n), matvec=matvec, dtype=np.float64)


def _flip_signs(vectors: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Make the largest-magnitude entry of each column positive (sklearn's ``svd_flip``)."""
    if vectors.shape[1] == 0:
        return vectors
    rows = np.argmax(np.abs(vectors), axis=0)
    signs = np.sign(vectors[rows, np.arange(vectors.shape[1])])
    signs[signs == 0] = 1.0
    return vectors * signs


def _extremes(
    sq: npt.NDArray[np.float64], m: int, solver: str, bottom: bool
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Top ``m`` eigenpairs of ``B`` and, if ``bottom``, its ``m`` most negative eigenvalues.

    From the squared distances ``sq`` (overwritten). Top descending, bottom ascending. For
    ``n <= 2m`` the bottom set is the rest of the spectrum (it may be shorter than ``m``).
    """
    n = sq.shape[0]
    dense = solver == "eigh" or (solver == "auto" and n <= DENSE_MAX_N) or 2 * m >= n
    if not dense and not sq.any():  # all distances zero (one repeated trajectory): B = 0
        dense = True
    low = np.zeros(0)
    if dense:
        b = _centre_squared(sq)
        if bottom and 2 * m >= n:
            w, u = scipy.linalg.eigh(b)
            return w[::-1][:m], u[:, ::-1][:, :m], w[: n - m]
        w, u = scipy.linalg.eigh(b, subset_by_index=[n - m, n - 1])
        if bottom:
            low = scipy.linalg.eigh(b, eigvals_only=True, subset_by_index=[0, m - 1])
        return w[::-1], u[:, ::-1], low
    # A fixed start vector makes ARPACK repeat itself; not the constant vector, which B maps
    # to 0 (B is double-centred).
    v0 = np.random.default_rng(0).standard_normal(n)
    try:
        w, u = scipy.sparse.linalg.eigsh(
            _centred_operator(sq), k=2 * m if bottom else m, which="BE" if bottom else "LA", v0=v0
        )
    except scipy.sparse.linalg.ArpackError as e:
        # Lanczos fails on some degenerate matrices (rank 1, say); dense eigh never does.
        warnings.warn(f"eigsh failed ({e}); classical MDS used dense eigh", stacklevel=3)
        return _extremes(sq, m, "eigh", bottom)
    order = np.argsort(w)[::-1]
    w, u = w[order], u[:, order]
    if bottom:
        low = w[::-1][:m]
    return w[:m], u[:, :m], low


class ClassicalMDS:
    """Classical MDS of a precomputed distance matrix from its top eigenpairs only.

    See the module docstring for the exact definitions (clipping, signs, ``weights_``,
    ``negative_share_``).

    Parameters
    ----------
    n_components : int, default=2
        Embedding dimension ``k``; must be smaller than the number of points.
    n_spectrum : int or None, default=10
        How many eigenvalues at each end of the spectrum to compute for ``weights_`` and
        ``negative_share_`` (raised to ``n_components`` if smaller; capped by ``n``). None: only
        the top ``n_components`` eigenpairs, the fastest; ``bottom_spectrum_`` is then empty and
        ``negative_share_`` NaN.
    solver : {"auto", "eigh", "eigsh"}, default="auto"
        ``"eigh"``: ``scipy.linalg.eigh`` with ``subset_by_index`` (dense, exact);
        ``"eigsh"``: ``scipy.sparse.linalg.eigsh(which="BE")`` (Lanczos, fast for large ``n``);
        ``"auto"``: ``eigh`` for ``n <= 100``, else ``eigsh``.

    Attributes
    ----------
    embedding_ : ndarray of shape (n, n_components)
        The points, ``U_k sqrt(max(lambda_k, 0))``.
    eigenvalues_ : ndarray of shape (n_components,)
        The ``k`` largest eigenvalues of ``B``, unclipped, descending.
    spectrum_ : ndarray of shape (m,)
        The ``m`` largest eigenvalues, descending (``m = min(max(n_spectrum, k), n)``).
    bottom_spectrum_ : ndarray of shape (m',)
        The most negative eigenvalues, ascending (``m' = min(m, n - m)``).
    weights_ : ndarray of shape (m,)
        Normalised weights of the first ``m`` components.
    negative_share_ : float
        Share of the negative end of the spectrum (module docstring).
    n_clipped_ : int
        How many of the ``k`` requested eigenvalues were <= 0 and clipped.

    Examples
    --------
    >>> import numpy as np
    >>> from scipy.spatial.distance import squareform, pdist
    >>> x = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0], [3.0, 1.0]])
    >>> mds = ClassicalMDS(n_components=2).fit(squareform(pdist(x)))
    >>> round(float(mds.negative_share_), 6)
    0.0
    """

    def __init__(
        self, n_components: int = 2, *, n_spectrum: int | None = N_SPECTRUM, solver: str = "auto"
    ):
        self.n_components = n_components
        self.n_spectrum = n_spectrum
        self.solver = solver

    def fit(self, distances: npt.ArrayLike, y: Any = None) -> ClassicalMDS:
        """Embed ``distances``.

        Parameters
        ----------
        distances : array-like of shape (n, n)
            See :func:`check_distance_matrix`.
        y : ignored

        Returns
        -------
        self
        """
        d = check_distance_matrix(distances)
        n = d.shape[0]
        k = self.n_components
        if not isinstance(k, (int, np.integer)) or isinstance(k, bool) or not 1 <= k < n:
            raise ValueError(
                f"n_components must be an int in [1, n - 1] = [1, {n - 1}] for {n} points; "
                f"got {k!r}."
            )
        s = self.n_spectrum
        if s is not None and (not isinstance(s, (int, np.integer)) or isinstance(s, bool) or s < 1):
            raise ValueError(f"n_spectrum must be an int >= 1 or None; got {s!r}.")
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}; got {self.solver!r}.")
        m = min(max(int(k) if s is None else int(s), int(k)), n)
        with one_blas_thread(d.shape[0]):  # small matrices: embedding._threads says why
            top, vectors, bottom = _extremes(np.square(d), m, self.solver, s is not None)
        vectors = _flip_signs(np.ascontiguousarray(vectors[:, :k]))
        self.eigenvalues_ = top[:k].copy()
        self.embedding_ = vectors * np.sqrt(np.maximum(self.eigenvalues_, 0.0))
        self.n_clipped_ = int(np.sum(self.eigenvalues_ <= 0))
        self.spectrum_ = top
        self.bottom_spectrum_ = bottom
        self.weights_, self.negative_share_ = spectrum_summary(top, None if s is None else bottom)
        return self

    def fit_transform(self, distances: npt.ArrayLike, y: Any = None) -> npt.NDArray[np.float64]:
        """Embed ``distances`` and return ``embedding_`` of shape (n, n_components)."""
        return self.fit(distances).embedding_


def spectrum_summary(
    top: npt.NDArray[np.float64], bottom: npt.NDArray[np.float64] | None
) -> tuple[npt.NDArray[np.float64], float]:
    """``weights_`` and ``negative_share_`` (module docstring) of the two ends of a spectrum.

    Parameters
    ----------
    top : ndarray of shape (m,)
        The largest eigenvalues, descending.
    bottom : ndarray of shape (m',) or None
        The most negative ones; None: not computed (``negative_share`` is NaN).

    Returns
    -------
    weights : ndarray of shape (m,)
    negative_share : float
    """
    pos = np.maximum(top, 0.0)
    total = pos.sum()
    weights = pos / total if total > 0 else np.zeros_like(pos)
    if bottom is None:
        return weights, float("nan")
    ends = np.concatenate([top, bottom])
    mass = float(np.abs(ends).sum())
    return weights, float(-ends[ends < 0].sum() / mass) if mass > 0 else 0.0


def classical_mds(
    distances: npt.ArrayLike, n_components: int = 2, *, solver: str = "auto"
) -> npt.NDArray[np.float64]:
    """Classical MDS points of a precomputed distance matrix.

    Parameters
    ----------
    distances : array-like of shape (n, n)
        Finite, non-negative, symmetric, zero diagonal.
    n_components : int, default=2
        Must be smaller than ``n``.
    solver : {"auto", "eigh", "eigsh"}, default="auto"
        See :class:`ClassicalMDS`.

    Returns
    -------
    ndarray of shape (n, n_components)
        Equal to ``sklearn.manifold.ClassicalMDS(n_components, metric="precomputed")`` where that
        has no negative eigenvalue among the ``n_components`` (it gives NaN there, this gives 0).
    """
    return ClassicalMDS(n_components, n_spectrum=None, solver=solver).fit_transform(distances)


def residual_variance(
    distances: npt.ArrayLike, dimensions: Sequence[int] = (1, 2, 3, 4, 5, 6)
) -> npt.NDArray[np.float64]:
    """Isomap's residual variance: how much of the input distances ``k`` MDS dimensions miss.

    ``1 - R**2``, where ``R`` is Pearson's correlation between the input distances and the
    Euclidean distances of the ``k``-dimensional classical MDS points, over all pairs ``i < j``
    (Tenenbaum, de Silva & Langford, Science 2000, Fig. 2). The intrinsic dimension shows as the
    ``k`` after which it stops falling. Points with no spread (every eigenvalue clipped) have
    residual variance 1.

    Parameters
    ----------
    distances : array-like of shape (n, n)
        See :func:`check_distance_matrix`.
    dimensions : sequence of int, default=(1, ..., 6)
        Each in ``[1, n - 1]``.

    Returns
    -------
    ndarray of shape (len(dimensions),)
    """
    d = check_distance_matrix(distances)
    n = d.shape[0]
    dims = [int(k) for k in dimensions]
    if not dims or any(not 1 <= k < n for k in dims):
        raise ValueError(
            f"dimensions must be ints in [1, n - 1] = [1, {n - 1}]; got {list(dimensions)!r}."
        )
    points = classical_mds(d, max(dims))
    upper = np.triu_indices(n, 1)
    x = d[upper]
    out = np.ones(len(dims))
    for i, k in enumerate(dims):
        y = pdist(points[:, :k])
        if np.ptp(x) > 0 and np.ptp(y) > 0:
            out[i] = 1.0 - float(np.corrcoef(x, y)[0, 1]) ** 2
    return out
