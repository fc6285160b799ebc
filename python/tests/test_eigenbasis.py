"""tec.eigenbasis / tec.compute_eigenbasis against scipy's eigsh on the same (L, M)."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh

import tec


def test_pairs_equal_eigsh_on_the_same_matrices(cup_laplacian):
    L, M = cup_laplacian
    k = 30
    lam, phi = tec.eigenbasis(L, M, k)
    assert lam.shape == (k,) and phi.shape == (L.shape[0], k)
    assert np.all(np.diff(lam) >= 0)
    # verified: M-orthonormal, small residual
    m = M.diagonal()
    assert np.abs(phi.T @ (m[:, None] * phi) - np.eye(k)).max() < 1e-10
    r = L @ phi - (m[:, None] * phi) * lam
    assert np.abs(r).max() < 1e-7 * np.abs(L).max()
    # the same problem as eigsh(L, k, M, sigma < 0): its k eigenvalues nearest sigma
    w, v = eigsh(L, k, M, sigma=-1e-8)
    assert np.allclose(lam[1:], w[1:], rtol=1e-8)
    assert abs(lam[0]) < 1e-8 and abs(w[0]) < 1e-8
    # and the same eigenspaces: Phi^T M v is orthogonal (a rotation within clusters)
    Q = phi.T @ (m[:, None] * v)
    assert np.allclose(Q.T @ Q, np.eye(k), atol=1e-7)


def test_eigenbasis_object_views_and_info(cup_laplacian):
    L, M = cup_laplacian
    b = tec.compute_eigenbasis(L, M, 20)
    assert b.n_points == L.shape[0] and b.n_eigen == 20
    assert abs(b.area - M.sum()) < 1e-15
    for a in (b.eigenvalues, b.phi, b.mass):
        assert not a.flags.writeable and not a.flags.owndata
    assert b.phi.flags.c_contiguous            # tec's row-major Phi, no copy
    info = b.info
    assert info["method"] == "single_shift" and info["max_residual"] < 1e-8
    lam, phi = tec.eigenbasis(L, M, 20)
    assert np.array_equal(lam, b.eigenvalues) and np.array_equal(phi, b.phi)
    assert phi.flags.writeable                   # eigsh's arrays are writable too


def test_sliced_method_and_csr_or_coo_input(cup_laplacian):
    L, M = cup_laplacian
    b1 = tec.compute_eigenbasis(L, M, 100, method="single_shift")
    b2 = tec.compute_eigenbasis(L.tocsr(), M.diagonal(), 100, method="sliced", slice_size=40)
    assert b2.info["method"] in ("sliced", "single_shift")
    assert np.allclose(b1.eigenvalues[1:], b2.eigenvalues[1:], rtol=1e-8)
    b3 = tec.compute_eigenbasis(L.tocoo(), sp.dia_matrix(M), 10)
    assert np.array_equal(b3.eigenvalues, tec.compute_eigenbasis(L, M, 10).eigenvalues)


def test_from_arrays_round_trip(cup_laplacian):
    L, M = cup_laplacian
    b = tec.compute_eigenbasis(L, M, 10)
    c = tec.Eigenbasis.from_arrays(b.eigenvalues, b.phi, M)
    assert np.array_equal(c.phi, b.phi) and np.array_equal(c.mass, b.mass)
    with pytest.raises(ValueError, match="not ascending"):
        tec.Eigenbasis.from_arrays(b.eigenvalues[::-1], b.phi, b.mass)
    with pytest.raises(ValueError, match="expected"):
        tec.Eigenbasis.from_arrays(b.eigenvalues, b.phi[:, :5], b.mass)


def test_bad_input(cup_laplacian):
    L, M = cup_laplacian
    n = L.shape[0]
    with pytest.raises(ValueError, match="nK = 0 must satisfy"):
        tec.eigenbasis(L, M, 0)
    with pytest.raises(ValueError, match=f"nK = {n} must satisfy"):
        tec.eigenbasis(L, M, n)
    with pytest.raises(ValueError, match="scipy.sparse matrix"):
        tec.eigenbasis(L.toarray(), M, 5)
    with pytest.raises(ValueError, match="real numbers"):
        tec.eigenbasis(L.astype(np.complex128), M, 5)
    with pytest.raises(ValueError, match="square"):
        tec.eigenbasis(L[:, :-1], M, 5)
    A = L.tolil()
    A[0, 5] = -1.0
    with pytest.raises(ValueError, match="not symmetric"):
        tec.eigenbasis(A.tocsc(), M, 5)
    B = L.copy()
    B.data[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        tec.eigenbasis(B, M, 5)
    with pytest.raises(ValueError, match="diagonal"):
        tec.eigenbasis(L, M + sp.eye(n, k=1, format="csc"), 5)
    m = M.diagonal().copy()
    m[7] = 0
    with pytest.raises(ValueError, match=r"mass M\[7\] = 0"):
        tec.eigenbasis(L, m, 5)
    with pytest.raises(ValueError, match="has 10 entries"):
        tec.eigenbasis(L, m[:10], 5)
    with pytest.raises(ValueError, match="method must be"):
        tec.eigenbasis(L, M, 5, method="lobpcg")
    with pytest.raises(tec.NumericalError):
        tec.eigenbasis(L, M, 20, max_iterations=1, ncv=21)
