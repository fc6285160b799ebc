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
///   relative to p_i (translation-invariant); each triangle is kept once in the soup, with its
///   agreement count c (how many of its three vertices' fans found it); triangles with c = 3
///   are all kept, the others are accepted greedily (c = 2 before c = 1, then shorter longest
///   edge first: a geometric order, so the result does not depend on the input order) while
///   each of their edges has fewer than two accepted triangles — two fans that split a
///   near-cocircular quad differently then do not stack both diagonals, and boundary
///   triangles (found by fewer fans) still fill in. The wrap-around boundary gap is detected,
///   and fans only turn counter-clockwise. Then the soup is repaired (detail::fill_small_holes):
///   "fin" triangles whose three edges all lack a second triangle (they lie over a vertex the
///   surface already triangulates around) are dropped, and cycles of 3 boundary edges are
///   closed with their triangle — sampling voids, where a random sample's large empty circle puts the
///   points of a true triangle outside each other's k nearest neighbours so that no fan finds
///   it; left open, each such void is a tiny Neumann hole that lowers the spectrum (one void on
///   a 3000-point random sphere: −0.7% on the 16th eigenvalue). Real holes (longer boundary
///   cycles) stay open. (Filling cycles of up to 8 edges changed no test case's accuracy but
///   did change the bunny's exploration in tests/ergodic/trapping_test.cpp; kept at 3.) Relative eigenvalue errors over the first 16 nonzero eigenvalues,
///   3000 samples: random sphere 1.39% (the lowest l = 4 value; l <= 3: 0.74%), which equals
///   the cotan Laplacian with the same lumped mass on the exact Delaunay mesh (convex hull) of
///   the same points (1.32-1.61% over seeds; Voronoi or mixed-area lumping 1.35% / 1.37%,
///   consistent mass +1.51%): the sampling's limit for a lumped mass, not the triangulation's;
///   below 1% from about 6000 points (5000: 0.83-1.12%, 6000: 0.65%, 10000: 0.40%). Fibonacci sphere 0.59%, random torus
///   0.50%, random square / disk (boundary sampled too) 0.75% / 0.75% (disk, exact Delaunay:
///   0.65%); ΣM within 0.2% of the area (closed surfaces).
/// - `compat`: the upstream package's behaviour, both defects included — the centre of the
///   normal fit is Σ_neighbours p_j / (k+1) in absolute coordinates (L depends on where the
///   cloud sits: translating it changes the spectrum), all fan triangles are kept (each true
///   triangle about three times, result divided by 3), which lowers eigenvalues by 4-7% on
///   random samples (random sphere, 3000 points: −5.6% to −7%); upstream's tie order for
///   coincident faces; the fan as upstream builds it (normal from a JacobiSVD of the
///   neighbourhood, whose sign sets the fan's orientation; the walk starts at the nearest
///   neighbour in tangent coordinates), and the tufted cover and the flips in upstream's order
///   (detail::upstream_cover_and_flips). For reproducing the paper's numbers. Equal to upstream's
///   own L and M to round-off (tests/spectral/data, two bunny clouds: ‖ΔL‖/‖L‖ 3.6e-16 / 7.6e-16,
///   masses within 1.5e-15 / 8.3e-15; docs/laplacian.md says how it was checked).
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
/// first bad point index. Duplicate points are accepted. compat: neighbours closer than
/// 10⁻⁷·(neighbourhood size) are pushed apart as upstream, and mollification keeps the tiny
/// triangles strict (the tiny triangles tie the copies). accurate: points that close are one
/// point: the Laplacian of the distinct points is built, each group's mass is split equally
/// among its copies, and every copy is tied to the group's lowest-index member by an edge of
/// weight 10⁶ × its diagonal (the spectrum is the distinct cloud's to ~1e-8). If
/// no triangle at all can be built (all points collinear) → `tec::Error`.
///
/// ## Complexity and threads
/// O(n·k²) for the fans, O(n·k log n) for the neighbours, O(n) for the rest (counting
/// sorts of 64-bit edge keys, CSR built directly; the soup repair is O(b log b + n) for b
/// boundary edges). The per-point stages (neighbours,
/// normals, fans, agreement counts) and the independent parts of the matrix stage (edge
/// buckets, cotangents, CSR rows) run on `options.threads` std::threads (0 = hardware
/// concurrency, at most 8; clouds under 2048 points stay on one thread); every thread count
/// gives bit-identical results (fixed per-item result slots, no reductions across threads;
/// the flips and the gluing are sequential). A `LaplacianWorkspace` passed in keeps all buffers across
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
#include <type_traits>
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

namespace detail {
struct NoWorkspace {};
}  // namespace detail

/// All buffers of a Laplacian build, reusable across calls (and across cloud sizes).
template <RealScalar Scalar>
struct LaplacianWorkspace {
  std::vector<std::int32_t> neighbors;  // n × k
  std::vector<std::int32_t> fan;        // n × k triangles, 2 indices each
  std::vector<std::int32_t> fan_count;
  std::vector<std::uint8_t> duplicate;  // accurate: the point has a copy among its neighbours
  std::vector<std::int32_t> soup;
  std::vector<std::uint8_t> keep;           // per fan triangle: 0 = dropped, else agreement count
  std::vector<std::uint8_t> soup_agreement;
  std::vector<std::uint8_t> edge_use;
  struct Candidate {
    int level;
    Scalar longest, sum;
    std::int32_t face;
  };
  std::vector<Candidate> candidates;
  detail::HoleScratch holes;
  std::vector<std::int32_t> hole_faces;
  Index filled_triangles = 0;   ///< of the last build (accurate mode): triangles added in sampling voids
  Index dropped_triangles = 0;  ///< of the last build (accurate mode): overlapping "fin" triangles removed
  detail::TuftedWorkspace<Scalar> tufted;
  detail::TuftedStats stats;  ///< of the last build: unique edges, flips, mollification ε
  /// float: the buffers of the double build that point_cloud_laplacian runs (unused for double)
  [[no_unique_address]] std::conditional_t<std::is_same_v<Scalar, float>, LaplacianWorkspace<double>,
                                           detail::NoWorkspace> in_double;
};

namespace detail {

inline Index resolve_threads(Index requested) {
  if (requested > 0) return requested;
  const auto hw = static_cast<Index>(std::thread::hardware_concurrency());
  return std::max<Index>(1, std::min<Index>(hw, 8));
}

}  // namespace detail

template <RealScalar Scalar>
[[nodiscard]] LaplacianMatrices<Scalar> point_cloud_laplacian(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& points,
                                                              const PointCloudLaplacianOptions& options,
                                                              LaplacianWorkspace<Scalar>& ws);

namespace detail {

/// accurate mode, a cloud with copies (points within 1e-7 × the neighbourhood size of each
/// other): the Laplacian of the distinct points (each group of copies merged into its
/// lowest-index member), expanded back. Each group's mass is split equally among its members;
/// the lowest-index member keeps the surface's couplings and every other member is tied to it
/// by an edge of weight kTie × its diagonal, so the low eigenpairs are those of the merged
/// cloud (each copy follows its original to within ~ λ·M_ii / (kTie·L_ii), about 1e-8 here).
template <RealScalar Scalar>
LaplacianMatrices<Scalar> merged_duplicates_laplacian(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& points,
                                                      const PointCloudLaplacianOptions& options,
                                                      LaplacianWorkspace<Scalar>& ws, Scalar duplicate2) {
  constexpr Scalar kTie = Scalar(1e6);
  const Index n = points.cols();
  const Index k = options.n_neighbors;
  std::vector<std::int32_t> root(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) root[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(i);
  auto find = [&](std::int32_t v) {
    while (root[static_cast<std::size_t>(v)] != v) v = root[static_cast<std::size_t>(v)] = root[static_cast<std::size_t>(root[static_cast<std::size_t>(v)])];
    return v;
  };
  for (Index i = 0; i < n; ++i) {
    if (!ws.duplicate[static_cast<std::size_t>(i)]) continue;
    const std::int32_t* row = ws.neighbors.data() + i * k;
    const Scalar limit = duplicate2 * (points.col(row[k - 1]) - points.col(i)).squaredNorm();
    for (Index j = 0; j < k && (points.col(row[j]) - points.col(i)).squaredNorm() <= limit; ++j) {
      const auto a = find(static_cast<std::int32_t>(i)), b = find(row[j]);
      root[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);  // the lowest index leads
    }
  }
  std::vector<std::int32_t> compact(static_cast<std::size_t>(n), -1), count;
  std::vector<Index> leader;
  for (Index i = 0; i < n; ++i) {
    const auto r = static_cast<std::size_t>(find(static_cast<std::int32_t>(i)));
    if (compact[r] < 0) {
      compact[r] = static_cast<std::int32_t>(leader.size());
      leader.push_back(static_cast<Index>(r));
      count.push_back(0);
    }
    compact[static_cast<std::size_t>(i)] = compact[r];
    ++count[static_cast<std::size_t>(compact[r])];
  }
  const auto nu = static_cast<Index>(leader.size());
  if (nu < k + 1)
    throw InvalidArgument("point_cloud_laplacian: only " + std::to_string(nu) + " distinct points among " +
                          std::to_string(n) + ", but n_neighbors = " + std::to_string(k) + " needs at least " +
                          std::to_string(k + 1));
  Eigen::Matrix<Scalar, 3, Eigen::Dynamic> distinct(3, nu);
  for (Index u = 0; u < nu; ++u) distinct.col(u) = points.col(leader[static_cast<std::size_t>(u)]);
  const LaplacianMatrices<Scalar> merged = point_cloud_laplacian(distinct, options, ws);
  LaplacianMatrices<Scalar> out;
  out.degenerate_points = merged.degenerate_points;
  out.M.resize(n);
  std::vector<Eigen::Triplet<Scalar>> entries;
  entries.reserve(static_cast<std::size_t>(merged.L.nonZeros() + 3 * (n - nu)));
  for (Index u = 0; u < nu; ++u)
    for (typename Eigen::SparseMatrix<Scalar>::InnerIterator it(merged.L, u); it; ++it)
      entries.emplace_back(leader[static_cast<std::size_t>(it.row())], leader[static_cast<std::size_t>(u)], it.value());
  for (Index i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(compact[static_cast<std::size_t>(i)]);
    out.M[i] = merged.M[static_cast<Index>(u)] / static_cast<Scalar>(count[u]);
    const Index r = leader[u];
    if (i == r) continue;
    const Scalar w = kTie * merged.L.coeff(static_cast<Index>(u), static_cast<Index>(u));
    entries.emplace_back(i, i, w);
    entries.emplace_back(r, r, w);
    entries.emplace_back(i, r, -w);
    entries.emplace_back(r, i, -w);
  }
  out.L.resize(n, n);
  out.L.setFromTriplets(entries.begin(), entries.end());
  return out;
}

}  // namespace detail

namespace detail {

/// The point-cloud pipeline itself; point_cloud_laplacian runs it in double for every scalar.
template <RealScalar Scalar>
LaplacianMatrices<Scalar> point_cloud_laplacian_impl(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& points,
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
  constexpr std::int32_t kMaxVoidLoop = 3;  // accurate mode: boundary triangles (3-cycles) are sampling voids
  const Index threads = detail::resolve_threads(options.threads);
  const auto kk = static_cast<std::int32_t>(k);

  const KdTree<Scalar> tree(points);
  ws.neighbors.resize(static_cast<std::size_t>(n * k));
  ws.fan.resize(static_cast<std::size_t>(2 * n * k));
  ws.fan_count.resize(static_cast<std::size_t>(n));
  ws.duplicate.resize(static_cast<std::size_t>(n));
  // (squared) a neighbour this close, relative to the k-th, is a copy of the point: upstream's
  // perturbation threshold
  constexpr Scalar kDuplicate2 = Scalar(1e-7) * Scalar(1e-7);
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
      Scalar d_first = 0, d_last = 0;  // squared distances of the nearest and the k-th neighbour
      for (Index j = 0; j < nb.size() && m < kk; ++j)
        if (const auto u = static_cast<std::size_t>(j); nb.indices[u] != i) {
          if (m == 0) d_first = nb.sq_distances[u];
          d_last = nb.sq_distances[u];
          row[m++] = static_cast<std::int32_t>(nb.indices[u]);
        }
      ws.duplicate[static_cast<std::size_t>(i)] = !compat && d_first <= kDuplicate2 * d_last;
      ws.fan_count[static_cast<std::size_t>(i)] =
          detail::local_fan(points, i, row, kk, compat, scratch, ws.fan.data() + 2 * i * k);
    }
  });
  if (!compat && std::find(ws.duplicate.begin(), ws.duplicate.end(), std::uint8_t(1)) != ws.duplicate.end())
    return detail::merged_duplicates_laplacian(points, options, ws, kDuplicate2);
  // Soup: point order, then sweep order. compat: every fan triangle. accurate: each triangle
  // once (the copy in the fan of its lowest-index vertex that has it), with its agreement
  // count c = how many of its three vertices' fans found it; then accepted greedily, c = 3
  // first, then c = 2, then c = 1, a c < 3 triangle only while each of its edges has fewer
  // than two accepted triangles (so two fans that split a near-cocircular quad differently
  // do not stack both diagonals; boundary triangles, found by fewer fans, still fill in).
  ws.keep.assign(static_cast<std::size_t>(n * k), compat ? 1 : 0);
  if (!compat) {
    detail::parallel_chunks(n, threads, [&](Index begin, Index end, Index) {
      auto has = [&](std::int32_t v, std::int32_t x, std::int32_t y) {
        const std::int32_t* vt = ws.fan.data() + 2 * Index(v) * k;
        for (std::int32_t u = 0; u < ws.fan_count[static_cast<std::size_t>(v)]; ++u)
          if ((vt[2 * u] == x && vt[2 * u + 1] == y) || (vt[2 * u] == y && vt[2 * u + 1] == x)) return true;
        return false;
      };
      for (Index i = begin; i < end; ++i) {
        const std::int32_t* tri = ws.fan.data() + 2 * i * k;
        const auto ii = static_cast<std::int32_t>(i);
        for (std::int32_t t = 0; t < ws.fan_count[static_cast<std::size_t>(i)]; ++t) {
          const std::int32_t a = tri[2 * t], b = tri[2 * t + 1];
          const bool in_a = has(a, ii, b), in_b = has(b, ii, a);
          if ((in_a && a < ii) || (in_b && b < ii)) continue;  // kept at a lower vertex
          ws.keep[static_cast<std::size_t>(i * k + t)] = static_cast<std::uint8_t>(1 + in_a + in_b);
        }
      }
    });
  }
  ws.soup.clear();
  ws.soup_agreement.clear();
  for (Index i = 0; i < n; ++i) {
    const std::int32_t* tri = ws.fan.data() + 2 * i * k;
    for (std::int32_t t = 0; t < ws.fan_count[static_cast<std::size_t>(i)]; ++t)
      if (const auto c = ws.keep[static_cast<std::size_t>(i * k + t)]) {
        ws.soup.push_back(static_cast<std::int32_t>(i));
        ws.soup.push_back(tri[2 * t]);
        ws.soup.push_back(tri[2 * t + 1]);
        ws.soup_agreement.push_back(c);
      }
  }
  if (!compat && !ws.soup.empty()) {
    const std::size_t ne = detail::unique_edges(ws.soup, n, ws.tufted, threads);
    ws.edge_use.assign(ne, 0);
    const std::size_t nf = ws.soup_agreement.size();
    // c = 3 first (point order: no conflicts among them to resolve), then the others by
    // (c descending, longest edge ascending, edge-length sum ascending): geometric keys, so
    // the choice does not depend on the input order (a near-cocircular quad keeps its
    // shorter diagonal).
    ws.candidates.clear();
    for (std::size_t f = 0; f < nf; ++f) {
      if (ws.soup_agreement[f] != 3) {
        const auto* t = ws.soup.data() + 3 * f;
        const Scalar l0 = (points.col(t[1]) - points.col(t[0])).squaredNorm();
        const Scalar l1 = (points.col(t[2]) - points.col(t[1])).squaredNorm();
        const Scalar l2 = (points.col(t[0]) - points.col(t[2])).squaredNorm();
        ws.candidates.push_back({static_cast<int>(ws.soup_agreement[f]), std::max({l0, l1, l2}), l0 + l1 + l2,
                                 static_cast<std::int32_t>(f)});
        continue;
      }
      ++ws.edge_use[detail::uidx(ws.tufted.edge_of[3 * f])];
      ++ws.edge_use[detail::uidx(ws.tufted.edge_of[3 * f + 1])];
      ++ws.edge_use[detail::uidx(ws.tufted.edge_of[3 * f + 2])];
    }
    std::sort(ws.candidates.begin(), ws.candidates.end(), [](const auto& x, const auto& y) {
      if (x.level != y.level) return x.level > y.level;
      if (x.longest != y.longest) return x.longest < y.longest;
      if (x.sum != y.sum) return x.sum < y.sum;
      return x.face < y.face;
    });
    for (const auto& c : ws.candidates) {
      const auto f = static_cast<std::size_t>(c.face);
      const auto e0 = ws.tufted.edge_of[3 * f], e1 = ws.tufted.edge_of[3 * f + 1], e2 = ws.tufted.edge_of[3 * f + 2];
      if (ws.edge_use[detail::uidx(e0)] >= 2 || ws.edge_use[detail::uidx(e1)] >= 2 || ws.edge_use[detail::uidx(e2)] >= 2) {
        ws.soup_agreement[f] = 0;
        continue;
      }
      ++ws.edge_use[detail::uidx(e0)];
      ++ws.edge_use[detail::uidx(e1)];
      ++ws.edge_use[detail::uidx(e2)];
    }
    // sampling voids: small boundary loops of a closed-up surface get triangulated
    ws.hole_faces.clear();
    ws.filled_triangles = static_cast<Index>(detail::fill_small_holes(
        points, ws.soup, ws.soup_agreement, ws.tufted.edge_of, ws.edge_use, ws.tufted.bucket, ws.tufted.records,
        kMaxVoidLoop, ws.holes, ws.hole_faces));
    ws.dropped_triangles = static_cast<Index>(ws.holes.dropped);
    std::size_t out = 0;
    for (std::size_t f = 0; f < nf; ++f)
      if (ws.soup_agreement[f]) {
        for (int c = 0; c < 3; ++c) ws.soup[3 * out + detail::uidx(c)] = ws.soup[3 * f + detail::uidx(c)];
        ++out;
      }
    ws.soup.resize(3 * out);
    ws.soup.insert(ws.soup.end(), ws.hole_faces.begin(), ws.hole_faces.end());
  } else {
    ws.filled_triangles = 0;
    ws.dropped_triangles = 0;
  }
  if (ws.soup.empty())
    throw RuntimeError("point_cloud_laplacian: no triangle could be built from " + std::to_string(n) +
                " points (are they all collinear or coincident?)");
  LaplacianMatrices<Scalar> out;
  detail::tufted_laplacian(points, ws.soup, static_cast<Scalar>(options.mollify_factor),
                           compat ? Scalar(1) / Scalar(3) : Scalar(1), compat, ws.tufted, out.L, out.M,
                           out.degenerate_points, &ws.stats, threads);
  return out;
}

}  // namespace detail

/// Robust Laplacian of a point cloud (3 × n, one point per column). See the file documentation.
/// A float cloud is built in double (its points are exact in double) and L and M are rounded
/// to float at the end: the numerical kernels are instantiated once per program, not once per
/// scalar (docs/build-time.md), and float gets the double build's discrete choices.
/// \throws InvalidArgument for too few points, n_neighbors < 3, a negative or non-finite
///         mollify_factor, or a non-finite coordinate (the message names the point index);
///         Error if no triangle can be built at all.
template <RealScalar Scalar>
[[nodiscard]] LaplacianMatrices<Scalar> point_cloud_laplacian(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& points,
                                                              const PointCloudLaplacianOptions& options,
                                                              LaplacianWorkspace<Scalar>& ws) {
  if constexpr (std::is_same_v<Scalar, float>) {
    LaplacianWorkspace<double>& wd = ws.in_double;
    const Eigen::Matrix<double, 3, Eigen::Dynamic> pd = points.template cast<double>();
    LaplacianMatrices<double> d = detail::point_cloud_laplacian_impl(pd, options, wd);
    ws.filled_triangles = wd.filled_triangles;
    ws.dropped_triangles = wd.dropped_triangles;
    ws.stats = wd.stats;
    LaplacianMatrices<Scalar> out;
    out.L = d.L.template cast<Scalar>();
    out.M = d.M.template cast<Scalar>();
    out.degenerate_points = d.degenerate_points;
    return out;
  } else {
    return detail::point_cloud_laplacian_impl(points, options, ws);
  }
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
                           out.L, out.M, out.degenerate_points, &ws.stats, detail::resolve_threads(0));
  return out;
}

template <RealScalar Scalar>
[[nodiscard]] LaplacianMatrices<Scalar> mesh_laplacian(const TriangleMesh<Scalar>& mesh, double mollify_factor = 1e-5) {
  LaplacianWorkspace<Scalar> ws;
  return mesh_laplacian(mesh, mollify_factor, ws);
}

}  // namespace tec
