"""DTW with a penalty, ERP, TWED and the cycle cut: known answers, oracles and metric properties."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from smembed.embedding.dtw import dtw, pairwise_dtw
from smembed.embedding.edit_distances import (
    cut_cycles,
    dtw_penalty,
    erp,
    pairwise_dtw_penalty,
    pairwise_erp,
    pairwise_twed,
    twed,
)

E, N, W, Z = [0, 1], [-1, 0], [0, -1], [0, 0]


def _seqs(seed, n=8):
    rng = np.random.default_rng(seed)
    return [rng.integers(-1, 2, size=(int(rng.integers(1, 10)), 2)).astype(float) for _ in range(n)]


def test_known_answers():
    a = np.array([E, E, N, W, W, W, Z], float)
    b = np.array([E, N, N, W, W, W, Z], float)
    assert dtw(a, b) == 0.0
    # One repeat each way (E matched twice, N matched twice): 2 * penalty, or one mismatch.
    assert dtw_penalty(a, b, penalty=0.5) == pytest.approx(1.0)
    assert dtw_penalty(a, b, penalty=1.0) == pytest.approx(np.sqrt(2))
    # ERP with gap 0: the single mismatch E vs N costs sqrt 2, as little as deleting E and N.
    assert erp(a, b) == pytest.approx(np.sqrt(2))
    assert erp([E, E, Z], [E, Z]) == pytest.approx(1.0)  # one unit move deleted
    assert erp([Z], [E, N, Z]) == pytest.approx(2.0)  # the motor length of a path to the goal
    assert twed(a, a) == 0.0 and twed(a, b) > 0


def test_penalty_zero_is_the_papers_dtw():
    seqs = _seqs(1)
    np.testing.assert_allclose(pairwise_dtw_penalty(seqs, penalty=0.0), pairwise_dtw(seqs))


def test_dtw_penalty_matches_dtaidistance():
    dtw_ndim = pytest.importorskip("dtaidistance.dtw_ndim")
    seqs = _seqs(2)
    d = pairwise_dtw_penalty(seqs, penalty=0.7)
    for i in range(len(seqs)):
        for j in range(i + 1, len(seqs)):
            ref = dtw_ndim.distance(seqs[i], seqs[j], inner_dist="euclidean", penalty=0.7)
            assert d[i, j] == pytest.approx(ref, abs=1e-9)


@pytest.mark.parametrize("pairwise", [pairwise_erp, pairwise_twed, pairwise_dtw_penalty])
def test_pairwise_equals_pairs_and_is_symmetric(pairwise):
    seqs = _seqs(3)
    single = {pairwise_erp: erp, pairwise_twed: twed, pairwise_dtw_penalty: dtw_penalty}[pairwise]
    d = pairwise(seqs)
    np.testing.assert_array_equal(d, d.T)
    np.testing.assert_array_equal(np.diag(d), 0.0)
    assert d[0, 3] == pytest.approx(single(seqs[0], seqs[3]), abs=1e-12)


sequence = arrays(np.float64, st.tuples(st.integers(1, 6), st.just(2)), elements=st.integers(-1, 1))


@settings(max_examples=40, deadline=None)
@given(sequence, sequence, sequence)
def test_erp_and_twed_are_metrics(a, b, c):
    for f in (erp, twed):
        assert f(a, b) == pytest.approx(f(b, a), abs=1e-9)
        assert f(a, c) <= f(a, b) + f(b, c) + 1e-9
        assert f(a, a) == 0.0


def test_cut_cycles():
    # Stuck against a wall: N forever after two E; one N kept.
    assert cut_cycles([E, E, N, N, N, N]).tolist() == [E, E, N]
    # A two-step oscillation.
    assert cut_cycles([N, E, W, E, W, E, W]).tolist() == [N, E, W]
    # No cycle seen twice: whole.
    assert cut_cycles([N, E, W, S := [1, 0]]).tolist() == [N, E, W, S]
    assert cut_cycles([N, E, N, E, N], min_repeats=3).tolist() == [N, E, N, E, N]


def test_bad_parameters():
    with pytest.raises(ValueError, match=r"penalty must be a float >= 0; got -1"):
        dtw_penalty([1.0], [1.0], penalty=-1)
    with pytest.raises(TypeError, match=r"nu must be a float >= 0"):
        twed([1.0], [1.0], nu="x")


# -- the numpy path for small work (no numba import or compilation) ---------------------------


@settings(max_examples=25, deadline=None)
@given(st.lists(sequence, min_size=1, max_size=9), st.sampled_from([0.0, 0.3, 1.0]))
def test_numpy_path_equals_the_compiled_kernels_bit_for_bit(seqs, penalty):
    from smembed.embedding import _diagonal
    from smembed.embedding import edit_distances as ed

    np.testing.assert_array_equal(
        _diagonal.pairwise(seqs, "erp"), ed._compiled_pairwise(ed._ERP, seqs, 0.0, 0.0)
    )
    np.testing.assert_array_equal(
        _diagonal.pairwise(seqs, "dtw-penalty", penalty=penalty),
        ed._compiled_pairwise(ed._DTW, seqs, penalty, 0.0),
    )


def test_numpy_path_sweeps_in_chunks_with_the_same_result(monkeypatch):
    from smembed.embedding import _diagonal

    seqs = _seqs(4, n=12)
    whole = _diagonal.pairwise(seqs, "erp")
    monkeypatch.setattr(_diagonal, "CHUNK", 5)  # 66 pairs in 14 chunks, the last one short
    np.testing.assert_array_equal(_diagonal.pairwise(seqs, "erp"), whole)
    with pytest.raises(ValueError, match="kind must be one of"):
        _diagonal.pairwise(seqs, "twed")


def _cut_by_definition(x, min_repeats):
    """The kept length straight from cut_cycles' definition: every (period, start) tried."""
    n = len(x)
    best = n
    for p in range(1, n // min_repeats + 1):
        for t0 in range(n):
            tail = x[t0:]
            if len(tail) >= min_repeats * p and all(
                tail[i] == tail[i + p] for i in range(len(tail) - p)
            ):
                best = min(best, t0 + p)
                break  # the longest periodic tail of period p starts at the first such t0
    return best


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.lists(st.integers(0, 2), min_size=1, max_size=40), min_size=1, max_size=6),
    st.integers(2, 3),
)
def test_cycle_cut_lengths_follow_the_definition_for_every_sequence(codes, min_repeats):
    from smembed.embedding.edit_distances import cycle_cut_lengths

    moves = [(0.0, 1.0), (1.0, 0.0), (0.0, -1.0)]
    seqs = [np.array([moves[c] for c in cs]) for cs in codes]
    expected = [_cut_by_definition([moves[c] for c in cs], min_repeats) for cs in codes]
    assert cycle_cut_lengths(seqs, min_repeats).tolist() == expected
    for s, k in zip(seqs, expected, strict=True):
        np.testing.assert_array_equal(cut_cycles(s, min_repeats), s[:k])


def _recurrence(a, b, kind, penalty=0.0):
    """ERP (gap 0) or DTW with a penalty, by the definition, on the full matrix."""
    n, m = len(a), len(b)
    D = np.full((n + 1, m + 1), np.inf)
    D[0, 0] = 0.0
    for i in range(n + 1):
        for j in range(m + 1):
            if i == j == 0:
                continue
            c = np.linalg.norm(a[i - 1] - b[j - 1]) if i and j else np.inf
            if kind == "erp":
                D[i, j] = min(
                    D[i - 1, j - 1] + c if i and j else np.inf,
                    D[i - 1, j] + np.linalg.norm(a[i - 1]) if i else np.inf,
                    D[i, j - 1] + np.linalg.norm(b[j - 1]) if j else np.inf,
                )
            elif i and j:
                D[i, j] = c + min(D[i - 1, j - 1], D[i - 1, j] + penalty, D[i, j - 1] + penalty)
    return D[n, m]


def test_compiled_erp_and_dtw_penalty_follow_their_recurrences_on_real_values():
    from smembed.embedding import _diagonal
    from smembed.embedding import edit_distances as ed

    rng = np.random.default_rng(7)
    seqs = [rng.normal(size=(int(rng.integers(1, 13)), 3)) for _ in range(9)]
    got_erp = ed._compiled_pairwise(ed._ERP, seqs, 0.0, 0.0)
    got_pen = ed._compiled_pairwise(ed._DTW, seqs, 0.4, 0.0)
    for i in range(len(seqs)):
        for j in range(len(seqs)):
            a, b = seqs[i], seqs[j]
            assert got_erp[i, j] == pytest.approx(_recurrence(a, b, "erp"), abs=1e-12)
            assert got_pen[i, j] == pytest.approx(_recurrence(a, b, "pen", 0.4), abs=1e-12)
    # and bit for bit what the numpy path computes, on real values too
    np.testing.assert_array_equal(_diagonal.pairwise(seqs, "erp"), got_erp)
    np.testing.assert_array_equal(_diagonal.pairwise(seqs, "dtw-penalty", penalty=0.4), got_pen)
