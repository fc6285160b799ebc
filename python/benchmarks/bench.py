#!/usr/bin/env python3
"""tec from Python against scipy (and robust_laplacian when installed), in one run.

    PYTHONPATH=build/python /usr/bin/python3 python/benchmarks/bench.py [--sizes 2996 9097] [--k 25 50 100]

For each bunny cloud (tec.bunny_cloud, the paper's Table I sizes):
- the Laplacian: tec.point_cloud_laplacian called from Python, next to the same C++ call timed
  inside C++ (steady_clock around tec::point_cloud_laplacian only) in the same run; their
  difference is the binding's overhead (numpy in, scipy.sparse out);
- the eigenbasis: tec.eigenbasis(L, M, k) from Python, the same call timed inside C++, and
  scipy.sparse.linalg.eigsh(L, k, M, sigma) on the same (L, M) with tec's own shift sigma;
- robust_laplacian.point_cloud_laplacian on the same points, only if that package imports.
Medians over --repeats runs; the Python and C++ timings alternate so that the machine's load
drifts over both alike. The overhead is the median of the paired differences.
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
from tec._spectral import _csc_arrays


def median_ms(xs):
    return 1e3 * statistics.median(xs)


def paired(py_call, native_call, repeats):
    """(python seconds, native seconds) lists, alternating, after one warm-up of each."""
    py_call()
    native_call()
    py, cpp = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        py_call()
        py.append(time.perf_counter() - t0)
        cpp.extend(native_call())
    return py, cpp


def report(name, py, cpp):
    diff = [p - c for p, c in zip(py, cpp)]
    over = statistics.median(diff) / statistics.median(cpp)
    print(f"  {name:<34} python {median_ms(py):9.2f} ms   C++ {median_ms(cpp):9.2f} ms   "
          f"overhead {1e3 * statistics.median(diff):+7.3f} ms = {100 * over:+6.2f} %  (goal < 5 %)")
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
            report(f"point_cloud_laplacian ({mode})",
                   *paired(lambda: tec.point_cloud_laplacian(P, mode=mode),
                           lambda: _tec.native_laplacian_seconds(P, 1e-5, 30, mode, 0, 1), args.repeats))
        if rl:
            ts = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                rl.point_cloud_laplacian(P)
                ts.append(time.perf_counter() - t0)
            print(f"  robust_laplacian.point_cloud_laplacian  {median_ms(ts):9.2f} ms")
        L, M = tec.point_cloud_laplacian(P)
        data, indices, indptr, nn = _csc_arrays(L)
        m = M.diagonal()
        sigma = -1e-6 * 4 * np.pi / m.sum()  # tec's own shift (EigenbasisOptions::shift_factor = 1e-6)
        for k in args.k:
            py, cpp = paired(lambda: tec.eigenbasis(L, M, k),
                             lambda: _tec.native_eigenbasis_seconds(data, indices, indptr, nn, m, k, 1), args.repeats)
            report(f"eigenbasis k = {k}", py, cpp)
            ts = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                w, _ = eigsh(L, k, M, sigma=sigma)
                ts.append(time.perf_counter() - t0)
            lam, _ = tec.eigenbasis(L, M, k)
            err = np.abs(lam[1:] - w[1:]).max() / lam[-1]
            print(f"  {'eigsh(L, k, M, sigma=%.3g)' % sigma:<34} scipy  {median_ms(ts):9.2f} ms   "
                  f"tec is {statistics.median(ts) / statistics.median(py):5.2f}x faster (goal >= 2x); "
                  f"max |lambda_tec - lambda_eigsh| / lambda_k = {err:.1e}")


if __name__ == "__main__":
    main()
