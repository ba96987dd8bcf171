"""Perceptual goals of an image: directional filters, ascent, maxima, regions of attraction.

The RovingEye's perceptual goals (Stober, Miikkulainen & Kuipers, ICDL 2011, section V.B) come from
the image itself. A bank of 16 directional derivative-of-Gaussian filters defines a *gradient
policy*: move in the direction of the strongest filter response. Following it from every pixel ends
at local maxima of the smoothed intensity; maxima that lie close together are merged into one goal,
and a goal's *region of attraction* is the set of pixels whose ascent ends at it.

Everything here is computed once per image and parameters and shared (:func:`get_scene` caches the
result; :class:`Scene` is immutable and ``copy.deepcopy`` returns the same object), so that the
hundreds of environment copies a rollout makes do not copy or recompute it.
"""

from __future__ import annotations

import hashlib
import math
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

#: Number of directions of the filter bank and of the eye's discrete moves.
N_DIRECTIONS = 16


def _directions() -> npt.NDArray[np.float64]:
    theta = 2.0 * np.pi * np.arange(N_DIRECTIONS) / N_DIRECTIONS
    d = np.stack([np.sin(theta), -np.cos(theta)], axis=1)
    d[np.abs(d) < 1e-12] = 0.0  # exact zeros, so that the cardinal moves keep integer poses
    d.flags.writeable = False
    return d


#: Unit ``(dx, dy)`` of direction ``k``: clockwise from north (0 N, 4 E, 8 S, 12 W) in image
#: coordinates (``y`` grows downwards).
DIRECTIONS: npt.NDArray[np.float64] = _directions()


def kernel_radius(sigma: float) -> int:
    """Half-width ``m = ceil(3 sigma)`` of the filters (their size is ``2 m + 1``)."""
    return math.ceil(3.0 * sigma - 1e-9)


def gaussian_kernels(sigma: float) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Build 1-D Gaussian and derivative-of-Gaussian kernels, truncated at ``ceil(3 sigma)``.

    Parameters
    ----------
    sigma : float
        Standard deviation in pixels.

    Returns
    -------
    g : ndarray of shape (2m + 1,)
        Gaussian normalised to sum 1 on ``-m..m``, ``m = ceil(3 sigma)``.
    d : ndarray of shape (2m + 1,)
        ``d[k] = (k - m) g[k] / sum_j (j - m)**2 g[j]``, the derivative of the Gaussian scaled so
        that correlating a ramp of slope ``a`` with it gives exactly ``a``: correlating a signal
        with it gives the derivative of the signal smoothed by ``g`` (``cv2.filter2D``
        correlates, it does not convolve).
    """
    m = kernel_radius(sigma)
    k = np.arange(-m, m + 1, dtype=np.float64)
    g = np.exp(-(k**2) / (2.0 * sigma**2))
    g /= g.sum()
    return g, k * g / np.sum(k * k * g)


def filter_bank(sigma: float) -> npt.NDArray[np.float32]:
    """Build the 16 directional filters: derivative-of-Gaussian kernels along :data:`DIRECTIONS`.

    Parameters
    ----------
    sigma : float
        Scale of the Gaussian in pixels.

    Returns
    -------
    ndarray of float32, shape (16, 2m + 1, 2m + 1)
        ``bank[k]`` correlated with an image (rows are ``y``, columns ``x``) gives the derivative of
        the Gaussian-smoothed intensity along direction ``k``. The bank is steerable:
        ``bank[k] = DIRECTIONS[k, 0] * Kx + DIRECTIONS[k, 1] * Ky``.
    """
    g, d = gaussian_kernels(sigma)
    kx, ky = np.outer(g, d), np.outer(d, g)
    bank = DIRECTIONS[:, 0, None, None] * kx + DIRECTIONS[:, 1, None, None] * ky
    return bank.astype(np.float32)


def _readonly(a: npt.NDArray[Any]) -> npt.NDArray[Any]:
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Scene:
    """An image with its filter responses, goals and regions of attraction (read-only, shared).

    Build one with :func:`get_scene`. Positions are ``(x, y)`` in pixels (``x`` the column); maps
    are indexed ``[y, x]``. Poses of the eye's centre live in the *pose domain*
    ``pose_low <= (x, y) <= pose_high``, where the eye's window lies inside the image.

    Attributes
    ----------
    image : ndarray of uint8, shape (H, W)
        Intensity image the eye sees.
    eye_size : int
        Side of the square eye; the window of pose ``(x, y)`` covers columns
        ``x - eye_size // 2 .. x - eye_size // 2 + eye_size - 1`` (and rows likewise).
    sigma : float
        Scale of the directional filters.
    merge_radius : float
        Maxima connected through discs of this diameter are one goal.
    bank : ndarray of float32, shape (16, k, k)
        :func:`filter_bank`; ``k = 2 ceil(3 sigma) + 1 <= eye_size``, so it fits inside the eye.
    smoothed, grad_x, grad_y : ndarray of float32, shape (H, W)
        Gaussian-smoothed intensity ``S`` and its derivatives; the response of filter ``k`` at a
        pixel is ``DIRECTIONS[k] @ (grad_x, grad_y)``.
    pose_low, pose_high : ndarray of float64, shape (2,)
        Bounds of the pose domain, ``(x, y)``.
    next_pixel : ndarray of int64, shape (H, W)
        One ascent step: flat index (``y * W + x``) of the pixel each domain pixel moves to
        (itself at a maximum); -1 outside the domain.
    ascent_end : ndarray of int64, shape (H, W)
        Flat index of the maximum the ascent from each pixel ends at; -1 outside the domain.
    maxima : ndarray of float64, shape (n_maxima, 2)
        Every end point of the ascent, ``(x, y)``.
    maxima_goal : ndarray of int64, shape (n_maxima,)
        Goal of each maximum; -1 for maxima on the border of the pose domain (the ascent was
        stopped by the border, not by the image), which belong to no goal.
    goals : ndarray of float64, shape (n_goals, 2)
        ``(x, y)`` of each goal: the highest maximum of its cluster. Sorted by region size, largest
        first.
    region_map : ndarray of int64, shape (H, W)
        Goal whose region of attraction holds each pixel; -1 outside the domain or for pixels
        whose ascent ends on the border.
    region_sizes : ndarray of int64, shape (n_goals,)
        Pixels in each region of attraction (non-increasing).
    """

    image: npt.NDArray[np.uint8]
    eye_size: int
    sigma: float
    merge_radius: float
    bank: npt.NDArray[np.float32]
    smoothed: npt.NDArray[np.float32]
    grad_x: npt.NDArray[np.float32]
    grad_y: npt.NDArray[np.float32]
    pose_low: npt.NDArray[np.float64]
    pose_high: npt.NDArray[np.float64]
    next_pixel: npt.NDArray[np.int64]
    ascent_end: npt.NDArray[np.int64]
    maxima: npt.NDArray[np.float64]
    maxima_goal: npt.NDArray[np.int64]
    goals: npt.NDArray[np.float64]
    region_map: npt.NDArray[np.int64]
    region_sizes: npt.NDArray[np.int64]
    #: Memo for quantities derived from the scene by its users (keyed by their parameters).
    memo: dict[Any, Any] = field(default_factory=dict, repr=False)

    def __deepcopy__(self, memo: dict[int, Any]) -> Scene:
        return self

    def __copy__(self) -> Scene:
        return self

    @property
    def n_goals(self) -> int:
        """Number of goals."""
        return len(self.goals)

    @property
    def centre(self) -> int:
        """Row (and column) of the eye's window that holds the pose: ``eye_size // 2``."""
        return self.eye_size // 2

    def responses(self, eyes: npt.NDArray[Any]) -> npt.NDArray[np.float64]:
        """Filter responses at the centre of each eye, from the eye's pixels alone.

        Parameters
        ----------
        eyes : ndarray of shape (n, eye_size, eye_size) or (n, eye_size, eye_size, 1)
            Eye windows (observations).

        Returns
        -------
        ndarray of shape (n, 16)
            Response of each directional filter, centred on the pose pixel ``(c, c)``,
            ``c = eye_size // 2``. The bank is steerable, so it is evaluated through its basis:
            ``responses = (patch . Kx, patch . Ky) @ DIRECTIONS.T`` (float32 dot products). Equals
            the field ``DIRECTIONS @ (grad_x, grad_y)`` at the pose (exactly at integer poses, up
            to the eye's uint8 rounding elsewhere).
        """
        e = np.asarray(eyes)
        n = self.eye_size
        if e.ndim == 4 and e.shape[-1] == 1:
            e = e[..., 0]
        if e.ndim != 3 or e.shape[1:] != (n, n):
            raise ValueError(
                f"eyes must have shape (n, {n}, {n}) or (n, {n}, {n}, 1); got {np.shape(eyes)}."
            )
        m = self.bank.shape[1] // 2
        c = self.centre
        patch = e[:, c - m : c + m + 1, c - m : c + m + 1].reshape(len(e), -1)
        basis = patch.astype(np.float32) @ self._basis
        return basis.astype(np.float64) @ DIRECTIONS.T

    def gradient_directions(self, eyes: npt.NDArray[Any]) -> npt.NDArray[np.int64]:
        """Index of the strongest of the 16 filter responses of each eye; shape (n,)."""
        return np.argmax(self.responses(eyes), axis=1)

    @property
    def _basis(self) -> npt.NDArray[np.float32]:
        basis = self.memo.get("basis")
        if basis is None:
            g, d = gaussian_kernels(self.sigma)
            kx, ky = np.outer(g, d), np.outer(d, g)
            basis = _readonly(np.stack([kx.ravel(), ky.ravel()], axis=1).astype(np.float32))
            self.memo["basis"] = basis
        return basis

    def region_pixels(self, goal: int) -> npt.NDArray[np.int64]:
        """``(x, y)`` of every pixel in the region of attraction of ``goal``, row-major."""
        ys, xs = np.nonzero(self.region_map == goal)
        return np.stack([xs, ys], axis=1).astype(np.int64)


def _ascent(
    s: npt.NDArray[Any], gx: npt.NDArray[Any], gy: npt.NDArray[Any]
) -> npt.NDArray[np.int64]:
    """One ascent step on a 2-D map: flat index of the next pixel of each pixel.

    The step goes to the 8-neighbour nearest to the strongest filter direction if that raises
    ``s``; otherwise to the 8-neighbour that raises ``s`` most, if any; otherwise nowhere (a local
    maximum). ``s`` strictly increases along every path, so the pointers have no cycles.
    """
    h, w = s.shape
    idx = np.arange(h * w, dtype=np.int64).reshape(h, w)
    yy, xx = np.mgrid[0:h, 0:w]
    pad = np.pad(s, 1, constant_values=-np.inf)
    # strongest directional response: argmax over k of DIRECTIONS[k] . (gx, gy)
    best = np.argmax(gx[..., None] * DIRECTIONS[:, 0] + gy[..., None] * DIRECTIONS[:, 1], axis=-1)
    off = np.rint(DIRECTIONS).astype(np.int64)[best]
    nx, ny = xx + off[..., 0], yy + off[..., 1]
    primary = pad[ny + 1, nx + 1] > s
    # steepest 8-neighbour
    offsets = np.rint(DIRECTIONS[::2]).astype(np.int64)
    nb = np.stack([pad[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w] for dx, dy in offsets], axis=-1)
    j = np.argmax(nb, axis=-1)
    fallback = np.take_along_axis(nb, j[..., None], axis=-1)[..., 0] > s
    fx, fy = xx + offsets[j, 0], yy + offsets[j, 1]
    nxt = np.where(primary, ny * w + nx, np.where(fallback, fy * w + fx, idx))
    return nxt.reshape(-1)


def _leave_plateaus(s: npt.NDArray[Any], nxt: npt.NDArray[np.int64]) -> npt.NDArray[np.int64]:
    """Point the stuck pixels of plateaus that are not maxima towards the plateau's way up.

    A pixel with no higher neighbour is a maximum only if its plateau (connected pixels of equal
    ``s``) has no higher neighbour either. Breadth-first from the plateau's pixels that can
    climb, each stuck pixel points to an equal neighbour one layer closer, so pointers stay
    acyclic; what is left stuck are the regional maxima.
    """
    h, w = s.shape
    flat = s.reshape(-1)
    stuck = np.flatnonzero(nxt == np.arange(h * w))
    is_stuck = np.zeros(h * w, dtype=bool)
    is_stuck[stuck] = True
    offsets = np.rint(DIRECTIONS[::2]).astype(np.int64)
    nxt = nxt.copy()
    while stuck.size:
        x, y = stuck % w, stuck // w
        target = np.full(stuck.size, -1, dtype=np.int64)
        for dx, dy in offsets:
            qx, qy = x + dx, y + dy
            ok = (target < 0) & (qx >= 0) & (qx < w) & (qy >= 0) & (qy < h)
            q = np.where(ok, qy * w + qx, 0)
            ok &= ~is_stuck[q] & (flat[q] == flat[stuck])
            target[ok] = q[ok]
        moved = target >= 0
        if not moved.any():
            break
        nxt[stuck[moved]] = target[moved]
        is_stuck[stuck[moved]] = False
        stuck = stuck[~moved]
    return nxt


def _jump_to_fixed_point(nxt: npt.NDArray[np.int64]) -> npt.NDArray[np.int64]:
    """Where each pointer chain ends: pointer jumping (``p <- p[p]``) until nothing changes."""
    end = nxt
    while True:
        nxt2 = end[end]
        if np.array_equal(nxt2, end):
            return end
        end = nxt2


def compute_scene(
    image: npt.NDArray[np.uint8], eye_size: int, sigma: float, merge_radius: float
) -> Scene:
    """Filter responses, ascent, goals and regions of attraction of an image (not cached).

    Parameters
    ----------
    image : ndarray of uint8, shape (H, W)
        Intensity image, already validated.
    eye_size : int
        Side of the eye; ``eye_size <= min(H, W)``.
    sigma : float
        Filter scale; ``2 ceil(3 sigma) + 1 <= eye_size``.
    merge_radius : float
        Maxima connected through discs of this diameter become one goal.

    Returns
    -------
    Scene
        See :class:`Scene`. ``n_goals`` may be 0 (no maximum inside the pose domain).
    """
    img = np.ascontiguousarray(image)
    h_img, w_img = img.shape
    s, gx, gy = _filter_responses(img, sigma)
    lo = eye_size // 2
    hi_x, hi_y = w_img - eye_size + lo, h_img - eye_size + lo
    dom = (slice(lo, hi_y + 1), slice(lo, hi_x + 1))
    h, w = hi_y + 1 - lo, hi_x + 1 - lo

    nxt = _leave_plateaus(s[dom], _ascent(s[dom], gx[dom], gy[dom]))
    end = _jump_to_fixed_point(nxt)
    fixed = np.flatnonzero(end == np.arange(h * w))  # sorted flat indices of the maxima
    fx, fy = fixed % w, fixed // w
    cluster = _cluster_maxima(fx, fy, (h, w), merge_radius)
    rank, order, region_c, sizes_c, top = _rank_goals(s[dom].reshape(-1), fixed, end, cluster)
    goals = np.stack([top[order] % w + lo, top[order] // w + lo], axis=1).astype(np.float64)
    region = np.full((h_img, w_img), -1, dtype=np.int64)
    region[dom] = rank[region_c].reshape(h, w)
    maxima = np.stack([fx + lo, fy + lo], axis=1).astype(np.float64)
    return Scene(
        image=_readonly(img.copy()),
        eye_size=eye_size,
        sigma=float(sigma),
        merge_radius=float(merge_radius),
        bank=_readonly(filter_bank(sigma)),
        smoothed=_readonly(s),
        grad_x=_readonly(gx),
        grad_y=_readonly(gy),
        pose_low=_readonly(np.array([lo, lo], dtype=np.float64)),
        pose_high=_readonly(np.array([hi_x, hi_y], dtype=np.float64)),
        next_pixel=_readonly(_to_image(nxt, lo, (h, w), img.shape)),
        ascent_end=_readonly(_to_image(end, lo, (h, w), img.shape)),
        maxima=_readonly(maxima),
        maxima_goal=_readonly(rank[cluster]),
        goals=_readonly(goals),
        region_map=_readonly(region),
        region_sizes=_readonly(sizes_c[order].astype(np.int64)),
    )


_CACHE: OrderedDict[tuple[Any, ...], Scene] = OrderedDict()
_CACHE_SIZE = 8


def get_scene(
    image: npt.NDArray[np.uint8], eye_size: int, sigma: float, merge_radius: float
) -> Scene:
    """:func:`compute_scene`, cached by a hash of the image bytes and the parameters.

    The cache keeps the 8 most recently used scenes, so that making the same environment twice
    (or a hundred copies of it) computes its goals once.
    """
    digest = hashlib.blake2b(np.ascontiguousarray(image).tobytes(), digest_size=16).hexdigest()
    key = (digest, image.shape, int(eye_size), float(sigma), float(merge_radius))
    scene = _CACHE.get(key)
    if scene is None:
        scene = compute_scene(image, eye_size, sigma, merge_radius)
        _CACHE[key] = scene
        if len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    return scene


def _to_image(
    flat_dom: npt.NDArray[np.int64], lo: int, dom_shape: tuple[int, int], shape: tuple[int, ...]
) -> npt.NDArray[np.int64]:
    """Turn a map of the pose domain's flat indices into one of the whole image's (-1 outside).

    The domain is the ``dom_shape`` block whose top-left pixel is ``(lo, lo)``.
    """
    h, w = dom_shape
    out = np.full(shape, -1, dtype=np.int64)
    out[lo : lo + h, lo : lo + w] = ((flat_dom // w + lo) * shape[1] + flat_dom % w + lo).reshape(
        h, w
    )
    return out


def _filter_responses(
    img: npt.NDArray[np.uint8], sigma: float
) -> tuple[npt.NDArray[Any], npt.NDArray[Any], npt.NDArray[Any]]:
    """Return the smoothed image and its x and y derivatives (Gaussian of ``sigma``, reflected)."""
    g, d = gaussian_kernels(sigma)
    f = img.astype(np.float32)
    border = cv2.BORDER_REFLECT
    s = cv2.sepFilter2D(f, cv2.CV_32F, g, g, borderType=border)
    gx = cv2.sepFilter2D(f, cv2.CV_32F, d, g, borderType=border)
    gy = cv2.sepFilter2D(f, cv2.CV_32F, g, d, borderType=border)
    return s, gx, gy


def _cluster_maxima(
    fx: npt.NDArray[np.int64],
    fy: npt.NDArray[np.int64],
    shape: tuple[int, int],
    merge_radius: float,
) -> npt.NDArray[np.int64]:
    """Cluster of each maximum (-1 on the domain's border), clusters numbered 0.. .

    The clusters are the connected components of the interior maxima's discs of diameter
    ``merge_radius``.
    """
    h, w = shape
    on_border = (fx == 0) | (fx == w - 1) | (fy == 0) | (fy == h - 1)
    mask = np.zeros((h, w), np.uint8)
    mask[fy[~on_border], fx[~on_border]] = 1
    size = 2 * math.floor(merge_radius / 2.0) + 1
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
    _, comp = cv2.connectedComponents(cv2.dilate(mask, disc), connectivity=8)
    out: npt.NDArray[np.int64] = np.where(on_border, -1, comp[fy, fx].astype(np.int64) - 1)
    return out  # components 1.. -> 0..


def _rank_goals(
    s_dom: npt.NDArray[np.float32],
    fixed: npt.NDArray[np.int64],
    end: npt.NDArray[np.int64],
    cluster: npt.NDArray[np.int64],
) -> tuple[npt.NDArray[np.int64], ...]:
    """Find the region of each cluster, and order the goals by region size (largest first).

    Returns ``rank`` (goal of each cluster, ``rank[-1] = -1`` for no cluster), ``order``
    (clusters by rank), ``region_c`` (cluster of each domain pixel's region), ``sizes_c``
    (region size of each cluster) and ``top`` (the highest maximum of each cluster).
    """
    n_clusters = int(cluster.max(initial=-1)) + 1
    max_of = np.full(len(s_dom), -1, dtype=np.int64)
    max_of[fixed] = np.arange(len(fixed))
    region_c = cluster[max_of[end]]
    sizes_c = np.bincount(region_c[region_c >= 0], minlength=n_clusters)
    inner = np.flatnonzero(cluster >= 0)
    by_height = inner[np.lexsort((-s_dom[fixed[inner]], cluster[inner]))]
    _, first = np.unique(cluster[by_height], return_index=True)
    top = fixed[by_height[first]]  # the highest maximum of each cluster (clusters 0..n-1)
    order = np.lexsort((np.arange(n_clusters), -sizes_c))
    rank = np.empty(n_clusters + 1, dtype=np.int64)
    rank[order] = np.arange(n_clusters)
    rank[-1] = -1  # cluster -1: no goal
    return rank, order, region_c, sizes_c, top
