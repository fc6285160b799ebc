"""Shared fixtures of the Python tests (run by ctest with PYTHONPATH at the build's module)."""

import os
import pathlib

import numpy as np
import pytest

import tec

DATA = pathlib.Path(os.environ.get("TEC_DATA_DIR", tec.data_dir()))
SOURCE = pathlib.Path(os.environ.get("TEC_SOURCE_DIR", DATA.parent))


@pytest.fixture(scope="session")
def cup():
    """The simulated cup scan (1458 points, 3 mm voxels, pure-red target)."""
    return tec.read_ply(DATA / "scans" / "cup.ply")


@pytest.fixture(scope="session")
def cup_laplacian(cup):
    return tec.point_cloud_laplacian(cup.positions)


def sphere(n, seed=1):
    """n random points on the unit sphere."""
    x = np.random.default_rng(seed).normal(size=(n, 3))
    return x / np.linalg.norm(x, axis=1, keepdims=True)
