#pragma once
/// \file
/// URDF robots: a `SerialChain` (with limits and link inertias) from the path of a URDF's
/// kinematic tree between a base link and a tip link, read with urdfdom. Optional part: link
/// the CMake target `tec::urdf` (defined when urdfdom is found, Debian `liburdfdom-dev`);
/// `tec::tec` never depends on urdfdom. Guide: docs/adapters.md, "URDF robots".
///
/// **Frames.** The chain's world frame is the base link's frame, its flange the tip link's
/// frame (the tool frame is the flange until `with_tool`). Every moving joint on the path is
/// one chain joint (`SerialChain::from_joint_frames`, Eq. 14's product of motors): C_i is the
/// joint's `<origin>` composed with the fixed joints before it, S_i its unit `<axis>`; link
/// frame i (`ChainData::world_M_link[i]`) is the URDF frame of the joint's child link.
///
/// **Joints.**
/// - `revolute`: limits lower/upper, velocity, effort → q_min/q_max, dq_max, tau_max.
/// - `continuous`: a revolute joint with no position limit (q_min = −∞, q_max = +∞); velocity
///   and effort from `<limit>` when present, else unlimited.
/// - `prismatic`: translation along the axis, limits in m, m/s and N.
/// - `fixed`: folded into the next joint's C_i (or into the flange after the last one).
/// - `floating`, `planar`: rejected (a serial chain has one dof per joint), as is a `mimic`
///   joint on the path (its q is not independent).
/// dtau_max is unlimited (URDF has no torque-rate limit); `<safety_controller>` soft limits,
/// `<dynamics>` damping/friction and `<calibration>` are ignored.
///
/// **Inertias.** `inertias[i]` is the rigid body moved by chain joint i, in link frame i:
/// link i's own `<inertial>` plus every link rigidly attached to it (fixed joints along the
/// path up to the next moving joint, and fixed sub-trees hanging off the path, including
/// everything fixed below the tip), lumped with the parallel-axis theorem. Links before the
/// first moving joint do not move and are left out. Append a tool as entry dof() (a flange
/// load, see inertia.hpp) for `joint_space_inertia` and `gravity_torque`.
///
/// **Branches.** A moving joint off the base → tip path (a gripper's fingers, a second arm)
/// cannot be followed by a serial chain: it is an error naming the joint, unless
/// `UrdfOptions::off_path_joints = OffPathJoints::lock_at_zero`, which treats it as fixed at
/// q = 0 so its links' masses count with the link they hang from.
///
/// **Errors** (at set-up, never in a control loop): `tec::Error` for a file that cannot be
/// read or does not parse (with urdfdom's messages), an unsupported joint type, a branch, bad
/// limits or inertias; `tec::InvalidArgument` for a base or tip link the model lacks (the
/// message lists the model's links), a tip not below the base, a Dof that does not match.
///
/// \code
/// tec::robot::UrdfOptions opt;
/// opt.base_link = "panda_link0";
/// opt.tip_link = "panda_link8";
/// auto robot = tec::robot::load_urdf_file<double, 7>("panda.urdf", opt);
/// tec::robot::ChainData<double, 7> data(robot.chain);
/// tec::robot::update_kinematics(robot.chain, data, q);
/// tec::robot::gravity_torque(robot.chain, data, robot.inertias, tau_g);
/// \endcode

#include <tec/core/error.hpp>
#include <tec/core/file.hpp>
#include <tec/robot/inertia.hpp>
#include <tec/robot/serial_chain.hpp>

#include <console_bridge/console.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>

#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace tec::robot {

/// What to do with a moving joint off the base → tip path (see the file docs).
enum class OffPathJoints { error, lock_at_zero };

/// Which part of the URDF tree becomes the chain.
struct UrdfOptions {
  std::string base_link;  ///< the chain's world frame; empty: the URDF's root link
  std::string tip_link;   ///< the chain's flange; empty: the only leaf below the base link
  OffPathJoints off_path_joints{OffPathJoints::error};
};

/// A chain read from a URDF, with the URDF names of its joints and links.
template <RealScalar Scalar, int Dof = Eigen::Dynamic>
struct UrdfChain {
  SerialChain<Scalar, Dof> chain;
  std::vector<LinkInertia<Scalar>> inertias;  ///< dof() entries, see the file docs
  std::vector<std::string> joint_names;       ///< URDF joint of chain joint i (q(i))
  std::vector<std::string> link_names;        ///< URDF child link of chain joint i (link frame i)
  std::string base_link, tip_link;
};

namespace detail::urdf_loader {

inline std::string type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

inline bool finite(double x) { return std::isfinite(x); }

template <class Scalar>
cga::Motor<Scalar> motor(const urdf::Pose& p, const std::string& where) {
  const urdf::Rotation& r = p.rotation;
  const urdf::Vector3& t = p.position;
  if (!(finite(r.x) && finite(r.y) && finite(r.z) && finite(r.w) && finite(t.x) && finite(t.y) && finite(t.z)))
    throw RuntimeError("URDF: " + where + " has a non-finite origin");
  Eigen::Quaterniond q(r.w, r.x, r.y, r.z);
  if (!(q.norm() > 0.0)) throw RuntimeError("URDF: " + where + " has a zero rotation quaternion");
  q.normalize();
  const Eigen::Matrix<Scalar, 3, 3> rot = q.toRotationMatrix().cast<Scalar>();
  return cga::Motor<Scalar>(cga::Rotor<Scalar>::from_matrix(rot), Vector3<Scalar>(Scalar(t.x), Scalar(t.y), Scalar(t.z)));
}

/// Σ of rigid bodies in one frame: mass, first moment Σ m c, inertia about the frame origin.
template <class Scalar>
struct Lump {
  Scalar mass{0};
  Vector3<Scalar> moment = Vector3<Scalar>::Zero();
  Eigen::Matrix<Scalar, 3, 3> about_origin = Eigen::Matrix<Scalar, 3, 3>::Zero();

  static Eigen::Matrix<Scalar, 3, 3> shift(Scalar m, const Vector3<Scalar>& c) {
    return m * (c.squaredNorm() * Eigen::Matrix<Scalar, 3, 3>::Identity() - c * c.transpose());
  }
  /// A link's `<inertial>`, the link at `body_M_link` in this lump's frame.
  void add(const urdf::Link& link, const cga::Motor<Scalar>& body_M_link) {
    if (!link.inertial) return;
    const urdf::Inertial& in = *link.inertial;
    const std::string where = "link '" + link.name + "'";
    if (!(finite(in.mass) && in.mass >= 0.0))
      throw RuntimeError("URDF: " + where + " has mass " + std::to_string(in.mass) + " (needs a finite value >= 0)");
    if (!(finite(in.ixx) && finite(in.iyy) && finite(in.izz) && finite(in.ixy) && finite(in.ixz) && finite(in.iyz)))
      throw RuntimeError("URDF: " + where + " has a non-finite inertia");
    const cga::Motor<Scalar> body_M_inertial(body_M_link * motor<Scalar>(in.origin, where + "'s <inertial>"));
    const Eigen::Matrix<Scalar, 3, 3> r = body_M_inertial.rotation_matrix();
    const Vector3<Scalar> c = body_M_inertial.translation();
    Eigen::Matrix<Scalar, 3, 3> i;
    i << Scalar(in.ixx), Scalar(in.ixy), Scalar(in.ixz), Scalar(in.ixy), Scalar(in.iyy), Scalar(in.iyz), Scalar(in.ixz), Scalar(in.iyz),
        Scalar(in.izz);
    const Scalar m(in.mass);
    mass += m;
    moment += m * c;
    about_origin += r * i * r.transpose() + shift(m, c);
  }
  [[nodiscard]] LinkInertia<Scalar> inertia() const {
    LinkInertia<Scalar> l;
    l.mass = mass;
    if (mass > Scalar(0)) l.com = moment / mass;
    l.inertia = about_origin - shift(mass, l.com);
    return l;
  }
};

inline std::string link_list(const urdf::ModelInterface& model) {
  std::string s;
  for (const auto& [name, link] : model.links_) s += (s.empty() ? "" : ", ") + name;
  return s;
}

inline urdf::LinkConstSharedPtr find_link(const urdf::ModelInterface& model, const std::string& name, const char* role,
                                          const std::string& source) {
  urdf::LinkConstSharedPtr l = model.getLink(name);
  if (!l) throw InvalidArgument("URDF " + source + ": no " + role + " link '" + name + "' (links: " + link_list(model) + ")");
  return l;
}

inline void leaves_below(const urdf::Link& link, std::vector<std::string>& out) {
  if (link.child_links.empty()) out.push_back(link.name);
  for (const auto& c : link.child_links) leaves_below(*c, out);
}

}  // namespace detail::urdf_loader

/// The chain base_link → tip_link of a parsed URDF model (see the file docs). `source` names
/// the model in error messages (e.g. the file).
template <RealScalar Scalar, int Dof = Eigen::Dynamic>
[[nodiscard]] UrdfChain<Scalar, Dof> chain_from_urdf(const urdf::ModelInterface& model, const UrdfOptions& options = {},
                                                     const std::string& source = "model") {
  namespace d = detail::urdf_loader;
  using Motor = cga::Motor<Scalar>;
  if (!model.getRoot()) throw RuntimeError("URDF " + source + ": the model has no root link");
  const urdf::LinkConstSharedPtr base =
      options.base_link.empty() ? model.getRoot() : d::find_link(model, options.base_link, "base", source);
  urdf::LinkConstSharedPtr tip;
  if (!options.tip_link.empty()) {
    tip = d::find_link(model, options.tip_link, "tip", source);
  } else {
    std::vector<std::string> leaves;
    d::leaves_below(*base, leaves);
    if (leaves.size() != 1) {
      std::string names;
      for (const auto& n : leaves) names += (names.empty() ? "" : ", ") + n;
      throw InvalidArgument("URDF " + source + ": the tree below base link '" + base->name + "' has " + std::to_string(leaves.size()) +
                            " leaves (" + names + "); name one as UrdfOptions::tip_link");
    }
    tip = model.getLink(leaves.front());
  }

  // The path, tip → base, then reversed.
  std::vector<urdf::JointConstSharedPtr> path;
  for (urdf::LinkConstSharedPtr l = tip; l->name != base->name;) {
    if (!l->parent_joint)
      throw InvalidArgument("URDF " + source + ": tip link '" + tip->name + "' is not below base link '" + base->name +
                            "' (going up from the tip reaches the root '" + l->name + "' without passing the base)");
    path.push_back(l->parent_joint);
    l = model.getLink(l->parent_joint->parent_link_name);
  }
  std::vector<urdf::JointConstSharedPtr> joints(path.rbegin(), path.rend());

  std::vector<JointFrame<Scalar>> frames;
  std::vector<d::Lump<Scalar>> lumps;
  std::vector<std::string> joint_names, link_names;
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  std::vector<Scalar> q_min, q_max, dq_max, tau_max;
  Motor pending;  // last moving link (or base) → current link, through fixed joints

  // Fixed sub-trees off the path are lumped into the current body; moving joints there are a
  // branch (error) or locked at q = 0.
  auto lump_off_path = [&](const urdf::Link& link, const std::string& next_on_path, const Motor& body_M_link, auto& self) -> void {
    for (const auto& j : link.child_joints) {
      if (j->child_link_name == next_on_path) continue;
      if (j->type != urdf::Joint::FIXED && options.off_path_joints == OffPathJoints::error)
        throw RuntimeError("URDF " + source + ": branch on the path: " + d::type_name(j->type) + " joint '" + j->name + "' below link '" +
                    link.name + "' moves links off the path '" + base->name + "' -> '" + tip->name +
                    "', which a serial chain cannot follow; choose another tip, remove the joint, or set "
                    "UrdfOptions::off_path_joints = OffPathJoints::lock_at_zero to treat it as fixed at q = 0");
      const urdf::LinkConstSharedPtr child = model.getLink(j->child_link_name);
      const Motor body_M_child(body_M_link * d::motor<Scalar>(j->parent_to_joint_origin_transform, "joint '" + j->name + "'"));
      lumps.back().add(*child, body_M_child);
      self(*child, std::string(), body_M_child, self);
    }
  };

  for (std::size_t k = 0; k < joints.size(); ++k) {
    const urdf::Joint& j = *joints[k];
    const std::string where = d::type_name(j.type) + " joint '" + j.name + "'";
    if (j.type == urdf::Joint::FLOATING || j.type == urdf::Joint::PLANAR || j.type == urdf::Joint::UNKNOWN)
      throw RuntimeError("URDF " + source + ": " + where + " is on the path '" + base->name + "' -> '" + tip->name +
                  "'; a serial chain takes revolute, continuous, prismatic and fixed joints");
    const Motor origin = d::motor<Scalar>(j.parent_to_joint_origin_transform, "joint '" + j.name + "'");
    if (j.type == urdf::Joint::FIXED) {
      pending = Motor(pending * origin);
    } else {
      if (j.mimic)
        throw RuntimeError("URDF " + source + ": " + where + " mimics joint '" + j.mimic->joint_name +
                    "'; a mimic joint on the path has no independent q and is not supported");
      const Vector3<Scalar> axis(Scalar(j.axis.x), Scalar(j.axis.y), Scalar(j.axis.z));
      if (!(d::finite(j.axis.x) && d::finite(j.axis.y) && d::finite(j.axis.z)) || !(axis.norm() > Scalar(0)))
        throw RuntimeError("URDF " + source + ": " + where + " has a zero or non-finite axis");
      const bool prismatic = j.type == urdf::Joint::PRISMATIC;
      frames.push_back({Motor(pending * origin), axis, prismatic ? JointType::prismatic : JointType::revolute});
      pending = Motor();
      lumps.emplace_back();
      joint_names.push_back(j.name);
      link_names.push_back(j.child_link_name);
      Scalar lo = -inf, hi = inf, v = inf, e = inf;
      if (j.limits) {
        const urdf::JointLimits& l = *j.limits;
        if (j.type != urdf::Joint::CONTINUOUS) {
          if (!(d::finite(l.lower) && d::finite(l.upper) && l.lower <= l.upper))
            throw RuntimeError("URDF " + source + ": " + where + " has lower = " + std::to_string(l.lower) + " > upper = " + std::to_string(l.upper) +
                        " (or a non-finite limit)");
          lo = Scalar(l.lower);
          hi = Scalar(l.upper);
        }
        if (!(l.velocity >= 0.0) || !(l.effort >= 0.0))
          throw RuntimeError("URDF " + source + ": " + where + " has velocity = " + std::to_string(l.velocity) + ", effort = " +
                      std::to_string(l.effort) + " (need >= 0)");
        v = Scalar(l.velocity);
        e = Scalar(l.effort);
      }
      q_min.push_back(lo);
      q_max.push_back(hi);
      dq_max.push_back(v);
      tau_max.push_back(e);
    }
    if (!lumps.empty()) {
      const urdf::LinkConstSharedPtr child = model.getLink(j.child_link_name);
      lumps.back().add(*child, pending);
      const std::string next = k + 1 < joints.size() ? joints[k + 1]->child_link_name : std::string();
      lump_off_path(*child, next, pending, lump_off_path);
    }
  }
  const auto n = static_cast<Index>(frames.size());
  if (n == 0)
    throw InvalidArgument("URDF " + source + ": no moving joint between base link '" + base->name + "' and tip link '" + tip->name + "'");
  if (Dof != Eigen::Dynamic && n != Dof) {
    std::string names;
    for (const auto& s : joint_names) names += (names.empty() ? "" : ", ") + s;
    throw InvalidArgument("URDF " + source + ": the path '" + base->name + "' -> '" + tip->name + "' has " + std::to_string(n) +
                          " moving joints (" + names + "), the requested chain has Dof = " + std::to_string(Dof));
  }

  JointLimits<Scalar, Dof> limits = JointLimits<Scalar, Dof>::unlimited(n);
  for (Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    limits.q_min(i) = q_min[k];
    limits.q_max(i) = q_max[k];
    limits.dq_max(i) = dq_max[k];
    limits.tau_max(i) = tau_max[k];
  }
  std::vector<LinkInertia<Scalar>> inertias;
  for (const auto& l : lumps) inertias.push_back(l.inertia());
  return UrdfChain<Scalar, Dof>{SerialChain<Scalar, Dof>::from_joint_frames(frames, pending).with_limits(limits), std::move(inertias),
                                std::move(joint_names), std::move(link_names), base->name, tip->name};
}

/// Parses a URDF document held in a string (see chain_from_urdf).
template <RealScalar Scalar, int Dof = Eigen::Dynamic>
[[nodiscard]] UrdfChain<Scalar, Dof> load_urdf_string(const std::string& xml, const UrdfOptions& options = {},
                                                      const std::string& source = "string") {
  // urdfdom reports why a document does not parse through console_bridge: collect it for the
  // exception instead of letting it go to stderr.
  struct Capture : console_bridge::OutputHandler {
    std::string text;
    void log(const std::string& t, console_bridge::LogLevel level, const char*, int) override {
      if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) text += (text.empty() ? "" : "; ") + t;
    }
  } capture;
  console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
  console_bridge::useOutputHandler(&capture);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (...) {
    console_bridge::useOutputHandler(previous);
    throw;
  }
  console_bridge::useOutputHandler(previous);
  if (!model) throw RuntimeError("URDF " + source + " does not parse: " + (capture.text.empty() ? "urdfdom gave no reason" : capture.text));
  return chain_from_urdf<Scalar, Dof>(*model, options, source);
}

/// Reads and parses a URDF file (see chain_from_urdf).
template <RealScalar Scalar, int Dof = Eigen::Dynamic>
[[nodiscard]] UrdfChain<Scalar, Dof> load_urdf_file(const std::string& path, const UrdfOptions& options = {}) {
  std::ifstream in = tec::detail::open_for_reading(path, "load_urdf_file");
  const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw RuntimeError("URDF file '" + path + "' cannot be read");
  return load_urdf_string<Scalar, Dof>(xml, options, "file '" + path + "'");
}

}  // namespace tec::robot
