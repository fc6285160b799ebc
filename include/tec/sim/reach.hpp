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
/// or the table.
/// A point fails with the IK residual when no spin converges, or with the name of the tool
/// part that hits the object or the table when every converged spin collides.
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
#include <vector>

namespace tec::sim {

struct ReachOptions {
  int spins = 8;             ///< spins about the tool axis tried per point (equal steps from the seed's)
  int max_points = 200;      ///< at most this many points are checked (evenly thinned)
  double max_tilt = 0;       ///< rad: the tool axis at most this from vertical (0 = the normal itself)
  double standoff = 0;       ///< m: the tool point this far out along the normal (0: on the surface)
};

/// One point that cannot be reached.
struct Unreachable {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< world
  double ik_residual = 0;                           ///< m, best spin's (IK failures only)
  std::string collider;  ///< the tool part that hits the object (collisions only); a copy: the model's names die with it
  bool on_table = false;                            ///< ... and it hits the table, not the object
};

struct ReachReport {
  Index checked = 0, reachable = 0, ik_failures = 0, collisions = 0;
  std::vector<Unreachable> failures;
  [[nodiscard]] bool ok() const noexcept { return checked > 0 && reachable == checked; }
  /// One paragraph: what fails, why, and where (world box and centroid of the failures).
  [[nodiscard]] std::string summary() const {
    char buf[512];
    if (checked == 0) return "reachability: no target points to check";
    if (ok()) {
      std::snprintf(buf, sizeof buf, "reachability: all %ld checked target points reachable without a tool collision", long(checked));
      return buf;
    }
    Eigen::AlignedBox3d box;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    double worst = 0;
    std::string parts;
    for (const Unreachable& u : failures) {
      box.extend(u.point);
      mean += u.point;
      worst = std::max(worst, u.ik_residual);
      if (!u.collider.empty()) {
        const std::string part = u.collider + (u.on_table ? " on the table" : " on the object");
        if (parts.find(part) == std::string::npos) parts += (parts.empty() ? "" : ", ") + part;
      }
    }
    mean /= double(failures.size());
    std::snprintf(buf, sizeof buf,
                  "reachability: %ld of %ld checked target points out of reach (%ld: no IK solution, worst residual %.3f m; "
                  "%ld: the tool would hit something: %s), in the box (%.3f, %.3f, %.3f)-(%.3f, %.3f, %.3f) m, centroid "
                  "(%.3f, %.3f, %.3f) m (world frame)",
                  long(checked - reachable), long(checked), long(ik_failures), worst, long(collisions), parts.empty() ? "-" : parts.c_str(),
                  box.min().x(), box.min().y(), box.min().z(), box.max().x(), box.max().y(), box.max().z(), mean.x(), mean.y(), mean.z());
    return buf;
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
  if (options.spins < 1 || options.max_points < 1 || !(options.max_tilt >= 0) || !std::isfinite(options.standoff))
    throw InvalidArgument("check_reach: spins and max_points must be >= 1, max_tilt >= 0, standoff finite");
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
  std::unique_ptr<mjData, void (*)(mjData*)> d(mj_makeData(m), mj_deleteData);
  if (!d) throw RuntimeError("check_reach: mj_makeData failed");
  mj_copyData(d.get(), m, scene.data());  // object (mocap) pose, sponge at its current state

  // Which tool part (if any) hits the object or the table with the arm at q.
  bool hit_table = false;
  auto hit = [&](const Eigen::Matrix<double, Dof, 1>& q) -> const char* {
    for (std::size_t i = 0; i < qadr.size(); ++i) d->qpos[qadr[i]] = q(Index(i));
    mj_fwdPosition(m, d.get());
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& k = d->contact[c];
      const bool t1 = std::find(colliders.begin(), colliders.end(), k.geom1) != colliders.end();
      const bool t2 = std::find(colliders.begin(), colliders.end(), k.geom2) != colliders.end();
      if (t1 == t2) continue;
      const int other = t1 ? k.geom2 : k.geom1;
      // The table too: a tool lying almost flat low on a side wall (the upright cup) puts the
      // flange or camera on it, and the F/T sensor then reads the table's push (62 N, safe stop).
      if (other != table_geom && std::find(object_geoms.begin(), object_geoms.end(), other) == object_geoms.end()) continue;
      const char* name = mj_id2name(m, mjOBJ_GEOM, t1 ? k.geom1 : k.geom2);
      hit_table = other == table_geom;
      return name ? name : "(unnamed tool geom)";
    }
    return nullptr;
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
    bool reached = false, converged_any = false;
    for (int s = 0; s < options.spins && !reached; ++s) {
      // 0, +1, −1, +2, … steps from the seed's spin.
      const int step = (s + 1) / 2 * (s % 2 == 1 ? 1 : -1);
      const double spin = 2 * detail::scene::pi * double(step) / double(options.spins);
      const Eigen::Vector3d x = Eigen::AngleAxisd(spin, z) * x0;
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear().col(0) = x;
      pose.linear().col(1) = z.cross(x);
      pose.linear().col(2) = z;
      pose.translation() = Eigen::Vector3d(points.col(i)) + options.standoff * nrm;
      auto ik = robot::inverse_kinematics(chain, cga::Motor<double>::from_isometry(pose), q_prev);
      if (!ik.converged && s == 0) ik = robot::inverse_kinematics(chain, cga::Motor<double>::from_isometry(pose), seed);
      if (!ik.converged) {
        best_residual = std::min(best_residual, double(ik.linear_error));
        continue;
      }
      converged_any = true;
      if (const char* h = hit(ik.q)) {
        collider = h;
        collider_on_table = hit_table;
        continue;
      }
      reached = true;
      q_prev = ik.q;
    }
    if (reached) {
      ++rep.reachable;
      continue;
    }
    Unreachable u;
    u.point = points.col(i);
    if (converged_any) {
      ++rep.collisions;
      u.collider = collider;
      u.on_table = collider_on_table;
    } else {
      ++rep.ik_failures;
      u.ik_residual = best_residual;
    }
    rep.failures.push_back(u);
  }
  return rep;
}

}  // namespace tec::sim
