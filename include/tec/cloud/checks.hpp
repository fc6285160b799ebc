#pragma once
/// \file
/// Cheap checks a program runs on a cloud before the heavy work (Laplacian, eigenbasis,
/// exploration), for the inputs on which the method runs but the result means nothing:
/// - `knn_components` + `check_target_reachable`: the cloud falls into parts that the kNN
///   graph (and so the Laplacian and the heat) does not connect, and target mass lies on a
///   part no agent starts on: ε cannot fall there (measured: ε stayed at 1.0 for 500 ticks
///   with the target on the other of two parts);
/// - `check_units`: the footprint radius against the point spacing (a cloud in millimetres
///   with a radius in metres covers at most one point per tick, and ε stays at 1.0).
/// Each check returns "" when the input is usable, else one message that names the problem
/// and says what to do. <tec/spectral/checks.hpp> has the same reachability check on the
/// eigenbasis (near-zero eigenvalues beyond the first).
///
/// \code
/// const auto parts = tec::knn_components(tree, 10);
/// if (auto m = tec::check_target_reachable(parts, target, start_points); !m.empty()) std::cerr << m << '\n';
/// if (auto m = tec::check_units(h, footprint_radius); !m.empty()) std::cerr << m << '\n';
/// \endcode

#include <tec/cloud/kdtree.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <span>
#include <sstream>
#include <string>
#include <vector>

namespace tec {

/// The connected parts of a cloud's kNN graph (i and j joined when either is among the
/// other's k nearest). Parts are numbered by size, largest first.
struct CloudComponents {
  std::vector<Index> label;  ///< per point: its part, 0 .. count() − 1
  std::vector<Index> sizes;  ///< points per part, descending
  [[nodiscard]] Index count() const noexcept { return static_cast<Index>(sizes.size()); }
};

/// The parts of the symmetrised kNN graph with k neighbours per point (use the Laplacian's
/// `n_neighbors`, 30 by default, to see what the Laplacian sees; fewer is cheaper and
/// stricter). Union-find over the n·k edges. \throws InvalidArgument if k < 1.
/// Complexity: n kNN queries, O(n k log n).
template <RealScalar Scalar>
[[nodiscard]] CloudComponents knn_components(const KdTree<Scalar>& tree, Index k = 30) {
  if (k < 1) throw InvalidArgument("knn_components: k = " + std::to_string(k) + " must be >= 1");
  const Index n = tree.size();
  std::vector<Index> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), Index(0));
  auto root = [&](Index i) {
    while (parent[static_cast<std::size_t>(i)] != i) {
      auto& p = parent[static_cast<std::size_t>(i)];
      p = parent[static_cast<std::size_t>(p)];  // path halving
      i = p;
    }
    return i;
  };
  Neighbors<Scalar> nb;
  nb.reserve(std::min(k + 1, n));
  for (Index i = 0; i < n; ++i) {
    tree.knn(tree.positions().col(i), std::min(k + 1, n), nb);
    for (Index j = 0; j < nb.size(); ++j) {
      const Index a = root(i), b = root(nb.indices[static_cast<std::size_t>(j)]);
      if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
  }
  std::vector<Index> count(static_cast<std::size_t>(n), 0);
  for (Index i = 0; i < n; ++i) ++count[static_cast<std::size_t>(root(i))];
  std::vector<Index> roots;
  for (Index i = 0; i < n; ++i)
    if (count[static_cast<std::size_t>(i)] > 0) roots.push_back(i);
  std::stable_sort(roots.begin(), roots.end(),
                   [&](Index a, Index b) { return count[static_cast<std::size_t>(a)] > count[static_cast<std::size_t>(b)]; });
  std::vector<Index> number(static_cast<std::size_t>(n), 0);
  CloudComponents out;
  for (std::size_t r = 0; r < roots.size(); ++r) {
    number[static_cast<std::size_t>(roots[r])] = static_cast<Index>(r);
    out.sizes.push_back(count[static_cast<std::size_t>(roots[r])]);
  }
  out.label.resize(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) out.label[static_cast<std::size_t>(i)] = number[static_cast<std::size_t>(root(i))];
  return out;
}

/// "" when every part of the cloud that holds target mass has an agent starting on it;
/// else a message with the share of the target out of reach and what to do. `target` has
/// one value per point (≥ 0), `start_points` the agents' start point indices.
/// \throws InvalidArgument on a size mismatch or a start index out of range.
template <class Derived>
[[nodiscard]] std::string check_target_reachable(const CloudComponents& parts, const Eigen::MatrixBase<Derived>& target,
                                                 std::span<const Index> start_points) {
  const Index n = static_cast<Index>(parts.label.size());
  if (target.size() != n)
    throw InvalidArgument("check_target_reachable: " + std::to_string(target.size()) + " target values for " +
                          std::to_string(n) + " points");
  std::vector<char> started(static_cast<std::size_t>(parts.count()), 0);
  for (const Index s : start_points) {
    if (s < 0 || s >= n)
      throw InvalidArgument("check_target_reachable: start point " + std::to_string(s) + " is not one of the " +
                            std::to_string(n) + " points");
    started[static_cast<std::size_t>(parts.label[static_cast<std::size_t>(s)])] = 1;
  }
  double total = 0, unreachable = 0;
  Index parts_missed = 0;
  std::vector<char> missed(static_cast<std::size_t>(parts.count()), 0);
  for (Index i = 0; i < n; ++i) {
    const double p = static_cast<double>(target[i]);
    if (!(p > 0)) continue;
    total += p;
    const auto part = static_cast<std::size_t>(parts.label[static_cast<std::size_t>(i)]);
    if (started[part]) continue;
    unreachable += p;
    if (!missed[part]) missed[part] = 1, ++parts_missed;
  }
  if (parts_missed == 0 || !(total > 0)) return {};
  std::ostringstream os;
  os.precision(3);
  os << "the cloud falls into " << parts.count() << " disconnected parts (largest " << parts.sizes[0] << " of " << n
     << " points) and " << 100.0 * unreachable / total << " % of the target lies on " << parts_missed
     << (parts_missed == 1 ? " part" : " parts")
     << " no agent starts on: heat does not cross between parts, so the coverage there stays 0. "
        "Start an agent on each part that holds target, or keep only the part with the target "
        "(crop the cloud or remove the stray parts)";
  return os.str();
}

/// "" when a footprint of radius `footprint_radius` covers several points of a cloud with
/// spacing h (`spacing`, e.g. tec::point_spacing); else a message. tec's defaults are in
/// metres (r_a = 7.5 mm = 0.0075); a cloud in millimetres has h of a few units, and such a
/// radius covers at most one point: ε cannot fall.
/// \throws InvalidArgument if either value is not positive and finite.
template <RealScalar Scalar>
[[nodiscard]] std::string check_units(Scalar spacing, Scalar footprint_radius) {
  auto positive = [](Scalar v) { return v > Scalar(0) && std::isfinite(static_cast<double>(v)); };
  if (!positive(spacing) || !positive(footprint_radius))
    throw InvalidArgument("check_units: spacing = " + std::to_string(double(spacing)) + " and footprint radius = " +
                          std::to_string(double(footprint_radius)) + " must be positive and finite");
  if (footprint_radius >= Scalar(2) * spacing) return {};
  std::ostringstream os;
  os.precision(3);
  os << "the footprint radius " << footprint_radius << " is " << (footprint_radius < spacing ? "below" : "under twice")
     << " the point spacing h = " << spacing << ": a footprint covers about "
     << (footprint_radius < spacing ? "one point" : "a handful of points") << " and the coverage hardly grows. ";
  if (spacing > Scalar(0.05))
    os << "A spacing of " << spacing << " m is unusual for a scan: if the cloud is in millimetres, scale it by 0.001 "
       << "(tec works in metres, e.g. r_a = 0.0075 m); otherwise give a footprint radius of at least " << Scalar(2) * spacing;
  else
    os << "Give a footprint radius of at least " << Scalar(2) * spacing << " (2 h), or resample the cloud more densely";
  return os.str();
}

}  // namespace tec
