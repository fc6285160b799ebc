// Point clouds in and out (PLY with fields), the bundled bunny, point spacing, seeded starts.
// A cloud crosses into Python as a dict of numpy views of one heap PointCloud<double>
// (positions (n, 3) float64, colors (n, 3) uint8, alphas (n,) uint8, normals (n, 3),
// fields {name: (n,)}): no copies; python/tec/cloud.py wraps it in tec.PointCloud.

#include "common.hpp"

#include <tec/cloud/filters.hpp>
#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/ply.hpp>
#include <tec/cloud/point_cloud.hpp>
#include <tec/cloud/sampling.hpp>

#include <cstdint>
#include <filesystem>
#include <string>

namespace tecpy {
namespace {

using Cloud = tec::PointCloud<double>;

py::dict cloud_to_python(std::unique_ptr<Cloud> cloud) {
  const Cloud& c = *cloud;
  py::capsule base = owner(std::move(cloud));
  py::dict out;
  out["positions"] = rows3(c.positions, base, true);
  out["colors"] = c.has_colors() ? py::object(rows3(c.colors, base, true)) : py::object(py::none());
  out["alphas"] = c.has_alphas() ? py::object(view(c.alphas.data(), {static_cast<py::ssize_t>(c.alphas.cols())}, base, true))
                                 : py::object(py::none());
  out["normals"] = c.has_normals() ? py::object(rows3(c.normals, base, true)) : py::object(py::none());
  py::dict fields;
  for (const auto& f : c.fields) fields[py::str(f.name)] = view(f.values.data(), {static_cast<py::ssize_t>(f.values.size())}, base, true);
  out["fields"] = fields;
  return out;
}

/// 0..255 integers (any integer dtype) with `rows` × `cols` entries, into an Eigen uint8 matrix.
template <int Rows>
Eigen::Matrix<std::uint8_t, Rows, Eigen::Dynamic> bytes(py::handle obj, const std::string& what, Index n) {
  py::array a = py::array::ensure(obj);
  if (!a) invalid(what + " must be a numpy array of integers 0..255");
  const char kind = a.dtype().kind();
  if (kind != 'u' && kind != 'i') invalid(what + " must hold integers 0..255 (uint8), got dtype " + dtype_name(a));
  const bool ok_shape = Rows == 1 ? (a.ndim() == 1 && a.shape(0) == n) : (a.ndim() == 2 && a.shape(0) == n && a.shape(1) == Rows);
  if (!ok_shape)
    invalid(what + " must have shape " + (Rows == 1 ? "(" + std::to_string(n) + ",)" : "(" + std::to_string(n) + ", 3)") +
            " for " + std::to_string(n) + " points");
  auto v = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
  Eigen::Matrix<std::uint8_t, Rows, Eigen::Dynamic> out(Rows, n);
  const std::int64_t* p = v.data();
  for (Index i = 0; i < Rows * n; ++i) {
    if (p[i] < 0 || p[i] > 255) invalid(what + ": value " + std::to_string(p[i]) + " at flat index " + std::to_string(i) + " is outside 0..255");
    out.data()[i] = static_cast<std::uint8_t>(p[i]);
  }
  return out;
}

Cloud cloud_from_python(py::handle positions_obj, py::handle colors, py::handle alphas, py::handle normals, py::handle fields) {
  Cloud c;
  c.positions = positions(positions_obj, "positions");
  const Index n = c.size();
  if (!colors.is_none()) c.colors = bytes<3>(colors, "colors", n);
  if (!alphas.is_none()) c.alphas = bytes<1>(alphas, "alphas", n);
  if (!normals.is_none()) {
    c.normals = positions(normals, "normals");
    if (c.normals.cols() != n) invalid("normals has " + std::to_string(c.normals.cols()) + " rows for " + std::to_string(n) + " points");
  }
  if (!fields.is_none()) {
    if (!py::isinstance<py::dict>(fields)) invalid("fields must be a dict {name: array of n values}");
    for (auto [key, value] : fields.cast<py::dict>()) {
      if (!py::isinstance<py::str>(key)) invalid("fields: every key must be a str (the PLY property name)");
      const auto name = key.cast<std::string>();
      c.set_field(name, vector(value, "fields['" + name + "']", n));
    }
  }
  return c;
}

tec::PlyFormat format_from(const std::string& name) {
  if (name == "binary_little_endian" || name == "binary") return tec::PlyFormat::binary_little_endian;
  if (name == "binary_big_endian") return tec::PlyFormat::binary_big_endian;
  if (name == "ascii") return tec::PlyFormat::ascii;
  invalid("write_ply: format must be 'binary_little_endian', 'binary_big_endian' or 'ascii', got '" + name + "'");
}

}  // namespace

void init_cloud(py::module_& m) {
  m.def(
      "read_ply",
      [](const std::string& path, bool fields) {
        auto cloud = std::make_unique<Cloud>();
        tec::PlyReadReport report;
        {
          py::gil_scoped_release nogil;
          *cloud = tec::read_ply<double>(std::filesystem::path(path), &report, tec::PlyReadOptions{fields});
        }
        py::dict out = cloud_to_python(std::move(cloud));
        py::dict r;
        r["format"] = tec::detail::ply::format_name(report.format);  // the PLY header word
        r["vertices_in_file"] = report.vertices_in_file;
        r["dropped_non_finite"] = report.dropped_non_finite;
        r["skipped_properties"] = report.skipped_properties;
        r["skipped_elements"] = report.skipped_elements;
        r["comments"] = report.comments;
        out["report"] = r;
        return out;
      },
      py::arg("path"), py::arg("fields"));

  m.def(
      "write_ply",
      [](const std::string& path, py::handle positions_obj, py::handle colors, py::handle alphas, py::handle normals,
         py::handle fields, const std::string& format, const std::string& comment) {
        Cloud cloud = cloud_from_python(positions_obj, colors, alphas, normals, fields);
        tec::PlyWriteOptions options;
        options.format = format_from(format);
        options.comment = comment;
        py::gil_scoped_release nogil;
        tec::write_ply(std::filesystem::path(path), cloud, options);
      },
      py::arg("path"), py::arg("positions"), py::arg("colors"), py::arg("alphas"), py::arg("normals"), py::arg("fields"),
      py::arg("format"), py::arg("comment"));

  m.def(
      "read_ply_mesh",
      [](const std::string& path) {
        auto mesh = std::make_unique<tec::TriangleMeshd>();
        {
          py::gil_scoped_release nogil;
          *mesh = tec::read_ply_mesh<double>(std::filesystem::path(path));
        }
        const auto& v = mesh->vertices;
        const auto& f = mesh->faces;
        py::capsule base = owner(std::move(mesh));
        return py::make_tuple(rows3(v, base, true), rows3(f, base, true));
      },
      py::arg("path"));

  m.def(
      "voxel_grid",
      [](py::handle positions_obj, py::handle colors, py::handle alphas, py::handle normals, py::handle fields, double leaf) {
        const Cloud cloud = cloud_from_python(positions_obj, colors, alphas, normals, fields);
        auto out = std::make_unique<Cloud>();
        {
          py::gil_scoped_release nogil;
          *out = tec::voxel_grid(cloud, leaf);
        }
        return cloud_to_python(std::move(out));
      },
      py::arg("positions"), py::arg("colors"), py::arg("alphas"), py::arg("normals"), py::arg("fields"), py::arg("leaf"));

  m.def(
      "bunny_cloud",
      [](const std::string& data_dir, Index n_points, std::uint64_t seed) {
        auto cloud = std::make_unique<Cloud>();
        {
          py::gil_scoped_release nogil;
          *cloud = tec::bunny_cloud<double>(std::filesystem::path(data_dir), n_points, seed);
        }
        return cloud_to_python(std::move(cloud));
      },
      py::arg("data_dir"), py::arg("n_points"), py::arg("seed"));

  m.def(
      "point_spacing",
      [](py::handle points, Index k) {
        const tec::KdTree<double> tree(positions(points, "points"));
        return tec::point_spacing(tree, k);
      },
      py::arg("points"), py::arg("k") = 3,
      "Mean distance of each point to its k nearest other points (the spacing h of Eq. 21).");

}

}  // namespace tecpy
