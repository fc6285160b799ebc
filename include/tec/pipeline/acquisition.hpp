#pragma once
/// \file
/// Surface acquisition for the closed loop (§V-A1): one camera frame → the object's surface as
/// a filtered, down-sampled cloud in the world frame with normals, and the target p read from
/// its colours; and the re-measurement of Fig. 3's outer loop: a later frame → the target on
/// the *same* points (so L, M and Φ are reused).
///
/// **acquire_surface** (the order of the paper's PCL chain):
/// 1. camera → world with the pose the camera reported; non-finite points dropped;
/// 2. crop to `workspace` (a world box around the object) and drop everything below
///    `table_height + table_clearance` (the table);
/// 3. voxel grid (`voxel`, 3 mm as the paper): centroids, colours averaged;
/// 4. statistical outlier removal (`outlier_neighbours`, `outlier_std`);
/// 5. PCA normals (`normal_neighbours`) oriented towards the camera centre; with
///    `pad_radius` > 0, the points where the pad would touch the table are dropped;
/// 6. target p_i = 1 where the colour rule holds, else 0.
/// A cloud left with fewer than `min_points` points or fewer than `min_target_points` target
/// points is an `Error` naming the stage and the counts (a wrong crop or a camera that sees
/// nothing is the usual cause).
///
/// **remeasure_target**: the new frame goes through steps 1-2; each point i of the model
/// cloud then looks at its (at most `match_votes`) nearest camera points within
/// `match_radius`: p_i = 1 if more than half of them satisfy the rule, else 0 (seen clean);
/// with none (occluded, out of view, dropped by the camera) p_i keeps its old value. The
/// model cloud is in the object frame; `world_T_object` places it. Complexity
/// O((n_camera + n) log n_camera).
///
/// **register_view**: a later frame (steps 1-2) aligned to the model by point-to-plane ICP
/// from the current `world_T_object`: each camera point (every k-th, at most `max_points`)
/// pairs with its nearest model point within `max_distance` (shrunk to `final_distance` over
/// the iterations), residual n_i · (q − m_i); a Gauss-Newton step on a rotation about the
/// pairs' centroid and a translation, solved in the eigenbasis of its normal matrix, `iterations` times or until a step is below 0.1 mm
/// and 0.01°. Returns the corrected world_T_object, the pairs and the RMS residual. Directions
/// the view does not constrain (a flat patch's slide, a plate's turn about its axis) are left
/// out of each step (`min_constraint`): they stay where they were. It also reports what tells
/// a move from noise: the residual at the start and end poses (same gate), how far the
/// correction moves the seen surface along its normals, and how much of it lies along weakly
/// constrained directions; `registration_is_move` decides from them.
///
/// \code
/// auto surface = tec::pipeline::acquire_surface(frame, world_T_camera, options, tec::rules::pure_red());
/// ... later ...
/// auto update = tec::pipeline::remeasure_target(surface.cloud, surface.target, object_pose, frame2, world_T_camera2, options, rule);
/// \endcode

#include <tec/cloud/filters.hpp>
#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/point_cloud.hpp>
#include <tec/cloud/target.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace tec::pipeline {

template <RealScalar Scalar>
struct AcquisitionOptions {
  /// World box the object lies in (default: everything).
  Eigen::AlignedBox<Scalar, 3> workspace{Vector3<Scalar>::Constant(-std::numeric_limits<Scalar>::max()),
                                         Vector3<Scalar>::Constant(std::numeric_limits<Scalar>::max())};
  Scalar table_height{0};          ///< world z of the table top (m)
  Scalar table_clearance{0.002};   ///< points below table_height + this are the table
  /// m (0 = off): the radius of the tool's round pad. A point where that sphere, touching the
  /// point along the point's normal n, would reach below `table_height + pad_margin ·
  /// sin(tilt)` (tilt: n from vertical) is dropped after the normals (step 5): the pad cannot
  /// press there without pressing on the table too. A flat top loses nothing (the pad's lowest
  /// point is the point itself); a wall standing on the table loses its lowest radius + margin
  /// (the upright cup: the pad had gone onto the table at the wall's foot, 31-50 N on the
  /// sensor, 6-8 N on the cup).
  Scalar pad_radius{0};
  /// m: how far the pad may get below its point along a wall: the agent wanders a few mm past
  /// the model's edge (the explorer has no leash in the closed loop) and the tool trails its
  /// line (up to 5 mm). Its vertical part, pad_margin · sin(tilt), is kept off the table too.
  /// Measured on the upright cup at 0.50 m with 0: the agent went 3 mm below the lowest model
  /// point and the pad onto the table (31.3 N, force ceiling, 25 Dec 2026).
  Scalar pad_margin{0.006};
  Scalar voxel{0.003};             ///< voxel-grid leaf (m), 3 mm as the paper
  Index outlier_neighbours = 16;   ///< statistical outlier removal: k (0 = off)
  Scalar outlier_std{2.5};         ///< and the std multiplier
  Index normal_neighbours = 20;    ///< PCA normals
  Index min_points = 200;          ///< fewer after filtering is an error
  Index min_target_points = 3;     ///< fewer target points is an error (nothing to clean)
  Scalar match_radius{0.003};      ///< remeasure: camera points within this of a model point ...
  Index match_votes = 5;           ///< ... at most this many nearest of them vote
};

template <RealScalar Scalar>
struct AcquiredSurface {
  PointCloud<Scalar> cloud;                     ///< world frame at capture, normals set
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> target;  ///< p per point (0/1)
  Index camera_points = 0, cropped_points = 0, filtered_points = 0, target_points = 0;
  Index pad_dropped_points = 0;  ///< dropped because the pad would touch the table there (`pad_radius`)
};

template <RealScalar Scalar>
struct TargetUpdate {
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> target;
  Index observed = 0;        ///< model points with camera points nearby
  Index target_points = 0;   ///< points with p > 0 after the update
  Index camera_points = 0;   ///< camera points after the crop
};

namespace detail {
template <class Scalar>
PointCloud<Scalar> to_world_and_crop(const PointCloud<Scalar>& camera_cloud, const Eigen::Transform<Scalar, 3, Eigen::Isometry>& world_T_camera,
                                     const AcquisitionOptions<Scalar>& o) {
  if (!world_T_camera.matrix().allFinite()) throw InvalidArgument("acquire_surface: the camera pose is not finite");
  std::vector<Index> keep;
  keep.reserve(static_cast<std::size_t>(camera_cloud.size()));
  const Scalar floor = o.table_height + o.table_clearance;
  for (Index i = 0; i < camera_cloud.size(); ++i) {
    const Vector3<Scalar> c = camera_cloud.positions.col(i);
    if (!c.allFinite()) continue;
    const Vector3<Scalar> w = world_T_camera * c;
    if (w.z() < floor || !o.workspace.contains(w)) continue;
    keep.push_back(i);
  }
  PointCloud<Scalar> out = camera_cloud.select(keep);
  for (Index i = 0; i < out.size(); ++i) out.positions.col(i) = world_T_camera * Vector3<Scalar>(out.positions.col(i));
  if (out.has_normals())
    for (Index i = 0; i < out.size(); ++i) out.normals.col(i) = world_T_camera.linear() * Vector3<Scalar>(out.normals.col(i));
  return out;
}
}  // namespace detail

/// One frame → the object's surface and target (see the file docs).
template <RealScalar Scalar, ColorRule Rule>
[[nodiscard]] AcquiredSurface<Scalar> acquire_surface(const PointCloud<Scalar>& camera_cloud,
                                                      const Eigen::Transform<Scalar, 3, Eigen::Isometry>& world_T_camera,
                                                      const AcquisitionOptions<Scalar>& o, const Rule& rule) {
  if (!camera_cloud.has_colors()) throw InvalidArgument("acquire_surface: the camera cloud has no colours (the target is read from them)");
  if (!(o.pad_radius >= Scalar(0) && o.pad_radius < Scalar(1)) || !(o.pad_margin >= Scalar(0) && o.pad_margin < Scalar(1)))
    throw InvalidArgument("acquire_surface: pad_radius = " + std::to_string(double(o.pad_radius)) + " m and pad_margin = " +
                          std::to_string(double(o.pad_margin)) + " m must be in [0, 1)");
  AcquiredSurface<Scalar> s;
  s.camera_points = camera_cloud.size();
  PointCloud<Scalar> w = detail::to_world_and_crop(camera_cloud, world_T_camera, o);
  s.cropped_points = w.size();
  if (w.size() < o.min_points)
    throw RuntimeError("acquire_surface: " + std::to_string(w.size()) + " of " + std::to_string(s.camera_points) +
                " camera points are inside the workspace box and above the table (need " + std::to_string(o.min_points) +
                "): check the crop box, the table height and that the camera sees the object");
  if (o.voxel > Scalar(0)) w = voxel_grid(w, o.voxel);
  if (o.outlier_neighbours > 0 && w.size() > o.outlier_neighbours + 1) w = statistical_outlier_removal(w, o.outlier_neighbours, o.outlier_std);
  s.filtered_points = w.size();
  if (w.size() < o.min_points)
    throw RuntimeError("acquire_surface: " + std::to_string(w.size()) + " points left after the voxel grid (" + std::to_string(double(o.voxel)) +
                " m) and outlier removal (need " + std::to_string(o.min_points) + ")");
  const Vector3<Scalar> eye = world_T_camera.translation();
  w = estimate_normals(w, o.normal_neighbours, Vector3<Scalar>(eye));
  if (o.pad_radius > Scalar(0)) {
    // The pad's lowest point, touching p along n (outward, towards the camera): p + r (n − e_z).
    const Scalar floor = o.table_height;
    std::vector<Index> keep;
    keep.reserve(static_cast<std::size_t>(w.size()));
    for (Index i = 0; i < w.size(); ++i) {
      const Scalar nz = std::clamp(w.normals(2, i), Scalar(-1), Scalar(1));
      const Scalar margin = o.pad_margin * std::sqrt(Scalar(1) - nz * nz);
      if (w.positions(2, i) + o.pad_radius * (nz - Scalar(1)) >= floor + margin) keep.push_back(i);
    }
    if (Index(keep.size()) < w.size()) w = w.select(keep);
    s.pad_dropped_points = s.filtered_points - w.size();
    if (w.size() < o.min_points)
      throw RuntimeError("acquire_surface: " + std::to_string(w.size()) + " points left where a pad of radius " +
                         std::to_string(double(o.pad_radius)) + " m clears the table (need " + std::to_string(o.min_points) + ")");
  }
  s.target = target_from_colors(w, rule);
  s.target_points = (s.target.array() > Scalar(0)).count();
  if (s.target_points < o.min_target_points)
    throw RuntimeError("acquire_surface: only " + std::to_string(s.target_points) + " of " + std::to_string(w.size()) +
                " surface points match the target colour rule (need " + std::to_string(o.min_target_points) + ")");
  s.cloud = std::move(w);
  return s;
}

/// A later frame → the target on the model's points (see the file docs). `model_points` in
/// the object frame, placed in the world by `world_T_object`.
template <RealScalar Scalar, ColorRule Rule>
[[nodiscard]] TargetUpdate<Scalar> remeasure_target(const KdTree<Scalar>& model_tree, const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& old_target,
                                                    const Eigen::Transform<Scalar, 3, Eigen::Isometry>& world_T_object,
                                                    const PointCloud<Scalar>& camera_cloud,
                                                    const Eigen::Transform<Scalar, 3, Eigen::Isometry>& world_T_camera,
                                                    const AcquisitionOptions<Scalar>& o, const Rule& rule) {
  if (old_target.size() != model_tree.size())
    throw InvalidArgument("remeasure_target: " + std::to_string(old_target.size()) + " target values for " +
                          std::to_string(model_tree.size()) + " model points");
  TargetUpdate<Scalar> u;
  u.target = old_target;
  u.target_points = (u.target.array() > Scalar(0)).count();
  // An empty frame, or none of it in the crop (a camera closer to the surface than its
  // minimum range sees nothing), is a view of nothing: every point keeps its value. (It used
  // to fail the run: an empty cloud has no colour columns.)
  if (camera_cloud.size() == 0) return u;
  if (!camera_cloud.has_colors()) throw InvalidArgument("remeasure_target: the camera cloud has no colours");
  const PointCloud<Scalar> w = detail::to_world_and_crop(camera_cloud, world_T_camera, o);
  u.camera_points = w.size();
  // A view with nothing in the box (e.g. a lifted wrist camera looking past a tilted wall)
  // observes no model point: every point keeps its value (checked before the colours are read).
  if (w.size() == 0) return u;
  const auto is_target = target_from_colors(w, rule);
  const Eigen::Transform<Scalar, 3, Eigen::Isometry> object_T_world = world_T_object.inverse();
  // The camera points in the object frame, and per model point the majority label of its
  // nearest camera points within match_radius (a vote, not "any": a single red point must not
  // dilate the dirt by the radius, and depth noise must not flip a point).
  typename PointCloud<Scalar>::Positions local(3, w.size());
  for (Index j = 0; j < w.size(); ++j) local.col(j) = object_T_world * Vector3<Scalar>(w.positions.col(j));
  const KdTree<Scalar> camera_tree(std::move(local));
  Neighbors<Scalar> nb;
  for (Index i = 0; i < model_tree.size(); ++i) {
    camera_tree.radius(model_tree.positions().col(i), o.match_radius, o.match_votes, nb);
    if (nb.indices.empty()) continue;
    ++u.observed;
    Index red = 0;
    for (const Index j : nb.indices) red += is_target(j) > Scalar(0) ? 1 : 0;
    u.target(i) = 2 * red > static_cast<Index>(nb.indices.size()) ? Scalar(1) : Scalar(0);
  }
  u.target_points = (u.target.array() > Scalar(0)).count();
  return u;
}

/// Settings of register_view (see the file docs).
template <RealScalar Scalar>
struct RegistrationOptions {
  Scalar max_distance{0.02};    ///< m: pairs farther apart are not used (first iteration)
  Scalar final_distance{0.005}; ///< m: ... shrinking to this by the last iteration
  int iterations = 30;
  Index max_points = 4000;      ///< camera points used (every k-th)
  Index min_pairs = 200;        ///< fewer pairs: not registered (ok = false)
  /// Directions of the step whose constraint (eigenvalue of the Gauss-Newton matrix, rotations
  /// scaled by the patch's radius) is below this fraction of the strongest are not moved: a
  /// plate's turn about its axis, a bowl's turns about its sphere's centre.
  Scalar min_constraint{1e-3};
};

/// What a registration found, and the figures that tell a move of the object from the noise
/// of a partial view (CleaningOptions' acceptance test, docs/closed-loop.md "Robustness").
template <RealScalar Scalar>
struct Registration {
  Eigen::Transform<Scalar, 3, Eigen::Isometry> world_T_object = Eigen::Transform<Scalar, 3, Eigen::Isometry>::Identity();
  Index pairs = 0;
  Scalar rms{0};     ///< m: point-to-plane residual of the pairs at the end
  bool ok = false;   ///< enough pairs, finite result
  /// m: point-to-plane residual at the start pose and at the end pose, both with pairs within
  /// `max_distance` (the same gate, so the two compare): how much the correction explains.
  Scalar rms_start{0}, rms_end{0};
  Index pairs_start = 0, pairs_end = 0;
  /// m: how far the correction moves the model's surface along its own normals, over the
  /// model points of the final pairs (RMS and largest): what the camera can see of it. A slide
  /// of a symmetric surface along itself (a bowl's turn about its axis) moves it by ~0.
  Scalar normal_rms{0}, normal_max{0};
  Scalar shift{0};   ///< m: the correction's move of the final pairs' model centroid
  Scalar turn{0};    ///< rad: the correction's rotation angle
  /// Conditioning of the final Gauss-Newton matrix (rotations scaled by the patch's radius):
  /// its smallest eigenvalue over its largest, and the part of the correction's (scaled)
  /// twist along directions weaker than 1e-2 of the strongest, as a fraction of its norm.
  Scalar condition{0}, weak_share{0};
};

/// A later frame aligned to the model (see the file docs). `model_normals` are the model
/// cloud's (object frame), one per tree point.
template <RealScalar Scalar>
[[nodiscard]] Registration<Scalar> register_view(const KdTree<Scalar>& model_tree, const typename PointCloud<Scalar>::Positions& model_normals,
                                                 const Eigen::Transform<Scalar, 3, Eigen::Isometry>& world_T_object,
                                                 const PointCloud<Scalar>& camera_cloud,
                                                 const Eigen::Transform<Scalar, 3, Eigen::Isometry>& world_T_camera,
                                                 const AcquisitionOptions<Scalar>& o, const RegistrationOptions<Scalar>& r = {}) {
  using Iso = Eigen::Transform<Scalar, 3, Eigen::Isometry>;
  if (model_normals.cols() != model_tree.size())
    throw InvalidArgument("register_view: " + std::to_string(model_normals.cols()) + " normals for " + std::to_string(model_tree.size()) +
                          " model points");
  if (!world_T_object.matrix().allFinite()) throw InvalidArgument("register_view: world_T_object is not finite");
  if (!(r.max_distance > Scalar(0)) || !(r.final_distance > Scalar(0)) || r.iterations < 1 || r.max_points < 1 ||
      !(r.min_constraint > Scalar(0) && r.min_constraint < Scalar(1)))
    throw InvalidArgument("register_view: distances must be > 0, iterations and max_points >= 1, min_constraint in (0, 1)");
  const PointCloud<Scalar> w = detail::to_world_and_crop(camera_cloud, world_T_camera, o);
  Registration<Scalar> out;
  out.world_T_object = world_T_object;
  const Index stride = std::max<Index>(1, (w.size() + r.max_points - 1) / r.max_points);
  std::vector<Vector3<Scalar>> pts;
  for (Index j = 0; j < w.size(); j += stride) pts.push_back(w.positions.col(j));
  if (Index(pts.size()) < r.min_pairs) return out;
  Iso T = world_T_object;
  Neighbors<Scalar> nb;
  std::vector<Vector3<Scalar>> q, n, m;
  // The residual at pose P with pairs within the first gate (for rms_start / rms_end).
  const auto wide_residual = [&](const Iso& P, Index& count) {
    const Iso P_inv = P.inverse();
    Scalar s2 = 0;
    count = 0;
    for (const auto& p : pts) {
      const Vector3<Scalar> ql = P_inv * p;
      model_tree.knn(ql, 1, nb);
      if (nb.indices.empty() || nb.sq_distances[0] > r.max_distance * r.max_distance) continue;
      const Vector3<Scalar> nn = model_normals.col(nb.indices[0]);
      if (!nn.allFinite() || nn.squaredNorm() < Scalar(0.25)) continue;
      const Scalar e = nn.normalized().dot(ql - model_tree.positions().col(nb.indices[0]));
      s2 += e * e;
      ++count;
    }
    return count > 0 ? std::sqrt(s2 / Scalar(count)) : Scalar(0);
  };
  out.rms_start = wide_residual(T, out.pairs_start);
  Eigen::Matrix<Scalar, 6, 6> A_last = Eigen::Matrix<Scalar, 6, 6>::Zero();
  Vector3<Scalar> c_last = Vector3<Scalar>::Zero();
  Scalar radius_last{1};
  for (int it = 0; it < r.iterations; ++it) {
    const Scalar frac = r.iterations > 1 ? Scalar(it) / Scalar(r.iterations - 1) : Scalar(1);
    const Scalar dmax = r.max_distance + (r.final_distance - r.max_distance) * frac;
    const Iso object_T_world = T.inverse();
    q.clear(), n.clear(), m.clear();
    Vector3<Scalar> c = Vector3<Scalar>::Zero();
    for (const auto& p : pts) {
      const Vector3<Scalar> ql = object_T_world * p;
      model_tree.knn(ql, 1, nb);
      if (nb.indices.empty() || nb.sq_distances[0] > dmax * dmax) continue;
      const Vector3<Scalar> nn = model_normals.col(nb.indices[0]);
      if (!nn.allFinite() || nn.squaredNorm() < Scalar(0.25)) continue;
      q.push_back(ql), n.push_back(nn.normalized()), m.push_back(model_tree.positions().col(nb.indices[0]));
      c += ql;
    }
    out.pairs = Index(q.size());
    if (out.pairs < r.min_pairs) return out;
    c /= Scalar(q.size());
    // r_i(ω, t) ≈ n·(q − m) + ((q − c) × n)·ω + n·t : the camera points moved by the correction.
    Eigen::Matrix<Scalar, 6, 6> A = Eigen::Matrix<Scalar, 6, 6>::Zero();
    Eigen::Matrix<Scalar, 6, 1> b = Eigen::Matrix<Scalar, 6, 1>::Zero();
    Scalar sq = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      Eigen::Matrix<Scalar, 6, 1> J;
      J.template head<3>() = (q[i] - c).cross(n[i]);
      J.template tail<3>() = n[i];
      const Scalar res = n[i].dot(q[i] - m[i]);
      A += J * J.transpose();
      b -= J * res;
      sq += res * res;
    }
    out.rms = std::sqrt(sq / Scalar(q.size()));
    // Rotations scaled by the patch's radius (metres, like the translations); the step only
    // along the directions the pairs constrain.
    Scalar spread = 0;
    for (const auto& qi : q) spread += (qi - c).squaredNorm();
    const Scalar radius = std::sqrt(std::max(spread / Scalar(q.size()), Scalar(1e-8)));
    Eigen::Matrix<Scalar, 6, 1> scale;
    scale << Scalar(1) / radius, Scalar(1) / radius, Scalar(1) / radius, Scalar(1), Scalar(1), Scalar(1);
    const Eigen::Matrix<Scalar, 6, 6> As = scale.asDiagonal() * A * scale.asDiagonal();
    A_last = As, c_last = c, radius_last = radius;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<Scalar, 6, 6>> eig(As);
    const auto& lam = eig.eigenvalues();
    const Eigen::Matrix<Scalar, 6, 1> bs = scale.asDiagonal() * b;
    Eigen::Matrix<Scalar, 6, 1> y = Eigen::Matrix<Scalar, 6, 1>::Zero();
    for (int k = 0; k < 6; ++k)
      if (lam(k) > r.min_constraint * lam(5)) y += eig.eigenvectors().col(k) * (eig.eigenvectors().col(k).dot(bs) / lam(k));
    const Eigen::Matrix<Scalar, 6, 1> x = scale.asDiagonal() * y;
    if (!x.allFinite()) return out;
    const Vector3<Scalar> omega = x.template head<3>(), t = x.template tail<3>();
    Iso C = Iso::Identity();
    if (omega.norm() > Scalar(0)) C.linear() = Eigen::AngleAxis<Scalar>(omega.norm(), omega.normalized()).toRotationMatrix();
    C.translation() = c + t - C.linear() * c;
    // The camera points in the object frame become C q: world_T_object becomes T C⁻¹.
    T = T * C.inverse();
    if (t.norm() < Scalar(1e-4) && omega.norm() < Scalar(1.75e-4)) break;
  }
  out.world_T_object = T;
  out.ok = T.matrix().allFinite();
  if (!out.ok) return out;
  out.rms_end = wide_residual(T, out.pairs_end);
  // The correction in the object frame: a model point m moves from world_T_object m to T m.
  const Iso D = world_T_object.inverse() * T;
  out.turn = Eigen::AngleAxis<Scalar>(D.linear()).angle();
  Scalar s2 = 0;
  Vector3<Scalar> mc = Vector3<Scalar>::Zero();
  for (std::size_t i = 0; i < m.size(); ++i) {
    const Scalar d = std::abs(n[i].dot(D * m[i] - m[i]));
    s2 += d * d;
    out.normal_max = std::max(out.normal_max, d);
    mc += m[i];
  }
  if (!m.empty()) {
    out.normal_rms = std::sqrt(s2 / Scalar(m.size()));
    mc /= Scalar(m.size());
    out.shift = (D * mc - mc).norm();
  }
  // The camera points moved by D⁻¹ (about the last pairs' centroid): its twist, scaled as the
  // Gauss-Newton matrix, split over that matrix's eigenvectors.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<Scalar, 6, 6>> eig(A_last);
  const auto& lam = eig.eigenvalues();
  if (lam(5) > Scalar(0)) {
    out.condition = std::max(lam(0), Scalar(0)) / lam(5);
    const Iso C = D.inverse();
    const Eigen::AngleAxis<Scalar> aa(C.linear());
    Eigen::Matrix<Scalar, 6, 1> y;
    y.template head<3>() = aa.angle() * aa.axis() * radius_last;
    y.template tail<3>() = C.translation() - c_last + C.linear() * c_last;
    const Scalar yy = y.squaredNorm();
    Scalar weak = 0;
    for (int k = 0; k < 6; ++k)
      if (lam(k) < Scalar(1e-2) * lam(5)) weak += Scalar(std::pow(eig.eigenvectors().col(k).dot(y), 2));
    out.weak_share = yy > Scalar(0) ? std::sqrt(weak / yy) : Scalar(0);
  }
  return out;
}

/// Whether a registration found a move of the object and not the noise of a partial view
/// (CleaningOptions::register_view applies only these). It must fit: residual at most
/// `max_rms`. It must move the surface the camera sees along its normals by at least
/// `min_normal` (RMS over the final pairs): a symmetric surface slid along itself, the turn
/// about a bowl's axis, moves it by ~0 whatever its angle. It must remove at least `min_gain`
/// of the start pose's residual (the same pairing gate at both poses): a still upright cup's
/// view moved 1.2-2.3 mm along the normals by corrections that explained nothing (0-4 %).
/// `weak_share` is not used: a plate's 1 cm slide is held by its rim alone, 98 % weak.
template <RealScalar Scalar>
[[nodiscard]] bool registration_is_move(const Registration<Scalar>& r, Scalar max_rms, Scalar min_normal, Scalar min_gain) noexcept {
  return r.ok && r.rms <= max_rms && r.normal_rms >= min_normal && r.rms_end <= (Scalar(1) - min_gain) * r.rms_start;
}

}  // namespace tec::pipeline
