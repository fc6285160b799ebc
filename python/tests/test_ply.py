"""tec.read_ply / tec.write_ply: fields round trip exactly; bad files raise tec.ParseError."""

import numpy as np
import pytest

import tec
from conftest import DATA


@pytest.mark.parametrize("fmt", ["binary_little_endian", "binary_big_endian", "ascii"])
def test_round_trip_with_fields(tmp_path, fmt):
    rng = np.random.default_rng(5)
    n = 257
    P = rng.normal(size=(n, 3))
    C = rng.integers(0, 256, size=(n, 3), dtype=np.uint8)
    N = P / np.linalg.norm(P, axis=1, keepdims=True)
    heat = rng.random(n).astype(np.float32).astype(np.float64)  # fields are float properties
    path = tmp_path / f"cloud_{fmt}.ply"
    tec.write_ply(path, P, colors=C, normals=N, fields={"heat": heat}, format=fmt, comment="round trip")
    c = tec.read_ply(path)
    assert np.array_equal(c.positions, P) and np.array_equal(c.normals, N)   # doubles, exact
    assert c.colors.dtype == np.uint8 and np.array_equal(c.colors, C)
    assert np.array_equal(c.fields["heat"], heat)
    assert c.report["format"] == fmt and "round trip" in c.report["comments"]
    # a PointCloud writes back the same file
    tec.write_ply(tmp_path / "again.ply", c, format=fmt, comment="round trip")
    assert (tmp_path / "again.ply").read_bytes() == path.read_bytes()
    without = tec.read_ply(path, fields=False)
    assert without.fields == {} and "heat" in without.report["skipped_properties"]


def test_read_views_and_scan_contents():
    c = tec.read_ply(DATA / "scans" / "cup.ply")
    assert len(c) == 1458 and c.colors.shape == (1458, 3) and c.normals is None
    assert not c.positions.flags.owndata and c.positions.flags.c_contiguous
    assert (c.colors[:, 0] == 255).sum() > 0


def test_voxel_grid_keeps_fields():
    c = tec.read_ply(DATA / "scans" / "cup.ply")
    c.fields["one"] = np.ones(len(c))
    v = tec.voxel_grid(c, 0.006)
    assert 0 < len(v) < len(c) and np.allclose(v.fields["one"], 1.0)


def test_errors(tmp_path):
    # A missing file is not a parse error: tec::FileError (a tec.RuntimeError) names the file and
    # the system's reason.
    with pytest.raises(tec.RuntimeError, match=r"missing.ply' for reading: No such file or directory"):
        tec.read_ply(tmp_path / "missing.ply")
    bad = tmp_path / "bad.ply"
    bad.write_text("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                   "end_header\n0 0 0\n1 2 x\n")
    with pytest.raises(RuntimeError, match=r"bad.ply:line 9"):
        tec.read_ply(bad)
    P = np.zeros((4, 3))
    with pytest.raises(ValueError, match="outside 0..255"):
        tec.write_ply(tmp_path / "c.ply", P, colors=np.full((4, 3), 300))
    with pytest.raises(ValueError, match=r"colors must have shape \(4, 3\)"):
        tec.write_ply(tmp_path / "c.ply", P, colors=np.zeros((3, 3), dtype=np.uint8))
    with pytest.raises(ValueError, match="has 3 entries, expected 4"):
        tec.write_ply(tmp_path / "c.ply", P, fields={"heat": np.zeros(3)})
    with pytest.raises(ValueError, match="format must be"):
        tec.write_ply(tmp_path / "c.ply", P, format="json")
    with pytest.raises(tec.RuntimeError, match="cannot open"):
        tec.write_ply(tmp_path / "no" / "such" / "dir.ply", P)
