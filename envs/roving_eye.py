"""RovingEye-v0: the paper's second domain, a small eye that moves over a natural image."""

from __future__ import annotations

import math
import os
from enum import IntEnum
from typing import Any, SupportsFloat, cast

import cv2
import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from smembed._checks import Bool, Int, OneOf, ParameterError, Real, check
from smembed.envs.saliency import DIRECTIONS, N_DIRECTIONS, Scene, get_scene, kernel_radius

#: The default photograph (shipped inside scikit-learn) and the factor it is downscaled by.
DEFAULT_IMAGE = "china.jpg"
DEFAULT_SCALE = 0.5
#: The photographs that ship with scikit-learn (``sklearn.datasets.load_sample_image``).
SAMPLE_IMAGES = ("china.jpg", "flower.jpg")
ACTION_TYPES = ("discrete16", "continuous")
#: How :meth:`RovingEyeEnv.evaluation_starts` picks its starts (``eval_starts=``).
EVAL_STARTS = ("region", "gradient-reachable")


class EyeAction(IntEnum):
    """The 16 discrete moves, clockwise from north (``y`` grows downwards, as in images)."""

    N = 0
    NNE = 1
    NE = 2
    ENE = 3
    E = 4
    ESE = 5
    SE = 6
    SSE = 7
    S = 8
    SSW = 9
    SW = 10
    WSW = 11
    W = 12
    WNW = 13
    NW = 14
    NNW = 15


def default_image(name: str = DEFAULT_IMAGE, scale: float = DEFAULT_SCALE) -> npt.NDArray[np.uint8]:
    """Load a photograph that ships with scikit-learn, as a grayscale intensity image.

    Parameters
    ----------
    name : {"china.jpg", "flower.jpg"}
        One of :func:`sklearn.datasets.load_sample_image`'s images (427 x 640 RGB).
    scale : float
        Resize factor (OpenCV ``INTER_AREA``). The default 0.5 gives 214 x 320 pixels: the regions
        of attraction are then a few thousand pixels, and the goals take tens of milliseconds.

    Returns
    -------
    ndarray of uint8, shape (H, W)
    """
    from sklearn.datasets import load_sample_image

    gray = cv2.cvtColor(load_sample_image(name), cv2.COLOR_RGB2GRAY)
    if scale != 1.0:
        gray = cv2.resize(gray, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(gray)


def load_image(image: Any) -> npt.NDArray[np.uint8]:
    """Validate ``image`` and return it as a uint8 intensity image.

    Parameters
    ----------
    image : None, str, os.PathLike or ndarray
        ``None``: :func:`default_image`. A path: read by OpenCV as grayscale. A name of
        :data:`SAMPLE_IMAGES` that is not a file: that scikit-learn photograph, as
        :func:`default_image` loads it (grayscale, half size). An array of shape
        (H, W), (H, W, 1) or (H, W, 3) (RGB): uint8, or floating point with values in [0, 1]
        (scaled by 255 and rounded).

    Returns
    -------
    ndarray of uint8, shape (H, W)
    """
    if image is None:
        return default_image()
    if isinstance(image, (str, os.PathLike)):
        path = os.fspath(image)
        if os.path.isdir(path):
            raise IsADirectoryError(
                f"image must be an image file or one of {list(SAMPLE_IMAGES)}; {path!r} is a "
                "directory."
            )
        if not os.path.isfile(path):
            if path in SAMPLE_IMAGES:
                return default_image(path)
            raise FileNotFoundError(
                f"image must be an image file or one of {list(SAMPLE_IMAGES)}; no file {path!r}."
            )
        read = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
        if read is None:
            raise ValueError(f"image file {path!r} could not be decoded by OpenCV.")
        return np.ascontiguousarray(read)
    if not isinstance(image, np.ndarray):
        raise TypeError(f"image must be None, a path or a numpy array; got {type(image).__name__}.")
    a = image
    if not (a.ndim == 2 or (a.ndim == 3 and a.shape[2] in (1, 3))):
        raise ValueError(f"image must have shape (H, W), (H, W, 1) or (H, W, 3); got {a.shape}.")
    if np.issubdtype(a.dtype, np.floating):
        if not np.all(np.isfinite(a)):
            raise ValueError("image must not contain NaN or infinite values.")
        lo, hi = (float(a.min()), float(a.max())) if a.size else (0.0, 0.0)
        if lo < 0.0 or hi > 1.0:
            raise ValueError(
                f"a floating-point image must have values in [0, 1]; got values in [{lo}, {hi}]."
            )
        a = np.rint(a * 255.0).astype(np.uint8)
    elif a.dtype != np.uint8:
        raise ValueError(
            f"image dtype must be uint8 or floating point; got {a.dtype}. "
            "Convert it, e.g. image.astype(np.uint8)."
        )
    if a.ndim == 3:
        a = (
            a[..., 0]
            if a.shape[2] == 1
            else cv2.cvtColor(np.ascontiguousarray(a), cv2.COLOR_RGB2GRAY)
        )
    return np.ascontiguousarray(a)


def _is_int(v: Any) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def _positive(name: str, v: Any) -> float:
    return float(check(name, v, Real(0, low_open=True)))


_UNKNOWN = -2  # reach_steps not computed yet


class _Starts:
    """Start candidates (read-only), shared between copies like the scene."""

    def __init__(self, pixels: npt.NDArray[np.float64]) -> None:
        pixels.flags.writeable = False
        self.pixels = pixels
        self.poses: list[tuple[float, float]] = [(float(x), float(y)) for x, y in pixels]

    def __deepcopy__(self, memo: dict[int, Any]) -> _Starts:
        return self


def _goal_index(goal: Any, n_goals: int) -> int:
    if goal == "largest" and isinstance(goal, str):
        return 0
    if not _is_int(goal) or not 0 <= goal < n_goals:
        raise ValueError(f"goal must be 'largest' or an int in [0, {n_goals - 1}]; got {goal!r}.")
    return int(goal)


def gradient_rollout(
    scene: Scene,
    starts: npt.ArrayLike,
    step_size: float,
    goal: npt.ArrayLike,
    goal_radius: float,
    max_steps: int,
) -> npt.NDArray[np.int64]:
    """Run the 16-way gradient policy from many starts at once, exactly as the environment would.

    Each step samples every active eye with ``cv2.getRectSubPix`` (as :meth:`RovingEyeEnv.step`),
    moves ``step_size`` pixels in the direction of the strongest filter response
    (:meth:`Scene.responses`), keeps the pose in the pose domain and stops within ``goal_radius``
    of ``goal``.

    Parameters
    ----------
    scene : Scene
    starts : array-like of shape (n, 2)
        ``(x, y)`` start poses inside the pose domain.
    step_size, goal_radius : float
    goal : array-like of shape (2,)
    max_steps : int

    Returns
    -------
    ndarray of int, shape (n,)
        Steps taken to come within ``goal_radius`` of the goal; -1 if not within ``max_steps``.

    Notes
    -----
    The policy is deterministic and its move depends on the pose alone, so an eye that comes
    back to the pose it had two moves earlier (within 1e-9 px) bounces between the two poses
    for ever: it is stopped there with -1, which is what ``max_steps`` moves would give. That
    2-cycle is how the policy fails inside a region of attraction (``docs/roving-eye.md``): a
    ridge narrower than one move, crossed by opposite moves whose along-ridge part the 16
    directions round away.
    """
    pos = np.array(starts, dtype=np.float64).reshape(-1, 2)
    before = np.full_like(pos, np.nan)  # each eye's pose one move earlier
    gx, gy = (float(v) for v in np.asarray(goal, dtype=np.float64))
    lo, hi = scene.pose_low, scene.pose_high
    moves = step_size * DIRECTIONS
    e = scene.eye_size
    off = (e - 1) / 2 - e // 2
    image = scene.image

    def dist(p: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        dx, dy = p[:, 0] - gx, p[:, 1] - gy
        return np.sqrt(dx * dx + dy * dy)

    steps = np.where(dist(pos) <= goal_radius, 0, -1)
    active = np.flatnonzero(steps < 0)
    for t in range(1, max_steps + 1):
        if active.size == 0:
            break
        p = pos[active]
        eyes = np.stack([cv2.getRectSubPix(image, (e, e), (x + off, y + off)) for x, y in p])
        k = scene.gradient_directions(eyes)
        q = np.minimum(np.maximum(p + moves[k], lo), hi)
        pos[active] = q
        reached = dist(q) <= goal_radius
        steps[active[reached]] = t
        bouncing = np.all(np.abs(q - before[active]) < 1e-9, axis=1)
        before[active] = p
        active = active[~(reached | bouncing)]
    return steps


def _check_options(
    render_modes: list[str], action_type: str, ballistic: Any, render_mode: str | None
) -> None:
    """Validate the action type, ``ballistic`` and the render mode (one-line errors)."""
    check("action_type", action_type, OneOf(ACTION_TYPES))
    check("ballistic", ballistic, Bool())
    if ballistic and action_type != "continuous":
        raise ValueError(
            "ballistic=True needs action_type='continuous' (one jump of any length); "
            f"got action_type={action_type!r}."
        )
    check("render_mode", render_mode, OneOf((*render_modes, None)))


def load_scene(
    image: Any, eye_size: Any, sigma: float | None = None, merge_radius: float = 5.0
) -> Scene:
    """Load ``image``, validate the eye and filter sizes, and return its (cached) scene.

    Parameters
    ----------
    image : None, str, os.PathLike or ndarray
        See :func:`load_image`.
    eye_size : int
        In [3, min(H, W)].
    sigma : float, optional
        Filter scale; default ``((eye_size - 1) // 2) / 3``, the widest that fits in the eye.
    merge_radius : float, default=5.0

    Returns
    -------
    Scene
        From :func:`envs.saliency.get_scene`, with at least one goal.
    """
    img = load_image(image)
    h, w = img.shape
    if img.size and img.min() == img.max():
        raise ValueError(
            f"image is constant (every pixel is {img.flat[0]}): it has no perceptual goal."
        )
    if not _is_int(eye_size) or not 3 <= eye_size <= min(h, w):
        raise ValueError(
            f"eye_size must be an int in [3, {min(h, w)}] (the image is {h} x {w}); "
            f"got {eye_size!r}."
        )
    widest = ((int(eye_size) - 1) // 2) / 3.0
    sigma = widest if sigma is None else _positive("sigma", sigma)
    if 2 * kernel_radius(sigma) + 1 > eye_size:
        raise ValueError(
            f"sigma must be in (0, {widest:.4g}] so that the directional filters "
            f"(2 ceil(3 sigma) + 1 pixels wide) fit inside an eye of {eye_size}; got {sigma!r}."
        )
    scene = get_scene(img, int(eye_size), sigma, _positive("merge_radius", merge_radius))
    if scene.n_goals == 0:
        raise ValueError(
            "image has no perceptual goal: no local maximum of the smoothed intensity lies "
            "inside the pose domain (a constant or featureless image, or an eye as large as "
            "the image?)."
        )
    return scene


class RovingEyeEnv(gym.Env[npt.NDArray[np.uint8], Any]):
    """A small square eye that moves over a static natural image towards a perceptual goal.

    ## Description
    The ROVINGEYE domain of Stober, Miikkulainen & Kuipers, "Learning Geometry from Sensorimotor
    Experience" (ICDL 2011, section V.B). The agent sees only the pixels under its eye, an
    ``eye_size`` x ``eye_size`` window of a grayscale image; its pose is the continuous ``(x, y)``
    of the window's centre pixel (column ``x``, row ``y``; the window covers columns
    ``x - eye_size // 2 .. x - eye_size // 2 + eye_size - 1`` and rows likewise), sampled with
    sub-pixel accuracy (bilinear, ``cv2.getRectSubPix``). Its goal is *perceptual*, found from the
    image (:mod:`envs.saliency`): 16 directional derivative-of-Gaussian filters (scale ``sigma``)
    define a gradient policy, move in the direction of the strongest response; its ascent from
    every pixel ends at local maxima of the smoothed intensity, maxima within about
    ``merge_radius`` pixels of each other form one goal, and a goal's region of attraction is the
    set of pixels whose ascent ends there (``region_map``, ``region_sizes``, ``goals``; goals are
    ordered by region size, so goal 0 is the largest, the paper's choice). The filters fit inside
    the eye, so the gradient policy can be computed from the observation alone
    (:meth:`gradient_directions`).

    The pose is kept in the *pose domain* ``pose_low <= (x, y) <= pose_high`` (the eye's window
    inside the image): a move that would leave it is clipped to its border, per coordinate.

    ## Action Space
    ``action_type="discrete16"`` (default): ``Discrete(16)``, a move of ``step_size`` pixels in
    direction ``k`` (clockwise from north, 22.5 degrees apart: 0 N, 4 E, 8 S, 12 W; see
    :class:`EyeAction`). ``action_type="continuous"``: ``Box(-1, 1, (2,), float32)``, the move
    ``(dx, dy) = max_displacement * clip(action, -1, 1)``. The motor vector of an action
    (:meth:`motor_vectors`) is its commanded ``(dx, dy)``, also when the border clips the move.

    ## Observation Space
    ``Box(0, 255, (eye_size, eye_size, 1), uint8)``: the eye's pixels (bilinear, rounded). Smaller
    than SB3's ``CnnPolicy`` minimum of 36 x 36 at the default size: use ``MlpPolicy``.

    ## Starting State
    A pixel of the goal's region of attraction farther than ``goal_radius`` from the goal, uniform,
    drawn from ``self.np_random``. ``reset(options={"start": (x, y)})`` starts at any pose inside
    the image (clipped into the pose domain; outside the image raises ``ValueError``).

    ## Rewards
    Zero on every step except the last of an episode (termination or truncation), which pays
    ``r = 1 - d / D``: ``d`` is the distance from the eye to the goal after the step and ``D`` the
    diagonal of the pose domain, so ``r`` is in [0, 1] and 1 on the goal. A trajectory's *score*
    ``sum_t score_discount**t * r_t = score_discount**(T - 1) * r`` (``T`` actions,
    ``score_discount = 0.9``) is the paper's: a reward based on the final distance, discounted by
    the number of actions, so shorter paths score higher.

    ## Episode End
    Terminates when the eye is within ``goal_radius`` of the goal (``info["is_success"] = True``).
    Truncates after ``max_steps`` steps (100; the environment counts them itself, because the last
    step pays the reward: change the limit with ``max_steps=``, not with ``gym.make``'s
    ``max_episode_steps``, which would cut episodes without that reward). With ``ballistic=True``
    every episode is one jump: the first step terminates it (``info["is_success"]`` says whether
    it landed within ``goal_radius``), since no action follows a jump.

    ## Information
    ``reset`` and ``step`` return ``info`` with ``"pose"`` (a new float64 array ``[x, y]``, for
    evaluation only, never part of the observation), ``"distance_to_goal"`` (float, pixels) and
    ``"is_success"`` (bool, distance within ``goal_radius``).

    ## Arguments
    ```python
    import gymnasium as gym
    env = gym.make("smembed.envs:RovingEye-v0", image=None, eye_size=28, step_size=5.0,
                   action_type="discrete16", goal="largest", render_mode="rgb_array")
    jump = gym.make("smembed.envs:RovingEyeBallistic-v0")   # continuous, one jump per episode
    ```
    ``image``: ``None`` (the scikit-learn photograph ``china.jpg`` in grayscale at half size,
    214 x 320, :func:`default_image`), a path or an array (:func:`load_image`). ``eye_size``: int
    in [3, min(H, W)] (28: the paper's "?8x?8" lost a digit; 28 leaves room for filters of scale
    4.3 inside the eye). ``step_size``: pixels per discrete move (5, the paper's "?5px"; one move
    is then small against the default region of attraction, 90 pixels across). ``action_type``:
    ``"discrete16"`` or ``"continuous"``. ``ballistic``: one jump per episode (continuous only).
    ``max_displacement``: the largest continuous move per coordinate (default ``step_size``;
    ballistic: the larger side of the pose domain, so that any pose can jump to any other).
    ``goal``: ``"largest"`` or an index into ``goals``. ``goal_radius``: default ``step_size``
    (the gradient policy oscillates around a maximum with an amplitude of up to one move).
    ``max_steps``: 100 (the gradient policy needs at most about 30 moves from the default
    region). ``sigma``: filter scale, default ``((eye_size - 1) // 2) / 3`` (the widest that fits
    in the eye). ``merge_radius``: 5.0. ``render_mode``: ``"rgb_array"``. ``render_scale``: pixels
    per image pixel in frames (2). ``eval_starts``: how :meth:`evaluation_starts` samples,
    ``"region"`` (uniform over the region of attraction, the paper's "random points of the
    region") or ``"gradient-reachable"`` (only the region's pixels from which the 16-way gradient
    policy arrives; a selection that favours that policy).

    ## Version History
    * v0: initial version.

    Sensorimotor protocol (what :mod:`embedding` uses): ``info["pose"]``, ``reset`` with
    ``options["start"]``, :meth:`motor_vectors`, :meth:`evaluation_starts`, ``score_discount``.
    The goals, regions and filter responses live in ``scene`` (:class:`envs.saliency.Scene`),
    shared between copies and cached per image.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 8}  # noqa: RUF012
    score_discount: float = 0.9

    def __init__(
        self,
        image: Any = None,
        eye_size: int = 28,
        step_size: float = 5.0,
        action_type: str = "discrete16",
        ballistic: bool = False,
        max_displacement: float | None = None,
        goal: int | str = "largest",
        goal_radius: float | None = None,
        max_steps: int = 100,
        sigma: float | None = None,
        merge_radius: float = 5.0,
        render_mode: str | None = None,
        render_scale: int = 2,
        eval_starts: str = "region",
    ) -> None:
        _check_options(self.metadata["render_modes"], action_type, ballistic, render_mode)
        if eval_starts not in EVAL_STARTS:
            raise ValueError(f"eval_starts must be one of {EVAL_STARTS}; got {eval_starts!r}.")
        self.eval_starts = eval_starts
        check("render_scale", render_scale, Int(low=1))
        check("max_steps", max_steps, Int(low=1))
        self.scene: Scene = load_scene(image, eye_size, sigma, merge_radius)
        sc = self.scene
        self.step_size = _positive("step_size", step_size)
        self.goal_radius = (
            self.step_size if goal_radius is None else _positive("goal_radius", goal_radius)
        )
        self.goal_index = _goal_index(goal, sc.n_goals)
        self.goal: npt.NDArray[np.float64] = sc.goals[self.goal_index]

        self.eye_size = int(eye_size)
        self.action_type = action_type
        self.ballistic = bool(ballistic)
        self.max_steps = int(max_steps)
        self.render_mode = render_mode
        self.render_scale = int(render_scale)
        span = sc.pose_high - sc.pose_low
        self.diagonal = float(np.hypot(*span))
        if max_displacement is None:
            max_displacement = float(span.max()) if ballistic else self.step_size
        self.max_displacement = _positive("max_displacement", max_displacement)

        self.observation_space = spaces.Box(0, 255, (self.eye_size, self.eye_size, 1), np.uint8)
        self.action_space: spaces.Space[Any]
        if action_type == "discrete16":
            self.action_space = spaces.Discrete(N_DIRECTIONS)
        else:
            self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.motor_table: npt.NDArray[np.float64] = self.step_size * DIRECTIONS
        self.motor_table.flags.writeable = False

        # Hot-path values as Python objects: a step is a few float operations and one window.
        self._moves: list[tuple[float, float]] = [(float(a), float(b)) for a, b in self.motor_table]
        self._lo = (float(sc.pose_low[0]), float(sc.pose_low[1]))
        self._hi = (float(sc.pose_high[0]), float(sc.pose_high[1]))
        self._gxy = (float(self.goal[0]), float(self.goal[1]))
        self._off = (self.eye_size - 1) / 2 - self.eye_size // 2
        self._patch = (self.eye_size, self.eye_size)
        self._shape = (self.eye_size, self.eye_size, 1)
        self._candidates = self._start_pixels()  # shared by copies, like the scene
        self.pose = self._candidates.poses[0]
        self.elapsed_steps = 0

    # -- derived, cached in the shared scene ---------------------------------------------------
    def _start_pixels(self) -> _Starts:
        key = ("starts", self.goal_index, self.goal_radius)
        starts = self.scene.memo.get(key)
        if starts is None:
            px = self.scene.region_pixels(self.goal_index).astype(np.float64)
            far = np.hypot(*(px - self.goal).T) > self.goal_radius
            if not far.any():
                raise ValueError(
                    f"goal {self.goal_index}'s region of attraction has no pixel farther than "
                    f"goal_radius={self.goal_radius} from the goal; choose another goal or a "
                    "smaller goal_radius."
                )
            starts = _Starts(px[far])
            self.scene.memo[key] = starts
        return starts

    @property
    def _starts(self) -> npt.NDArray[np.float64]:
        return self._candidates.pixels

    def reach_steps(self, index: npt.ArrayLike | None = None) -> npt.NDArray[np.int64]:
        """Count the moves the 16-way gradient policy needs from start candidates to the goal.

        The candidates are the pixels of the goal's region of attraction farther than
        ``goal_radius`` from the goal, row-major. Results are computed on demand
        (:func:`gradient_rollout`) and memoised in the shared scene.

        Parameters
        ----------
        index : array-like of int, optional
            Candidates to return (default: all of them, which runs every rollout once).

        Returns
        -------
        ndarray of int
            Moves to come within ``goal_radius``; -1 where the policy does not arrive within
            ``max_steps``.
        """
        key = ("reach", self.goal_index, self.goal_radius, self.step_size, self.max_steps)
        status = self.scene.memo.get(key)
        if status is None:
            status = np.full(len(self._starts), _UNKNOWN, dtype=np.int64)
            self.scene.memo[key] = status
        idx = np.arange(len(self._starts)) if index is None else np.asarray(index, dtype=np.int64)
        todo = np.unique(idx[status[idx] == _UNKNOWN])
        if todo.size:
            status[todo] = gradient_rollout(
                self.scene,
                self._starts[todo],
                self.step_size,
                self.goal,
                self.goal_radius,
                self.max_steps,
            )
        out: npt.NDArray[np.int64] = status[idx].copy()
        return out

    @property
    def start_candidates(self) -> npt.NDArray[np.float64]:
        """Pixels of the goal's region farther than ``goal_radius`` from the goal; (n, 2), (x, y).

        Random resets draw from them; :meth:`reach_steps` and :meth:`evaluation_starts` index
        them.
        """
        return self._starts

    @property
    def goals(self) -> npt.NDArray[np.float64]:
        """``(x, y)`` of every goal, largest region first; shape (n_goals, 2)."""
        return self.scene.goals

    @property
    def region_map(self) -> npt.NDArray[np.int64]:
        """Goal index of every pixel's region of attraction (-1: none); shape (H, W)."""
        return self.scene.region_map

    @property
    def region_sizes(self) -> npt.NDArray[np.int64]:
        """Pixels in each goal's region of attraction; shape (n_goals,)."""
        return self.scene.region_sizes

    @property
    def image(self) -> npt.NDArray[np.uint8]:
        """The intensity image; shape (H, W)."""
        return self.scene.image

    # -- gymnasium API -------------------------------------------------------------------------
    def _observe(self) -> npt.NDArray[np.uint8]:
        x, y = self.pose
        o = self._off
        eye = cv2.getRectSubPix(self.scene.image, self._patch, (x + o, y + o))
        return cast("npt.NDArray[np.uint8]", eye.reshape(self._shape))

    def _distance(self) -> float:
        dx, dy = self.pose[0] - self._gxy[0], self.pose[1] - self._gxy[1]
        return math.sqrt(dx * dx + dy * dy)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.uint8], dict[str, Any]]:
        """Start at a random pixel of the goal's region, or at ``options["start"]``."""
        super().reset(seed=seed)
        start = None if options is None else options.get("start")
        if start is None:
            # floor(u * n) is a uniform index (a scalar random() is 5x cheaper than integers())
            poses = self._candidates.poses
            self.pose = poses[int(self.np_random.random() * len(poses))]
        else:
            self.pose = self._check_start(start)
        self.elapsed_steps = 0
        d = self._distance()
        info = {
            "pose": np.array(self.pose),
            "distance_to_goal": d,
            "is_success": d <= self.goal_radius,
        }
        return self._observe(), info

    def _check_start(self, start: Any) -> tuple[float, float]:
        try:
            x, y = start
            x, y = float(x), float(y)
        except (TypeError, ValueError):
            x = y = math.nan
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"start must be a finite (x, y) pair; got {start!r}.")
        h, w = self.scene.image.shape
        if not (0 <= x <= w - 1 and 0 <= y <= h - 1):
            raise ValueError(
                f"start must lie inside the image, 0 <= x <= {w - 1} and 0 <= y <= {h - 1}; "
                f"got {start!r}."
            )
        lo, hi = self._lo, self._hi
        return min(max(x, lo[0]), hi[0]), min(max(y, lo[1]), hi[1])

    def step(
        self, action: Any
    ) -> tuple[npt.NDArray[np.uint8], SupportsFloat, bool, bool, dict[str, Any]]:
        """Move the eye (clipped to the pose domain); an episode's last step pays the reward."""
        if self.action_type == "discrete16":
            if not self.action_space.contains(action):
                raise ParameterError("action", f"an int in [0, {N_DIRECTIONS - 1}]", action)
            dx, dy = self._moves[int(action)]
        else:
            try:
                a = np.asarray(action, dtype=np.float64)
            except (TypeError, ValueError):
                a = np.full(0, np.nan)
            if a.shape != (2,) or not np.all(np.isfinite(a)):
                raise ParameterError("action", "a finite array of shape (2,)", action)
            a0, a1 = float(a[0]), float(a[1])
            m = self.max_displacement
            dx, dy = m * min(max(a0, -1.0), 1.0), m * min(max(a1, -1.0), 1.0)
        x, y = self.pose
        lo, hi = self._lo, self._hi
        self.pose = (min(max(x + dx, lo[0]), hi[0]), min(max(y + dy, lo[1]), hi[1]))
        self.elapsed_steps += 1
        d = self._distance()
        success = d <= self.goal_radius
        terminated = success or self.ballistic
        truncated = not terminated and self.elapsed_steps >= self.max_steps
        reward = 1.0 - d / self.diagonal if terminated or truncated else 0.0
        info = {"pose": np.array(self.pose), "distance_to_goal": d, "is_success": success}
        return self._observe(), reward, terminated, truncated, info

    # -- batch protocol (embedding.protocol): many eyes at once, no copies ----------------------
    def _observe_batch(self, poses: npt.NDArray[np.float64]) -> npt.NDArray[np.uint8]:
        o, image, patch = self._off, self.scene.image, self._patch
        out = np.empty((len(poses), *self._shape), dtype=np.uint8)
        for i, (x, y) in enumerate(poses.tolist()):
            out[i, :, :, 0] = cv2.getRectSubPix(image, patch, (x + o, y + o))
        return out

    def _distances(self, poses: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        dx, dy = poses[:, 0] - self._gxy[0], poses[:, 1] - self._gxy[1]
        return np.sqrt(dx * dx + dy * dy)

    def reset_batch(
        self, starts: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
        """``reset(options={"start": s})`` for every ``s`` of ``starts`` at once.

        Parameters
        ----------
        starts : array-like of shape (n, 2)
            ``(x, y)`` inside the image (clipped into the pose domain, as :meth:`reset` does).

        Returns
        -------
        observations : ndarray of uint8, shape (n, eye_size, eye_size, 1)
        poses : ndarray of shape (n, 2)
            ``info["pose"]`` of each reset.
        success : ndarray of bool, shape (n,)
            ``info["is_success"]``.
        """
        p = np.array([self._check_start(s) for s in np.asarray(starts, dtype=np.float64)])
        p = p.reshape(-1, 2)
        return self._observe_batch(p), p, self._distances(p) <= self.goal_radius

    def step_batch(
        self, poses: npt.ArrayLike, actions: npt.ArrayLike, elapsed: npt.ArrayLike
    ) -> tuple[
        npt.NDArray[np.uint8],
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
    ]:
        """:meth:`step` for many eyes at once, each given by its pose and step count.

        The same floating-point operations as :meth:`step`, so the results are equal exactly.

        Parameters
        ----------
        poses : array-like of shape (n, 2)
            ``(x, y)`` of each eye, inside the pose domain (as ``info["pose"]`` gave it).
        actions : array-like, shape (n,) (``discrete16``) or (n, 2) (``continuous``)
        elapsed : array-like of int, shape (n,)
            Steps each eye has taken before this one (for the ``max_steps`` truncation).

        Returns
        -------
        observations, poses, rewards, terminated, truncated, success
            Arrays of length ``n``: what ``step`` returns from each eye's state, with
            ``info["pose"]`` and ``info["is_success"]`` as ``poses`` and ``success``.
        """
        p = np.asarray(poses, dtype=np.float64).reshape(-1, 2)
        if self.action_type == "discrete16":
            k = np.asarray(actions).reshape(-1)
            if k.size and (k.min() < 0 or k.max() >= N_DIRECTIONS):
                raise ValueError(
                    f"actions must be ints in 0..{N_DIRECTIONS - 1}; got {k.min()}..{k.max()}."
                )
            move = self.motor_table[k.astype(np.int64)]
        else:
            a = np.asarray(actions, dtype=np.float64).reshape(-1, 2)
            if not np.all(np.isfinite(a)):
                raise ValueError("actions must be finite.")
            move = self.max_displacement * np.clip(a, -1.0, 1.0)
        lo, hi = np.array(self._lo), np.array(self._hi)
        new = np.minimum(np.maximum(p + move, lo), hi)
        d = self._distances(new)
        success = d <= self.goal_radius
        terminated = success | self.ballistic
        steps = np.asarray(elapsed, dtype=np.int64).reshape(-1) + 1
        truncated = ~terminated & (steps >= self.max_steps)
        reward = np.where(terminated | truncated, 1.0 - d / self.diagonal, 0.0)
        return self._observe_batch(new), new, reward, terminated, truncated, success

    def render(self) -> npt.NDArray[np.uint8] | None:
        """Draw the image with the regions of attraction tinted, the goals and the eye's window."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode= to make.")
            return None
        k = self.render_scale
        frame = self._background().copy()
        x, y = self.pose
        lo = np.array([x, y]) - self.eye_size // 2
        p0 = (round(lo[0] * k), round(lo[1] * k))
        p1 = (
            round((lo[0] + self.eye_size) * k) - 1,
            round((lo[1] + self.eye_size) * k) - 1,
        )
        cv2.rectangle(frame, p0, p1, (230, 40, 40), max(1, k), lineType=cv2.LINE_AA)
        centre = (round((x + 0.5) * k), round((y + 0.5) * k))
        cv2.circle(frame, centre, max(2, k), (230, 40, 40), -1, lineType=cv2.LINE_AA)
        return frame

    def _background(self) -> npt.NDArray[np.uint8]:
        key = ("render", self.goal_index, self.goal_radius, self.render_scale)
        bg = self.scene.memo.get(key)
        if bg is None:
            bg = render_regions(self.scene, self.goal_index, self.goal_radius, self.render_scale)
            bg.flags.writeable = False
            self.scene.memo[key] = bg
        return bg

    # -- sensorimotor protocol -----------------------------------------------------------------
    def motor_vectors(self, actions: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Commanded displacement of each action.

        Parameters
        ----------
        actions : array-like
            ``discrete16``: ints of shape (n,). ``continuous``: floats of shape (n, 2).

        Returns
        -------
        ndarray of shape (n, 2)
            ``(dx, dy)`` in pixels: ``step_size * DIRECTIONS[a]``, or
            ``max_displacement * clip(a, -1, 1)``.
        """
        a = np.asarray(actions)
        if self.action_type == "discrete16":
            a = a.reshape(-1)
            if a.size and (not np.issubdtype(a.dtype, np.integer) and not np.all(a == np.round(a))):
                raise ValueError(f"actions must be ints in 0..{N_DIRECTIONS - 1}; got {a!r}.")
            if a.size and (a.min() < 0 or a.max() >= N_DIRECTIONS):
                raise ValueError(
                    f"actions must be in 0..{N_DIRECTIONS - 1}; got values {a.min()}..{a.max()}."
                )
            return self.motor_table[a.astype(np.int64)]
        a = a.astype(np.float64).reshape(-1, 2) if a.size else np.zeros((0, 2))
        if not np.all(np.isfinite(a)):
            raise ValueError("actions must be finite.")
        return self.max_displacement * np.clip(a, -1.0, 1.0)

    def evaluation_starts(
        self, n: int | None = None, rng: np.random.Generator | None = None
    ) -> npt.NDArray[np.float64]:
        """Start poses sampled in the goal's region of attraction.

        ``eval_starts="region"`` (default): distinct pixels of the region farther than
        ``goal_radius`` from the goal (:attr:`start_candidates`), uniform, whatever any policy
        does from them. ``eval_starts="gradient-reachable"``: only the candidates from which the
        16-way gradient policy (:func:`gradient_rollout`, ``step_size`` moves) arrives within
        ``max_steps``. The pixel-grid ascent that defines the region and the policy's moves
        disagree: on ridges narrower than one move the policy bounces between two poses
        (about 5 % of the default region, half of ``flower.jpg``'s; ``docs/roving-eye.md``), so
        this filter selects the starts the gradient policy finishes from; it is drawn by
        rejection (candidates in a random order, the first ``n`` the policy finishes from,
        :meth:`reach_steps`), so only about ``n`` rollouts run. The candidates do not depend on
        ``action_type``, so discrete, continuous and ballistic environments on the same image,
        ``eval_starts`` and ``rng`` share their evaluation starts.

        Parameters
        ----------
        n : int, optional
            Number of distinct poses (default 100, or all candidates if fewer).
        rng : numpy.random.Generator, optional
            Generator for the sample; defaults to the env's ``np_random``.

        Returns
        -------
        ndarray of shape (n, 2)
            Integer-valued ``(x, y)`` poses as floats, row-major.
        """
        check("n", n, Int(low=1, none=True))
        want = 100 if n is None else int(n)
        rng = self.np_random if rng is None else rng
        if self.eval_starts == "region":
            if n is not None and want > len(self._starts):
                raise ValueError(f"n must be an int in [1, {len(self._starts)}]; got {n!r}.")
            pick = rng.permutation(len(self._starts))[: min(want, len(self._starts))]
            return self._starts[np.sort(pick)]
        # Rejection sampling in a random order: a uniform sample of the candidates the gradient
        # policy finishes from, running only about n rollouts instead of one per region pixel.
        order = rng.permutation(len(self._starts))
        chosen: list[npt.NDArray[np.int64]] = []
        found, i = 0, 0
        while found < want and i < len(order):
            batch = order[i : i + max(64, 2 * (want - found))]
            ok = batch[self.reach_steps(batch) > 0][: want - found]
            chosen.append(ok)
            found, i = found + len(ok), i + len(batch)
        if found == 0:
            raise ValueError(
                f"the gradient policy reaches goal {self.goal_index} from none of its region's "
                f"pixels within max_steps={self.max_steps}: there is no evaluation start."
            )
        if n is not None and found < want:
            n_ok = int(np.count_nonzero(self.reach_steps() > 0))
            raise ParameterError("n", f"an int in [1, {n_ok}]", n)
        return self._starts[np.sort(np.concatenate(chosen))]

    def gradient_directions(self, observations: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """Give the gradient policy's move: the strongest of the 16 directional filters of each eye.

        Parameters
        ----------
        observations : array-like of uint8, shape (n, eye_size, eye_size, 1)

        Returns
        -------
        ndarray of int, shape (n,)
            Direction index (a ``discrete16`` action) computed from the pixels alone.
        """
        return self.scene.gradient_directions(np.asarray(observations))

    def distances_to_goal(self, poses: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Euclidean distance from each ``(x, y)`` pose to the goal; shape (n,)."""
        p = np.asarray(poses, dtype=np.float64).reshape(-1, 2)
        return np.hypot(p[:, 0] - self.goal[0], p[:, 1] - self.goal[1])


def _palette(n: int) -> npt.NDArray[np.uint8]:
    hues = (np.arange(n) * 0.618034 % 1.0 * 180).astype(np.uint8)
    hsv = np.stack([hues, np.full(n, 150, np.uint8), np.full(n, 230, np.uint8)], axis=1)
    return cv2.cvtColor(hsv[None], cv2.COLOR_HSV2RGB)[0]


def render_regions(
    scene: Scene, goal: int, goal_radius: float, scale: int = 1
) -> npt.NDArray[np.uint8]:
    """Picture of the scene: regions of attraction tinted, goals marked, the chosen one circled.

    Parameters
    ----------
    scene : Scene
    goal : int
        The highlighted goal (its region drawn stronger and outlined, a circle of ``goal_radius``).
    goal_radius : float
    scale : int
        Output pixels per image pixel.

    Returns
    -------
    ndarray of uint8, shape (H * scale, W * scale, 3)
        RGB. Pixels outside the pose domain or in no region are shown in gray.
    """
    gray = cv2.cvtColor(scene.image, cv2.COLOR_GRAY2RGB).astype(np.float32)
    region = scene.region_map
    colours = _palette(max(scene.n_goals, 1)).astype(np.float32)
    tint = colours[np.maximum(region, 0)]
    alpha = np.where(region >= 0, 0.35, 0.0)[..., None]
    chosen = region == goal
    alpha[chosen] = 0.6
    tint[chosen] = (220, 40, 40)
    out = (gray * (1 - alpha) + tint * alpha).astype(np.uint8)
    if scale > 1:
        out = cv2.resize(out, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    out = np.ascontiguousarray(out)
    mask = cv2.resize(
        chosen.astype(np.uint8), (out.shape[1], out.shape[0]), interpolation=cv2.INTER_NEAREST
    )
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(out, contours, -1, (255, 255, 255), 1)
    for i, (gx, gy) in enumerate(scene.goals):
        c = (round((gx + 0.5) * scale), round((gy + 0.5) * scale))
        if i == goal:
            cv2.circle(
                out,
                c,
                round(goal_radius * scale),
                (40, 220, 60),
                max(1, scale // 2 + 1),
                lineType=cv2.LINE_AA,
            )
            cv2.circle(out, c, max(2, scale), (40, 220, 60), -1, lineType=cv2.LINE_AA)
        else:
            cv2.circle(out, c, max(1, scale), (255, 255, 255), -1, lineType=cv2.LINE_AA)
    return out
