#pragma once
/// \file
/// The surface normal at a query point from a cloud's per-point normals, smoothed over a
/// disc: n(q) = normalise(Σ_j w_j s_j n_j) over the points p_j with |p_j − q| ≤ r, with the
/// biweight w_j = (1 − |p_j − q|²/r²)² (continuous in q: a point enters and leaves the sum
/// with weight 0) and s_j = ±1 orienting n_j along the hint.
///
/// Why: a normal fitted to the nN = 20 nearest points of a camera cloud carries the depth
/// noise. Measured on the simulated camera's clouds of the shipped kitchenware (3 mm voxels,
/// σ ≈ 0.85 mm at 0.42 m; median angle to the exact normal over the points): the step's
/// sphere/plane fit with 20 neighbours 2.7° (bowl) and 3.8° (plate); the PCA normals with 20
/// neighbours the same; their mean over r = 12 mm 0.63° (bowl) and 0.85° (plate). On a
/// sphere the mean over a disc is the normal at its centre; where the surface bends within r
/// (the plate's rim foot) it is the disc's average, as a pad of that size would feel it.
///
/// `first_order`: the normals are fitted as n_j ≈ a + B (p_j − q) over the disc (weighted least
/// squares, B in the tangent plane of the mean) and a is returned. Where the disc is one-sided
/// (a hole in the cloud, the cloud's edge) the plain mean is the normal at the disc points'
/// centroid, not at q: on a curved wall the offset over the radius of curvature (3 mm on the
/// 82 mm bowl: 2°). The fit reads the normal at q itself; a full disc gives the mean again.
/// Falls back to the mean when the disc's points do not span the tangent plane.
///
/// Allocation-free when `nb` is reserved for `max_count` (`Neighbors::reserve`). Nothing
/// throws for a finite query; `ok` is false when no point lies within r or the weighted sum
/// vanishes (then `normal` is the normalised hint, or +z for a zero hint).
///
/// \code
/// tec::Neighbors<double> nb; nb.reserve(256);
/// const auto sn = tec::smoothed_normal(tree, cloud.normals, agent, 0.012, 256, nb, previous_normal);
/// if (sn.ok) line = tec::cga::Line<double>(agent, sn.normal);
/// \endcode

#include <tec/cloud/kdtree.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>

#include <cmath>
#include <string>

namespace tec {

template <RealScalar Scalar>
struct SmoothedNormal {
  bool ok = false;
  Vector3<Scalar> normal = Vector3<Scalar>::UnitZ();  ///< unit, n · hint ≥ 0
  Index count = 0;                                  ///< points within r
};

/// See the file docs. `normals` is 3 × tree.size() (unit, any sign); `hint` orients the
/// result and each n_j (zero hint: the nearest point's normal orients them).
/// \throws InvalidArgument if normals has the wrong size, r is not positive and finite, or
///         max_count < 1; the tree's query checks (non-finite query).
template <RealScalar Scalar>
[[nodiscard]] SmoothedNormal<Scalar> smoothed_normal(const KdTree<Scalar>& tree, const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& normals,
                                                     const Vector3<Scalar>& query, Scalar r, Index max_count,
                                                     Neighbors<Scalar>& nb, const Vector3<Scalar>& hint = Vector3<Scalar>::Zero(),
                                                     bool first_order = false) {
  if (normals.cols() != tree.size())
    throw InvalidArgument("smoothed_normal: " + std::to_string(normals.cols()) + " normals for " + std::to_string(tree.size()) + " points");
  if (!(r > Scalar(0)) || !std::isfinite(static_cast<double>(r)))
    throw InvalidArgument("smoothed_normal: radius " + std::to_string(double(r)) + " must be positive and finite");
  if (max_count < 1) throw InvalidArgument("smoothed_normal: max_count " + std::to_string(max_count) + " must be >= 1");
  SmoothedNormal<Scalar> out;
  const Scalar hn = hint.norm();
  if (hn > Scalar(0) && hint.allFinite()) out.normal = hint / hn;
  tree.radius(query, r, max_count, nb);
  out.count = nb.size();
  if (nb.empty()) return out;
  Vector3<Scalar> orient = hn > Scalar(0) && hint.allFinite() ? Vector3<Scalar>(hint) : Vector3<Scalar>(normals.col(nb.indices[0]));
  const Scalar inv_r2 = Scalar(1) / (r * r);
  Vector3<Scalar> sum = Vector3<Scalar>::Zero();
  for (Index k = 0; k < nb.size(); ++k) {
    const auto i = nb.indices[static_cast<std::size_t>(k)];
    const Scalar u = Scalar(1) - nb.sq_distances[static_cast<std::size_t>(k)] * inv_r2;
    const Scalar w = u * u;
    const Vector3<Scalar> n = normals.col(i);
    sum += (n.dot(orient) < Scalar(0) ? -w : w) * n;
  }
  const Scalar len = sum.norm();
  if (!(len > Scalar(1e-12)) || !sum.allFinite()) return out;
  out.normal = sum / len;
  out.ok = true;
  if (first_order && nb.size() >= 3) {
    // Second pass: weighted means, then the 2×2 tangent covariance of the positions and the
    // 3×2 cross-covariance of the (oriented) normals with them.
    Scalar W = 0;
    Vector3<Scalar> pbar = Vector3<Scalar>::Zero(), nbar = Vector3<Scalar>::Zero();
    for (Index k = 0; k < nb.size(); ++k) {
      const auto i = nb.indices[static_cast<std::size_t>(k)];
      const Scalar u = Scalar(1) - nb.sq_distances[static_cast<std::size_t>(k)] * inv_r2;
      const Scalar w = u * u;
      const Vector3<Scalar> n = normals.col(i);
      W += w;
      pbar += w * tree.positions().col(i);
      nbar += (n.dot(orient) < Scalar(0) ? -w : w) * n;
    }
    if (!(W > Scalar(0))) return out;
    pbar /= W;
    nbar /= W;
    const Vector3<Scalar> t1 = out.normal.unitOrthogonal(), t2 = out.normal.cross(t1);
    Eigen::Matrix<Scalar, 2, 2> C = Eigen::Matrix<Scalar, 2, 2>::Zero();
    Eigen::Matrix<Scalar, 3, 2> D = Eigen::Matrix<Scalar, 3, 2>::Zero();
    for (Index k = 0; k < nb.size(); ++k) {
      const auto i = nb.indices[static_cast<std::size_t>(k)];
      const Scalar u = Scalar(1) - nb.sq_distances[static_cast<std::size_t>(k)] * inv_r2;
      const Scalar w = u * u;
      const Vector3<Scalar> dp = Vector3<Scalar>(tree.positions().col(i)) - pbar;
      const Eigen::Matrix<Scalar, 2, 1> d(dp.dot(t1), dp.dot(t2));
      const Vector3<Scalar> n = normals.col(i);
      const Vector3<Scalar> dn = (n.dot(orient) < Scalar(0) ? Vector3<Scalar>(-n) : n) - nbar;
      C.noalias() += w * d * d.transpose();
      D.noalias() += w * dn * d.transpose();
    }
    // Spread of the disc's points: well below (r/4)² · W per axis means a sliver, no slope.
    const Scalar floor = Scalar(1e-3) * r * r * W;
    if (!(C.determinant() > floor * floor)) return out;
    const Vector3<Scalar> e3 = query - pbar;
    const Eigen::Matrix<Scalar, 2, 1> e(e3.dot(t1), e3.dot(t2));
    const Vector3<Scalar> a = nbar + D * C.inverse() * e;
    const Scalar la = a.norm();
    if (la > Scalar(1e-12) && a.allFinite()) out.normal = a / la;
  }
  return out;
}

}  // namespace tec
