import numpy as np
import pytest
import scipy.sparse as sp
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st

from smembed.agents import BasisFunction, RBFFeatures, TabularFeatures, make_features

D4 = spaces.Discrete(4)


def test_tabular_indicator_layout():
    phi = TabularFeatures(spaces.Discrete(3), D4)
    assert phi.n_features == 12
    m = phi.features(phi.encode([0, 2, 1]), [3, 0, 2])
    assert sp.isspmatrix_csr(m) or isinstance(m, sp.csr_matrix)
    expected = np.zeros((3, 12))
    expected[0, 3] = expected[1, 8] = expected[2, 6] = 1
    np.testing.assert_array_equal(m.toarray(), expected)


def test_tabular_bias_adds_a_constant_column():
    phi = TabularFeatures(spaces.Discrete(3), D4, bias=True)
    m = phi.features(np.array([1, 2]), [0, 1]).toarray()
    assert phi.n_features == 13
    np.testing.assert_array_equal(m[:, -1], 1)
    np.testing.assert_array_equal(m.sum(axis=1), 2)


def test_discrete_start_offsets_are_removed():
    phi = TabularFeatures(spaces.Discrete(3, start=10), spaces.Discrete(2, start=-1))
    np.testing.assert_array_equal(phi.encode([10, 12]), [0, 2])
    m = phi.features(phi.encode([12]), [0]).toarray()  # action 0 is index 1
    assert m[0, 2 * 2 + 1] == 1
    with pytest.raises(ValueError, match=r"observations must lie in Discrete\(3, start=10\)"):
        phi.encode([9])
    with pytest.raises(ValueError, match=r"actions must lie in Discrete\(2, start=-1\)"):
        phi.features(phi.encode([10]), [1])


def test_onehot_box_is_encoded_to_indices():
    phi = TabularFeatures(spaces.Box(0, 1, (5,), np.float32), D4)
    obs = np.eye(5, dtype=np.float32)[[4, 0, 2]]
    np.testing.assert_array_equal(phi.encode(obs), [4, 0, 2])
    with pytest.raises(ValueError, match="observations must be one-hot rows"):
        phi.encode(np.full((1, 5), 0.2, np.float32))


@pytest.mark.parametrize(
    "space",
    [
        spaces.Box(-1, 1, (3,)),
        spaces.Box(0, 1, (2, 2)),
        spaces.MultiDiscrete([2, 3]),
    ],
    ids=["box-bounds", "box-2d", "multidiscrete"],
)
def test_tabular_rejects_other_spaces(space):
    with pytest.raises(TypeError, match=r"TabularFeatures needs a Discrete observation space"):
        TabularFeatures(space, D4)


def test_continuous_actions_are_rejected():
    with pytest.raises(TypeError, match=r"needs a Discrete action space; got Box"):
        TabularFeatures(spaces.Discrete(3), spaces.Box(-1, 1, (1,)))


def test_rbf_values_match_the_formula():
    space = spaces.Box(np.array([0.0, -1.0]), np.array([1.0, 1.0]), dtype=np.float64)
    phi = RBFFeatures(space, spaces.Discrete(3), n_centers=(3, 5))
    assert phi.n_rbf == 15 and phi.n_features == 3 * 16
    np.testing.assert_allclose(phi.width, [0.5, 0.5])
    x = np.array([[0.3, 0.2], [1.0, -1.0]])
    m = phi.features(phi.encode(x), [2, 0]).toarray()
    c = phi.centers
    for i, a in enumerate([2, 0]):
        want = np.exp(-0.5 * (((x[i] - c) / 0.5) ** 2).sum(axis=1))
        block = m[i, a * 16 : (a + 1) * 16]
        np.testing.assert_allclose(block[:15], want)
        assert block[15] == 1.0
        assert np.count_nonzero(m[i]) == 16
    at_centre = phi.features(phi.encode(x[1:]), [0]).toarray()[0, 10]  # centre 10 is (1, -1)
    assert at_centre == pytest.approx(1.0)


def test_rbf_explicit_centers_and_errors():
    space = spaces.Box(-np.inf, np.inf, (1,))
    with pytest.raises(ValueError, match="low and high must be finite"):
        RBFFeatures(space, D4)
    phi = RBFFeatures(space, D4, centers=[[0.0], [1.0]], width=0.5, bias=False)
    assert phi.n_features == 8
    with pytest.raises(ValueError, match=r"centers must be a finite array of shape \(n_rbf, 1\)"):
        RBFFeatures(space, D4, centers=[[0.0, 1.0]], width=1.0)
    with pytest.raises(ValueError, match="width must be positive"):
        RBFFeatures(space, D4, centers=[[0.0]], width=0.0)
    with pytest.raises(ValueError, match="more than 10,000"):
        RBFFeatures(spaces.Box(0, 1, (6,)), D4, n_centers=5)
    with pytest.raises(ValueError, match="n_centers must be positive ints"):
        RBFFeatures(spaces.Box(0, 1, (2,)), D4, n_centers=0)
    with pytest.raises(TypeError, match=r"RBFFeatures needs a 1-D Box .*; got Box\(0, 255"):
        RBFFeatures(spaces.Box(0, 255, (8, 8, 3), np.uint8), D4)


class _Generic(BasisFunction):
    """Only ``features``: uses the default ``q_values`` and ``encode``."""

    def __init__(self, inner):
        super().__init__(inner.observation_space, inner.action_space)
        self.inner, self.n_features = inner, inner.n_features

    def features(self, encoded, actions):
        return self.inner.features(encoded, actions)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), bias=st.booleans())
def test_fast_q_values_equal_features_times_weights(seed, bias):
    rng = np.random.default_rng(seed)
    tab = TabularFeatures(spaces.Discrete(6), D4, bias=bias)
    rbf = RBFFeatures(spaces.Box(0, 1, (2,)), D4, n_centers=3, bias=bias)
    for phi, obs in [(tab, rng.integers(6, size=9)), (rbf, rng.random((9, 2)))]:
        w = rng.standard_normal(phi.n_features)
        x = phi.encode(obs)
        np.testing.assert_allclose(phi.q_values(x, w), _Generic(phi).q_values(x, w), atol=1e-12)


def test_make_features_names():
    assert isinstance(make_features("tabular", spaces.Discrete(2), D4), TabularFeatures)
    with pytest.raises(ValueError, match=r"features must be one of \['rbf', 'tabular'\]"):
        make_features("tiles", spaces.Discrete(2), D4)
    with pytest.raises(TypeError, match="bias must be a bool"):
        TabularFeatures(spaces.Discrete(2), D4, bias="yes")
