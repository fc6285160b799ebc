#!/usr/bin/env python3
"""Tactile ergodic exploration of a PLY point cloud from Python, with a picture.

    python3 examples/python/explore.py data/scans/cup.ply cup.png --steps 300 --agents 2

A PLY in (metres; pure red points, red = 255, are the target, as tec-explore's --target red),
the robust Laplacian (Sharp & Crane), its eigenbasis (paper Eq. 20), the explorer's agents
(Eq. 6) diffusing the target's remaining part over the surface (Eq. 4), and a PNG out:
the trajectories over the surface and the ergodic metric (Eq. 48) over the ticks. Needs the
module tec (PYTHONPATH=build/python in a build tree) and matplotlib.
"""

import argparse
import sys

import numpy as np

import tec


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cloud", help="PLY point cloud, metres, pure red = target")
    ap.add_argument("png", help="picture to write")
    ap.add_argument("--steps", type=int, default=300, help="ticks (default 300)")
    ap.add_argument("--agents", type=int, default=1, help="agents sharing one coverage (default 1)")
    ap.add_argument("--nk", type=int, default=100, help="eigenpairs (default 100)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the random start points (default 1)")
    ap.add_argument("--laplacian", choices=["accurate", "compat"], default="accurate")
    ap.add_argument("--radius", type=float, default=0.0075, help="footprint radius r_a in metres")
    args = ap.parse_args(argv)

    try:
        cloud = tec.read_ply(args.cloud)
    except tec.Error as e:
        print(f"explore.py: {e}", file=sys.stderr)
        return 2
    if cloud.colors is None:
        print(f"explore.py: '{args.cloud}' has no colours, so no red target", file=sys.stderr)
        return 2
    target = (cloud.colors[:, 0] == 255).astype(float)
    if not target.any():
        print(f"explore.py: '{args.cloud}' has no pure red point (the target)", file=sys.stderr)
        return 2
    nk = min(args.nk, len(cloud) - 1)

    L, M = tec.point_cloud_laplacian(cloud.positions, n_neighbors=40, mode=args.laplacian)
    basis = tec.compute_eigenbasis(L, M, nk)
    starts = tec.random_start_points(len(cloud), args.agents, args.seed)
    ex = tec.Explorer(cloud, target, basis, starts, radius=args.radius)
    e0 = ex.metric
    rec = ex.step(args.steps, record=True)
    print(f"{args.cloud}: {len(cloud)} points, target {int(target.sum())} points, nK = {nk}, "
          f"lambda_1 = {basis.eigenvalues[1]:.4g} 1/m^2")
    print(f"{args.agents} agent(s), {args.steps} ticks: epsilon {e0:.4f} -> {ex.metric:.4f}, "
          f"untouched fraction {rec['untouched'][-1]:.4f}")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(12, 5.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    P = cloud.positions
    hit = target > 0
    ax.scatter(*P[~hit].T, s=1, c="#bbbbbb", depthshade=False)
    ax.scatter(*P[hit].T, s=2, c="#dd2222", depthshade=False)
    for a in range(args.agents):
        ax.plot(*rec["positions"][:, a, :].T, lw=1.2, c=plt.cm.winter(a / max(1, args.agents - 1)))
    ax.set_box_aspect(np.ptp(P, axis=0))
    ax.set_axis_off()
    ax.set_title("trajectories over the surface (grey), target (red)")
    ax2 = fig.add_subplot(1, 2, 2)
    ticks = np.arange(args.steps + 1)
    ax2.plot(ticks, np.r_[e0, rec["metric"]], lw=2, label="epsilon (Eq. 48, normalised)")
    ax2.plot(ticks[1:], rec["untouched"], lw=1, ls="--", label="untouched fraction")
    ax2.set_xlabel("tick")
    ax2.set_ylim(0, 1.05)
    ax2.legend()
    ax2.set_title("ergodic metric")
    fig.tight_layout()
    fig.savefig(args.png, dpi=100)
    print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
