"""tec.Explorer: the same exploration as the C++ tool tec-explore, bit for bit, and its errors."""

import os
import subprocess
import threading
import time

import numpy as np
import pytest

import tec
from conftest import DATA

CUP = DATA / "scans" / "cup.ply"
STEPS, AGENTS, SEED, NK = 120, 2, 4, 30


@pytest.fixture(scope="module")
def cup_basis(cup):
    # tec-explore's defaults: the accurate Laplacian with 40 neighbours
    L, M = tec.point_cloud_laplacian(cup.positions, n_neighbors=40)
    return tec.compute_eigenbasis(L, M, NK)


def cup_target(cup):
    return (cup.colors[:, 0] == 255).astype(np.float64)  # tec-explore's --target red


def make(cup, basis, **kw):
    starts = tec.random_start_points(len(cup), AGENTS, SEED)
    return tec.Explorer(cup, cup_target(cup), basis, starts, **kw)


@pytest.mark.skipif("TEC_EXPLORE" not in os.environ, reason="tec-explore was not built (TEC_BUILD_EXAMPLES=OFF)")
def test_same_trajectory_heat_and_coverage_as_tec_explore(cup, cup_basis, tmp_path):
    # The C++ program on the file ...
    subprocess.run([os.environ["TEC_EXPLORE"], "--in", str(CUP), "--out", str(tmp_path), "--nk", str(NK),
                    "--steps", str(STEPS), "--agents", str(AGENTS), "--seed", str(SEED)],
                   check=True, capture_output=True)
    # ... and the same run through the bindings: read_ply -> numpy -> point_cloud_laplacian ->
    # scipy.sparse -> compute_eigenbasis -> Explorer. Every conversion on the way must be exact.
    ex = make(cup, cup_basis)
    rec = ex.step(STEPS, record=True)
    traj = tec.read_ply(tmp_path / "trajectory.ply")  # double positions, agent by agent
    mine = rec["positions"].transpose(1, 0, 2).reshape(-1, 3)
    assert traj.positions.shape == mine.shape
    assert np.array_equal(traj.positions, mine)
    assert np.array_equal(traj.fields["agent"], np.repeat(np.arange(AGENTS), STEPS))
    # fields are written as float32: equal after the same rounding
    heat = tec.read_ply(tmp_path / "heat.ply").fields["potential"]
    assert np.array_equal(heat, ex.potential().astype(np.float32))
    coverage = tec.read_ply(tmp_path / "coverage.ply").fields["coverage"]
    assert np.array_equal(coverage, (ex.coverage / ex.coverage_total).astype(np.float32))
    target = tec.read_ply(tmp_path / "target.ply").fields["target"]
    assert np.array_equal(target, ex.target.astype(np.float32))
    # trajectory.csv holds the normals (9 significant digits), epsilon.csv the metric (6)
    csv = np.loadtxt(tmp_path / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.allclose(csv[:, 5:8], rec["normals"].reshape(-1, 3), rtol=0, atol=1e-8)
    eps = np.loadtxt(tmp_path / "epsilon.csv", delimiter=",", skiprows=1)
    assert np.allclose(eps[1:, 1], rec["metric"], rtol=1e-5)
    assert np.allclose(eps[1:, 2], rec["untouched"], rtol=1e-5, atol=1e-6)


def test_several_agents_and_outputs(cup, cup_basis):
    ex = make(cup, cup_basis)
    assert ex.n_agents == AGENTS and ex.size == len(cup) and ex.ticks == 0
    assert ex.time_step == pytest.approx(10 * ex.spacing**2)
    e0 = ex.metric
    ex.step(60)
    assert ex.ticks == 60 and ex.metric < e0 and ex.ok.all()
    assert ex.positions.shape == ex.normals.shape == ex.gradients.shape == (AGENTS, 3)
    assert np.allclose(np.linalg.norm(ex.normals, axis=1), 1)
    lines = ex.normal_lines                                  # Plücker [d, m], m = x' x d
    assert lines.shape == (AGENTS, 6)
    assert np.allclose(lines[:, 3:], np.cross(ex.positions_world, lines[:, :3]), atol=1e-12)
    cov = ex.coverage
    assert not cov.flags.writeable and cov.sum() == pytest.approx(ex.coverage_total)
    before = cov.copy()
    ex.step(5)
    assert not np.array_equal(before, cov)                   # a live view of the C++ field
    assert ex.potential().shape == (len(cup),) and np.array_equal(ex.heat(), ex.potential())
    # the world frame follows the object pose; the object frame does not change
    T = np.eye(4)
    T[:3, 3] = [1.0, 2.0, 3.0]
    p = ex.positions.copy()
    ex.set_object_pose(T)
    assert np.allclose(ex.positions_world, p + [1.0, 2.0, 3.0]) and np.array_equal(ex.positions, p)
    assert np.array_equal(ex.object_pose, T)
    # set_target with reset: the coverage starts over
    ex.set_target(np.ones(len(cup)))
    assert ex.coverage_total == 0 and ex.metric == pytest.approx(1.0)


def test_gaussian_footprint_and_tuple_basis(cup, cup_basis):
    b = cup_basis
    ex = make(cup, (b.eigenvalues, b.phi, b.mass), footprint="gaussian", sharpness=2.0, potential="accumulating")
    ex.step(20)
    assert ex.ok.all() and ex.metric < 1.0


def test_the_gil_is_released_during_step(cup, cup_basis):
    ex = make(cup, cup_basis)
    worker = threading.Thread(target=ex.step, args=(40000,))  # about 0.4 s quiet, seconds under load
    beats = []
    worker.start()
    t_start = time.perf_counter()
    while worker.is_alive():
        beats.append(time.perf_counter())         # pure Python: runs only while the GIL is free
        time.sleep(0.001)
    worker.join()
    span = time.perf_counter() - t_start
    gaps = np.diff([t_start] + beats)
    # with the GIL held for the whole call the main thread would stall for the entire span
    assert ex.ticks == 40000 and span > 0.1
    assert len(beats) > 20 and gaps.max() < 0.5 * span


def test_busy_explorer_refuses_a_second_thread(cup, cup_basis):
    ex = make(cup, cup_basis)
    worker = threading.Thread(target=ex.step, args=(5000,))
    worker.start()
    refused = None
    while worker.is_alive() and refused is None:
        try:
            ex.metric                          # a read while the other thread is inside step()
        except tec.RuntimeError as e:
            refused = str(e)
    worker.join()
    assert refused is not None and "another thread is running step()" in refused
    assert ex.ticks == 5000                    # the step itself was not disturbed


@pytest.mark.parametrize("kw, message", [
    (dict(footprint="square"), "footprint must be one of 'disk', 'gaussian'"),
    (dict(radius=-1.0), "radius"),
    (dict(n_fit=2), "n_fit = 2 must be in"),
    (dict(v_max=np.nan), "v_max"),
    (dict(mode="sparse"), "mode must be one of"),
    (dict(time_step=0.0), "time_step"),
    (dict(alpha=-1.0), "alpha"),
    (dict(lookahead=65), "lookahead = 65 must be in"),
])
def test_bad_options(cup, cup_basis, kw, message):
    with pytest.raises(ValueError, match=message):
        make(cup, cup_basis, **kw)


def test_bad_arrays(cup, cup_basis):
    p = cup_target(cup)
    starts = cup.positions[:2]
    with pytest.raises(ValueError, match="target has 10 entries"):
        tec.Explorer(cup, p[:10], cup_basis, starts)
    with pytest.raises(ValueError, match="negative or not finite"):
        tec.Explorer(cup, -p, cup_basis, starts)
    with pytest.raises(ValueError, match="empty"):
        tec.Explorer(cup, np.zeros_like(p), cup_basis, starts)
    with pytest.raises(ValueError, match="real numbers"):
        tec.Explorer(cup, p.astype(np.complex128), cup_basis, starts)
    with pytest.raises(ValueError, match="the eigenbasis has 1458 points, the cloud 100"):
        tec.Explorer(cup.positions[:100], p[:100], cup_basis, starts)
    with pytest.raises(ValueError, match="start position is not finite"):
        tec.Explorer(cup, p, cup_basis, np.full((1, 3), np.nan))
    with pytest.raises(ValueError, match="no agents"):
        tec.Explorer(cup, p, cup_basis, np.zeros((0, 3)))
    with pytest.raises(ValueError, match="outside 0..1457"):
        tec.Explorer(cup, p, cup_basis, np.array([5000]))
    with pytest.raises(ValueError, match="tec.Eigenbasis"):
        tec.Explorer(cup, p, "basis", starts)
    P = cup.positions.copy()
    P[3] = np.nan
    with pytest.raises(ValueError, match="point 3 has a non-finite coordinate"):
        tec.Explorer(P, p, cup_basis, starts)
    ex = tec.Explorer(cup, p, cup_basis, starts)
    with pytest.raises(ValueError, match="agent 5 of 2"):
        ex.set_agent_position_world(5, [0, 0, 0])
    with pytest.raises(ValueError, match="rigid transform"):
        ex.set_object_pose(2 * np.eye(4))
    with pytest.raises(ValueError, match="n = -1"):
        ex.step(-1)
