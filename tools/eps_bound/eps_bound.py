#!/usr/bin/python3
"""Lower bound and decomposition of the scan protocol's metric (docs/exploration.md, "Real scans").

  eps_bound.py bound SCAN_DIR                 teleporting-oracle lower bound on eps per scan setting
  eps_bound.py decompose SWEEP_OUT SCAN_DIR   where eps goes, from exploration_sweep's trajectories
  eps_bound.py untouched SWEEP_OUT SCAN_DIR SCAN R_MM
                                              the target's pieces: who leaves them untouched, what
                                              they cost in eps^2, and what covering them would give
  eps_bound.py greedy SCAN_DIR SCAN R_MM STEP_MM [STARTS]
                                              a path-limited greedy on the evaluator's exact eps^2
  eps_bound.py plan SCAN_DIR SCAN R_MM REACH_MM [STARTS]
                                              a goal-committing planner on the same (see below)
  eps_bound.py tour SCAN_DIR SCAN R_MM RHO_MM [STARTS [REACH_MM]]
                                              a tour over the oracle's centres, dwell ~ its time shares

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

untouched: the target's pieces (single linkage at 4.5 mm = 1.5 voxels); per piece its size, centroid,
the untouched points it keeps at t = 500 (mean over starts) for tec and the reference, and its share of
eps^2 for the oracle, tec and the reference; then, for tec's runs, eps(500) when the last K ticks are
moved (teleported, no travel) onto the disks that hold the most untouched target points
(a greedy set cover).

greedy: from the sweep's 10 starts (random_start_points(n, 10, 1)), 500 ticks of a disk centred at cloud
points: each tick it moves to the cloud point within STEP of its centre that minimises the evaluator's
eps after the tick (the exact eps, one tick ahead). plan: each tick the disk moves up to 6 mm towards a
goal (a cloud point); a new goal is chosen when it is reached, among the cloud points within REACH, by
the first-order decrease of eps^2 per tick, sum over the disk of (max(p^ - c^, 0) - K), K = sum_A
(p^ - c^) c^, divided by 1 + distance / 6 mm (multiplied by it when negative). Both know the exact
coverage: they show what a path limited to 6 mm per tick can do with this disk, not what an explorer
should be.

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


def oracle_coverage(x, target, radius):
    """The oracle's coverage field A w at every point (as oracle_bound solves it), its time shares w
    and the target share of each of its disks."""
    tree = cKDTree(x)
    p = target / target.sum()
    inside = tree.query_ball_point(x, radius)
    centres = [j for j in range(len(x)) if target[inside[j]].any()]
    rows = [i for j in centres for i in inside[j]]
    cols = [k for k, j in enumerate(centres) for _ in inside[j]]
    a_mat = sp.csc_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(x), len(centres)))
    per_disk = np.asarray(a_mat.sum(0)).ravel()
    share = np.asarray(a_mat[target].sum(0)).ravel() / per_disk

    def objective(w):
        aw = a_mat @ w
        total = per_disk @ w
        res = np.maximum(p - aw / total, 0)
        return res @ res, -2 * ((a_mat.T @ res) / total - (res @ aw) / total**2 * per_disk)

    w0 = share**4 / (share**4).sum()
    o = minimize(objective, w0, jac=True, method="L-BFGS-B", bounds=[(0, None)] * len(centres),
                 options={"maxiter": 20000, "maxfun": 40000, "ftol": 1e-15, "gtol": 1e-12})
    return a_mat @ o.x, o.x / o.x.sum(), share


def start_points(n, count, seed):
    """tec::random_start_points (splitmix64), the sweep's starts."""
    m = (1 << 64) - 1
    out, s = [], seed
    while len(out) < count:
        s = (s + 0x9E3779B97F4A7C15) & m
        z = s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & m
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & m
        z ^= z >> 31
        if z % n not in out:
            out.append(z % n)
    return out


def eps_of(p, c):
    return np.linalg.norm(np.maximum(p - c / c.sum(), 0)) / np.linalg.norm(p)


def pieces(x, target, link=4.5e-3):
    """Target pieces: connected components of the target points at single linkage `link`."""
    idx = np.where(target)[0]
    parent = list(range(len(idx)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in cKDTree(x[idx]).query_pairs(link):
        parent[root(a)] = root(b)
    label = np.array([root(i) for i in range(len(idx))])
    return idx, [np.where(label == u)[0] for u in np.unique(label)]


def untouched_report(sweep, scan_dir, scan, r_mm):
    x, t = read_ply(f"{scan_dir}/{scan}.ply")
    r = r_mm * 1e-3
    tree = cKDTree(x)
    p = t / t.sum()
    idx, parts = pieces(x, t)
    ball = tree.query_ball_point(x, r)
    cov = {}
    for m in ("tec", "reference"):
        cov[m] = []
        for s in range(100):
            try:
                traj = np.loadtxt(f"{sweep}/trajectories/{scan}_r{r_mm:.1f}_{m}_s{s}.csv", delimiter=",", skiprows=1)
            except OSError:
                break
            c = np.zeros(len(x))
            for q in traj[:500, 1:4]:
                c[tree.query_ball_point(q, r)] += 1
            cov[m].append((traj[:500, 1:4], c))
    oracle, w_oracle, share_oracle = oracle_coverage(x, t, r)
    bins = np.arange(0, 1.01, 0.1)
    print("share of the ticks by the target share of the disk (0-0.1, ..., 0.9-1):")
    print(f"  oracle     {np.round(np.histogram(share_oracle, bins, weights=w_oracle)[0], 2)}, mean {w_oracle @ share_oracle:.3f}")
    for m in cov:
        if cov[m]:
            sh = np.array([t[tree.query_ball_point(q, r)].mean() for traj, _ in cov[m] for q in traj])
            print(f"  {m:10s} {np.round(np.histogram(sh, bins)[0] / len(sh), 2)}, mean {sh.mean():.3f}")

    def share_eps2(c):
        d2 = np.maximum(p - c / c.sum(), 0) ** 2 / (p @ p)
        return [d2[idx[q]].sum() for q in parts]

    cols = [("oracle", [share_eps2(oracle)])] + [(m, [share_eps2(c) for _, c in cov[m]]) for m in cov if cov[m]]
    print(f"{scan} r_a = {r_mm} mm: {len(idx)} target points in {len(parts)} pieces")
    print("points  centroid (mm)          untouched at 500 tec / ref   eps^2 share: " + " / ".join(n for n, _ in cols))
    for k, q in enumerate(parts):
        un = [np.mean([(c[idx[q]] == 0).sum() for _, c in cov[m]]) if cov[m] else float("nan") for m in ("tec", "reference")]
        share = [np.mean([v[k] for v in vals]) for _, vals in cols]
        cen = np.round(x[idx[q]].mean(0) * 1e3).astype(int)
        print(f"{len(q):6d}  {str(cen):22s} {un[0]:8.1f} / {un[1]:5.1f}          " + " / ".join(f"{v:.4f}" for v in share))
    print("eps^2: " + " / ".join(f"{n} {np.mean([sum(v) for v in vals]):.4f}" for n, vals in cols))
    for k_ticks in (0, 8, 16, 32):
        e, un = [], []
        for traj, _ in cov["tec"]:
            c = np.zeros(len(x))
            for q in traj[:500 - k_ticks]:
                c[tree.query_ball_point(q, r)] += 1
            for _ in range(k_ticks):  # greedy set cover: the disk holding the most untouched target
                hole = np.where(t & (c == 0))[0]
                if not len(hole):
                    break
                j = max(set(i for h in hole for i in tree.query_ball_point(x[h], r)), key=lambda i: (c[ball[i]] == 0).dot(t[ball[i]]))
                c[ball[j]] += 1
            e.append(eps_of(p, c))
            un.append((t & (c == 0)).sum() / t.sum())
        print(f"tec, last {k_ticks:2d} ticks moved onto untouched target: eps(500) {np.mean(e):.3f}, untouched {np.mean(un):.1%}")


def path_limited(scan_dir, scan, r_mm, arg_mm, n_starts, mode):
    x, t = read_ply(f"{scan_dir}/{scan}.ply")
    r, step = r_mm * 1e-3, 6e-3
    tree = cKDTree(x)
    tgt = np.where(t)[0]
    slot = -np.ones(len(x), int)
    slot[tgt] = np.arange(len(tgt))
    ball = [np.array(b) for b in tree.query_ball_point(x, r)]
    ball_t = [slot[b][slot[b] >= 0] for b in ball]
    size = np.array([len(b) for b in ball], dtype=float)
    near = tree.query_ball_point(x, arg_mm * 1e-3)
    ph = 1.0 / len(tgt)
    out = []
    for s0 in start_points(len(x), 10, 1)[:n_starts]:
        ct, total, cur, goal = np.zeros(len(tgt)), 0.0, s0, None
        for _ in range(500):
            if mode == "greedy":
                best, best_e = cur, np.inf
                for j in near[cur]:
                    c2 = ct.copy()
                    c2[ball_t[j]] += 1
                    e = np.sum(np.maximum(ph - c2 / (total + size[j]), 0) ** 2)
                    if e < best_e:
                        best, best_e = j, e
                cur = best
            else:
                d = np.maximum(ph - ct / total, 0) if total > 0 else np.full(len(tgt), ph)
                k = (d * ct / total).sum() if total > 0 else 0.0
                if goal is None:
                    cand = np.array(near[cur])
                    gain = np.array([d[ball_t[j]].sum() - k * size[j] for j in cand])
                    dist = 1 + np.linalg.norm(x[cand] - x[cur], axis=1) / step
                    score = np.where(gain > 0, gain / dist, gain * dist)
                    goal = cand[np.argmax(score)]
                    goal = None if goal == cur else goal
                if goal is not None:
                    v = x[goal] - x[cur]
                    cur = tree.query(x[cur] + min(1.0, step / np.linalg.norm(v)) * v)[1]
                    goal = None if cur == goal else goal
            ct[ball_t[cur]] += 1
            total += size[cur]
        out.append(np.sqrt(np.sum(np.maximum(ph - ct / total, 0) ** 2) / (len(tgt) * ph * ph)))
    print(f"{scan} r_a = {r_mm} mm, {mode} {arg_mm} mm: eps(500) over {len(out)} starts "
          f"{' '.join(f'{e:.3f}' for e in out)}, mean {np.mean(out):.3f}")


def tour(scan_dir, scan, r_mm, rho_mm, n_starts, reach_mm=None):
    """A path-limited tour over the oracle's centres: budget b_j = 500 w_j ticks at centre j (w the
    oracle's time shares, oracle_coverage). A tick spent at a point credits the centres within RHO
    (one tick, shared in proportion to their remaining budgets). The next goal, among the centres within REACH (default everywhere), maximises
    the remaining budget within RHO of it divided by 1 + distance / 6 mm; the disk moves up to 6 mm
    per tick towards it, and stays there while the budget there is left."""
    x, t = read_ply(f"{scan_dir}/{scan}.ply")
    r, step, rho = r_mm * 1e-3, 6e-3, rho_mm * 1e-3
    tree = cKDTree(x)
    _, w_c, _ = oracle_coverage(x, t, r)
    inside = tree.query_ball_point(x, r)
    centres = np.array([j for j in range(len(x)) if t[inside[j]].any()])
    w = np.zeros(len(x))
    w[centres] = w_c
    p = t / t.sum()
    near_rho = tree.query_ball_point(x, rho)
    keep = np.where(w > 1e-4 * w.max())[0]
    out = []
    for s0 in start_points(len(x), 10, 1)[:n_starts]:
        budget = 500 * w.copy()
        c = np.zeros(len(x))
        cur, goal = s0, None
        for _ in range(500):
            if goal is None or budget[near_rho[goal]].max() <= 1e-9:
                rem = np.array([np.maximum(budget[near_rho[j]], 0).sum() for j in keep])
                d = np.linalg.norm(x[keep] - x[cur], axis=1)
                score = rem / (1 + d / step)
                if reach_mm is not None:
                    score[d > reach_mm * 1e-3] = -1
                goal = keep[np.argmax(score)]
            if goal != cur:
                v = x[goal] - x[cur]
                cur = tree.query(x[cur] + min(1.0, step / np.linalg.norm(v)) * v)[1]
            nb = near_rho[cur]
            pos = np.maximum(budget[nb], 0)
            if pos.sum() > 0:  # one tick of credit, shared in proportion to what is left
                budget[nb] -= pos * min(1.0, 1.0 / pos.sum())
            c[inside[cur]] += 1
        out.append(eps_of(p, c))
    print(f"{scan} r_a = {r_mm} mm, tour rho {rho_mm} mm: eps(500) over {len(out)} starts "
          f"{' '.join(f'{e:.3f}' for e in out)}, mean {np.mean(out):.3f}")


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
    if len(argv) == 6 and argv[1] == "untouched":
        untouched_report(argv[2], argv[3], argv[4], float(argv[5]))
        return 0
    if len(argv) in (6, 7) and argv[1] in ("greedy", "plan"):
        path_limited(argv[2], argv[3], float(argv[4]), float(argv[5]), int(argv[6]) if len(argv) == 7 else 10, argv[1])
        return 0
    if len(argv) in (6, 7, 8) and argv[1] == "tour":
        tour(argv[2], argv[3], float(argv[4]), float(argv[5]), int(argv[6]) if len(argv) >= 7 else 10,
             float(argv[7]) if len(argv) == 8 else None)
        return 0
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
