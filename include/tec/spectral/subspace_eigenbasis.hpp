#pragma once
/// \file
/// An approximate eigenbasis for large clouds (10⁵-10⁶ points), and the size rule that
/// chooses between it and the exact `compute_eigenbasis` (docs/large-surfaces.md).
///
/// ## Method (subspace / Rayleigh-Ritz, after Nasikun, Brandt & Hildebrandt, SGP 2018)
/// The nK smallest pairs of L φ = λ M φ (Eq. 20) are smooth; they are sought in a space of
/// m ≪ nP locally supported functions, the columns of a sparse U (nP × m):
/// 1. centres: a greedy Poisson-disk sample of the points in graph distance (edges of L,
///    Euclidean edge lengths): a point becomes a centre unless a centre lies within r_c;
///    r_c is set from Weyl's area per centre, then rescaled once to hit the wanted count;
/// 2. weights: w_j(x) = ψ(d_j(x)/ρ), ψ(t) = (1 − t)⁴(4t + 1) (Wendland, C²) with d_j the
///    graph distance from centre j (bounded Dijkstra, so the two sides of a thin part are
///    never coupled through the air) and ρ = support_factor · r_c; normalised to a partition
///    of unity ϑ_j = w_j / Σ_l w_l (every point lies within r_c of a centre, so Σ_l w_l > 0);
/// 3. functions: ϑ_j and, with `linear`, ϑ_j·ξ₁ and ϑ_j·ξ₂, ξ the tangent coordinates about
///    centre j (principal axes of its support) divided by ρ: a partition-of-unity basis with
///    linear precision, so smooth modes are approximated to second order in r_c;
/// 4. the reduced pencil Ur = Uᵀ L U, Mr = Uᵀ M U (m × m, sparse; Mr is the consistent
///    mass of the functions), its nK smallest pairs Ur y = λ Mr y by a shift-invert Lanczos
///    solve (Spectra, sparse LDLᵀ of Ur − σMr), Y M_r-orthonormal;
/// 5. prolongation Φ = U Y. Then ΦᵀMΦ = YᵀMrY = I to round-off, and by Courant-Fischer
///    every Ritz value is an upper bound: λ_k ≤ λ̃_k (k-th exact ≤ k-th approximate).
/// 6. optional refinement (`refinement_steps`): block inverse iteration with the fine
///    operator, Z = (L − σM)⁻¹ M Φ̃ on nK + guard vectors, then Rayleigh-Ritz on span Z.
///
/// The result is an ordinary `Eigenbasis` (Φ dense, row-major), so every integrator and the
/// Explorer take it unchanged. It is NOT verified against the fine residual bound of
/// `verify_eigenpairs` (it is an approximation): with `residuals`, `info().max_residual` and
/// `info().max_eigen_residual` report its backward error and residual; `orthonormality` is
/// its max |ΦᵀMΦ − I|, and `info().method == EigenMethod::subspace`.
///
/// ## Size rule (`choose_eigen_solver`, `compute_eigenbasis_by_size`)
/// `EigenSolver::automatic` uses the exact `compute_eigenbasis` (unchanged: the paper's
/// path) below `subspace_from_points` points (default 40 000) and the subspace method from
/// there on, unless m (the basis size) would not be below nP / 4; `EigenSolver::exact` and
/// `EigenSolver::subspace` force one. The default threshold is where the exact solve at
/// nK = 200 passes about 5 s of CPU on the reference machine (docs/large-surfaces.md).
///
/// ## nK for a large surface (`eigenpairs_for_detail`)
/// By Weyl's law λ_k ≈ 4πk/A, the k-th mode has wavelength ℓ = 2π/√λ_k, so the nK that
/// resolves detail of wavelength ℓ is nK = πA/ℓ² (`eigenpairs_for_detail`), and
/// `resolved_wavelength(A, nK)` = √(πA/nK) inverts it. The same target detail on a surface of
/// another area needs nK in proportion to the area; a denser cloud of the same surface needs
/// the same nK.
///
/// ## Errors
/// InvalidArgument (naming the value) for mismatched sizes, nK < 1, nK ≥ nP, a basis size
/// that is not above nK (m ≤ nK: raise basis_factor), a non-positive option; NumericalError
/// if the reduced solve fails.
///
/// ## Complexity and memory
/// O(nP · c) for the centres and weights (c ≈ 8 centres cover a point at support_factor
/// 1.5), nnz(U) ≈ 3c·nP, O(nnz(L)·3c + nP·(3c)²) for the reduced pencil, the reduced
/// solve on m ≈ basis_factor·nK, O(nnz(U)·nK) for Φ; memory nP·nK·8 bytes for Φ plus
/// nnz(U)·12 bytes. Measured figures: docs/large-surfaces.md.
///
/// \code
/// auto lm = tec::point_cloud_laplacian(cloud.positions);
/// tec::Eigenbasis<double> basis = tec::compute_eigenbasis_by_size(cloud.positions, lm.L, lm.M, 200);
/// // forced: tec::compute_eigenbasis_by_size(X, L, M, 200, {.solver = tec::EigenSolver::subspace});
/// \endcode

#include <tec/core/error.hpp>
#include <tec/core/types.hpp>
#include <tec/spectral/detail/sparse_factor.hpp>
#include <tec/spectral/eigenbasis.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <numbers>
#include <queue>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace tec {

/// Which eigensolver `compute_eigenbasis_by_size` runs.
enum class EigenSolver {
  automatic,  ///< exact below SizedEigenbasisOptions::subspace_from_points, else subspace
  exact,      ///< compute_eigenbasis (the paper's path)
  subspace,   ///< compute_subspace_eigenbasis
};

/// nK that resolves detail of wavelength ℓ on a surface of area A: ⌈πA/ℓ²⌉ (Weyl's law, file
/// comment). Throws InvalidArgument unless both are positive and finite.
[[nodiscard]] inline Index eigenpairs_for_detail(double area, double wavelength) {
  if (!(area > 0) || !std::isfinite(area) || !(wavelength > 0) || !std::isfinite(wavelength))
    throw InvalidArgument("eigenpairs_for_detail: area = " + std::to_string(area) + " and wavelength = " +
                          std::to_string(wavelength) + " must be positive and finite");
  return static_cast<Index>(std::ceil(std::numbers::pi * area / (wavelength * wavelength)));
}

/// The wavelength nK pairs resolve on area A: √(πA/nK).
[[nodiscard]] inline double resolved_wavelength(double area, Index nK) {
  if (!(area > 0) || !std::isfinite(area) || nK < 1)
    throw InvalidArgument("resolved_wavelength: area = " + std::to_string(area) + ", nK = " + std::to_string(nK) +
                          ": need a positive area and nK >= 1");
  return std::sqrt(std::numbers::pi * area / double(nK));
}

/// Options of `compute_subspace_eigenbasis`.
struct SubspaceEigenbasisOptions {
  /// Target basis size m ≈ basis_factor · nK functions (3 per centre with `linear`).
  double basis_factor = 10;
  /// ρ = support_factor · r_c (> 1, so that every point has a weight).
  double support_factor = 1.5;
  /// 3 functions per centre (constant and two tangent-linear), else 1.
  bool linear = true;
  /// Block inverse iterations with the fine L − σM after the subspace solve (0 = none).
  Index refinement_steps = 0;
  /// Extra pairs carried through the refinement (0: max(8, nK/4)).
  Index guard = 0;
  /// Also compute info().max_residual and max_eigen_residual: one product L·Φ (nnz(L)·nK
  /// work and nP·nK·8 bytes more memory: 12 s CPU and 1.6 GB at 1M points, nK = 200), so off
  /// by default (then both stay 0). ΦᵀMΦ is always checked (in the reduced space, cheap).
  bool residuals = false;
  /// Threads for the weights (bounded Dijkstra per centre); 0: hardware concurrency, ≤ 8.
  int threads = 0;
  /// Lanczos options of the reduced solve (tolerance, ncv, max_iterations, shift_factor).
  EigenbasisOptions reduced{};
};

/// What `compute_subspace_eigenbasis` built, and how long each stage took (wall seconds).
struct SubspaceEigenbasisReport {
  Index centres = 0, basis_size = 0;
  Index prolongation_nonzeros = 0, reduced_nonzeros = 0;
  double centre_radius = 0, support_radius = 0;
  double seconds_centres = 0, seconds_weights = 0, seconds_reduced = 0, seconds_solve = 0, seconds_prolong = 0,
         seconds_refine = 0, seconds_check = 0;
};

namespace detail {

/// Adjacency (CSR) of L's off-diagonal pattern with Euclidean edge lengths.
template <class Scalar>
struct LengthGraph {
  std::vector<Index> start;
  std::vector<std::int32_t> to;
  std::vector<Scalar> length;
};

template <class Scalar>
LengthGraph<Scalar> length_graph(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& X, const Eigen::SparseMatrix<Scalar>& L) {
  LengthGraph<Scalar> g;
  const Index n = L.cols();
  g.start.assign(static_cast<std::size_t>(n + 1), 0);
  g.to.reserve(static_cast<std::size_t>(L.nonZeros()));
  g.length.reserve(static_cast<std::size_t>(L.nonZeros()));
  for (Index j = 0; j < n; ++j) {
    for (typename Eigen::SparseMatrix<Scalar>::InnerIterator it(L, j); it; ++it)
      if (it.row() != j && it.value() != Scalar(0)) {
        g.to.push_back(static_cast<std::int32_t>(it.row()));
        g.length.push_back((X.col(it.row()) - X.col(j)).norm());
      }
    g.start[static_cast<std::size_t>(j + 1)] = static_cast<Index>(g.to.size());
  }
  return g;
}

/// Bounded Dijkstra from `source` up to `radius`; appends (point, distance) in settle order.
/// `dist` must be +inf everywhere on entry and is restored before returning.
template <class Scalar>
void bounded_dijkstra(const LengthGraph<Scalar>& g, std::int32_t source, Scalar radius, std::vector<Scalar>& dist,
                      std::vector<std::pair<Scalar, std::int32_t>>& heap,
                      std::vector<std::pair<std::int32_t, Scalar>>& out) {
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  const std::size_t first = out.size();
  heap.clear();
  auto cmp = [](const auto& a, const auto& b) { return a.first > b.first; };
  dist[static_cast<std::size_t>(source)] = 0;
  heap.push_back({Scalar(0), source});
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), cmp);
    const auto [d, v] = heap.back();
    heap.pop_back();
    if (d > dist[static_cast<std::size_t>(v)]) continue;
    out.push_back({v, d});
    for (Index e = g.start[static_cast<std::size_t>(v)]; e < g.start[static_cast<std::size_t>(v) + 1]; ++e) {
      const std::int32_t w = g.to[static_cast<std::size_t>(e)];
      const Scalar nd = d + g.length[static_cast<std::size_t>(e)];
      if (nd < radius && nd < dist[static_cast<std::size_t>(w)]) {
        dist[static_cast<std::size_t>(w)] = nd;
        heap.push_back({nd, w});
        std::push_heap(heap.begin(), heap.end(), cmp);
      }
    }
  }
  // restore: every point given a finite distance was pushed, hence settled (listed)
  for (std::size_t k = first; k < out.size(); ++k) dist[static_cast<std::size_t>(out[k].first)] = inf;
  for (const auto& h : heap) dist[static_cast<std::size_t>(h.second)] = inf;
}

/// Greedy Poisson-disk centres in graph distance r (index order): every point ends up within
/// r of a centre, and centres are at least r apart (along the graph).
template <class Scalar>
std::vector<std::int32_t> poisson_centres(const LengthGraph<Scalar>& g, Index n, Scalar r) {
  std::vector<std::uint8_t> covered(static_cast<std::size_t>(n), 0);
  std::vector<Scalar> dist(static_cast<std::size_t>(n), std::numeric_limits<Scalar>::infinity());
  std::vector<std::pair<Scalar, std::int32_t>> heap;
  std::vector<std::pair<std::int32_t, Scalar>> ball;
  std::vector<std::int32_t> centres;
  for (Index i = 0; i < n; ++i) {
    if (covered[static_cast<std::size_t>(i)]) continue;
    centres.push_back(static_cast<std::int32_t>(i));
    ball.clear();
    bounded_dijkstra(g, static_cast<std::int32_t>(i), r, dist, heap, ball);
    for (const auto& b : ball) covered[static_cast<std::size_t>(b.first)] = 1;
  }
  return centres;
}

inline double seconds_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace detail

/// The approximate nK smallest eigenpairs of (L, M) by the subspace method (file comment).
/// \param X  the cloud's points (3 × nP; the geometry of L)
/// \param L  weak Laplacian, nP × nP, symmetric PSD, both triangles stored
/// \param M  lumped mass, nP, positive
/// \param report  optional: sizes and per-stage wall times
template <RealScalar Scalar>
Eigenbasis<Scalar> compute_subspace_eigenbasis(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& X,
                                               const Eigen::SparseMatrix<Scalar>& L,
                                               const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& M, Index nK,
                                               const SubspaceEigenbasisOptions& options = {},
                                               SubspaceEigenbasisReport* report = nullptr) {
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Dense = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Sparse = Eigen::SparseMatrix<Scalar>;
  using Clock = std::chrono::steady_clock;
  const Index n = L.rows();
  if (L.cols() != n || M.size() != n || X.cols() != n)
    throw InvalidArgument("compute_subspace_eigenbasis: L is " + std::to_string(L.rows()) + "x" +
                          std::to_string(L.cols()) + ", M has " + std::to_string(M.size()) + " entries and X " +
                          std::to_string(X.cols()) + " points; they must agree");
  if (nK < 1 || nK >= n)
    throw InvalidArgument("compute_subspace_eigenbasis: nK = " + std::to_string(nK) + " must satisfy 1 <= nK < nP = " +
                          std::to_string(n));
  if (!(options.basis_factor > 1) || !std::isfinite(options.basis_factor))
    throw InvalidArgument("compute_subspace_eigenbasis: basis_factor = " + std::to_string(options.basis_factor) +
                          " must be finite and > 1 (the basis must hold more than nK functions)");
  if (!(options.support_factor > 1) || !std::isfinite(options.support_factor))
    throw InvalidArgument("compute_subspace_eigenbasis: support_factor = " + std::to_string(options.support_factor) +
                          " must be finite and > 1 (every point needs a centre inside its support)");
  if (options.refinement_steps < 0 || options.guard < 0 || options.threads < 0)
    throw InvalidArgument("compute_subspace_eigenbasis: refinement_steps, guard and threads must be >= 0");
  for (Index i = 0; i < n; ++i)
    if (!(M[i] > Scalar(0)) || !std::isfinite(static_cast<double>(M[i])))
      throw InvalidArgument("compute_subspace_eigenbasis: mass M[" + std::to_string(i) + "] = " +
                            std::to_string(double(M[i])) + " is not positive and finite");
  if (!X.allFinite()) throw InvalidArgument("compute_subspace_eigenbasis: X has a non-finite coordinate");
  const Index per_centre = options.linear ? 3 : 1;
  const Index guard = options.refinement_steps > 0 ? (options.guard > 0 ? options.guard : std::max<Index>(8, nK / 4)) : 0;
  const Index wanted = nK + guard;
  const Index m_target = static_cast<Index>(std::ceil(options.basis_factor * double(nK)));
  if (m_target >= n)
    throw InvalidArgument("compute_subspace_eigenbasis: the basis would hold m = " + std::to_string(m_target) +
                          " functions (basis_factor " + std::to_string(options.basis_factor) + " x nK " +
                          std::to_string(nK) + ") for only nP = " + std::to_string(n) +
                          " points; use compute_eigenbasis for a cloud this small");
  SubspaceEigenbasisReport rep;
  auto t0 = Clock::now();

  // 1. centres
  const detail::LengthGraph<Scalar> g = detail::length_graph(X, L);
  const double area = static_cast<double>(M.sum());
  const double centres_wanted = double(m_target) / double(per_centre);
  // hexagonal packing with spacing r: area per centre (√3/2) r²; a greedy packing is looser
  double rc = std::sqrt(area / (0.866 * centres_wanted)) * 1.1;
  std::vector<std::int32_t> centres = detail::poisson_centres(g, n, static_cast<Scalar>(rc));
  rc *= std::sqrt(double(centres.size()) / centres_wanted);  // count ∝ r⁻²: one correction
  centres = detail::poisson_centres(g, n, static_cast<Scalar>(rc));
  const Index nc = static_cast<Index>(centres.size());
  const double rho = options.support_factor * rc;
  auto t1 = Clock::now();
  rep.seconds_centres = detail::seconds_between(t0, t1);

  // 2-3. weights (bounded Dijkstra per centre, in parallel over centres) and functions
  struct Ball {
    std::vector<std::pair<std::int32_t, Scalar>> points;  // (index, ψ(d/ρ)), sorted by index
  };
  std::vector<Ball> balls(static_cast<std::size_t>(nc));
  int threads = options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, 8);
  if (nc < 64) threads = 1;
  {
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(threads));
    auto work = [&](int t) {
      try {
        std::vector<Scalar> dist(static_cast<std::size_t>(n), std::numeric_limits<Scalar>::infinity());
        std::vector<std::pair<Scalar, std::int32_t>> heap;
        std::vector<std::pair<std::int32_t, Scalar>> out;
        for (Index c = t; c < nc; c += threads) {
          out.clear();
          detail::bounded_dijkstra(g, centres[static_cast<std::size_t>(c)], static_cast<Scalar>(rho), dist, heap, out);
          for (auto& p : out) {
            const Scalar s = p.second / static_cast<Scalar>(rho);
            const Scalar a = Scalar(1) - s;
            p.second = a * a * a * a * (Scalar(4) * s + Scalar(1));
          }
          std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
          balls[static_cast<std::size_t>(c)].points = out;
        }
      } catch (...) {
        errors[static_cast<std::size_t>(t)] = std::current_exception();
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& th : pool) th.join();
    for (auto& e : errors)
      if (e) std::rethrow_exception(e);
  }
  Vector weight_sum = Vector::Zero(n);
  for (const auto& b : balls)
    for (const auto& p : b.points) weight_sum[p.first] += p.second;
  for (Index i = 0; i < n; ++i)
    if (!(weight_sum[i] > Scalar(0)))
      throw NumericalError("compute_subspace_eigenbasis: point " + std::to_string(i) +
                           " lies in no centre's support (internal error: the Poisson-disk cover failed)");
  // columns: ϑ_j, ϑ_j ξ₁/ρ, ϑ_j ξ₂/ρ
  Index nnz = 0, m = 0;
  std::vector<Index> columns_of(static_cast<std::size_t>(nc));
  for (Index c = 0; c < nc; ++c) {
    const auto size = static_cast<Index>(balls[static_cast<std::size_t>(c)].points.size());
    const Index cols = (options.linear && size >= 6) ? 3 : 1;
    columns_of[static_cast<std::size_t>(c)] = cols;
    m += cols;
    nnz += cols * size;
  }
  if (m <= wanted)
    throw InvalidArgument("compute_subspace_eigenbasis: the basis has m = " + std::to_string(m) +
                          " functions, not more than the " + std::to_string(wanted) +
                          " pairs asked for (nK plus refinement guard); raise basis_factor");
  Sparse U(n, m);
  U.reserve(nnz);
  {
    Index col = 0;
    for (Index c = 0; c < nc; ++c) {
      const auto& pts = balls[static_cast<std::size_t>(c)].points;
      const Index cols = columns_of[static_cast<std::size_t>(c)];
      Vector3<Scalar> t1 = Vector3<Scalar>::Zero(), t2 = Vector3<Scalar>::Zero();
      const Vector3<Scalar> xc = X.col(centres[static_cast<std::size_t>(c)]);
      if (cols == 3) {  // principal axes of the support, weighted by mass and ψ
        Eigen::Matrix<Scalar, 3, 3> C = Eigen::Matrix<Scalar, 3, 3>::Zero();
        Vector3<Scalar> mean = Vector3<Scalar>::Zero();
        Scalar wsum = 0;
        for (const auto& p : pts) {
          const Scalar w = M[p.first] * p.second;
          mean += w * X.col(p.first);
          wsum += w;
        }
        mean /= wsum;
        for (const auto& p : pts) {
          const Vector3<Scalar> d = X.col(p.first) - mean;
          C.noalias() += (M[p.first] * p.second) * d * d.transpose();
        }
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix<Scalar, 3, 3>> es(C);
        t1 = es.eigenvectors().col(2) / static_cast<Scalar>(rho);
        t2 = es.eigenvectors().col(1) / static_cast<Scalar>(rho);
      }
      for (Index f = 0; f < cols; ++f, ++col) {
        U.startVec(col);
        for (const auto& p : pts) {
          const Scalar pu = p.second / weight_sum[p.first];
          Scalar v = pu;
          if (f == 1) v = pu * t1.dot(X.col(p.first) - xc);
          if (f == 2) v = pu * t2.dot(X.col(p.first) - xc);
          U.insertBack(p.first, col) = v;
        }
      }
    }
    U.finalize();
  }
  balls.clear();
  balls.shrink_to_fit();
  auto t2 = Clock::now();
  rep.seconds_weights = detail::seconds_between(t1, t2);

  // 4. reduced pencil
  const Sparse LU = L * U;
  Sparse Ur = (U.transpose() * LU).pruned();
  const Sparse MU = M.asDiagonal() * U;
  Sparse Mr = (U.transpose() * MU).pruned();
  // exact symmetry (the products round differently in the two triangles)
  Ur = Sparse(Scalar(0.5) * (Ur + Sparse(Ur.transpose())));
  Mr = Sparse(Scalar(0.5) * (Mr + Sparse(Mr.transpose())));
  auto t3 = Clock::now();
  rep.seconds_reduced = detail::seconds_between(t2, t3);

  // 5. reduced solve
  // 1e-8: the subspace's own error (percent) dominates far above Lanczos round-off
  const Scalar tol = static_cast<Scalar>(detail::default_or<Scalar>(
      options.reduced.tolerance, 1e-8, 1000 * static_cast<double>(Eigen::NumTraits<Scalar>::epsilon())));
  const Scalar weyl = static_cast<Scalar>(4 * std::numbers::pi / area);
  const Scalar sigma = -static_cast<Scalar>(detail::default_or<Scalar>(options.reduced.shift_factor, 1e-6, 0.05)) * weyl;
  detail::ShiftInvertLdlt<Scalar> op(Ur, Mr);  // Mr is sparse, not lumped
  Spectra::SparseSymMatProd<Scalar> bop(Mr);
  const Index ncv = detail::default_ncv(wanted, m, options.reduced.ncv);
  Spectra::SymGEigsShiftSolver<detail::ShiftInvertLdlt<Scalar>, Spectra::SparseSymMatProd<Scalar>,
                               Spectra::GEigsMode::ShiftInvert>
      solver(op, bop, wanted, ncv, sigma);
  solver.init();
  Index nconv = 0;
  try {
    nconv = solver.compute(Spectra::SortRule::LargestMagn, std::max<Index>(1, options.reduced.max_iterations), tol,
                           Spectra::SortRule::SmallestAlge);
  } catch (const tec::Error&) {
    throw;
  } catch (const std::exception& e) {
    throw NumericalError(std::string("compute_subspace_eigenbasis: the reduced solve failed: ") + e.what());
  }
  if (solver.info() != Spectra::CompInfo::Successful || nconv < wanted)
    throw NumericalError("compute_subspace_eigenbasis: the reduced shift-invert solve converged " +
                         std::to_string(nconv) + " of " + std::to_string(wanted) + " pairs (m = " + std::to_string(m) +
                         ", ncv = " + std::to_string(ncv) + "); raise reduced.max_iterations or ncv");
  Vector values = solver.eigenvalues();
  const Dense Yc = solver.eigenvectors();
  EigenbasisInfo info;
  info.method = EigenMethod::subspace;
  info.iterations = solver.num_iterations();
  info.operations = solver.num_operations();
  info.shifts = {static_cast<double>(sigma)};
  auto t4 = Clock::now();
  rep.seconds_solve = detail::seconds_between(t3, t4);

  // 6. prolongation (and refinement)
  using RowDense = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const Eigen::SparseMatrix<Scalar, Eigen::RowMajor> Urow = U;  // row i of Φ = Σ_j U_ij Y_j
  const RowDense Y = Yc;
  RowDense Phi = Urow * Y;  // nP × wanted
  auto t5 = Clock::now();
  rep.seconds_prolong = detail::seconds_between(t4, t5);
  bool refined = false;
  if (options.refinement_steps > 0) {
    detail::ShiftInvertLdlt<Scalar> fine(L, M);
    fine.set_shift(sigma);
    Dense Z(n, wanted);
    for (Index step = 0; step < options.refinement_steps; ++step) {
      for (Index c = 0; c < wanted; ++c) {
        const Vector rhs = M.cwiseProduct(Phi.col(c));
        fine.perform_op(rhs.data(), Z.col(c).data());
      }
      // Rayleigh-Ritz on span Z: (ZᵀLZ) w = λ (ZᵀMZ) w
      const Dense LZ = L * Z;
      Dense A = Z.transpose() * LZ;
      Dense B = Z.transpose() * M.asDiagonal() * Z;
      A = Scalar(0.5) * (A + A.transpose()).eval();
      B = Scalar(0.5) * (B + B.transpose()).eval();
      Eigen::GeneralizedSelfAdjointEigenSolver<Dense> ges(A, B);
      if (ges.info() != Eigen::Success)
        throw NumericalError("compute_subspace_eigenbasis: the refinement's Rayleigh-Ritz step failed (Z^T M Z is "
                             "not positive definite)");
      values = ges.eigenvalues();
      Phi = Z * ges.eigenvectors();
      refined = true;
    }
    rep.seconds_refine = detail::seconds_between(t5, Clock::now());
  }
  auto t6 = Clock::now();

  // keep nK, report orthonormality and residuals (not enforced: an approximation)
  typename Eigenbasis<Scalar>::Matrix phi;
  if (Phi.cols() == nK) phi.swap(Phi);
  else phi = Phi.leftCols(nK);
  Phi.resize(0, 0);
  Vector lambda = values.head(nK);
  for (Index k = 1; k < nK; ++k) lambda[k] = std::max(lambda[k], lambda[k - 1]);  // ascending to round-off
  {
    const Vector sqrt_m = M.cwiseSqrt();
    Scalar beta = 0;
    for (Index j = 0; j < L.outerSize(); ++j) {
      Scalar row = 0;
      for (typename Sparse::InnerIterator it(L, j); it; ++it) row += std::abs(it.value());
      beta = std::max(beta, row / M[j]);
    }
    // ΦᵀMΦ = Yᵀ Mr Y (O(m·nK²) instead of O(nP·nK²)); after a refinement, on Φ itself
    Dense G;
    if (refined) {
      G = phi.transpose() * M.asDiagonal() * phi;
    } else {
      const Dense Yk = Yc.leftCols(nK);
      G = Yk.transpose() * (Mr * Yk);
    }
    info.orthonormality_before = static_cast<double>((G - Dense::Identity(nK, nK)).cwiseAbs().maxCoeff());
    info.orthonormality = info.orthonormality_before;
    const RowDense LPhi = options.residuals ? RowDense(L * phi) : RowDense();
    for (Index c = 0; c < (options.residuals ? nK : 0); ++c) {
      const Vector r = (LPhi.col(c) - lambda[c] * M.cwiseProduct(phi.col(c))).cwiseQuotient(sqrt_m);
      const Scalar phi_norm = std::sqrt(phi.col(c).dot(M.cwiseProduct(phi.col(c))));
      info.max_residual = std::max(info.max_residual, static_cast<double>(r.norm() / (beta * phi_norm)));
      double scale = std::max(std::abs(static_cast<double>(lambda[c])), static_cast<double>(lambda[nK - 1]) / double(nK));
      if (!(scale > 0)) scale = static_cast<double>(beta);
      info.max_eigen_residual = std::max(info.max_eigen_residual, static_cast<double>(r.norm()) / scale);
    }
  }
  rep.seconds_check = detail::seconds_between(t6, Clock::now());
  rep.centres = nc;
  rep.basis_size = m;
  rep.prolongation_nonzeros = U.nonZeros();
  rep.reduced_nonzeros = Ur.nonZeros();
  rep.centre_radius = rc;
  rep.support_radius = rho;
  if (report) *report = rep;
  return Eigenbasis<Scalar>(std::move(phi), std::move(lambda), M, std::move(info));
}

/// Options of `compute_eigenbasis_by_size` (the size rule, file comment).
struct SizedEigenbasisOptions {
  EigenSolver solver = EigenSolver::automatic;
  /// automatic: the subspace method from this many points on.
  Index subspace_from_points = 40000;
  EigenbasisOptions exact{};
  SubspaceEigenbasisOptions subspace{};
};

/// The solver `compute_eigenbasis_by_size` runs for nP points and nK pairs (never automatic).
[[nodiscard]] inline EigenSolver choose_eigen_solver(Index n_points, Index nK, const SizedEigenbasisOptions& options = {}) {
  if (options.solver != EigenSolver::automatic) return options.solver;
  if (options.subspace_from_points < 1)
    throw InvalidArgument("choose_eigen_solver: subspace_from_points = " + std::to_string(options.subspace_from_points) +
                          " must be positive");
  const double m = options.subspace.basis_factor * double(nK);
  if (n_points >= options.subspace_from_points && m < double(n_points) / 4) return EigenSolver::subspace;
  return EigenSolver::exact;
}

/// The eigenbasis by the size rule: exact (`compute_eigenbasis`, unchanged) for small clouds,
/// the subspace method for large ones; `options.solver` overrides. `report` is filled when the
/// subspace method runs.
template <RealScalar Scalar>
Eigenbasis<Scalar> compute_eigenbasis_by_size(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& X,
                                              const Eigen::SparseMatrix<Scalar>& L,
                                              const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& M, Index nK,
                                              const SizedEigenbasisOptions& options = {},
                                              SubspaceEigenbasisReport* report = nullptr) {
  if (choose_eigen_solver(L.rows(), nK, options) == EigenSolver::exact) return compute_eigenbasis<Scalar>(L, M, nK, options.exact);
  return compute_subspace_eigenbasis<Scalar>(X, L, M, nK, options.subspace, report);
}

}  // namespace tec
