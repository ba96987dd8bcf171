"""Procrustes error of an embedding against ground-truth poses (``scipy.spatial.procrustes``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.spatial

__all__ = ["ProcrustesResult", "procrustes"]


@dataclass(frozen=True)
class ProcrustesResult:
    """Outcome of :func:`procrustes`.

    Attributes
    ----------
    error : float
        scipy's disparity: both configurations centred and scaled to unit Frobenius norm, the
        points rotated/reflected and scaled onto the poses; the sum of squared differences that
        remains. In [0, 1]: 0 for a similar copy, 1 for a configuration with no spread.
    aligned : ndarray of shape (n, d)
        The points after that fit, mapped back to the poses' own location and scale (``d`` is the
        larger of the two dimensions; see :func:`procrustes`), so a figure can draw each point
        beside its true pose.
    reference : ndarray of shape (n, d)
        The poses (zero-padded to ``d`` columns where needed).
    degenerate : bool
        True when the points have no spread (all equal); ``error`` is then 1.0 by definition, the
        limit of the disparity, and ``aligned`` is the poses' centroid repeated.
    """

    error: float
    aligned: npt.NDArray[np.float64]
    reference: npt.NDArray[np.float64]
    degenerate: bool = False


def _as_matrix(x: npt.ArrayLike, name: str) -> npt.NDArray[np.float64]:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise ValueError(f"{name} must be an array of shape (n, d); got shape {a.shape}.")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite; got {int(np.sum(~np.isfinite(a)))} NaN or inf.")
    return a


def _pad(a: npt.NDArray[np.float64], d: int) -> npt.NDArray[np.float64]:
    if a.shape[1] == d:
        return a
    return np.hstack([a, np.zeros((a.shape[0], d - a.shape[1]))])


def procrustes(poses: npt.ArrayLike, points: npt.ArrayLike) -> ProcrustesResult:
    """Procrustes error of ``points`` against the ground truth ``poses``.

    Translation, rotation, reflection and scale are removed (``scipy.spatial.procrustes``, with
    the poses as the reference). If the two have different dimensions the smaller is padded with
    zero columns (scipy needs equal shapes): a 3-D embedding of 2-D poses is compared with the
    poses lying in the plane ``z = 0``.

    Parameters
    ----------
    poses : array-like of shape (n, d_pose)
        Ground truth; must have spread (at least two distinct poses).
    points : array-like of shape (n, k)
        The embedding.

    Returns
    -------
    ProcrustesResult

    Raises
    ------
    ValueError
        Different numbers of rows, fewer than 3 points, NaN/inf, or poses with no spread.

    Examples
    --------
    >>> import numpy as np
    >>> poses = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [2.0, 3.0]])
    >>> rot = np.array([[0.0, -1.0], [1.0, 0.0]])
    >>> round(procrustes(poses, 5 * poses @ rot + 7).error, 12)
    0.0
    """
    ref = _as_matrix(poses, "poses")
    pts = _as_matrix(points, "points")
    if ref.shape[0] != pts.shape[0]:
        raise ValueError(
            f"poses and points must have the same number of rows; got {ref.shape[0]} poses and "
            f"{pts.shape[0]} points."
        )
    n = ref.shape[0]
    if n < 3:
        raise ValueError(f"procrustes needs at least 3 points; got {n}.")
    d = max(ref.shape[1], pts.shape[1])
    ref, pts = _pad(ref, d), _pad(pts, d)
    centre = ref.mean(axis=0)
    scale = float(np.linalg.norm(ref - centre))
    if scale == 0:
        raise ValueError("poses must contain at least 2 distinct poses; all are equal.")
    if float(np.linalg.norm(pts - pts.mean(axis=0))) == 0:
        return ProcrustesResult(1.0, np.tile(centre, (n, 1)), ref, degenerate=True)
    _, fitted, disparity = scipy.spatial.procrustes(ref, pts)
    return ProcrustesResult(float(disparity), fitted * scale + centre, ref)
