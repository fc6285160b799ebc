#pragma once
/// \file
/// Reachability of a cleaning target before the arm moves (opt-in: needs `tec::sim`).
///
/// For every checked point x_i of the target with its outward normal n_i (world frame), the
/// tool must be able to stand on the normal line there: tool point at x_i, tool +z = −n_i
/// (turned towards +z to at most `max_tilt` from vertical, as `CleaningOptions::max_line_tilt`
/// turns the line), its spin about the axis free. `check_reach` solves this with damped
/// least-squares IK (`robot::inverse_kinematics`, inside the joint limits) for up to `spins`
/// spins, seeded from the previous point's solution, and puts the arm there in a scratch copy
/// of the scene's MuJoCo data: the pose counts only if none of the tool's rigid parts
/// (`names::tool_colliders`: sensor housing, holder, camera body, flange) touches the object
/// or the table, and the pad (geom "pad", with the sponge compressed by `force` / k and its
/// face on the point) keeps `pad_clearance` from everything but the object. The pad test is a
/// contact test on a scratch copy of the model whose pad has that margin.
/// A point fails with the IK residual when no spin converges, or with the name of the tool
/// part that hits the object or the table ("pad" for the pad) when every converged spin
/// collides.
///
/// The report says which part is out of reach: how many points fail and why, and the world
/// box and centroid of the failing points. tec-clean runs it on the scene's dirt before the
/// arm moves and refuses an unreachable placement (exit 2, docs/cli.md).
///
/// Cost: one IK (a few FK + Jacobian iterations from a near seed, up to 200 from a far one)
/// and one `mj_fwdPosition` per tried spin and point; points are thinned to `max_points`
/// evenly over the input order. About 0.1-1 s for 200 points on this project's machine.
///
/// \code
/// tec::sim::ReachOptions ro;
/// const auto reach = tec::sim::check_reach(world.scene(), chain, dirt_points, dirt_normals, q_picture, ro);
/// if (!reach.ok()) std::cerr << reach.summary() << '\n';
/// \endcode

#include <tec/core/error.hpp>
#include <tec/robot/inverse_kinematics.hpp>
#include <tec/robot/serial_chain.hpp>
#include <tec/sim/mujoco_model.hpp>
#include <tec/sim/scene.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace tec::sim {

struct ReachOptions {
  int spins = 8;             ///< spins about the tool axis tried per point (equal steps from the seed's)
  int max_points = 200;      ///< at most this many points are checked (evenly thinned)
  double max_tilt = 0;       ///< rad: the tool axis at most this from vertical (0 = the normal itself)
  double standoff = 0;       ///< m: the tool point this far out along the normal (0: on the surface)
  /// N: the pressing force the pose is checked at. The sponge (slide joint "sponge") is then
  /// compressed by force / k (the joint's stiffness in the model, capped by its travel) with
  /// its face on the surface, so the tool point and every rigid part sit that much closer to
  /// the surface, as while cleaning (tec-clean: the desired force; 5 N: 2.5 mm). 0: the sponge
  /// at rest, the tool point on the surface.
  double force = 0;
  /// m: the pad must keep at least this from everything but the object (the table). A pad
  /// that presses on the table cleans nothing there, and the F/T sensor reads the table's push
  /// as the object's (the upright cup low on its wall: 34.5 N on the sensor, 6-8 N on the cup).
  /// < 0: the pad is not tested (only the rigid parts).
  double pad_clearance = 0.002;
  /// m (0 = off): the in-place re-measurement's lift (CleaningOptions::view_lift). A reached
  /// point also needs an IK solution with the tool this far out along its line (orientation
  /// kept), keeping `lift_limit_margin` inside every joint limit: where the arm cannot back off
  /// that far, the in-place picture sees nothing (the upright cup at 0.45 m: 8 of 8 lifts
  /// incomplete, 8 empty views, no re-measurement ever said clean).
  double lift = 0;
  double lift_limit_margin = 0.02;  ///< rad (IkOptions::limit_margin's default)
  double lift_rise = 0;             ///< rad: the lift rises at least this steeply (CleaningOptions::lift_min_rise)
  /// Share of the checked points whose lift may fail without refusing the placement: a lift
  /// that stops early takes its picture from where it got. Measured (25 Dec 2026): the bowl at
  /// (0.46, −0.02), −60° and (0.47, 0.01), 90° have 2 and 4 of 200 (both clean on 24 Dec, the
  /// second within every goal); the upright cup at 0.45 m has 10 of 91, and there all 8 lifts
  /// stopped early and saw nothing.
  double lift_tolerance = 0.05;
};

/// One point that cannot be reached.
struct Unreachable {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< world
  double ik_residual = 0;                           ///< m, best spin's (IK failures only)
  std::string collider;  ///< the tool part that hits something (collisions only; "pad" included); a copy: the model's names die with it
  bool on_table = false;                            ///< ... and it hits the table, not the object
  bool lift = false;                                ///< reached, but the in-place lift from it is not (`ReachOptions::lift`)
};

struct ReachReport {
  Index checked = 0, reachable = 0, ik_failures = 0, collisions = 0, lift_failures = 0;
  Index lift_allowed = 0;  ///< lift failures tolerated (ReachOptions::lift_tolerance × checked)
  std::vector<Unreachable> failures;
  [[nodiscard]] bool ok() const noexcept {
    return checked > 0 && ik_failures == 0 && collisions == 0 && lift_failures <= lift_allowed && reachable + lift_failures == checked;
  }
  /// One paragraph: what fails, why, and where (world box and centroid of the failures).
  [[nodiscard]] std::string summary() const {
    char buf[512];
    if (checked == 0) return "reachability: no target points to check";
    if (ok()) {
      std::snprintf(buf, sizeof buf, "reachability: all %ld checked target points reachable without a tool collision", long(checked));
      std::string out = buf;
      if (lift_failures > 0) {
        std::snprintf(buf, sizeof buf, " (%ld with an in-place lift that has no IK solution: tolerated up to %ld)", long(lift_failures),
                      long(lift_allowed));
        out += buf;
      }
      return out;
    }
    Eigen::AlignedBox3d box;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    double worst = 0;
    // Each part that would hit something, with the count of points where it is the reason.
    std::vector<std::pair<std::string, long>> hits;
    for (const Unreachable& u : failures) {
      box.extend(u.point);
      mean += u.point;
      worst = std::max(worst, u.ik_residual);
      if (!u.collider.empty()) {
        const std::string part = u.collider + (u.on_table ? " on the table" : " on the object");
        auto it = std::find_if(hits.begin(), hits.end(), [&](const auto& h) { return h.first == part; });
        if (it == hits.end()) hits.emplace_back(part, 1);
        else ++it->second;
      }
    }
    std::string parts;
    for (const auto& [part, count] : hits) parts += (parts.empty() ? "" : ", ") + part + " (" + std::to_string(count) + ")";
    mean /= double(failures.size());
    std::snprintf(buf, sizeof buf, "reachability: %ld of %ld checked target points out of reach (%ld: no IK solution, worst residual %.3f m; "
                  "%ld: the tool would hit something: ", long(checked - reachable), long(checked), long(ik_failures), worst, long(collisions));
    std::string out = buf;
    out += parts.empty() ? "-" : parts;
    if (lift_failures > 0) out += "; " + std::to_string(lift_failures) + ": the in-place picture's lift out along the line has no IK solution";
    std::snprintf(buf, sizeof buf, "), in the box (%.3f, %.3f, %.3f)-(%.3f, %.3f, %.3f) m, centroid (%.3f, %.3f, %.3f) m (world frame)",
                  box.min().x(), box.min().y(), box.min().z(), box.max().x(), box.max().y(), box.max().z(), mean.x(), mean.y(), mean.z());
    return out + buf;
  }
};

/// See the file docs. `points`, `normals`: 3 × N, world frame (normals out of the object).
/// `seed`: the arm's pose before it moves (e.g. the picture pose). Throws InvalidArgument
/// for mismatched or non-finite input, a chain whose dof differs from the scene's arm, or a
/// scene without an object.
template <int Dof>
[[nodiscard]] ReachReport check_reach(const Scene& scene, const robot::SerialChain<double, Dof>& chain, const Eigen::Matrix3Xd& points,
                                      const Eigen::Matrix3Xd& normals, const Eigen::Matrix<double, Dof, 1>& seed,
                                      const ReachOptions& options = {}) {
  const mjModel* m = scene.model();
  if (points.cols() != normals.cols() || !points.allFinite() || !normals.allFinite())
    throw InvalidArgument("check_reach: points and normals must be finite and of the same count (" + std::to_string(points.cols()) +
                          " and " + std::to_string(normals.cols()) + ")");
  if (scene.object_body() < 0) throw InvalidArgument("check_reach: the scene has no object");
  if (options.spins < 1 || options.max_points < 1 || !(options.max_tilt >= 0) || !std::isfinite(options.standoff) ||
      !(options.force >= 0 && std::isfinite(options.force)) || !std::isfinite(options.pad_clearance) || !(options.lift >= 0) ||
      !std::isfinite(options.lift) || !(options.lift_limit_margin >= 0 && options.lift_limit_margin < 1) || !(options.lift_rise >= 0 && options.lift_rise < 1.5) ||
      !(options.lift_tolerance >= 0 && options.lift_tolerance <= 1))
    throw InvalidArgument("check_reach: spins and max_points must be >= 1, max_tilt >= 0, standoff and pad_clearance finite, force "
                          "finite and >= 0 (force " + std::to_string(options.force) + " N)");
  if (chain.dof() != Index(names::joints.size())) throw InvalidArgument("check_reach: the chain must be the scene's 7-joint arm");
  std::vector<int> qadr;
  for (const char* j : names::joints) {
    const int id = mj_name2id(m, mjOBJ_JOINT, j);
    if (id < 0) throw InvalidArgument(std::string("check_reach: the scene has no joint '") + j + "'");
    qadr.push_back(m->jnt_qposadr[id]);
  }
  std::vector<int> colliders;
  for (const char* g : names::tool_colliders)
    if (const int id = mj_name2id(m, mjOBJ_GEOM, g); id >= 0) colliders.push_back(id);
  const auto& object_geoms = scene.object_geoms();
  const int table_geom = mj_name2id(m, mjOBJ_GEOM, names::table_geom);
  const int pad_geom = options.pad_clearance >= 0 ? mj_name2id(m, mjOBJ_GEOM, names::pad_geom) : -1;
  // The sponge: compressed by force / k with its face on the surface (the tool point then
  // that much inside it), or at rest.
  const int sponge = mj_name2id(m, mjOBJ_JOINT, names::sponge_joint);
  double compression = 0;
  if (sponge >= 0 && options.force > 0 && m->jnt_stiffness[sponge] > 0)
    compression = std::min(options.force / m->jnt_stiffness[sponge], m->jnt_limited[sponge] ? -m->jnt_range[2 * sponge] : 1e9);
  // A scratch model whose pad reports contacts within pad_clearance (MuJoCo's geom margin),
  // so that "clear by pad_clearance" is a contact test like the rigid parts'.
  std::unique_ptr<mjModel, void (*)(mjModel*)> mc(mj_copyModel(nullptr, m), mj_deleteModel);
  if (!mc) throw RuntimeError("check_reach: mj_copyModel failed");
  if (pad_geom >= 0) mc->geom_margin[pad_geom] = std::max(mc->geom_margin[pad_geom], options.pad_clearance);
  std::unique_ptr<mjData, void (*)(mjData*)> d(mj_makeData(mc.get()), mj_deleteData);
  if (!d) throw RuntimeError("check_reach: mj_makeData failed");
  mj_copyData(d.get(), mc.get(), scene.data());  // object (mocap) pose
  if (sponge >= 0) d->qpos[m->jnt_qposadr[sponge]] = -compression;

  // Which tool part (if any) hits the object or the table with the arm at q, or the pad
  // anything but the object.
  bool hit_table = false;
  auto is_object = [&](int g) { return std::find(object_geoms.begin(), object_geoms.end(), g) != object_geoms.end(); };
  // A rigid part is named before the pad when both are in the way.
  auto hit = [&](const Eigen::Matrix<double, Dof, 1>& q) -> const char* {
    for (std::size_t i = 0; i < qadr.size(); ++i) d->qpos[qadr[i]] = q(Index(i));
    mj_fwdPosition(mc.get(), d.get());
    bool pad_hit = false, pad_on_table = false;
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& k = d->contact[c];
      if (pad_geom >= 0 && (k.geom1 == pad_geom) != (k.geom2 == pad_geom)) {
        const int other = k.geom1 == pad_geom ? k.geom2 : k.geom1;
        if (is_object(other) || k.dist >= options.pad_clearance) continue;
        pad_hit = true;
        pad_on_table = pad_on_table || other == table_geom;
        continue;
      }
      const bool t1 = std::find(colliders.begin(), colliders.end(), k.geom1) != colliders.end();
      const bool t2 = std::find(colliders.begin(), colliders.end(), k.geom2) != colliders.end();
      if (t1 == t2) continue;
      const int other = t1 ? k.geom2 : k.geom1;
      // The table too: a tool lying almost flat low on a side wall (the upright cup) puts the
      // flange or camera on it, and the F/T sensor then reads the table's push (62 N, safe stop).
      if (other != table_geom && !is_object(other)) continue;
      if (k.dist > 0) continue;  // a margin's near miss, not a contact
      const char* name = mj_id2name(m, mjOBJ_GEOM, t1 ? k.geom1 : k.geom2);
      hit_table = other == table_geom;
      return name ? name : "(unnamed tool geom)";
    }
    hit_table = pad_on_table;
    return pad_hit ? names::pad_geom : nullptr;
  };

  ReachReport rep;
  const Index n = points.cols();
  const Index count = std::min<Index>(n, options.max_points);
  robot::ChainData<double, Dof> data(chain);
  robot::update_kinematics(chain, data, seed);
  const Eigen::Vector3d x_seed = data.world_M_tool.apply_direction(Eigen::Vector3d::UnitX());
  Eigen::Matrix<double, Dof, 1> q_prev = seed;
  for (Index k = 0; k < count; ++k) {
    const Index i = count == n ? k : Index((double(k) + 0.5) * double(n) / double(count));
    Eigen::Vector3d nrm = normals.col(i).normalized();
    if (options.max_tilt > 0) {
      const double tilt = std::acos(std::clamp(nrm.z(), -1.0, 1.0)), h = std::hypot(nrm.x(), nrm.y());
      if (tilt > options.max_tilt && h > 1e-9)
        nrm = Eigen::Vector3d(std::sin(options.max_tilt) * nrm.x() / h, std::sin(options.max_tilt) * nrm.y() / h, std::cos(options.max_tilt));
    }
    const Eigen::Vector3d z = -nrm;
    Eigen::Vector3d x0 = x_seed - x_seed.dot(z) * z;
    if (x0.norm() < 1e-6) x0 = z.unitOrthogonal();
    x0.normalize();
    ++rep.checked;
    double best_residual = 1e9;
    const char* collider = nullptr;
    bool collider_on_table = false;
    bool reached = false, converged_any = false, lifted = true;
    for (int s = 0; s < options.spins && !reached; ++s) {
      // 0, +1, −1, +2, … steps from the seed's spin.
      const int step = (s + 1) / 2 * (s % 2 == 1 ? 1 : -1);
      const double spin = 2 * detail::scene::pi * double(step) / double(options.spins);
      const Eigen::Vector3d x = Eigen::AngleAxisd(spin, z) * x0;
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear().col(0) = x;
      pose.linear().col(1) = z.cross(x);
      pose.linear().col(2) = z;
      // The pad's face on the point (or standoff out), the tool point `compression` further in.
      pose.translation() = Eigen::Vector3d(points.col(i)) + options.standoff * nrm + compression * z;
      auto ik = robot::inverse_kinematics(chain, cga::Motor<double>::from_isometry(pose), q_prev);
      if (!ik.converged && s == 0) ik = robot::inverse_kinematics(chain, cga::Motor<double>::from_isometry(pose), seed);
      if (!ik.converged) {
        best_residual = std::min(best_residual, double(ik.linear_error));
        continue;
      }
      converged_any = true;
      if (const char* h = hit(ik.q)) {
        // The reason reported is the nearest miss: a spin blocked by the pad alone wins over
        // one that a rigid part blocks.
        if (!collider || std::string(collider) != names::pad_geom) {
          collider = h;
          collider_on_table = hit_table;
        }
        continue;
      }
      reached = true;
      q_prev = ik.q;
      if (options.lift > 0) {
        Eigen::Isometry3d up = pose;
        up.translation() -= options.lift * z;  // out along the tool axis, raised as the task raises it
        const double deficit = std::sin(options.lift_rise) - (-z.z());
        const Eigen::Vector3d w = Eigen::Vector3d::UnitZ() - z.z() * z;  // up, across the axis
        if (options.lift_rise > 0 && deficit > 0 && w.norm() > 1e-6) up.translation() += options.lift * deficit / w.squaredNorm() * w;
        robot::IkOptions<double, Dof> lo;
        lo.limit_margin = options.lift_limit_margin;
        lifted = robot::inverse_kinematics(chain, cga::Motor<double>::from_isometry(up), ik.q, lo).converged;
      }
    }
    if (reached && lifted) {
      ++rep.reachable;
      continue;
    }
    if (reached) {
      ++rep.lift_failures;
      Unreachable u;
      u.point = points.col(i);
      u.lift = true;
      rep.failures.push_back(u);
      continue;
    }
    Unreachable u;
    u.point = points.col(i);
    if (converged_any) {
      ++rep.collisions;
      u.collider = collider ? collider : "";
      u.on_table = collider_on_table;
    } else {
      ++rep.ik_failures;
      u.ik_residual = best_residual;
    }
    rep.failures.push_back(u);
  }
  rep.lift_allowed = Index(std::floor(options.lift_tolerance * double(rep.checked)));
  return rep;
}

}  // namespace tec::sim
