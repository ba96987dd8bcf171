import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from smembed.embedding.dtw import as_sequences, dtw, pairwise_dtw


def reference_dtw(a, b):
    """Plain-Python full-matrix DP: Euclidean local cost, unit steps, no window."""
    a, b = np.atleast_2d(np.asarray(a, float).T).T, np.atleast_2d(np.asarray(b, float).T).T
    n, m = len(a), len(b)
    D = [[math.inf] * (m + 1) for _ in range(n + 1)]
    D[0][0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            cost = math.sqrt(sum((x - y) ** 2 for x, y in zip(a[i - 1], b[j - 1], strict=True)))
            D[i][j] = cost + min(D[i - 1][j - 1], D[i - 1][j], D[i][j - 1])
    return D[n][m]


finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)


@st.composite
def sequence_lists(draw, min_n=1, max_n=6, max_len=8):
    d = draw(st.integers(1, 3))
    n = draw(st.integers(min_n, max_n))
    return [
        draw(arrays(np.float64, (draw(st.integers(1, max_len)), d), elements=finite))
        for _ in range(n)
    ]


# -- known answers -----------------------------------------------------------------------------


def test_repeated_element_costs_nothing():
    assert dtw([1, 2, 3], [1, 2, 2, 3]) == 0.0


def test_hand_computed_2d():
    # costs: row a0 = (0, 1, sqrt 2), row a1 = (1, sqrt 2, 1); best path (0,0)(0,1)(1,2): 0+1+1.
    a = [[0, 0], [1, 0]]
    b = [[0, 0], [0, 1], [1, 1]]
    assert dtw(a, b) == pytest.approx(2.0, abs=1e-15)
    assert dtw(b, a) == pytest.approx(2.0, abs=1e-15)


def test_euclidean_not_squared_and_no_final_sqrt():
    # one step, one pair: the cost is ||(3, 4)|| = 5 (squared + sqrt would also give 5, so add a
    # second step that tells them apart: 5 + 5 = 10, whereas sqrt(25 + 25) = 7.07).
    assert dtw([[0, 0]], [[3, 4]]) == 5.0
    assert dtw([[0, 0], [0, 0]], [[3, 4], [3, 4]]) == 10.0


def test_distance_to_goal_sequence_is_motor_length():
    path = [[3, 4], [0, 1], [-1, 0], [0, 0]]
    assert dtw(path, [[0, 0]]) == pytest.approx(5 + 1 + 1)


def test_one_dimensional_equals_column_vectors():
    a, b = [0.5, 2.0, -1.0], [1.0, 1.0]
    assert dtw(a, b) == dtw(np.array(a)[:, None], np.array(b)[:, None])


def test_pairwise_small_matches_dtw():
    seqs = [[[0, 0], [1, 0]], [[0, 0], [0, 1], [1, 1]], [[2, 2]]]
    D = pairwise_dtw(seqs)
    assert D.shape == (3, 3)
    for i in range(3):
        for j in range(3):
            assert D[i, j] == dtw(seqs[i], seqs[j])
    assert D[0, 1] == pytest.approx(2.0)


# -- properties --------------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(sequence_lists(min_n=2, max_n=2))
def test_dtw_equals_reference(seqs):
    a, b = seqs
    assert dtw(a, b) == pytest.approx(reference_dtw(a, b), rel=1e-12, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(sequence_lists())
def test_pairwise_properties(seqs):
    D = pairwise_dtw(seqs)
    n = len(seqs)
    assert D.shape == (n, n)
    np.testing.assert_array_equal(D, D.T)
    np.testing.assert_array_equal(np.diag(D), 0.0)
    assert (D >= 0).all()
    for i in range(n):
        for j in range(i + 1, n):
            assert D[i, j] == dtw(seqs[i], seqs[j])
            assert D[i, j] == pytest.approx(reference_dtw(seqs[i], seqs[j]), rel=1e-12, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(sequence_lists(min_n=2))
def test_pairwise_equals_dtaidistance(seqs):
    dtw_ndim = pytest.importorskip("dtaidistance.dtw_ndim")
    ours = pairwise_dtw(seqs)
    theirs = dtw_ndim.distance_matrix_fast(as_sequences(seqs), inner_dist="euclidean")
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("n", [1, 2, 3, 50, 51])
def test_pairwise_variable_lengths_equals_dtaidistance(n):
    dtw_ndim = pytest.importorskip("dtaidistance.dtw_ndim")
    rng = np.random.default_rng(n)
    seqs = [rng.standard_normal((int(rng.integers(1, 45)), 2)) for _ in range(n)]
    ours = pairwise_dtw(seqs)
    theirs = dtw_ndim.distance_matrix_fast(seqs, inner_dist="euclidean")
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=0)
    for i, j in [(0, n - 1), (n // 2, n // 3)]:
        assert ours[i, j] == pytest.approx(dtw(seqs[i], seqs[j]), rel=1e-12)


def test_pairwise_accepts_2d_array_as_scalar_sequences():
    X = np.array([[0.0, 1.0, 2.0], [0.0, 1.0, 1.0]])
    D = pairwise_dtw(X)
    assert D.shape == (2, 2)
    assert D[0, 1] == dtw(X[0], X[1]) == 1.0


# -- bad input ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("a", "b", "match"),
    [
        ([], [1.0], r"sequences\[0\] must have at least one step"),
        ([[1.0, 2.0]], [[1.0]], r"same vector dimension d; got d = 2 .* d = 1 for sequences\[1\]"),
        ([1.0, np.nan], [1.0], r"sequences\[0\] must contain only finite values"),
        ([1.0], [np.inf], r"sequences\[1\] must contain only finite values"),
        (np.zeros((2, 2, 2)), [1.0], r"must have shape \(length,\) or \(length, d\)"),
    ],
)
def test_dtw_rejects_bad_input(a, b, match):
    with pytest.raises(ValueError, match=match):
        dtw(a, b)


def test_pairwise_rejects_empty_list():
    with pytest.raises(ValueError, match="at least one sequence; got an empty list"):
        pairwise_dtw([])


def test_rejects_non_numeric():
    with pytest.raises(TypeError, match=r"sequences\[1\] must be an array of numbers"):
        pairwise_dtw([[1.0], ["a", object()]])


def test_pairwise_same_with_one_thread():
    numba = pytest.importorskip("numba")
    rng = np.random.default_rng(7)
    seqs = [rng.standard_normal((int(rng.integers(1, 30)), 2)) for _ in range(40)]
    many = pairwise_dtw(seqs)
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        one = pairwise_dtw(seqs)
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(one, many)


@pytest.mark.parametrize("serial_below", [0, 10**12])
def test_parallel_and_serial_paths_agree(monkeypatch, serial_below):
    import smembed.embedding.dtw as module

    rng = np.random.default_rng(3)
    seqs = [rng.standard_normal((int(rng.integers(1, 30)), 3)) for _ in range(37)]
    expected = np.array([[reference_dtw(a, b) for b in seqs[:5]] for a in seqs[:5]])
    monkeypatch.setattr(module, "SERIAL_BELOW", serial_below)
    D = pairwise_dtw(seqs)
    np.testing.assert_allclose(D[:5, :5], expected, rtol=1e-12, atol=1e-12)
    assert D[3, 36] == dtw(seqs[3], seqs[36])


def test_parallel_kernel_avoids_spinning_openmp_layer():
    """Numba's OpenMP workers spin after a region and slow torch down 10x beside them."""
    import os
    import subprocess
    import sys

    code = (
        "import numpy as np, numba\n"
        "from embedding.dtw import pairwise_dtw\n"
        "rng = np.random.default_rng(0)\n"
        "pairwise_dtw([rng.random((40, 2)) for _ in range(1500)])\n"
        "print(numba.threading_layer())\n"
    )
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_THREADING")}
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env=env,
        check=True,
        cwd=os.path.dirname(os.path.dirname(os.path.dirname(__file__))),
    )
    assert out.stdout.strip() in ("tbb", "workqueue")


# -- the numpy path for small work (no numba import or compilation) ---------------------------


@settings(max_examples=25, deadline=None)
@given(sequence_lists(min_n=2, max_n=9, max_len=9))
def test_numpy_path_equals_the_compiled_kernel_bit_for_bit(seqs):
    import smembed.embedding.dtw as module

    seqs = as_sequences(seqs)
    np.testing.assert_array_equal(module._numpy_pairwise(seqs), module._compiled_pairwise(seqs))


def test_small_work_waits_for_no_compilation_in_a_fresh_process(tmp_path):
    """The first small call runs in numpy; another process fills the kernel cache meanwhile."""
    import os
    import subprocess
    import sys

    code = (
        "import sys, numpy as np\n"
        "import smembed.embedding.dtw as m\n"
        "rng = np.random.default_rng(0)\n"
        "seqs = [rng.standard_normal((int(rng.integers(1, 20)), 2)) for _ in range(60)]\n"
        "first = m.pairwise_dtw(seqs)\n"
        "from smembed.embedding import edit_distances as ed\n"
        "erp = ed.pairwise_erp(seqs)\n"
        "assert 'numba' not in sys.modules and not m._state['ready']\n"
        "assert m._state['process'].wait() == 0\n"
        "assert m.compiled_ready()\n"
        "assert np.array_equal(m.pairwise_dtw(seqs), first)\n"
        "assert np.array_equal(ed.pairwise_erp(seqs), erp)\n"
        "assert 'numba' in sys.modules and m._state['ready']\n"
        "print('ok')\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
    cached = {p.name.split(".")[0] for p in tmp_path.rglob("*.nbi")}
    # The warm-up process filled the on-disk cache with every kernel a default measurement runs.
    assert {"_dtw_kernels", "_edit_kernels"} <= cached, cached
    assert len(list(tmp_path.glob("smembed-kernels-*.ready"))) == 1
    # The next process finds the warm cache: the compiled kernels at once, no warm-up process.
    again = (
        "import sys, numpy as np\n"
        "import smembed.embedding.dtw as m\n"
        "rng = np.random.default_rng(0)\n"
        "seqs = [rng.standard_normal((int(rng.integers(1, 20)), 2)) for _ in range(60)]\n"
        "m.pairwise_dtw(seqs)\n"
        "assert m._state['process'] is None and 'numba' in sys.modules\n"
        "print('warm')\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", again], capture_output=True, text=True, env=env, check=False
    )
    assert out.returncode == 0 and out.stdout.strip() == "warm", out.stderr
