"""Point clouds: PLY files with fields, the voxel grid, the bundled bunny (tec/cloud/*.hpp)."""

import os
from dataclasses import dataclass, field

import numpy as np

from . import _tec


@dataclass
class PointCloud:
    """A point cloud as numpy arrays, one row per point (tec::PointCloud<double>).

    positions (n, 3) float64; colors (n, 3) uint8 or None; normals (n, 3) or None; alphas (n,)
    uint8 or None; fields {name: (n,) float64} (per-point values: heat, coverage, a target...).
    From read_ply the arrays are views of the C++ reader's buffers (no copies).
    """
    positions: np.ndarray
    colors: np.ndarray = None
    normals: np.ndarray = None
    alphas: np.ndarray = None
    fields: dict = field(default_factory=dict)
    report: dict = None  # read_ply: what the reader saw (format, dropped points, skipped properties...)

    def __len__(self):
        return int(np.shape(self.positions)[0])


def _cloud(d, report=None):
    return PointCloud(d["positions"], d["colors"], d["normals"], d["alphas"], dict(d["fields"]), report)


def read_ply(path, fields=True):
    """Reads a PLY point cloud (ascii or binary, any scalar types; tec/cloud/ply.hpp). With
    fields=True every other scalar vertex property becomes a field. Points with a non-finite
    coordinate are dropped (counted in .report["dropped_non_finite"]). Raises tec.ParseError
    (a RuntimeError) naming the file and the place for a malformed file."""
    d = _tec.read_ply(os.fspath(path), bool(fields))
    return _cloud(d, d["report"])


def write_ply(path, cloud, *, colors=None, normals=None, alphas=None, fields=None, format="binary_little_endian",
              comment=""):
    """Writes a PLY point cloud: `cloud` a PointCloud or an (n, 3) array of positions (then the
    keyword arguments give the attributes). Positions and normals as double, colours as uchar,
    each field as a float property of its name. format: binary_little_endian (default),
    binary_big_endian or ascii (shortest exact text)."""
    if isinstance(cloud, PointCloud):
        positions = cloud.positions
        colors = cloud.colors if colors is None else colors
        normals = cloud.normals if normals is None else normals
        alphas = cloud.alphas if alphas is None else alphas
        fields = cloud.fields if fields is None else fields
    else:
        positions = cloud
    _tec.write_ply(os.fspath(path), positions, colors, alphas, normals, fields if fields is not None else {}, format,
                   comment)


def read_ply_mesh(path):
    """(verts (n, 3) float64, faces (F, 3) int32) of a PLY mesh; polygons are fanned into triangles."""
    return _tec.read_ply_mesh(os.fspath(path))


def voxel_grid(cloud, leaf):
    """One point per occupied voxel of edge `leaf` at its centroid; colours, normals and fields
    averaged (tec::voxel_grid, as PCL's VoxelGrid)."""
    if not isinstance(cloud, PointCloud):
        cloud = PointCloud(cloud)
    return _cloud(_tec.voxel_grid(cloud.positions, cloud.colors, cloud.alphas, cloud.normals, cloud.fields, leaf))


def data_dir():
    """tec's bundled data folder (the source tree's data/ or <prefix>/share/tec/data)."""
    from . import _paths
    return _paths.data_dir


def bunny_cloud(n_points, seed=1, data_dir=None):
    """The bundled Stanford bunny as a cloud of exactly n_points (2 million area-uniform samples,
    then a voxel grid sized to the count; the paper's Table I sizes 2996 ... 18001), with normals."""
    return _cloud(_tec.bunny_cloud(os.fspath(data_dir) if data_dir is not None else globals()["data_dir"](),
                                   n_points, seed))


def point_spacing(points, k=3):
    """h: the mean distance of each point to its k nearest other points (Eq. 21's spacing)."""
    if isinstance(points, PointCloud):
        points = points.positions
    return _tec.point_spacing(points, k)
