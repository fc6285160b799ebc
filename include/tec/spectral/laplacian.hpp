#pragma once
/// \file
/// The robust Laplacian of a point cloud or of a (possibly non-manifold) triangle mesh:
/// weak cotan Laplacian L and lumped mass M on the tufted cover of a triangle soup, after
/// intrinsic Delaunay flips (Sharp & Crane, "A Laplacian for Nonmanifold Triangle Meshes",
/// CGF 39(5), 2020). This is the geometry-intrinsic operator of the paper's §IV-A: its
/// generalised eigenpairs L φ = λ M φ (Eq. 20) are the basis of the spectral diffusion
/// (Eq. 19); Table I times exactly this build.
///
/// ## Maths and conventions
/// - L is the *weak* (stiffness) Laplacian: symmetric positive semidefinite, off-diagonals
///   L_ij = −w_ij ≤ 0 for intrinsic Delaunay edges (w_ij = ½(cot α_ij + cot β_ij) ≥ 0), diagonal
///   L_ii = Σ_j w_ij, so L·1 = 0. (The opposite sign of libigl's cotmatrix.) Units: L is
///   scale-invariant (cotangents are angles); M has units of area (scales with s²); the
///   eigenvalues of L φ = λ M φ scale with 1/s².
/// - M is the diagonal lumped *barycentric* mass: each triangle gives a third of its area to
///   each corner. ΣM = area of the triangulated surface.
/// - Degenerate points (in no triangle: isolated, or with a collinear neighbourhood) get
///   L_ii = 1, M_ii = 10⁻³ · (smallest positive mass) and no off-diagonal entries, as upstream;
///   their rows are the only ones with a non-zero row sum. `degenerate_points` counts them.
///
/// ## Point-cloud pipeline (`point_cloud_laplacian`)
/// 1. k = n_neighbors nearest neighbours per point (tec::KdTree; the point itself dropped).
/// 2. Normal: smallest principal direction of the neighbourhood (3×3 closed-form eigensolver).
/// 3. Tangent coordinates, then the local Delaunay fan around the point (triangles whose
///    circumcircle holds no other neighbour, with upstream's tolerances 1e-7 / 1e-5 / 1e-4).
/// 4. Soup of all fan triangles → mollification (δ = mollify_factor × mean edge length, every
///    edge lengthened by the smallest ε ≥ 0 making each triangle strict by δ) → tufted cover
///    (front and back copy of every triangle, glued around each edge in angular order: a
///    closed, oriented, edge-manifold intrinsic surface) → intrinsic Delaunay flips (while
///    ½(cot α + cot β) < −10⁻⁶) → cotan L and barycentric M (×½ for the double cover).
///
/// Two modes (`LaplacianMode`):
/// - `accurate` (default): the normal is computed about the true centroid of the k+1 points,
///   relative to p_i (translation-invariant); each triangle is kept once in the soup
///   (de-duplicated across the three fans that usually find it); the wrap-around boundary
///   gap is detected; fans only turn counter-clockwise. Eigenvalue errors below 1% on random
///   samples (see tests/spectral/laplacian_test.cpp for the per-case figures).
/// - `compat`: the upstream package's behaviour, both defects included — the centre of the
///   normal fit is Σ_neighbours p_j / (k+1) in absolute coordinates (L depends on where the
///   cloud sits: translating it changes the spectrum), all fan triangles are kept (each true
///   triangle about three times, result divided by 3), which lowers eigenvalues by ~4-5% on
///   random samples; upstream's tie order for coincident faces. For reproducing the paper's
///   numbers; not bit-for-bit verified against upstream here (it is not installed).
///
/// ## Mesh pipeline (`mesh_laplacian`)
/// The mesh's faces are the soup (as given, no de-duplication, no ÷3); faces with a repeated
/// vertex index are skipped. Steps as above from mollification on. On a clean manifold mesh
/// that is already intrinsically Delaunay this is exactly the standard cotan Laplacian;
/// non-manifold edges and vertices, boundaries and inconsistent orientation are handled by
/// the tufted cover. Unreferenced vertices are degenerate points.
///
/// ## Preconditions and errors
/// point cloud: at least n_neighbors + 1 points, n_neighbors ≥ 3, finite coordinates,
/// mollify_factor ≥ 0 and finite; otherwise `tec::InvalidArgument` naming the parameter or the
/// first bad point index. Duplicate points are accepted: their neighbours closer than
/// 10⁻⁷·(neighbourhood size) are pushed apart as upstream, and mollification keeps the tiny
/// triangles strict, so L stays finite and PSD (a strongly weighted edge ties the copies). If
/// no triangle at all can be built (all points collinear) → `tec::Error`.
///
/// ## Complexity and threads
/// O(n·k²) for the fans, O(n·k log n) for the neighbours, O(n) for the rest (counting
/// sorts of 64-bit edge keys, CSR built directly). The per-point stages (neighbours,
/// normals, fans, de-duplication) run on `options.threads` std::threads (0 = hardware
/// concurrency); every thread count gives bit-identical results (per-point result slots,
/// sequential everything else). A `LaplacianWorkspace` passed in keeps all buffers across
/// calls (no page faults on rebuilds).
///
/// \code
/// tec::PointCloud<double> cloud = ...;
/// auto [L, M, degenerate] = tec::point_cloud_laplacian(cloud);          // accurate, k = 30
/// auto lm = tec::point_cloud_laplacian(cloud.positions, {.n_neighbors = 40,
///                                       .mode = tec::LaplacianMode::compat});
/// // then: L φ = λ M φ, e.g. tec::Eigenbasis (tec/spectral/eigenbasis.hpp)
/// \endcode

#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/point_cloud.hpp>
#include <tec/cloud/triangle_mesh.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>
#include <tec/spectral/detail/laplacian_fan.hpp>
#include <tec/spectral/detail/tufted_laplacian.hpp>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <string>
#include <thread>
#include <vector>

namespace tec {

/// L (weak Laplacian: symmetric PSD, zero row sums, positive diagonal) and the diagonal of
/// the lumped mass M. See the file documentation.
template <RealScalar Scalar>
struct LaplacianMatrices {
  Eigen::SparseMatrix<Scalar> L;               ///< n × n, compressed, column-major (= CSR, symmetric)
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> M;  ///< n, the diagonal of the lumped mass matrix
  Index degenerate_points = 0;                 ///< points in no triangle (L_ii = 1, M_ii = 1e-3·min mass)
};

/// `accurate`: translation-invariant normals and a de-duplicated soup (default).
/// `compat`: the upstream package's behaviour including its two defects (file documentation).
enum class LaplacianMode { accurate, compat };

struct PointCloudLaplacianOptions {
  Index n_neighbors = 30;        ///< k nearest neighbours per point (upstream default 30; the authors use 40)
  double mollify_factor = 1e-5;  ///< δ = mollify_factor × mean edge length
  LaplacianMode mode = LaplacianMode::accurate;
  Index threads = 0;             ///< per-point stages on this many threads; 0 = hardware concurrency
};

/// All buffers of a Laplacian build, reusable across calls (and across cloud sizes).
template <RealScalar Scalar>
struct LaplacianWorkspace {
  std::vector<std::int32_t> neighbors;  // n × k
  std::vector<std::int32_t> fan;        // n × k triangles, 2 indices each
  std::vector<std::int32_t> fan_count;
  std::vector<std::int32_t> soup;
  std::vector<std::uint8_t> keep;
  detail::TuftedWorkspace<Scalar> tufted;
  detail::TuftedStats stats;  ///< of the last build: unique edges, flips, mollification ε
};

namespace detail {

/// Runs body(begin, end, thread) over [0, n) split into `threads` contiguous chunks.
template <class F>
void parallel_chunks(Index n, Index threads, F&& body) {
  if (threads <= 1 || n < 2048) {
    body(Index(0), n, Index(0));
    return;
  }
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(threads));
  for (Index t = 1; t < threads; ++t)
    pool.emplace_back([&, t] {
      try {
        body(n * t / threads, n * (t + 1) / threads, t);
      } catch (...) {
        errors[static_cast<std::size_t>(t)] = std::current_exception();
      }
    });
  try {
    body(Index(0), n / threads, Index(0));
  } catch (...) {
    errors[0] = std::current_exception();
  }
  for (auto& th : pool) th.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

inline Index resolve_threads(Index requested) {
  if (requested > 0) return requested;
  const auto hw = static_cast<Index>(std::thread::hardware_concurrency());
  return std::max<Index>(1, std::min<Index>(hw, 8));
}

}  // namespace detail

/// Robust Laplacian of a point cloud (3 × n, one point per column). See the file documentation.
/// \throws InvalidArgument for too few points, n_neighbors < 3, a negative or non-finite
///         mollify_factor, or a non-finite coordinate (the message names the point index);
///         Error if no triangle can be built at all.
template <RealScalar Scalar>
[[nodiscard]] LaplacianMatrices<Scalar> point_cloud_laplacian(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& points,
                                                              const PointCloudLaplacianOptions& options,
                                                              LaplacianWorkspace<Scalar>& ws) {
  const Index n = points.cols();
  const Index k = options.n_neighbors;
  if (k < 3)
    throw InvalidArgument("point_cloud_laplacian: n_neighbors = " + std::to_string(k) + " must be at least 3");
  if (n < k + 1)
    throw InvalidArgument("point_cloud_laplacian: " + std::to_string(n) + " points, but n_neighbors = " +
                          std::to_string(k) + " needs at least " + std::to_string(k + 1));
  if (!(options.mollify_factor >= 0) || !std::isfinite(options.mollify_factor))
    throw InvalidArgument("point_cloud_laplacian: mollify_factor = " + std::to_string(options.mollify_factor) +
                          " must be finite and >= 0");
  for (Index i = 0; i < n; ++i)
    if (!points.col(i).allFinite())
      throw InvalidArgument("point_cloud_laplacian: point " + std::to_string(i) + " has a non-finite coordinate");
  if (n >= (Index(1) << 31) / (2 * k))
    throw InvalidArgument("point_cloud_laplacian: " + std::to_string(n) + " points exceed the 32-bit index range");
  const bool compat = options.mode == LaplacianMode::compat;
  const Index threads = detail::resolve_threads(options.threads);
  const auto kk = static_cast<std::int32_t>(k);

  const KdTree<Scalar> tree(points);
  ws.neighbors.resize(static_cast<std::size_t>(n * k));
  ws.fan.resize(static_cast<std::size_t>(2 * n * k));
  ws.fan_count.resize(static_cast<std::size_t>(n));
  // Neighbours, normals and fans: per point, into per-point slots.
  detail::parallel_chunks(n, threads, [&](Index begin, Index end, Index) {
    Neighbors<Scalar> nb;
    nb.reserve(k + 1);
    detail::FanScratch<Scalar> scratch;
    scratch.resize(static_cast<std::size_t>(k));
    for (Index i = begin; i < end; ++i) {
      tree.knn(points.col(i), k + 1, nb);
      std::int32_t* row = ws.neighbors.data() + i * k;
      std::int32_t m = 0;
      for (Index j = 0; j < nb.size() && m < kk; ++j)
        if (nb.indices[static_cast<std::size_t>(j)] != i) row[m++] = static_cast<std::int32_t>(nb.indices[static_cast<std::size_t>(j)]);
      ws.fan_count[static_cast<std::size_t>(i)] =
          detail::local_fan(points, i, row, kk, compat, scratch, ws.fan.data() + 2 * i * k);
    }
  });
  // Soup: point order, then sweep order. accurate keeps a triangle only in the fan of its
  // lowest-index vertex among those whose fan has it.
  ws.keep.assign(static_cast<std::size_t>(n * k), 1);
  if (!compat) {
    detail::parallel_chunks(n, threads, [&](Index begin, Index end, Index) {
      for (Index i = begin; i < end; ++i) {
        const std::int32_t* tri = ws.fan.data() + 2 * i * k;
        for (std::int32_t t = 0; t < ws.fan_count[static_cast<std::size_t>(i)]; ++t) {
          const std::int32_t a = tri[2 * t], b = tri[2 * t + 1];
          bool duplicate = false;
          for (const auto& [v, other] : {std::pair{a, b}, std::pair{b, a}}) {
            if (v >= i || duplicate) continue;
            const std::int32_t* vt = ws.fan.data() + 2 * Index(v) * k;
            for (std::int32_t u = 0; u < ws.fan_count[static_cast<std::size_t>(v)]; ++u)
              if ((vt[2 * u] == i && vt[2 * u + 1] == other) || (vt[2 * u] == other && vt[2 * u + 1] == i)) {
                duplicate = true;
                break;
              }
          }
          if (duplicate) ws.keep[static_cast<std::size_t>(i * k + t)] = 0;
        }
      }
    });
  }
  ws.soup.clear();
  for (Index i = 0; i < n; ++i) {
    const std::int32_t* tri = ws.fan.data() + 2 * i * k;
    for (std::int32_t t = 0; t < ws.fan_count[static_cast<std::size_t>(i)]; ++t)
      if (ws.keep[static_cast<std::size_t>(i * k + t)]) {
        ws.soup.push_back(static_cast<std::int32_t>(i));
        ws.soup.push_back(tri[2 * t]);
        ws.soup.push_back(tri[2 * t + 1]);
      }
  }
  if (ws.soup.empty())
    throw Error("point_cloud_laplacian: no triangle could be built from " + std::to_string(n) +
                " points (are they all collinear or coincident?)");
  LaplacianMatrices<Scalar> out;
  detail::tufted_laplacian(points, ws.soup, static_cast<Scalar>(options.mollify_factor),
                           compat ? Scalar(1) / Scalar(3) : Scalar(1), compat, ws.tufted, out.L, out.M,
                           out.degenerate_points, &ws.stats);
  return out;
}

template <RealScalar Scalar>
[[nodiscard]] LaplacianMatrices<Scalar> point_cloud_laplacian(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& points,
                                                              const PointCloudLaplacianOptions& options = {}) {
  LaplacianWorkspace<Scalar> ws;
  return point_cloud_laplacian(points, options, ws);
}

template <RealScalar Scalar>
[[nodiscard]] LaplacianMatrices<Scalar> point_cloud_laplacian(const PointCloud<Scalar>& cloud,
                                                              const PointCloudLaplacianOptions& options = {}) {
  return point_cloud_laplacian(cloud.positions, options);
}

/// Robust Laplacian of a triangle mesh (non-manifold, unoriented and boundary input allowed).
/// \throws InvalidArgument for a face index out of range, a non-finite vertex coordinate
///         (naming the vertex) or a negative / non-finite mollify_factor.
template <RealScalar Scalar>
[[nodiscard]] LaplacianMatrices<Scalar> mesh_laplacian(const TriangleMesh<Scalar>& mesh, double mollify_factor,
                                                       LaplacianWorkspace<Scalar>& ws) {
  mesh.validate();
  if (!(mollify_factor >= 0) || !std::isfinite(mollify_factor))
    throw InvalidArgument("mesh_laplacian: mollify_factor = " + std::to_string(mollify_factor) +
                          " must be finite and >= 0");
  for (Index v = 0; v < mesh.vertex_count(); ++v)
    if (!mesh.vertices.col(v).allFinite())
      throw InvalidArgument("mesh_laplacian: vertex " + std::to_string(v) + " has a non-finite coordinate");
  ws.soup.clear();
  ws.soup.reserve(static_cast<std::size_t>(3 * mesh.face_count()));
  for (Index f = 0; f < mesh.face_count(); ++f) {
    const auto a = mesh.faces(0, f), b = mesh.faces(1, f), c = mesh.faces(2, f);
    if (a == b || b == c || c == a) continue;
    ws.soup.push_back(a);
    ws.soup.push_back(b);
    ws.soup.push_back(c);
  }
  LaplacianMatrices<Scalar> out;
  detail::tufted_laplacian(mesh.vertices, ws.soup, static_cast<Scalar>(mollify_factor), Scalar(1), false, ws.tufted,
                           out.L, out.M, out.degenerate_points, &ws.stats);
  return out;
}

template <RealScalar Scalar>
[[nodiscard]] LaplacianMatrices<Scalar> mesh_laplacian(const TriangleMesh<Scalar>& mesh, double mollify_factor = 1e-5) {
  LaplacianWorkspace<Scalar> ws;
  return mesh_laplacian(mesh, mollify_factor, ws);
}

}  // namespace tec
