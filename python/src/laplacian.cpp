// The robust Laplacian (include/tec/spectral/laplacian.hpp) for numpy. Returns the CSC
// arrays of L (data, indices, indptr) and the lumped mass M as numpy views of one heap
// LaplacianMatrices (no copies); python/tec/spectral.py builds the scipy.sparse matrices on
// them. The GIL is released while tec computes.

#include "common.hpp"

#include <tec/spectral/laplacian.hpp>

#include <chrono>
#include <cstdint>
#include <limits>

namespace tecpy {

/// Seconds the last point_cloud_laplacian / mesh_laplacian / compute_eigenbasis call of this
/// thread spent inside tec (steady_clock around the C++ function only): the benchmark subtracts
/// it from the same call's Python time to get the binding's overhead exactly.
double& last_native_seconds() {
  static thread_local double seconds = 0;
  return seconds;
}

namespace {

template <class F>
decltype(auto) timed(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  decltype(auto) out = f();
  last_native_seconds() = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

using Matrices = tec::LaplacianMatrices<double>;

py::tuple matrices_to_python(std::unique_ptr<Matrices> lm) {
  lm->L.makeCompressed();  // already compressed: a no-op that makes the arrays' meaning certain
  const auto& L = lm->L;
  const auto& M = lm->M;
  static_assert(sizeof(*L.innerIndexPtr()) == 4, "Eigen's default StorageIndex (int) is scipy's int32");
  const auto n = static_cast<py::ssize_t>(L.rows());
  const auto nnz = static_cast<py::ssize_t>(L.nonZeros());
  const Index degenerate = lm->degenerate_points;
  py::capsule base = owner(std::move(lm));
  return py::make_tuple(view(L.valuePtr(), {nnz}, base, true), view(L.innerIndexPtr(), {nnz}, base, true),
                        view(L.outerIndexPtr(), {n + 1}, base, true), view(M.data(), {n}, base, true), degenerate);
}

tec::PointCloudLaplacianOptions options_from(double mollify_factor, Index n_neighbors, const std::string& mode,
                                             Index threads) {
  tec::PointCloudLaplacianOptions o;
  o.mollify_factor = mollify_factor;
  o.n_neighbors = n_neighbors;
  if (mode == "accurate") o.mode = tec::LaplacianMode::accurate;
  else if (mode == "compat") o.mode = tec::LaplacianMode::compat;
  else invalid("point_cloud_laplacian: mode must be 'accurate' or 'compat', got '" + mode + "'");
  if (threads < 0) invalid("point_cloud_laplacian: threads = " + std::to_string(threads) + " must be >= 0 (0 = all cores)");
  o.threads = threads;
  return o;
}

Eigen::Matrix<std::int32_t, 3, Eigen::Dynamic> faces_from(py::handle obj) {
  py::array a = py::array::ensure(obj);
  if (!a) invalid("faces must be a numpy array of vertex indices, shape (F, 3)");
  const char kind = a.dtype().kind();
  if (kind != 'i' && kind != 'u') invalid("faces must hold integer vertex indices, got dtype " + dtype_name(a));
  if (a.ndim() != 2 || a.shape(1) != 3) invalid("faces must have shape (F, 3)");
  auto v = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
  Eigen::Matrix<std::int32_t, 3, Eigen::Dynamic> out(3, v.shape(0));
  for (py::ssize_t k = 0; k < 3 * v.shape(0); ++k) {
    const std::int64_t x = v.data()[k];
    if (x < 0 || x > std::numeric_limits<std::int32_t>::max())
      invalid("faces: index " + std::to_string(x) + " (face " + std::to_string(k / 3) + ") is not a vertex index");
    out.data()[k] = static_cast<std::int32_t>(x);
  }
  return out;
}

}  // namespace

void init_laplacian(py::module_& m) {
  m.def(
      "point_cloud_laplacian",
      [](py::handle points, double mollify_factor, Index n_neighbors, const std::string& mode, Index threads) {
        const Eigen::Matrix3Xd P = positions(points, "points");
        const auto options = options_from(mollify_factor, n_neighbors, mode, threads);
        auto lm = std::make_unique<Matrices>();
        {
          py::gil_scoped_release nogil;
          *lm = timed([&] { return tec::point_cloud_laplacian(P, options); });
        }
        return matrices_to_python(std::move(lm));
      },
      py::arg("points"), py::arg("mollify_factor"), py::arg("n_neighbors"), py::arg("mode"), py::arg("threads"));

  m.def(
      "mesh_laplacian",
      [](py::handle verts, py::handle faces, double mollify_factor) {
        tec::TriangleMeshd mesh;
        mesh.vertices = positions(verts, "verts");
        mesh.faces = faces_from(faces);
        auto lm = std::make_unique<Matrices>();
        {
          py::gil_scoped_release nogil;
          *lm = timed([&] { return tec::mesh_laplacian(mesh, mollify_factor); });
        }
        return matrices_to_python(std::move(lm));
      },
      py::arg("verts"), py::arg("faces"), py::arg("mollify_factor"));

  m.def("last_native_seconds", [] { return last_native_seconds(); },
        "Seconds this thread's last Laplacian or eigenbasis call spent inside tec's C++ function.");

  // For python/benchmarks/bench.py: the same call as point_cloud_laplacian, timed inside C++
  // (steady_clock around tec::point_cloud_laplacian only), one entry per repeat.
  m.def(
      "native_laplacian_seconds",
      [](py::handle points, double mollify_factor, Index n_neighbors, const std::string& mode, Index threads,
         int repeats) {
        const Eigen::Matrix3Xd P = positions(points, "points");
        const auto options = options_from(mollify_factor, n_neighbors, mode, threads);
        std::vector<double> seconds;
        py::gil_scoped_release nogil;
        for (int r = 0; r < repeats; ++r) {
          const auto t0 = std::chrono::steady_clock::now();
          const Matrices lm = tec::point_cloud_laplacian(P, options);
          seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
          if (lm.L.rows() != P.cols()) throw tec::RuntimeError("native_laplacian_seconds: wrong size");
        }
        return seconds;
      },
      py::arg("points"), py::arg("mollify_factor"), py::arg("n_neighbors"), py::arg("mode"), py::arg("threads"),
      py::arg("repeats"));
}

}  // namespace tecpy
