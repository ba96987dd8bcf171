import numpy as np
import pytest
import scipy.spatial

from smembed.embedding.procrustes import procrustes


def _rotation(theta):
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def test_rotated_scaled_reflected_shifted_copy_has_zero_error():
    poses = np.random.default_rng(0).uniform(0, 9, size=(40, 2))
    reflect = np.diag([1.0, -1.0])
    points = 3.7 * poses @ _rotation(0.8) @ reflect + np.array([-12.0, 5.0])
    fit = procrustes(poses, points)
    assert fit.error < 1e-12 and not fit.degenerate
    # Aligned points are back in the poses' frame and scale.
    np.testing.assert_allclose(fit.aligned, poses, atol=1e-9)


def test_error_equals_scipy_disparity_and_aligned_is_in_pose_frame():
    rng = np.random.default_rng(1)
    poses, points = rng.normal(size=(30, 2)) * 5 + 3, rng.normal(size=(30, 2))
    fit = procrustes(poses, points)
    _, m2, disparity = scipy.spatial.procrustes(poses, points)
    assert fit.error == pytest.approx(disparity, rel=1e-12)
    centre, scale = poses.mean(axis=0), np.linalg.norm(poses - poses.mean(axis=0))
    np.testing.assert_allclose(fit.aligned, m2 * scale + centre)
    assert 0 < fit.error < 1


def test_three_dimensional_points_are_compared_with_zero_padded_poses():
    poses = np.random.default_rng(2).uniform(0, 9, size=(25, 2))
    q, _ = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))
    points = np.hstack([poses, np.zeros((25, 1))]) @ q * 2.0
    fit = procrustes(poses, points)
    assert fit.error < 1e-12
    assert fit.aligned.shape == (25, 3) and fit.reference.shape == (25, 3)
    np.testing.assert_allclose(fit.aligned[:, :2], poses, atol=1e-9)


def test_one_dimensional_points_are_padded():
    poses = np.column_stack([np.arange(6.0), np.zeros(6)])
    fit = procrustes(poses, -np.arange(6.0)[:, None])
    assert fit.error < 1e-12 and fit.aligned.shape == (6, 2)


def test_points_without_spread_give_error_one():
    poses = np.random.default_rng(4).normal(size=(10, 2))
    fit = procrustes(poses, np.ones((10, 2)))
    assert fit.error == 1.0 and fit.degenerate
    np.testing.assert_allclose(fit.aligned, np.tile(poses.mean(axis=0), (10, 1)))


@pytest.mark.parametrize(
    ("poses", "points", "match"),
    [
        (np.zeros((4, 2)) + np.arange(4)[:, None], np.zeros((5, 2)), "4 poses and 5 points"),
        (np.arange(4.0)[:, None] * [1, 1], np.arange(4.0)[:, None] * [1, 0], None),
        (np.eye(2), np.eye(2), "at least 3 points; got 2"),
        (np.array([[0, 0], [1, np.nan], [2, 2]]), np.eye(3)[:, :2], "poses must be finite"),
        (np.eye(3)[:, :2], np.array([[0, 0], [1, np.inf], [2, 2]]), "points must be finite"),
        (np.ones((4, 2)), np.eye(4)[:, :2], "at least 2 distinct poses"),
        (np.zeros((2, 2, 2)), np.zeros((2, 2, 2)), r"shape \(n, d\)"),
    ],
)
def test_bad_input_raises(poses, points, match):
    if match is None:  # a valid pair in the table, to show the others fail for their reason
        # the points are the poses rotated by 45 degrees and scaled: a perfect fit
        assert procrustes(poses, points).error == pytest.approx(0.0, abs=1e-12)
        return
    with pytest.raises(ValueError, match=match):
        procrustes(poses, points)
