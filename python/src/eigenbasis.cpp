// The Laplacian eigenbasis (include/tec/spectral/eigenbasis.hpp) for numpy/scipy: L φ = λ M φ,
// the k smallest pairs, M-orthonormal and verified. L arrives as CSC arrays (python/tec/
// spectral.py canonicalises any scipy.sparse matrix first); λ, Φ, M leave as read-only
// numpy views of the C++ Eigenbasis (Φ is row-major n × k, numpy's C order). The GIL is
// released while tec computes.

#include "common.hpp"

#include <tec/spectral/eigenbasis.hpp>

#include <Eigen/SparseCore>

#include <chrono>
#include <cstdint>

namespace tecpy {

double& last_native_seconds();  // laplacian.cpp

namespace {

using Basis = tec::Eigenbasisd;

/// L from CSC arrays (the arrays of a scipy.sparse.csc_matrix; for a symmetric L those of
/// its CSR form are the same). One copy into tec's owning SparseMatrix.
Eigen::SparseMatrix<double> sparse_from(const py::array_t<double, py::array::c_style>& data,
                                        const py::array_t<std::int32_t, py::array::c_style>& indices,
                                        const py::array_t<std::int32_t, py::array::c_style>& indptr, Index n) {
  if (n < 1) invalid("L must be a non-empty square matrix");
  if (data.ndim() != 1 || indices.ndim() != 1 || indptr.ndim() != 1) invalid("L: data, indices and indptr must be 1-D");
  if (indptr.shape(0) != n + 1)
    invalid("L: indptr has " + std::to_string(indptr.shape(0)) + " entries for " + std::to_string(n) + " columns");
  const std::int32_t* outer = indptr.data();
  const std::int32_t* inner = indices.data();
  if (outer[0] != 0) invalid("L: indptr must start with 0");
  for (Index j = 0; j < n; ++j)
    if (outer[j + 1] < outer[j]) invalid("L: indptr decreases at column " + std::to_string(j));
  const Index nnz = outer[n];
  if (nnz > indices.shape(0) || nnz > data.shape(0)) invalid("L: indptr[-1] exceeds the number of stored entries");
  for (Index k = 0; k < nnz; ++k)
    if (inner[k] < 0 || inner[k] >= n) invalid("L: row index " + std::to_string(inner[k]) + " is out of range");
  const Eigen::Map<const Eigen::SparseMatrix<double>> map(n, n, nnz, outer, inner, data.data());
  return Eigen::SparseMatrix<double>(map);
}

tec::EigenbasisOptions options_from(const std::string& method, Index ncv, Index max_iterations, double tolerance,
                                    double shift_factor, Index slice_size, int threads, double residual_tolerance,
                                    double orthonormality_tolerance) {
  tec::EigenbasisOptions o;
  if (method == "automatic") o.method = tec::EigenMethod::automatic;
  else if (method == "single_shift") o.method = tec::EigenMethod::single_shift;
  else if (method == "sliced") o.method = tec::EigenMethod::sliced;
  else invalid("eigenbasis: method must be 'automatic', 'single_shift' or 'sliced', got '" + method + "'");
  auto non_negative = [](double v, const char* name) {
    if (!(v >= 0) || !std::isfinite(v)) invalid(std::string("eigenbasis: ") + name + " = " + std::to_string(v) + " must be finite and >= 0 (0 = default)");
  };
  non_negative(static_cast<double>(ncv), "ncv");
  non_negative(tolerance, "tolerance");
  non_negative(shift_factor, "shift_factor");
  non_negative(static_cast<double>(slice_size), "slice_size");
  non_negative(threads, "threads");
  non_negative(residual_tolerance, "residual_tolerance");
  non_negative(orthonormality_tolerance, "orthonormality_tolerance");
  o.ncv = ncv;
  o.max_iterations = max_iterations;
  o.tolerance = tolerance;
  o.shift_factor = shift_factor;
  o.slice_size = slice_size;
  o.threads = threads;
  o.residual_tolerance = residual_tolerance;
  o.orthonormality_tolerance = orthonormality_tolerance;
  return o;
}

const char* method_name(tec::EigenMethod m) {
  switch (m) {
    case tec::EigenMethod::automatic: return "automatic";
    case tec::EigenMethod::single_shift: return "single_shift";
    case tec::EigenMethod::sliced: return "sliced";
    case tec::EigenMethod::subspace: return "subspace";
  }
  return "?";
}

py::dict info_dict(const tec::EigenbasisInfo& i) {
  py::dict d;
  d["method"] = method_name(i.method);
  d["fallback_reason"] = i.fallback_reason;
  d["slices"] = i.slices;
  d["shifts"] = i.shifts;
  d["iterations"] = i.iterations;
  d["operations"] = i.operations;
  d["max_residual"] = i.max_residual;
  d["max_eigen_residual"] = i.max_eigen_residual;
  d["orthonormality_before"] = i.orthonormality_before;
  d["orthonormality"] = i.orthonormality;
  d["reorthonormalised"] = i.reorthonormalised;
  d["inertia_count"] = i.inertia_count;
  d["inertia_shift"] = i.inertia_shift;
  return d;
}

#define TEC_EIGEN_OPTION_ARGS                                                                                       \
  py::arg("method"), py::arg("ncv"), py::arg("max_iterations"), py::arg("tolerance"), py::arg("shift_factor"),    \
      py::arg("slice_size"), py::arg("threads"), py::arg("residual_tolerance"), py::arg("orthonormality_tolerance")

}  // namespace

void init_eigenbasis(py::module_& m) {
  py::class_<Basis, std::shared_ptr<Basis>>(m, "Eigenbasis", R"(The k smallest eigenpairs of L phi = lambda M phi
(paper Eq. 20), M-orthonormal, lambda ascending, verified (tec::Eigenbasis<double>).
Build it with tec.compute_eigenbasis(L, M, k) or tec.Eigenbasis.from_arrays(...).
Its arrays are read-only views of the C++ object (no copies).)")
      .def_property_readonly("eigenvalues", [](py::object self) {
        const Basis& b = self.cast<const Basis&>();
        return view(b.eigenvalues().data(), {static_cast<py::ssize_t>(b.n_eigen())}, self, false);
      }, "lambda, (k,), ascending")
      .def_property_readonly("phi", [](py::object self) {
        const Basis& b = self.cast<const Basis&>();
        return view(b.phi().data(), {static_cast<py::ssize_t>(b.n_points()), static_cast<py::ssize_t>(b.n_eigen())}, self, false);
      }, "Phi, (n, k), M-orthonormal columns")
      .def_property_readonly("mass", [](py::object self) {
        const Basis& b = self.cast<const Basis&>();
        return view(b.mass().data(), {static_cast<py::ssize_t>(b.n_points())}, self, false);
      }, "the diagonal of M, (n,)")
      .def_property_readonly("n_points", &Basis::n_points)
      .def_property_readonly("n_eigen", &Basis::n_eigen)
      .def_property_readonly("area", &Basis::area, "sum of M")
      .def_property_readonly("info", [](const Basis& b) { return info_dict(b.info()); },
                             "what the solver did: method, shifts, iterations, residuals, orthonormality")
      .def("_writable_arrays", [](py::object self) {
        // tec.eigenbasis() hands out (lambda, Phi) of a basis nobody else holds: writable views
        const Basis& b = self.cast<const Basis&>();
        return py::make_tuple(view(b.eigenvalues().data(), {static_cast<py::ssize_t>(b.n_eigen())}, self, true),
                              view(b.phi().data(), {static_cast<py::ssize_t>(b.n_points()), static_cast<py::ssize_t>(b.n_eigen())}, self, true));
      })
      .def_static("_from_arrays", [](py::handle eigenvalues, py::handle phi, py::handle mass) {
        const Eigen::VectorXd lambda = vector(eigenvalues, "eigenvalues");
        const Eigen::VectorXd M = vector(mass, "mass");
        auto a = real_array(phi, "phi", 2);
        if (a.shape(0) != M.size() || a.shape(1) != lambda.size())
          invalid("phi has shape (" + std::to_string(a.shape(0)) + ", " + std::to_string(a.shape(1)) + "), expected (" +
                  std::to_string(M.size()) + ", " + std::to_string(lambda.size()) + ") for the mass and eigenvalues given");
        Basis::Matrix P(a.shape(0), a.shape(1));
        if (P.size() > 0) std::memcpy(P.data(), a.data(), sizeof(double) * static_cast<std::size_t>(P.size()));
        for (Index k = 0; k < P.size(); ++k)
          if (!std::isfinite(P.data()[k])) invalid("phi has a non-finite entry at flat index " + std::to_string(k));
        for (Index k = 0; k < lambda.size(); ++k)
          if (!std::isfinite(lambda[k])) invalid("eigenvalues[" + std::to_string(k) + "] is not finite");
        return std::make_shared<Basis>(std::move(P), lambda, M);
      });

  m.def(
      "compute_eigenbasis",
      [](const py::array_t<double, py::array::c_style>& data, const py::array_t<std::int32_t, py::array::c_style>& indices,
         const py::array_t<std::int32_t, py::array::c_style>& indptr, Index n, py::handle mass, Index k,
         const std::string& method, Index ncv, Index max_iterations, double tolerance, double shift_factor,
         Index slice_size, int threads, double residual_tolerance, double orthonormality_tolerance) {
        const Eigen::SparseMatrix<double> L = sparse_from(data, indices, indptr, n);
        const Eigen::VectorXd M = vector(mass, "M", n);
        const auto options = options_from(method, ncv, max_iterations, tolerance, shift_factor, slice_size, threads,
                                          residual_tolerance, orthonormality_tolerance);
        std::shared_ptr<Basis> basis;
        {
          py::gil_scoped_release nogil;
          const auto t0 = std::chrono::steady_clock::now();
          auto computed = tec::compute_eigenbasis<double>(L, M, k, options);
          last_native_seconds() = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          basis = std::make_shared<Basis>(std::move(computed));
        }
        return basis;
      },
      py::arg("data"), py::arg("indices"), py::arg("indptr"), py::arg("n"), py::arg("mass"), py::arg("k"),
      TEC_EIGEN_OPTION_ARGS);

  // For python/benchmarks/bench.py: compute_eigenbasis timed inside C++ (the call only).
  m.def(
      "native_eigenbasis_seconds",
      [](const py::array_t<double, py::array::c_style>& data, const py::array_t<std::int32_t, py::array::c_style>& indices,
         const py::array_t<std::int32_t, py::array::c_style>& indptr, Index n, py::handle mass, Index k, int repeats) {
        const Eigen::SparseMatrix<double> L = sparse_from(data, indices, indptr, n);
        const Eigen::VectorXd M = vector(mass, "M", n);
        std::vector<double> seconds;
        py::gil_scoped_release nogil;
        for (int r = 0; r < repeats; ++r) {
          const auto t0 = std::chrono::steady_clock::now();
          const Basis b = tec::compute_eigenbasis<double>(L, M, k);
          seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
          if (b.n_eigen() != k) throw tec::RuntimeError("native_eigenbasis_seconds: wrong size");
        }
        return seconds;
      },
      py::arg("data"), py::arg("indices"), py::arg("indptr"), py::arg("n"), py::arg("mass"), py::arg("k"),
      py::arg("repeats"));
}

}  // namespace tecpy
