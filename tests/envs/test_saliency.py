import copy

import cv2
import numpy as np
import pytest

from smembed.envs import default_image
from smembed.envs.saliency import (
    DIRECTIONS,
    compute_scene,
    filter_bank,
    gaussian_kernels,
    get_scene,
)

SIGMA = 13 / 3


@pytest.fixture(scope="module")
def scene():
    return get_scene(default_image(), 28, SIGMA, 5.0)


def _blobs(shape, centres, widths):
    yy, xx = np.mgrid[0 : shape[0], 0 : shape[1]]
    img = np.zeros(shape)
    for (x, y), w in zip(centres, widths, strict=True):
        img += np.exp(-((xx - x) ** 2 + (yy - y) ** 2) / (2 * w**2))
    return np.rint(40 + 180 * img / img.max()).astype(np.uint8)


def test_directions_are_unit_and_clockwise_from_north():
    np.testing.assert_allclose(np.linalg.norm(DIRECTIONS, axis=1), 1.0)
    assert DIRECTIONS[[0, 4, 8, 12]].tolist() == [[0, -1], [1, 0], [0, 1], [-1, 0]]
    angles = np.degrees(np.arctan2(DIRECTIONS[:, 0], -DIRECTIONS[:, 1])) % 360
    np.testing.assert_allclose(angles, np.arange(16) * 22.5, atol=1e-9)


def test_kernels_differentiate_the_smoothed_image():
    g, d = gaussian_kernels(2.0)
    assert len(g) == 2 * 6 + 1 and g.sum() == pytest.approx(1.0)
    # correlating a ramp with d gives its slope, for any slope
    ramp = 3.0 * np.arange(40, dtype=np.float64)
    out = np.correlate(ramp, d, mode="valid")
    np.testing.assert_allclose(out, 3.0, rtol=1e-12)


def test_filter_bank_matches_the_steered_field(scene):
    # filter2D with bank[k] (what the eye computes) equals DIRECTIONS[k] . (grad_x, grad_y)
    img = scene.image.astype(np.float32)
    bank = filter_bank(SIGMA)
    for k in (0, 3, 7, 10):
        direct = cv2.filter2D(img, cv2.CV_32F, bank[k], borderType=cv2.BORDER_REFLECT)
        steered = DIRECTIONS[k, 0] * scene.grad_x + DIRECTIONS[k, 1] * scene.grad_y
        np.testing.assert_allclose(direct[20:-20, 20:-20], steered[20:-20, 20:-20], atol=1e-3)


def test_single_blob_gives_one_goal_at_its_peak():
    img = _blobs((80, 110), [(61, 37)], [12])
    sc = compute_scene(img, 15, 2.0, 5.0)
    assert sc.n_goals == 1
    np.testing.assert_allclose(sc.goals[0], (61, 37), atol=1)
    inside = sc.region_map[sc.region_map >= 0]
    assert inside.size > 0.9 * np.count_nonzero(sc.ascent_end >= 0)


def test_goals_are_ordered_by_region_size():
    # the blob at x = 30 collects everything left of about x = 55: the larger region
    img = _blobs((60, 100), [(30, 30), (80, 30)], [8, 8])
    sc = compute_scene(img, 9, 4 / 3, 5.0)
    assert sc.n_goals == 2
    np.testing.assert_allclose(sc.goals, [(30, 30), (80, 30)], atol=1)
    assert sc.region_sizes[0] > sc.region_sizes[1]
    assert sc.region_sizes.tolist() == np.bincount(sc.region_map[sc.region_map >= 0]).tolist()


def test_ascent_from_any_region_pixel_ends_at_its_goal(scene):
    rng = np.random.default_rng(0)
    ys, xs = np.nonzero(scene.region_map >= 0)
    pick = rng.choice(len(xs), 300, replace=False)
    w = scene.image.shape[1]
    s = scene.smoothed.reshape(-1)
    nxt = scene.next_pixel.reshape(-1)
    maxima = {int(y) * w + int(x): i for i, (x, y) in enumerate(scene.maxima.astype(int))}
    for x, y in zip(xs[pick], ys[pick], strict=True):
        p = int(y) * w + int(x)
        path = [p]
        while nxt[p] != p:
            assert s[nxt[p]] >= s[p]  # an ascent (flat only across plateaus)
            p = int(nxt[p])
            path.append(p)
            assert len(path) < 2000
        assert p == scene.ascent_end[y, x]
        assert scene.maxima_goal[maxima[p]] == scene.region_map[y, x]


def test_each_goal_is_the_highest_maximum_of_its_cluster(scene):
    s = scene.smoothed
    for g, (gx, gy) in enumerate(scene.goals.astype(int)):
        members = scene.maxima[scene.maxima_goal == g].astype(int)
        assert len(members) >= 1
        assert s[gy, gx] == s[members[:, 1], members[:, 0]].max()
        assert scene.region_map[gy, gx] == g


def test_border_maxima_belong_to_no_goal():
    ramp = np.tile(np.linspace(10, 240, 90), (60, 1)).astype(np.uint8)  # brighter to the right
    sc = compute_scene(ramp, 9, 4 / 3, 5.0)
    assert sc.n_goals == 0 and len(sc.maxima) > 0
    assert np.all(sc.maxima_goal == -1) and np.all(sc.region_map == -1)
    assert np.all(sc.maxima[:, 0] == sc.pose_high[0])


def test_larger_merge_radius_never_adds_goals(scene):
    more = compute_scene(scene.image, 28, SIGMA, 1.0)
    fewer = compute_scene(scene.image, 28, SIGMA, 25.0)
    assert fewer.n_goals < scene.n_goals <= more.n_goals


def test_scene_is_cached_shared_and_read_only(scene):
    assert get_scene(default_image(), 28, SIGMA, 5.0) is scene
    assert get_scene(default_image(), 28, SIGMA, 6.0) is not scene
    assert copy.deepcopy(scene) is scene and copy.copy(scene) is scene
    with pytest.raises(ValueError, match="read-only"):
        scene.region_map[0, 0] = 3


def test_responses_reject_wrong_shapes(scene):
    with pytest.raises(ValueError, match=r"eyes must have shape \(n, 28, 28\)"):
        scene.responses(np.zeros((2, 27, 27, 1)))


def test_saturated_plateau_is_one_goal():
    # a flat-topped (saturated) blob on a flat background: plateaus both
    img = np.minimum(_blobs((70, 90), [(45, 35)], [14]), 180)
    sc = compute_scene(img, 9, 4 / 3, 5.0)
    assert sc.n_goals == 1
    top = sc.smoothed == sc.smoothed[35, 45]
    gx, gy = sc.goals[0].astype(int)
    assert top[gy, gx] and sc.region_sizes[0] == np.count_nonzero(sc.ascent_end >= 0)
