"""tec.point_cloud_laplacian / tec.mesh_laplacian: robust_laplacian's interface, tec's numbers."""

import numpy as np
import pytest
import scipy.sparse as sp

import tec
from conftest import DATA, sphere


def owner_of(a):
    """The object at the end of an array's base chain (our capsule for a zero-copy view)."""
    while isinstance(a, np.ndarray) and a.base is not None:
        a = a.base
    return a


def check_laplacian(L, M, n):
    assert isinstance(L, sp.csc_matrix) and isinstance(M, sp.csc_matrix)  # as robust_laplacian returns them
    assert L.shape == M.shape == (n, n)
    assert L.dtype == M.dtype == np.float64
    assert abs(L - L.T).max() == 0                       # symmetric
    assert np.abs(np.asarray(L.sum(axis=1))).max() < 1e-9 * abs(L.diagonal()).max()  # L 1 = 0
    off = L - sp.diags(L.diagonal())
    # weak Laplacian: non-positive off-diagonals, up to the intrinsic Delaunay flips' tolerance
    # (edges are flipped while their weight is below -1e-6, as upstream)
    assert off.max() <= 1e-6
    assert L.diagonal().min() > 0
    assert M.nnz == n and np.array_equal(M.indices, np.arange(n)) and M.diagonal().min() > 0


def test_same_interface_and_signs_as_robust_laplacian(cup_laplacian, cup):
    L, M = cup_laplacian
    check_laplacian(L, M, len(cup))
    # PSD: the smallest eigenvalue of the generalised problem is 0 (up to round-off)
    lam, _ = tec.eigenbasis(L, M, 3)
    assert abs(lam[0]) < 1e-8 * lam[1] and lam[1] > 0
    # the positional call of robust_laplacian, and return_mass=False
    L2 = tec.point_cloud_laplacian(cup.positions, 1e-5, 30, False)
    assert isinstance(L2, sp.csc_matrix) and (L2 != L).nnz == 0


def test_results_are_views_of_tec_buffers(cup_laplacian):
    L, M = cup_laplacian
    for a in (L.data, L.indices, L.indptr, M.data):
        assert not a.flags.owndata
        assert type(owner_of(a)).__name__ == "PyCapsule"  # tec's LaplacianMatrices, kept alive by the arrays
    assert L.indices.dtype == np.int32 and L.indptr.dtype == np.int32


def test_unit_sphere_spectrum_and_area():
    P = sphere(3000)
    L, M = tec.point_cloud_laplacian(P)
    check_laplacian(L, M, 3000)
    assert abs(M.sum() - 4 * np.pi) < 0.01 * 4 * np.pi
    lam, _ = tec.eigenbasis(L, M, 4)
    assert np.allclose(lam[1:4], 2.0, rtol=0.03)          # l = 1: lambda = 2, multiplicity 3


def test_compat_mode_is_robust_laplacians_construction():
    P = sphere(3000, seed=2)
    La, Ma = tec.point_cloud_laplacian(P)
    Lc, Mc = tec.point_cloud_laplacian(P, mode="compat")
    check_laplacian(Lc, Mc, 3000)
    # compat keeps upstream's defect: its normals depend on where the cloud sits
    Lt, _ = tec.point_cloud_laplacian(P + [5.0, 0, 0], mode="compat")
    assert abs(Lt - Lc).max() > 0
    La_t, _ = tec.point_cloud_laplacian(P + [5.0, 0, 0])
    assert abs(La_t - La).max() < 1e-9 * abs(La).max()
    # and the tripled soup's ~5% low eigenvalues on a random sample
    lam_c, _ = tec.eigenbasis(Lc, Mc, 4)
    lam_a, _ = tec.eigenbasis(La, Ma, 4)
    assert lam_c[1:].mean() < 0.97 * lam_a[1:].mean()


def test_robust_laplacian_agreement_when_installed():
    rl = pytest.importorskip("robust_laplacian", reason="robust_laplacian is not installed: no comparison")
    P = sphere(2000, seed=3)
    L0, M0 = rl.point_cloud_laplacian(P)
    L1, M1 = tec.point_cloud_laplacian(P, mode="compat")
    assert type(L0) is type(L1) and type(M0) is type(M1)
    assert abs(L1 - L0).max() < 0.05 * abs(L0).max()


def test_threads_give_identical_results(cup):
    L1, M1 = tec.point_cloud_laplacian(cup.positions, threads=1)
    L2, M2 = tec.point_cloud_laplacian(cup.positions, threads=2)
    assert np.array_equal(L1.indptr, L2.indptr) and np.array_equal(L1.data, L2.data)
    assert np.array_equal(M1.data, M2.data)


def test_float32_and_integer_input_are_converted(cup):
    P = cup.positions
    L64, _ = tec.point_cloud_laplacian(P.astype(np.float32).astype(np.float64))
    L32, _ = tec.point_cloud_laplacian(P.astype(np.float32))
    assert np.array_equal(L32.data, L64.data)
    Li, _ = tec.point_cloud_laplacian(np.round(P * 1e4).astype(np.int64))
    assert Li.shape == L64.shape


def test_mesh_laplacian_of_the_bunny():
    V, F = tec.read_ply_mesh(DATA / "bunny.ply")
    L, M = tec.mesh_laplacian(V, F)
    check_laplacian(L, M, len(V))
    assert abs(M.sum() - 0.0563) < 0.003      # the bunny's area, m^2 (docs: about 0.0563)
    L2 = tec.mesh_laplacian(V, F, 1e-5, False)
    assert (L2 != L).nnz == 0


@pytest.mark.parametrize("bad, message", [
    (np.zeros((100, 3), dtype=np.complex128), "real numbers"),
    (np.array([["a", "b", "c"]] * 40), "real numbers"),
    (np.zeros((100, 3), dtype=bool), "real numbers"),
    (np.zeros((100, 2)), r"shape \(n, 3\)"),
    (np.zeros(300), "2-D array"),
    ("points", "real numbers"),
    (np.zeros((20, 3)), "20 points, but n_neighbors = 30 needs at least 31"),
])
def test_bad_points_raise_value_error(bad, message):
    with pytest.raises(ValueError, match=message):
        tec.point_cloud_laplacian(bad)


def test_nan_and_bad_parameters(cup):
    P = cup.positions.copy()
    P[17, 1] = np.nan
    with pytest.raises(tec.InvalidArgument, match="point 17 has a non-finite coordinate"):
        tec.point_cloud_laplacian(P)
    with pytest.raises(ValueError, match="mode must be 'accurate' or 'compat'"):
        tec.point_cloud_laplacian(cup.positions, mode="fast")
    with pytest.raises(ValueError, match="n_neighbors = 2 must be at least 3"):
        tec.point_cloud_laplacian(cup.positions, n_neighbors=2)
    with pytest.raises(ValueError, match="mollify_factor"):
        tec.point_cloud_laplacian(cup.positions, mollify_factor=-1.0)
    with pytest.raises(tec.RuntimeError, match="no triangle could be built"):
        tec.point_cloud_laplacian(np.c_[np.linspace(0, 1, 50), np.zeros(50), np.zeros(50)])


def test_bad_mesh_input():
    V, F = tec.read_ply_mesh(DATA / "bunny.ply")
    with pytest.raises(ValueError, match="integer vertex indices"):
        tec.mesh_laplacian(V, F.astype(np.float64))
    with pytest.raises(ValueError, match="refers to vertex"):
        tec.mesh_laplacian(V[:100], F)
    V2 = V.copy()
    V2[5] = np.inf
    with pytest.raises(ValueError, match="vertex 5 has a non-finite coordinate"):
        tec.mesh_laplacian(V2, F)
