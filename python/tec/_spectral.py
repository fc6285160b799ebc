"""The robust Laplacian and the eigenbasis on scipy.sparse matrices (tec/spectral/*.hpp)."""

import numpy as np
import scipy.sparse as sp

from . import _tec
from ._tec import Eigenbasis, InvalidArgument


def _matrices(data, indices, indptr, mass, return_mass):
    # data/indices/indptr/mass are numpy views of tec's own L and M: scipy keeps them as they
    # are (float64, int32: no conversion, no copy).
    n = mass.shape[0]
    L = sp.csc_matrix((data, indices, indptr), shape=(n, n), copy=False)
    if not return_mass:
        return L
    diag = np.arange(n + 1, dtype=np.int32)
    M = sp.csc_matrix((mass, diag[:n], diag), shape=(n, n), copy=False)
    return L, M


def point_cloud_laplacian(points, mollify_factor=1e-5, n_neighbors=30, return_mass=True, *, mode="accurate",
                          threads=0):
    """The robust Laplacian of a point cloud, as robust_laplacian.point_cloud_laplacian.

    points: (n, 3) array of real numbers (float64 is used as it is, other real dtypes are
    converted). Returns (L, M), both scipy.sparse.csc_matrix (n x n, float64), as the
    robust_laplacian package returns them: L the weak Laplacian (symmetric positive
    semi-definite, non-positive off-diagonals, zero row sums), M the diagonal lumped
    (barycentric) mass, units of area. Only L with return_mass=False.

    mode="accurate" (default): translation-invariant normals and a de-duplicated triangle
    soup (eigenvalue errors below 1% on random samples). mode="compat": robust_laplacian's own
    construction, both of its defects included (docs/python.md). threads: 0 = all cores,
    bit-identical results for every count. Needs at least n_neighbors + 1 finite points;
    raises tec.InvalidArgument (ValueError) otherwise, naming the problem.
    """
    data, indices, indptr, mass, _ = _tec.point_cloud_laplacian(points, mollify_factor, n_neighbors, mode, threads)
    return _matrices(data, indices, indptr, mass, return_mass)


def mesh_laplacian(verts, faces, mollify_factor=1e-5, return_mass=True):
    """The robust Laplacian of a triangle mesh (non-manifold, unoriented, with boundary allowed),
    as robust_laplacian.mesh_laplacian: verts (n, 3) reals, faces (F, 3) integer indices.
    Returns (L, M) as scipy.sparse.csc_matrix, like point_cloud_laplacian (no 1/3 scaling)."""
    data, indices, indptr, mass, _ = _tec.mesh_laplacian(verts, faces, mollify_factor)
    return _matrices(data, indices, indptr, mass, return_mass)


def _csc_arrays(L):
    """The CSC arrays (float64, int32, int32) of a square scipy.sparse L, canonical (sorted,
    no duplicates). For csc/csr input in canonical form with these dtypes nothing is copied.
    (A CSR matrix's arrays are the CSC arrays of its transpose: for the symmetric L that tec
    requires, and checks, they are the same matrix.)"""
    if not sp.issparse(L):
        raise InvalidArgument(f"L must be a scipy.sparse matrix, got {type(L).__name__}")
    if L.shape[0] != L.shape[1] or L.shape[0] < 1:
        raise InvalidArgument(f"L must be a non-empty square matrix, got shape {L.shape}")
    if L.dtype.kind not in "fiu":
        raise InvalidArgument(f"L must hold real numbers, got dtype {L.dtype}")
    A = L if L.format in ("csc", "csr") else L.tocsc()
    if not A.has_canonical_format:
        A = A.copy()
        A.sum_duplicates()
    if A.nnz >= 2**31:
        raise InvalidArgument(f"L has {A.nnz} stored entries, more than 32-bit indices address")
    data = np.ascontiguousarray(A.data, dtype=np.float64)
    indices = np.ascontiguousarray(A.indices, dtype=np.int32)
    indptr = np.ascontiguousarray(A.indptr, dtype=np.int32)
    return data, indices, indptr, A.shape[0]


def _mass_vector(M, n):
    """The diagonal of the lumped mass: a diagonal scipy.sparse matrix (as point_cloud_laplacian
    returns) or a 1-D array of n values."""
    if sp.issparse(M):
        if M.shape != (n, n):
            raise InvalidArgument(f"M has shape {M.shape}, L is {n} x {n}")
        C = M.tocoo()
        off = C.row != C.col
        if np.any(C.data[off] != 0):
            raise InvalidArgument("M must be diagonal (a lumped mass): it has non-zero off-diagonal entries")
        if M.dtype.kind not in "fiu":
            raise InvalidArgument(f"M must hold real numbers, got dtype {M.dtype}")
        return np.asarray(M.diagonal(), dtype=np.float64)
    m = np.asarray(M)
    if m.ndim != 1:
        raise InvalidArgument(f"M must be a diagonal scipy.sparse matrix or a 1-D array of {n} masses, "
                              f"got an array of shape {m.shape}")
    return m


def compute_eigenbasis(L, M, k, *, method="automatic", ncv=0, max_iterations=1000, tolerance=0.0, shift_factor=0.0,
                       slice_size=0, threads=0, residual_tolerance=0.0, orthonormality_tolerance=0.0):
    """The k smallest eigenpairs of L phi = lambda M phi (paper Eq. 20) as a tec.Eigenbasis.

    L: symmetric positive semi-definite scipy.sparse matrix (n x n); M: its diagonal lumped mass
    (a diagonal scipy.sparse matrix or a 1-D array, positive). 1 <= k < n. Shift-invert Lanczos
    (Spectra) on a sparse LDL^T of L - sigma M at a small negative, scale-aware sigma, or
    spectrum slicing for large k (method="sliced"; "automatic" picks it from k >= 2*slice_size),
    then verified: max|Phi^T M Phi - I| and every column's backward error are checked (the basis
    is re-orthonormalised first when needed). The options are tec::EigenbasisOptions' (0 = the
    default). Raises tec.InvalidArgument for bad input, tec.NumericalError when the solve or
    the verification fails (the message says what to change).
    """
    data, indices, indptr, n = _csc_arrays(L)
    mass = _mass_vector(M, n)
    return _tec.compute_eigenbasis(data, indices, indptr, n, mass, k, method, ncv, max_iterations, tolerance,
                                   shift_factor, slice_size, threads, residual_tolerance, orthonormality_tolerance)


def eigenbasis(L, M, k, **options):
    """(lambda, Phi): the k smallest eigenpairs of L phi = lambda M phi, ascending, M-orthonormal
    (Phi^T M Phi = I), verified; lambda (k,), Phi (n, k). The same problem and output shapes as
    scipy.sparse.linalg.eigsh(L, k, M, sigma=s) for a small negative s (its k eigenvalues
    nearest s are the k smallest; see docs/python.md). Options: those of compute_eigenbasis."""
    return compute_eigenbasis(L, M, k, **options)._writable_arrays()


def _from_arrays(eigenvalues, phi, mass):
    """A tec.Eigenbasis from (lambda (k,), Phi (n, k), M) computed elsewhere (e.g. by eigsh);
    M a 1-D array or a diagonal scipy.sparse matrix. Copies; lambda must be ascending and M
    positive. Phi^T M Phi = I is the caller's promise (not checked)."""
    phi = np.asarray(phi)
    n = phi.shape[0] if phi.ndim == 2 else -1
    return Eigenbasis._from_arrays(eigenvalues, phi, _mass_vector(mass, n) if sp.issparse(mass) else mass)


Eigenbasis.from_arrays = staticmethod(_from_arrays)
