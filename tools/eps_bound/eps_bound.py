#!/usr/bin/python3
"""Lower bound and decomposition of the scan protocol's metric (docs/exploration.md, "Real scans").

  eps_bound.py bound SCAN_DIR                 teleporting-oracle lower bound on eps per scan setting
  eps_bound.py decompose SWEEP_OUT SCAN_DIR   where eps goes, from exploration_sweep's trajectories

The evaluator of exploration_sweep: a flat disk (3-D ball) of radius r_a at each applied position
adds +1 to every cloud point inside; p^ = uniform on the pure-red points, c^ = c / sum c,
eps = ||max(p^ - c^, 0)|| / ||p^||.

bound: let w >= 0 be the share of ticks spent with the disk centred at each cloud point (no path,
no start-up: the agent may jump). eps depends on w only up to scale; with y = w / (1' A w) the
problem min ||max(p^ - A y, 0)|| s.t. y >= 0, 1' A y = 1 is convex, so the local minimum that
L-BFGS-B finds over w is the global one. No path of any explorer, with any speed, scores a lower
eps than this bound with the same disk (up to the discreteness of 500 ticks and the choice of
centres at cloud points). If the whole coverage were spread evenly over the target, eps = 1 - f
with f the share of coverage that falls on target points, so 1 - f is printed too.

decompose: per method, mean over starts of eps(500), 1 - f, the tick of the first target contact,
the ticks whose disk holds no target point, and the on-target coverage's coefficient of variation.
Needs numpy and scipy (Debian: python3-numpy, python3-scipy).
"""
import sys
import numpy as np
import scipy.sparse as sp
from scipy.optimize import minimize
from scipy.spatial import cKDTree

SETTINGS = [("bunny", 7.5), ("cup", 7.5), ("plate", 7.5), ("plate", 15.0), ("halfcyl", 7.5)]


def read_ply(path):
    """Binary little-endian PLY of make_scans (float x y z, uchar red green blue); target = pure red."""
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode()
    n = int(next(l for l in header.split("\n") if l.startswith("element vertex")).split()[2])
    dt = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")])
    a = np.frombuffer(data[end:end + n * dt.itemsize], dtype=dt)
    x = np.stack([a["x"], a["y"], a["z"]], 1).astype(float)
    return x, (a["r"] == 255) & (a["g"] == 0) & (a["b"] == 0)


def oracle_bound(x, target, radius):
    tree = cKDTree(x)
    p = target / target.sum()
    inside = tree.query_ball_point(x, radius)
    centres = [j for j in range(len(x)) if target[inside[j]].any()]  # others only add spill
    rows = [i for j in centres for i in inside[j]]
    cols = [k for k, j in enumerate(centres) for _ in inside[j]]
    a_mat = sp.csc_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(x), len(centres)))
    per_disk = np.asarray(a_mat.sum(0)).ravel()
    share = np.asarray(a_mat[target].sum(0)).ravel() / per_disk

    def objective(w):
        aw = a_mat @ w
        total = per_disk @ w
        res = np.maximum(p - aw / total, 0)
        grad = -2 * ((a_mat.T @ res) / total - (res @ aw) / total**2 * per_disk)
        return res @ res, grad

    w0 = share**4 / (share**4).sum()
    o = minimize(objective, w0, jac=True, method="L-BFGS-B", bounds=[(0, None)] * len(centres),
                 options={"maxiter": 20000, "maxfun": 40000, "ftol": 1e-15, "gtol": 1e-12})
    aw = a_mat @ o.x
    return np.sqrt(o.fun) / np.linalg.norm(p), 1 - aw[target].sum() / aw.sum(), share.max(), per_disk.mean()


def evaluate(x, target, traj, radius):
    tree = cKDTree(x)
    p = target / target.sum()
    c = np.zeros(len(x))
    on = []
    for q in traj:
        idx = tree.query_ball_point(q, radius)
        c[idx] += 1
        on.append(target[idx].sum())
    on = np.array(on)
    eps = np.linalg.norm(np.maximum(p - c / c.sum(), 0)) / np.linalg.norm(p)
    first = int(np.argmax(on > 0)) + 1 if (on > 0).any() else -1
    ct = c[target]
    return eps, 1 - ct.sum() / c.sum(), first, int((on == 0).sum()), ct.std() / ct.mean()


def main(argv):
    if len(argv) == 3 and argv[1] == "bound":
        print("scan      r_a  oracle eps  1-f at the oracle  best disk's target share  points per disk")
        for scan, r in SETTINGS:
            x, t = read_ply(f"{argv[2]}/{scan}.ply")
            b, spill, best, per = oracle_bound(x, t, r * 1e-3)
            print(f"{scan:8s} {r:4.1f}  {b:10.3f}  {spill:17.3f}  {best:24.3f}  {per:15.1f}")
        return 0
    if len(argv) == 4 and argv[1] == "decompose":
        print("scan      r_a  method     eps(500)  1-f    first contact  ticks off target  cv on target")
        for scan, r in SETTINGS:
            x, t = read_ply(f"{argv[3]}/{scan}.ply")
            for m in ("tec", "reference"):
                rows = []
                for s in range(100):
                    try:
                        traj = np.loadtxt(f"{argv[2]}/trajectories/{scan}_r{r}_{m}_s{s}.csv", delimiter=",", skiprows=1)
                    except OSError:
                        break
                    rows.append(evaluate(x, t, traj[:, 1:4], r * 1e-3))
                if rows:
                    a = np.array(rows, dtype=float).mean(0)
                    print(f"{scan:8s} {r:4.1f}  {m:9s}  {a[0]:8.3f}  {a[1]:.3f}  {a[2]:13.1f}  {a[3]:16.1f}  {a[4]:12.2f}")
        return 0
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
