#pragma once
/// \file
/// Point-cloud filters with PCL's semantics (paper §V-A1: the RealSense capture is filtered
/// with VoxelGrid at 3 mm, PassThrough and StatisticalOutlierRemoval), normal estimation,
/// and removal of non-finite points.
///
/// Every filter returning a cloud keeps all attributes (colours, alphas, normals, named
/// fields) in step with the points. Each has an index variant (`…_indices`, or
/// `voxel_grid_labels`) so callers can keep their own per-point data in step.
///
/// | function | rule | PCL counterpart |
/// |---|---|---|
/// | `voxel_grid(c, leaf)` | one point per occupied voxel: centroid; colours, alphas averaged and rounded; normals averaged and renormalised; fields averaged | `pcl::VoxelGrid` |
/// | `pass_through(c, axis, lo, hi, keep_outside)` | keep lo <= p[axis] <= hi (or the complement) | `pcl::PassThrough` (+ `setNegative`) |
/// | `statistical_outlier_removal(c, k, m)` | keep d̄_i <= μ + m σ, d̄_i the mean distance to the k nearest other points | `pcl::StatisticalOutlierRemoval` |
/// | `estimate_normals(c, k, viewpoint)` | PCA of the k nearest points (the point included), oriented towards the viewpoint | `pcl::NormalEstimation` (setKSearch) |
/// | `remove_non_finite(c)` | drop points with a NaN/inf coordinate | `pcl::removeNaNFromPointCloud` |
///
/// Non-finite points: voxel_grid, pass_through and statistical_outlier_removal ignore and
/// drop points with a non-finite coordinate (PCL does so for non-dense clouds);
/// estimate_normals needs finite positions (it throws InvalidArgument naming the point).
/// Empty clouds give empty results. Bad parameters throw InvalidArgument.
///
/// \code
/// tec::PointCloudd cloud = tec::read_ply("scan.ply");
/// cloud = tec::voxel_grid(cloud, 0.003);                         // 3 mm leaf
/// cloud = tec::pass_through(cloud, tec::Axis::z, 0.0, 0.5);       // keep 0 <= z <= 0.5 m
/// cloud = tec::statistical_outlier_removal(cloud, 50, 1.0);       // PCL's tutorial values
/// cloud = tec::estimate_normals(cloud, 20, Eigen::Vector3d(0, 0, 1));  // towards the camera
/// \endcode

#include <tec/cloud/detail/voxel.hpp>
#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/point_cloud.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace tec {

/// A coordinate axis.
enum class Axis : int { x = 0, y = 1, z = 2 };

namespace detail {

template <class Scalar>
[[nodiscard]] inline bool finite_point(const PointCloud<Scalar>& cloud, Index i) {
  return cloud.positions.col(i).allFinite();
}

template <class Scalar>
[[nodiscard]] std::string to_text(Scalar v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace detail

// ---------------------------------------------------------------------------------------------
// remove_non_finite
// ---------------------------------------------------------------------------------------------

/// Indices (ascending) of the points whose three coordinates are finite.
/// Complexity O(n).
template <RealScalar Scalar>
[[nodiscard]] std::vector<Index> finite_indices(const PointCloud<Scalar>& cloud) {
  std::vector<Index> kept;
  kept.reserve(static_cast<std::size_t>(cloud.size()));
  for (Index i = 0; i < cloud.size(); ++i)
    if (detail::finite_point(cloud, i)) kept.push_back(i);
  return kept;
}

/// The cloud without the points that have a NaN or infinite coordinate (positions only;
/// normals and fields are not inspected), every attribute kept. `*dropped` (if given)
/// receives the number of points removed. Complexity O(n).
template <RealScalar Scalar>
[[nodiscard]] PointCloud<Scalar> remove_non_finite(const PointCloud<Scalar>& cloud, Index* dropped = nullptr) {
  cloud.validate();
  const auto kept = finite_indices(cloud);
  if (dropped) *dropped = cloud.size() - static_cast<Index>(kept.size());
  return cloud.select(kept);
}

// ---------------------------------------------------------------------------------------------
// pass_through
// ---------------------------------------------------------------------------------------------

/// Indices (ascending) of the points with lo <= p[axis] <= hi (inclusive, as PCL), or, with
/// keep_outside (PCL's setNegative(true)), of those outside [lo, hi]. Points with a
/// non-finite coordinate are dropped in both modes. lo and hi may be ±infinity.
/// \throws InvalidArgument if lo or hi is NaN or lo > hi.
template <RealScalar Scalar>
[[nodiscard]] std::vector<Index> pass_through_indices(const PointCloud<Scalar>& cloud, Axis axis,
                                                      std::type_identity_t<Scalar> lo,
                                                      std::type_identity_t<Scalar> hi, bool keep_outside = false) {
  const int a = static_cast<int>(axis);
  if (a < 0 || a > 2) throw InvalidArgument("pass_through: axis " + std::to_string(a) + " is not 0, 1 or 2");
  if (!(lo <= hi))
    throw InvalidArgument("pass_through: need min <= max (not NaN), got min = " + detail::to_text(lo) +
                          ", max = " + detail::to_text(hi));
  std::vector<Index> kept;
  for (Index i = 0; i < cloud.size(); ++i) {
    if (!detail::finite_point(cloud, i)) continue;
    const Scalar v = cloud.positions(a, i);
    const bool inside = lo <= v && v <= hi;
    if (inside != keep_outside) kept.push_back(i);
  }
  return kept;
}

/// Axis given as 0, 1 or 2. \throws InvalidArgument for another value.
template <RealScalar Scalar>
[[nodiscard]] std::vector<Index> pass_through_indices(const PointCloud<Scalar>& cloud, int axis,
                                                      std::type_identity_t<Scalar> lo,
                                                      std::type_identity_t<Scalar> hi, bool keep_outside = false) {
  if (axis < 0 || axis > 2) throw InvalidArgument("pass_through: axis " + std::to_string(axis) + " is not 0, 1 or 2");
  return pass_through_indices(cloud, static_cast<Axis>(axis), lo, hi, keep_outside);
}

/// The cloud restricted to `pass_through_indices(cloud, axis, lo, hi, keep_outside)`.
template <RealScalar Scalar>
[[nodiscard]] PointCloud<Scalar> pass_through(const PointCloud<Scalar>& cloud, Axis axis, std::type_identity_t<Scalar> lo,
                                              std::type_identity_t<Scalar> hi, bool keep_outside = false) {
  cloud.validate();
  return cloud.select(pass_through_indices(cloud, axis, lo, hi, keep_outside));
}

template <RealScalar Scalar>
[[nodiscard]] PointCloud<Scalar> pass_through(const PointCloud<Scalar>& cloud, int axis, std::type_identity_t<Scalar> lo,
                                              std::type_identity_t<Scalar> hi, bool keep_outside = false) {
  cloud.validate();
  return cloud.select(pass_through_indices(cloud, axis, lo, hi, keep_outside));
}

// ---------------------------------------------------------------------------------------------
// voxel_grid
// ---------------------------------------------------------------------------------------------

/// Voxel assignment of a cloud: `labels[i]` is the output voxel of input point i (-1 for a
/// non-finite point); voxels are numbered 0..voxel_count-1 in ascending key order.
struct VoxelLabels {
  std::vector<Index> labels;
  Index voxel_count = 0;
};

namespace detail {

struct VoxelEntry {
  std::uint64_t key;
  Index index;
};

/// Stable LSD radix sort of `a` by the low `bits` bits of the key (11-bit digits), so equal
/// keys keep their (ascending index) order. O(n · ceil(bits / 11)).
inline void radix_sort_by_key(std::vector<VoxelEntry>& a, int bits) {
  constexpr int digit_bits = 11;
  constexpr std::size_t buckets = std::size_t(1) << digit_bits;
  if (bits <= 0 || a.size() < 2) return;
  std::vector<VoxelEntry> tmp(a.size());
  std::vector<std::size_t> count(buckets);
  for (int shift = 0; shift < bits; shift += digit_bits) {
    std::fill(count.begin(), count.end(), std::size_t(0));
    for (const auto& e : a) ++count[(e.key >> shift) & (buckets - 1)];
    std::size_t sum = 0;
    for (auto& c : count) {
      const std::size_t here = c;
      c = sum;
      sum += here;
    }
    for (const auto& e : a) tmp[count[(e.key >> shift) & (buckets - 1)]++] = e;
    a.swap(tmp);
  }
}

/// Groups as contiguous runs: group g is { members[t] : starts[g] <= t < starts[g+1] },
/// each non-empty. Averages every attribute over each group (see voxel_grid).
template <class Scalar>
[[nodiscard]] PointCloud<Scalar> average_groups(const PointCloud<Scalar>& cloud, const std::vector<Index>& members,
                                                const std::vector<Index>& starts) {
  const Index m = static_cast<Index>(starts.size()) - 1;
  auto member = [&](Index t) { return members[static_cast<std::size_t>(t)]; };
  auto begin = [&](Index g) { return starts[static_cast<std::size_t>(g)]; };
  PointCloud<Scalar> out;
  out.positions.resize(3, m);
  // Positions accumulate offsets from each group's first point: exact for one point, and no
  // cancellation far from the origin (also in float).
  for (Index g = 0; g < m; ++g) {
    const auto first = cloud.positions.col(member(begin(g)));
    Vector3<Scalar> acc = Vector3<Scalar>::Zero();
    for (Index t = begin(g) + 1; t < begin(g + 1); ++t) acc += cloud.positions.col(member(t)) - first;
    out.positions.col(g) = first + acc / static_cast<Scalar>(begin(g + 1) - begin(g));
  }
  auto average_u8 = [&](const auto& in, auto& result) {
    const Index rows = in.rows();
    result.resize(rows, m);
    for (Index g = 0; g < m; ++g) {
      const auto c = static_cast<std::uint64_t>(begin(g + 1) - begin(g));
      for (Index r = 0; r < rows; ++r) {
        std::uint64_t sum = 0;
        for (Index t = begin(g); t < begin(g + 1); ++t) sum += in(r, member(t));
        result(r, g) = static_cast<std::uint8_t>((sum + c / 2) / c);  // rounded to nearest
      }
    }
  };
  if (cloud.has_colors()) average_u8(cloud.colors, out.colors);
  if (cloud.has_alphas()) average_u8(cloud.alphas, out.alphas);
  if (cloud.has_normals()) {
    out.normals.resize(3, m);
    for (Index g = 0; g < m; ++g) {
      Vector3<Scalar> acc = Vector3<Scalar>::Zero();
      for (Index t = begin(g); t < begin(g + 1); ++t) acc += cloud.normals.col(member(t));
      const Scalar len = acc.norm();
      if (len > Scalar(0) && std::isfinite(len))
        out.normals.col(g) = acc / len;
      else
        out.normals.col(g) = cloud.normals.col(member(begin(g)));  // zero mean: the first point's normal
    }
  }
  out.fields.reserve(cloud.fields.size());
  for (const auto& f : cloud.fields) {
    typename PointCloud<Scalar>::Field avg{f.name, Eigen::Matrix<Scalar, Eigen::Dynamic, 1>(m)};
    for (Index g = 0; g < m; ++g) {
      Scalar sum(0);
      for (Index t = begin(g); t < begin(g + 1); ++t) sum += f.values(member(t));
      avg.values(g) = sum / static_cast<Scalar>(begin(g + 1) - begin(g));
    }
    out.fields.push_back(std::move(avg));
  }
  return out;
}

/// The finite points' voxel entries sorted by (key, index). See voxel_grid_labels.
template <class Scalar>
[[nodiscard]] std::vector<VoxelEntry> sorted_voxel_entries(const PointCloud<Scalar>& cloud, Scalar leaf_size) {
  if (!(leaf_size > Scalar(0)) || !(leaf_size < std::numeric_limits<Scalar>::infinity()))
    throw InvalidArgument("voxel_grid: leaf size " + to_text(leaf_size) + " must be finite and > 0");
  const Index n = cloud.size();
  Vector3<Scalar> lo = Vector3<Scalar>::Constant(std::numeric_limits<Scalar>::infinity());
  Vector3<Scalar> hi = -lo;
  Index finite = 0;
  for (Index i = 0; i < n; ++i)
    if (finite_point(cloud, i)) {
      lo = lo.cwiseMin(cloud.positions.col(i));
      hi = hi.cwiseMax(cloud.positions.col(i));
      ++finite;
    }
  std::vector<VoxelEntry> entries;
  if (finite == 0) return entries;

  // Grid size per axis and the overflow guard (PCL warns and skips the filter; tec refuses).
  constexpr std::uint64_t max_cells = std::uint64_t(1) << 62;
  std::uint64_t cells[3];
  std::uint64_t total = 1;
  for (int d = 0; d < 3; ++d) {
    const Scalar c = voxel_cells(Scalar(hi(d) - lo(d)), leaf_size);
    if (!(c < static_cast<Scalar>(max_cells)) || total > max_cells / static_cast<std::uint64_t>(c)) {
      std::ostringstream os;
      os << "voxel_grid: leaf size " << leaf_size << " is too small for the cloud's extent (" << (hi - lo).transpose()
         << "): more than 2^62 voxels, integer voxel indices would overflow";
      throw InvalidArgument(os.str());
    }
    cells[d] = static_cast<std::uint64_t>(c);
    total *= cells[d];
  }

  // The voxel key of each point: detail/voxel.hpp, the one grid voxel_grid_to_count counts.
  const VoxelGrid<Scalar> grid(lo, leaf_size, cells);
  entries.reserve(static_cast<std::size_t>(finite));
  for (Index i = 0; i < n; ++i) {
    if (!finite_point(cloud, i)) continue;
    entries.push_back({grid.key(cloud.positions.col(i)), i});
  }
  int bits = 0;
  while (bits < 64 && ((total - 1) >> bits) != 0) ++bits;
  radix_sort_by_key(entries, bits);
  return entries;
}

}  // namespace detail

/// The voxel of each point. Voxel of p: v = floor((p − min) / leaf) per axis, min the
/// componentwise minimum over the finite points (the grid is anchored there); key
/// v_x + n_x (v_y + n_y v_z), n_d = floor((max_d − min_d)/leaf) + 1. Output voxels are
/// numbered by ascending key (z slowest, x fastest): the output order is deterministic.
/// \throws InvalidArgument if leaf is not finite and > 0, or if the grid would have more
///         than 2^62 cells (a tiny leaf for the extent: voxel indices would overflow).
/// Complexity O(n) (a radix sort of the 64-bit keys, one pass per 11 bits of key).
template <RealScalar Scalar>
[[nodiscard]] VoxelLabels voxel_grid_labels(const PointCloud<Scalar>& cloud, std::type_identity_t<Scalar> leaf_size) {
  const auto entries = detail::sorted_voxel_entries<Scalar>(cloud, leaf_size);
  VoxelLabels out;
  out.labels.assign(static_cast<std::size_t>(cloud.size()), Index(-1));
  Index voxel = -1;
  for (std::size_t j = 0; j < entries.size(); ++j) {
    if (j == 0 || entries[j].key != entries[j - 1].key) ++voxel;
    out.labels[static_cast<std::size_t>(entries[j].index)] = voxel;
  }
  out.voxel_count = voxel + 1;
  return out;
}

/// Averages every attribute of `cloud` over the groups `labels` (label -1 = dropped; labels
/// 0..voxel_count-1, each used): positions → centroid; colours and alphas → mean rounded to
/// nearest; normals → mean renormalised (if the mean is the zero vector, the normal of the
/// group's lowest-index point); fields → mean. `voxel_grid(c, leaf)` equals
/// `average_by_label(c, voxel_grid_labels(c, leaf))`; use this with your own labels too.
/// \throws InvalidArgument on a label count that is not cloud.size(), a label out of range
///         or an empty group.
template <RealScalar Scalar>
[[nodiscard]] PointCloud<Scalar> average_by_label(const PointCloud<Scalar>& cloud, const VoxelLabels& groups) {
  cloud.validate();
  if (static_cast<Index>(groups.labels.size()) != cloud.size())
    throw InvalidArgument("average_by_label: " + std::to_string(groups.labels.size()) + " labels for " +
                          std::to_string(cloud.size()) + " points");
  const auto m = static_cast<std::size_t>(std::max<Index>(groups.voxel_count, 0));
  std::vector<Index> starts(m + 1, 0);
  for (const Index g : groups.labels) {
    if (g < -1 || g >= groups.voxel_count)
      throw InvalidArgument("average_by_label: label " + std::to_string(g) + " outside -1.." +
                            std::to_string(groups.voxel_count - 1));
    if (g >= 0) ++starts[static_cast<std::size_t>(g) + 1];
  }
  for (std::size_t g = 0; g < m; ++g) {
    if (starts[g + 1] == 0) throw InvalidArgument("average_by_label: group " + std::to_string(g) + " has no point");
    starts[g + 1] += starts[g];
  }
  std::vector<Index> members(static_cast<std::size_t>(starts[m]));
  std::vector<Index> fill(starts.begin(), starts.end() - 1);
  for (Index i = 0; i < cloud.size(); ++i) {
    const Index g = groups.labels[static_cast<std::size_t>(i)];
    if (g >= 0) members[static_cast<std::size_t>(fill[static_cast<std::size_t>(g)]++)] = i;
  }
  return detail::average_groups(cloud, members, starts);
}

/// PCL's VoxelGrid: one point per occupied voxel of edge `leaf_size` (the grid of
/// `voxel_grid_labels`), at the centroid of the voxel's points, with averaged colours and
/// alphas (rounded to nearest), normals (renormalised) and fields. Output in ascending voxel
/// key order (deterministic). Non-finite points are dropped. The paper uses a 3 mm leaf.
/// \throws InvalidArgument on a leaf size that is not finite and > 0, or a grid that would
///         overflow 64-bit voxel indices.
/// Complexity O(n): a radix sort of 64-bit voxel keys and one averaging pass.
template <RealScalar Scalar>
[[nodiscard]] PointCloud<Scalar> voxel_grid(const PointCloud<Scalar>& cloud, std::type_identity_t<Scalar> leaf_size) {
  cloud.validate();
  const auto entries = detail::sorted_voxel_entries<Scalar>(cloud, leaf_size);
  std::vector<Index> members(entries.size());
  std::vector<Index> starts;
  for (std::size_t j = 0; j < entries.size(); ++j) {
    if (j == 0 || entries[j].key != entries[j - 1].key) starts.push_back(static_cast<Index>(j));
    members[j] = entries[j].index;
  }
  starts.push_back(static_cast<Index>(entries.size()));
  return detail::average_groups(cloud, members, starts);
}

// ---------------------------------------------------------------------------------------------
// statistical_outlier_removal
// ---------------------------------------------------------------------------------------------

/// Indices (ascending) of the points kept by PCL's StatisticalOutlierRemoval:
/// d̄_i = mean Euclidean distance from p_i to its k nearest other points (the point itself
/// excluded by index; min(k, n−1) if the cloud is smaller), μ and σ the mean and sample
/// standard deviation (n − 1 in the denominator, as PCL) of the d̄_i, keep d̄_i <= μ + m σ.
/// Only finite points take part; non-finite ones are dropped. Clouds with fewer than two
/// finite points are returned whole (minus non-finite points).
/// \param k number of neighbours, >= 1 (PCL's setMeanK).
/// \param std_mul m, finite (PCL's setStddevMulThresh; may be negative).
/// \throws InvalidArgument on k < 1 or a non-finite std_mul.
/// Complexity O(n k log n).
template <RealScalar Scalar>
[[nodiscard]] std::vector<Index> statistical_outlier_removal_indices(const PointCloud<Scalar>& cloud, Index k,
                                                                     std::type_identity_t<Scalar> std_mul) {
  if (k < 1) throw InvalidArgument("statistical_outlier_removal: k = " + std::to_string(k) + " must be >= 1");
  if (!std::isfinite(std_mul))
    throw InvalidArgument("statistical_outlier_removal: std_mul = " + detail::to_text(std_mul) + " must be finite");
  const auto finite = finite_indices(cloud);
  const auto n = static_cast<Index>(finite.size());
  if (n < 2) return finite;
  typename PointCloud<Scalar>::Positions pts(3, n);
  for (Index j = 0; j < n; ++j) pts.col(j) = cloud.positions.col(finite[static_cast<std::size_t>(j)]);
  const KdTree<Scalar> tree(std::move(pts));
  const Index others = std::min(k, n - 1);
  std::vector<Scalar> mean_distance(static_cast<std::size_t>(n));
  Neighbors<Scalar> nb;
  nb.reserve(others + 1);
  Scalar sum(0);
  for (Index j = 0; j < n; ++j) {
    tree.knn(tree.positions().col(j), others + 1, nb);
    Scalar local(0);
    Index used = 0;
    for (Index t = 0; t < nb.size() && used < others; ++t) {
      if (nb.indices[static_cast<std::size_t>(t)] == j) continue;
      local += std::sqrt(nb.sq_distances[static_cast<std::size_t>(t)]);
      ++used;
    }
    const Scalar d = local / static_cast<Scalar>(others);
    mean_distance[static_cast<std::size_t>(j)] = d;
    sum += d;
  }
  const Scalar mean = sum / static_cast<Scalar>(n);
  // Two-pass variance (PCL uses the one-pass formula; this is the same quantity, stabler).
  Scalar var(0);
  for (const Scalar d : mean_distance) var += (d - mean) * (d - mean);
  var /= static_cast<Scalar>(n - 1);
  const Scalar threshold = mean + std_mul * std::sqrt(var);
  std::vector<Index> kept;
  kept.reserve(static_cast<std::size_t>(n));
  for (Index j = 0; j < n; ++j)
    if (mean_distance[static_cast<std::size_t>(j)] <= threshold) kept.push_back(finite[static_cast<std::size_t>(j)]);
  return kept;
}

/// The cloud restricted to `statistical_outlier_removal_indices(cloud, k, std_mul)`;
/// `*kept` (if given) receives those indices.
template <RealScalar Scalar>
[[nodiscard]] PointCloud<Scalar> statistical_outlier_removal(const PointCloud<Scalar>& cloud, Index k,
                                                             std::type_identity_t<Scalar> std_mul,
                                                             std::vector<Index>* kept = nullptr) {
  cloud.validate();
  auto indices = statistical_outlier_removal_indices(cloud, k, std_mul);
  auto out = cloud.select(indices);
  if (kept) *kept = std::move(indices);
  return out;
}

// ---------------------------------------------------------------------------------------------
// estimate_normals
// ---------------------------------------------------------------------------------------------

/// PCA normals of the tree's points (PCL's NormalEstimation with setKSearch(k)): for each
/// point, the k nearest points of the tree (the point itself included), C = Σ (p_j − c)(p_j − c)ᵀ
/// about their centroid c, and n = the unit eigenvector of C's smallest eigenvalue
/// (Eigen's SelfAdjointEigenSolver::computeDirect). If a viewpoint v is given (default: the
/// origin, as PCL), n is flipped when (v − p)·n < 0, so normals face the viewpoint; with
/// std::nullopt the sign is whatever the solver returns. A collinear neighbourhood gives
/// some unit normal perpendicular to the line. `curvature` (if given) receives PCL's surface
/// variation λ0 / (λ0 + λ1 + λ2) per point (0 for coincident points).
/// \throws InvalidArgument if k < 3 or the tree has fewer than 3 points.
/// Complexity O(n k log n).
template <RealScalar Scalar>
[[nodiscard]] typename PointCloud<Scalar>::Positions estimate_normals(
    const KdTree<Scalar>& tree, Index k,
    std::type_identity_t<std::optional<Vector3<Scalar>>> viewpoint = Vector3<Scalar>::Zero(),
    Eigen::Matrix<Scalar, Eigen::Dynamic, 1>* curvature = nullptr) {
  if (k < 3) throw InvalidArgument("estimate_normals: k = " + std::to_string(k) + " must be >= 3");
  const Index n = tree.size();
  if (n < 3) throw InvalidArgument("estimate_normals: needs at least 3 points, got " + std::to_string(n));
  if (viewpoint && !viewpoint->allFinite()) throw InvalidArgument("estimate_normals: the viewpoint is not finite");
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  const auto& pts = tree.positions();
  typename PointCloud<Scalar>::Positions normals(3, n);
  if (curvature) curvature->resize(n);
  Neighbors<Scalar> nb;
  nb.reserve(std::min(k, n));
  Eigen::SelfAdjointEigenSolver<Matrix3> solver;
  for (Index i = 0; i < n; ++i) {
    tree.knn(pts.col(i), k, nb);
    const Index m = nb.size();
    Vector3<Scalar> c = Vector3<Scalar>::Zero();
    for (Index t = 0; t < m; ++t) c += pts.col(nb.indices[static_cast<std::size_t>(t)]);
    c /= static_cast<Scalar>(m);
    Matrix3 cov = Matrix3::Zero();
    for (Index t = 0; t < m; ++t) {
      const Vector3<Scalar> d = pts.col(nb.indices[static_cast<std::size_t>(t)]) - c;
      cov.noalias() += d * d.transpose();
    }
    cov /= static_cast<Scalar>(m);
    solver.computeDirect(cov, Eigen::ComputeEigenvectors);
    Vector3<Scalar> normal = solver.eigenvectors().col(0);
    normal.normalize();
    if (viewpoint && (*viewpoint - pts.col(i)).dot(normal) < Scalar(0)) normal = -normal;
    normals.col(i) = normal;
    if (curvature) {
      const Vector3<Scalar> ev = solver.eigenvalues().cwiseMax(Scalar(0));
      const Scalar total = ev.sum();
      (*curvature)(i) = total > Scalar(0) ? ev(0) / total : Scalar(0);
    }
  }
  return normals;
}

/// A copy of the cloud with `normals` set by `estimate_normals(KdTree(cloud), k, viewpoint)`
/// (existing normals are replaced; every other attribute is kept).
/// \throws InvalidArgument as the tree overload, or for a non-finite point (naming it).
template <RealScalar Scalar>
[[nodiscard]] PointCloud<Scalar> estimate_normals(
    const PointCloud<Scalar>& cloud, Index k,
    std::type_identity_t<std::optional<Vector3<Scalar>>> viewpoint = Vector3<Scalar>::Zero()) {
  cloud.validate();
  if (k < 3) throw InvalidArgument("estimate_normals: k = " + std::to_string(k) + " must be >= 3");
  if (cloud.size() < 3)
    throw InvalidArgument("estimate_normals: needs at least 3 points, got " + std::to_string(cloud.size()));
  PointCloud<Scalar> out = cloud;
  out.normals = estimate_normals(KdTree<Scalar>(cloud), k, viewpoint);
  return out;
}

}  // namespace tec
