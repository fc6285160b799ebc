#!/usr/bin/env python3
"""The binding's overhead in instructions (independent of the machine's load).

Run it twice under callgrind, with 1 and with 3 calls; the difference of the two totals is
what two complete Python calls of tec.point_cloud_laplacian cost, and the difference of the
inclusive cost of tec::point_cloud_laplacian<double> between the two profiles is what tec's
C++ function itself costs in those two calls:

    PYTHONPATH=build/python python3 -c "import tec; tec.write_ply('/tmp/bunny2996.ply', tec.bunny_cloud(2996).positions)"
    for n in 1 3; do PYTHONPATH=build/python valgrind --tool=callgrind --callgrind-out-file=cg_$n.out \
        /usr/bin/python3 python/benchmarks/overhead_callgrind.py /tmp/bunny2996.ply $n; done
    callgrind_annotate --inclusive=yes cg_N.out | grep 'tec::point_cloud_laplacian<double>(Eigen::Matrix<double, 3, -1, 0, 3, -1> const&, tec::PointCloudLaplacianOptions const&, tec::LaplacianWorkspace'
"""
import sys

import numpy as np

import tec

P = np.ascontiguousarray(tec.read_ply(sys.argv[1]).positions)
tec.point_cloud_laplacian(P[:100], threads=1)  # warm-up: the scipy.sparse paths are imported
for _ in range(int(sys.argv[2])):
    tec.point_cloud_laplacian(P, threads=1)    # one thread: callgrind runs threads one at a time
