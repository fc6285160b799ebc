"""tec: tactile ergodic control (Bilaloglu, Löw & Calinon) from Python.

The robust point-cloud Laplacian, the Laplacian eigenbasis and the surface explorer of the
C++ library tec, on numpy arrays and scipy.sparse matrices (docs/python.md):

    import tec                                   # instead of: import robust_laplacian
    L, M = tec.point_cloud_laplacian(points)     # same signature, types, signs and scaling
    lam, phi = tec.eigenbasis(L, M, 100)         # like scipy's eigsh(L, 100, M, sigma=-1e-8)
    ex = tec.Explorer(points, target, tec.compute_eigenbasis(L, M, 100), starts)
    ex.step(500)

Errors: tec.InvalidArgument (a ValueError) for bad input, tec.RuntimeError (a RuntimeError)
and its subclasses tec.ParseError and tec.NumericalError for files and solvers; all derive
from tec.Error. Long calls release the GIL.
"""

from ._tec import (Eigenbasis, Error, InvalidArgument, NumericalError, ParseError, RuntimeError,
                   __version__)
from ._cloud import (PointCloud, bunny_cloud, data_dir, point_spacing, read_ply, read_ply_mesh,
                     voxel_grid, write_ply)
from ._spectral import compute_eigenbasis, eigenbasis, mesh_laplacian, point_cloud_laplacian
from ._explorer import Explorer, diffusion_time_step, random_start_points

__all__ = [
    "Eigenbasis", "Error", "InvalidArgument", "NumericalError", "ParseError", "PointCloud", "Explorer",
    "bunny_cloud", "compute_eigenbasis", "data_dir", "diffusion_time_step", "eigenbasis", "mesh_laplacian",
    "point_cloud_laplacian", "point_spacing", "random_start_points", "read_ply", "read_ply_mesh",
    "voxel_grid", "write_ply", "__version__",
]  # tec.RuntimeError is left out so that `from tec import *` keeps the builtin RuntimeError
