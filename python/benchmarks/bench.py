#!/usr/bin/env python3
"""tec from Python against scipy (and robust_laplacian when installed), in one run.

    PYTHONPATH=build/python /usr/bin/python3 python/benchmarks/bench.py [--sizes 2996 9097] [--k 25 50 100]

For each bunny cloud (tec.bunny_cloud, the paper's Table I sizes):
- the Laplacian: tec.point_cloud_laplacian called from Python (perf_counter around the call),
  and the time the same call spent inside tec's C++ function (steady_clock around
  tec::point_cloud_laplacian in the binding, tec._tec.last_native_seconds()); their difference is
  the binding's overhead (numpy in, the views and scipy.sparse matrices out);
- the eigenbasis: tec.eigenbasis(L, M, k) the same way, and scipy.sparse.linalg.eigsh(L, k, M,
  sigma) on the same (L, M) with tec's own shift sigma, alternating with tec's calls;
- robust_laplacian.point_cloud_laplacian on the same points, only if that package imports;
- for reference, the same C++ calls in a loop inside C++ ("C++ loop alone").
Medians over --repeats calls; the overhead is the median of the per-call differences (both
clocks read around the same call, so the machine's load cancels out of the difference).
"""

import argparse
import os
import statistics
import sys
import time

import numpy as np
from scipy.sparse.linalg import eigsh

import tec
from tec import _tec


def median_ms(xs):
    return 1e3 * statistics.median(xs)


def paired(py_call, repeats, between=None):
    """(python seconds, seconds inside tec's C++) per call, after one warm-up; `between` (if
    given) runs after each call (the competitor, so that both see the same load)."""
    py_call()
    py, cpp = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        py_call()
        py.append(time.perf_counter() - t0)
        cpp.append(_tec.last_native_seconds())
        if between:
            between()
    return py, cpp


def report(name, py, cpp, alone):
    diff = [p - c for p, c in zip(py, cpp)]
    over = statistics.median(diff) / statistics.median(cpp)
    print(f"  {name:<34} python {median_ms(py):9.2f} ms   C++ inside the call {median_ms(cpp):9.2f} ms "
          f"(C++ loop alone {median_ms(alone):9.2f} ms)   overhead {1e3 * statistics.median(diff):+7.3f} ms = "
          f"{100 * over:+6.2f} %  (goal < 5 %)")
    return over


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[2996])
    ap.add_argument("--k", type=int, nargs="+", default=[25, 50, 100])
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    try:
        import robust_laplacian as rl
    except ImportError:
        rl = None
    print(f"tec {tec.__version__}, numpy {np.__version__}, scipy {__import__('scipy').__version__}, "
          f"{os.cpu_count()} cores, python {sys.version.split()[0]}")
    print("robust_laplacian: " + ("installed, timed below" if rl else "not installed: its timing is skipped"))
    for n in args.sizes:
        cloud = tec.bunny_cloud(n)
        P = np.ascontiguousarray(cloud.positions)
        print(f"\nbunny, {len(P)} points (medians of {args.repeats})")
        for mode in ("accurate", "compat"):
            report(f"point_cloud_laplacian ({mode})", *paired(lambda: tec.point_cloud_laplacian(P, mode=mode),
                                                               args.repeats),
                   _tec.native_laplacian_seconds(P, 1e-5, 30, mode, 0, args.repeats))
        if rl:
            ts = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                rl.point_cloud_laplacian(P)
                ts.append(time.perf_counter() - t0)
            print(f"  robust_laplacian.point_cloud_laplacian  {median_ms(ts):9.2f} ms")
        L, M = tec.point_cloud_laplacian(P)
        m = M.diagonal()
        sigma = -1e-6 * 4 * np.pi / M.sum()  # tec's own shift (EigenbasisOptions::shift_factor = 1e-6)
        for k in args.k:
            ts = []

            def scipy_eigsh():
                t0 = time.perf_counter()
                eigsh(L, k, M, sigma=sigma)
                ts.append(time.perf_counter() - t0)
            py, cpp = paired(lambda: tec.eigenbasis(L, M, k), args.repeats, scipy_eigsh)
            report(f"eigenbasis k = {k}", py, cpp,
                   _tec.native_eigenbasis_seconds(L.data, L.indices, L.indptr, L.shape[0], m, k, args.repeats))
            w, _ = eigsh(L, k, M, sigma=sigma)
            lam, _ = tec.eigenbasis(L, M, k)
            err = np.abs(lam[1:] - w[1:]).max() / lam[-1]
            print(f"  {'eigsh(L, k, M, sigma=%.3g)' % sigma:<34} scipy  {median_ms(ts):9.2f} ms   "
                  f"tec is {statistics.median(ts) / statistics.median(py):5.2f}x faster (goal >= 2x); "
                  f"max |lambda_tec - lambda_eigsh| / lambda_k = {err:.1e}")


if __name__ == "__main__":
    main()
