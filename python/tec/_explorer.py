"""The surface explorer (tec/ergodic/explorer.hpp): agents guided by the diffused target."""

import numpy as np

from . import _tec
from ._cloud import PointCloud
from ._tec import Eigenbasis, InvalidArgument

random_start_points = _tec.random_start_points
diffusion_time_step = _tec.diffusion_time_step


class Explorer(_tec.Explorer):
    """N agents exploring a point cloud's surface (paper §III-A, §IV-A), sharing one coverage.

    points: (n, 3) array or a PointCloud (its normals, if any, orient the first tangent fits, as
    tec-explore does); target: p >= 0 per point (any scale); basis: a tec.Eigenbasis of the
    cloud's Laplacian (or a tuple (eigenvalues, phi, mass)); starts: (A, 3) start positions or
    A point indices (one agent each).

    Options (defaults: tec-explore's, i.e. the paper's Table II with the disk footprint):
    alpha (dt = alpha h^2, Eq. 21, h = point spacing) or time_step; footprint "disk" or
    "gaussian" (Eq. 30, sharpness); radius r_a; n_fit (nN), max_coverage (nJ); model
    "second_order" (Eq. 6) or "first_order"; v_max, a_max; drive "unit" or "raw"; potential
    "screened" (Eq. 4) or "accumulating" (Eq. 19 per tick); screening_ticks; surface_leash
    (0 = off); transport_velocity; mode "incremental", "source_support" or "dense"; lookahead,
    the directions of the look-ahead drive (0 = off, the library's default; tec-explore's is 16:
    docs/exploration.md, "The look-ahead drive").

    step(n=1, record=False) runs n ticks with the GIL released; with record=True it returns
    {"positions": (n, A, 3), "normals": (n, A, 3), "metric": (n,), "untouched": (n,)} (world
    frame, after each tick). Per agent after the last tick: positions / positions_world (x'_a),
    normals / normals_world (outward), normal_lines ((A, 6) Plücker [direction, moment] of L_a
    in the world), gradients, ok. The field: coverage (raw c~, a live read-only view),
    coverage_total, target (p-hat, a view), potential() or heat() (u, a new array), metric (Eq. 48),
    untouched. set_target, set_object_pose, set_agent_position_world as in C++.
    """

    def __init__(self, points, target, basis, starts, *, normals=None, alpha=10.0, time_step=None, footprint="disk",
                 radius=0.0075, sharpness=1.0, n_fit=20, max_coverage=500, model="second_order", v_max=0.003,
                 a_max=0.003, drive="unit", potential="screened", screening_ticks=10.0, surface_leash=0.004,
                 transport_velocity=True, mode="incremental", lookahead=16):
        if isinstance(points, PointCloud):
            if normals is None:
                normals = points.normals
            points = points.positions
        if isinstance(basis, tuple):
            basis = Eigenbasis.from_arrays(*basis)
        if not isinstance(basis, Eigenbasis):
            raise InvalidArgument("basis must be a tec.Eigenbasis (tec.compute_eigenbasis) or a tuple "
                                  f"(eigenvalues, phi, mass), got {type(basis).__name__}")
        s = np.asarray(starts)
        if s.ndim == 1 and s.dtype.kind in "iu":  # point indices
            p = np.asarray(points)
            if s.size and (s.min() < 0 or s.max() >= len(p)):
                raise InvalidArgument(f"starts: a point index is outside 0..{len(p) - 1}")
            s = p[s]
        super().__init__(points, target, basis, s, normals, alpha, -1.0 if time_step is None else time_step,
                         footprint, radius, sharpness, n_fit, max_coverage, model, v_max, a_max, drive, potential,
                         screening_ticks, surface_leash, transport_velocity, mode, lookahead)

    def heat(self):
        """The diffused target u at every point (the same as potential(); tec-explore's heat.ply)."""
        return self.potential()
