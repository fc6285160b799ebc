// tec/robot/urdf.hpp: chains from the Panda, FR3 and UR5 URDFs in data/robots/ and from small
// URDFs written here, against Orocos KDL (a chain built in this file straight from urdfdom's
// model, not through tec) for FK, Jacobians, M(q) and gravity; the Panda and UR5 URDFs against
// tec's hand-written models; every load error.
#include <tec/robot/robot.hpp>
#include <tec/robot/urdf.hpp>

#include <support/approx.hpp>

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <string>

using namespace tec;
using tec::test::max_abs_diff;
using Dyn = robot::UrdfChain<double>;

namespace {

const std::string robots = std::string(TEC_DATA_DIR) + "/robots/";

urdf::ModelInterfaceSharedPtr parse_file(const std::string& path) {
  urdf::ModelInterfaceSharedPtr m = urdf::parseURDFFile(path);
  REQUIRE(m);
  return m;
}

// ---- the reference: a KDL chain from urdfdom's model (URDF semantics written out here) ----
KDL::Frame kdl_frame(const urdf::Pose& p) {
  return KDL::Frame(KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
                    KDL::Vector(p.position.x, p.position.y, p.position.z));
}
KDL::RigidBodyInertia kdl_inertia(const urdf::Link& link) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();
  const urdf::Inertial& in = *link.inertial;
  const KDL::Frame f = kdl_frame(in.origin);
  Eigen::Matrix3d r, i;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) r(a, b) = f.M(a, b);
  i << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  const Eigen::Matrix3d w = r * i * r.transpose();
  return KDL::RigidBodyInertia(in.mass, f.p, KDL::RotationalInertia(w(0, 0), w(1, 1), w(2, 2), w(0, 1), w(0, 2), w(1, 2)));
}
KDL::Chain kdl_chain(const urdf::ModelInterface& model, const std::string& base, const std::string& tip) {
  std::vector<urdf::JointConstSharedPtr> path;
  for (urdf::LinkConstSharedPtr l = model.getLink(tip); l->name != base; l = model.getLink(l->parent_joint->parent_link_name))
    path.insert(path.begin(), l->parent_joint);
  KDL::Chain chain;
  for (const auto& j : path) {
    const KDL::Frame origin = kdl_frame(j->parent_to_joint_origin_transform);
    const KDL::Vector axis = origin.M * KDL::Vector(j->axis.x, j->axis.y, j->axis.z);
    KDL::Joint joint(j->name, KDL::Joint::Fixed);
    if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) joint = KDL::Joint(j->name, origin.p, axis, KDL::Joint::RotAxis);
    if (j->type == urdf::Joint::PRISMATIC) joint = KDL::Joint(j->name, origin.p, axis, KDL::Joint::TransAxis);
    chain.addSegment(KDL::Segment(j->child_link_name, joint, origin, kdl_inertia(*model.getLink(j->child_link_name))));
  }
  return chain;
}

Eigen::VectorXd random_q(std::mt19937& rng, const robot::JointLimits<double, Eigen::Dynamic>& l) {
  Eigen::VectorXd q(l.q_min.size());
  for (Index i = 0; i < q.size(); ++i) {
    const double lo = std::isfinite(l.q_min(i)) ? l.q_min(i) : -M_PI, hi = std::isfinite(l.q_max(i)) ? l.q_max(i) : M_PI;
    q(i) = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

struct KdlErrors {
  double fk = 0, world_j = 0, tool_j = 0, mass = 0, gravity = 0;
};

// tec's chain from the URDF against KDL on `trials` random configurations.
KdlErrors compare_with_kdl(const urdf::ModelInterface& model, const Dyn& r, int trials, bool dynamics) {
  const KDL::Chain kc = kdl_chain(model, r.base_link, r.tip_link);
  const auto n = static_cast<unsigned>(r.chain.dof());
  REQUIRE(kc.getNrOfJoints() == n);
  KDL::ChainFkSolverPos_recursive fk(kc);
  KDL::ChainJntToJacSolver jac(kc);
  KDL::ChainDynParam dyn(kc, KDL::Vector(0, 0, -9.81));
  robot::ChainData<double> data(r.chain);
  std::mt19937 rng(42);
  KdlErrors e;
  Eigen::MatrixXd m(n, n);
  Eigen::VectorXd g(n);
  for (int t = 0; t < trials; ++t) {
    const Eigen::VectorXd q = random_q(rng, r.chain.limits());
    KDL::JntArray kq(n);
    kq.data = q;
    KDL::Frame f;
    REQUIRE(fk.JntToCart(kq, f) >= 0);
    KDL::Jacobian kj(n);
    REQUIRE(jac.JntToJac(kq, kj) >= 0);
    robot::update_kinematics(r.chain, data, q);
    Eigen::Matrix4d kf = Eigen::Matrix4d::Identity();
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) kf(a, b) = f.M(a, b);
      kf(a, 3) = f.p(a);
    }
    e.fk = std::max(e.fk, max_abs_diff(data.world_M_tool.matrix4(), kf));
    // KDL: [v of the tip point; ω] in the base frame. tec: [ω; v of the point at the origin].
    const Eigen::Vector3d p = data.world_M_tool.translation();
    const Eigen::Matrix3d rt = data.world_M_tool.rotation_matrix().transpose();
    for (unsigned c = 0; c < n; ++c) {
      const Eigen::Vector3d w = data.world_J_q.col(c).head<3>(), v0 = data.world_J_q.col(c).tail<3>();
      const Eigen::Vector3d kv = kj.data.col(c).head<3>(), kw = kj.data.col(c).tail<3>();
      e.world_j = std::max({e.world_j, max_abs_diff(w, kw), max_abs_diff(Eigen::Vector3d(v0 + w.cross(p)), kv)});
      e.tool_j = std::max({e.tool_j, max_abs_diff(Eigen::Vector3d(data.tool_J_q.col(c).head<3>()), Eigen::Vector3d(rt * kw)),
                           max_abs_diff(Eigen::Vector3d(data.tool_J_q.col(c).tail<3>()), Eigen::Vector3d(rt * kv))});
    }
    if (dynamics) {
      KDL::JntSpaceInertiaMatrix km(n);
      KDL::JntArray kg(n);
      REQUIRE(dyn.JntToMass(kq, km) >= 0);
      REQUIRE(dyn.JntToGravity(kq, kg) >= 0);
      robot::joint_space_inertia(r.chain, data, r.inertias, m);
      robot::gravity_torque(r.chain, data, r.inertias, g);
      e.mass = std::max(e.mass, max_abs_diff(m, km.data));
      e.gravity = std::max(e.gravity, max_abs_diff(g, kg.data));
    }
  }
  return e;
}

// A URDF from a list of joint/link snippets.
std::string robot_xml(const std::string& body) { return "<?xml version=\"1.0\"?><robot name=\"t\">" + body + "</robot>"; }
std::string link(const std::string& name) { return "<link name=\"" + name + "\"/>"; }
std::string joint(const std::string& name, const std::string& type, const std::string& parent, const std::string& child,
                  const std::string& extra = "") {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent + "\"/><child link=\"" + child + "\"/>" + extra + "</joint>";
}
const std::string lim = "<limit lower=\"-1\" upper=\"1\" velocity=\"2\" effort=\"3\"/>";

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no exception";
}

}  // namespace

TEST_CASE("Panda, FR3 and UR5 URDFs: FK and both Jacobians equal KDL's on 1000 random configurations, M(q) and gravity too") {
  struct Case {
    const char* file;
    const char* base;
    const char* tip;
    bool dynamics;
  };
  for (const Case& c : {Case{"panda.urdf", "panda_link0", "panda_link8", false}, Case{"panda.urdf", "panda_link0", "panda_hand_tcp", true},
                        Case{"fr3.urdf", "fr3_link0", "fr3_hand_tcp", false}, Case{"ur5.urdf", "base_link", "tool0", true}}) {
    const auto model = parse_file(robots + c.file);
    robot::UrdfOptions o;
    o.base_link = c.base;
    o.tip_link = c.tip;
    const Dyn r = robot::chain_from_urdf<double>(*model, o, c.file);
    CHECK(r.chain.dof() == (std::string(c.file) == "ur5.urdf" ? 6 : 7));
    const KdlErrors e = compare_with_kdl(*model, r, 1000, c.dynamics);
    WARN(c.file << " " << c.base << " -> " << c.tip << " vs KDL, 1000 q: FK " << e.fk << ", world J " << e.world_j << ", tool J " << e.tool_j
                << ", M(q) " << e.mass << ", gravity " << e.gravity << " Nm");
    CHECK(e.fk < 1e-12);
    CHECK(e.world_j < 1e-12);
    CHECK(e.tool_j < 1e-12);
    CHECK(e.mass < 1e-12);
    CHECK(e.gravity < 1e-12);
  }
}

TEST_CASE("the Panda URDF's chain equals tec::robot::panda: FK, Jacobians, limits, inertias, M(q), gravity") {
  robot::UrdfOptions o;
  o.tip_link = "panda_link8";
  const auto r = robot::load_urdf_file<double, 7>(robots + "panda.urdf", o);
  CHECK(r.base_link == "panda_link0");
  CHECK(r.joint_names.front() == "panda_joint1");
  CHECK(r.link_names.back() == "panda_link7");
  const auto ref = robot::panda<double>();
  const auto& l = r.chain.limits();
  const auto& lr = ref.limits();
  CHECK(l.q_min == lr.q_min);
  CHECK(l.q_max == lr.q_max);
  CHECK(l.dq_max == lr.dq_max);
  CHECK(l.tau_max == lr.tau_max);
  CHECK(std::isinf(l.dtau_max(0)));
  // Links 1-6: Gaz et al. as written; link 7 carries the hand (fixed below the tip), which
  // panda_inertias() keeps as a separate flange load.
  const auto gaz = robot::panda_inertias<double>();
  for (std::size_t i = 0; i < 6; ++i) {
    CHECK(r.inertias[i].mass == gaz[i].mass);
    CHECK(max_abs_diff(r.inertias[i].com, gaz[i].com) < 1e-15);
    CHECK(max_abs_diff(r.inertias[i].inertia, gaz[i].inertia) < 1e-15);
  }
  CHECK(r.inertias[6].mass == Approx(gaz[6].mass + gaz[7].mass).epsilon(1e-15));

  robot::ChainData<double, 7> a(r.chain), b(ref);
  std::mt19937 rng(1);
  double fk = 0, jac = 0, mass = 0, grav = 0;
  Eigen::Matrix<double, 7, 7> ma, mb;
  Eigen::Matrix<double, 7, 1> ga, gb;
  for (int t = 0; t < 1000; ++t) {
    Eigen::Matrix<double, 7, 1> q;
    for (int i = 0; i < 7; ++i) q(i) = std::uniform_real_distribution<double>(lr.q_min(i), lr.q_max(i))(rng);
    robot::update_kinematics(r.chain, a, q);
    robot::update_kinematics(ref, b, q);
    fk = std::max(fk, max_abs_diff(a.world_M_tool.matrix4(), b.world_M_tool.matrix4()));
    for (std::size_t i = 0; i < 7; ++i) fk = std::max(fk, max_abs_diff(a.world_M_link[i].matrix4(), b.world_M_link[i].matrix4()));
    jac = std::max({jac, max_abs_diff(a.world_J_q, b.world_J_q), max_abs_diff(a.tool_J_q, b.tool_J_q)});
    robot::joint_space_inertia(r.chain, a, r.inertias, ma);
    robot::joint_space_inertia(ref, b, gaz, mb);
    robot::gravity_torque(r.chain, a, r.inertias, ga);
    robot::gravity_torque(ref, b, gaz, gb);
    mass = std::max(mass, max_abs_diff(ma, mb));
    grav = std::max(grav, max_abs_diff(ga, gb));
  }
  WARN("panda.urdf vs tec::robot::panda, 1000 q: FK (every link) " << fk << ", Jacobians " << jac << ", M(q) " << mass << ", gravity " << grav);
  CHECK(fk < 1e-12);
  CHECK(jac < 1e-12);
  CHECK(mass < 1e-12);
  CHECK(grav < 1e-12);
}

TEST_CASE("the UR5 URDF's chain equals tec::robot::ur5, and the FR3's limits are Franka's") {
  const auto r = robot::load_urdf_file<double, 6>(robots + "ur5.urdf");  // the only leaf: tool0
  CHECK(r.tip_link == "tool0");
  const auto ref = robot::ur5<double>();
  CHECK(r.chain.limits().q_max == ref.limits().q_max);
  CHECK(r.chain.limits().dq_max == ref.limits().dq_max);
  CHECK(r.chain.limits().tau_max == ref.limits().tau_max);
  robot::ChainData<double, 6> a(r.chain), b(ref);
  std::mt19937 rng(2);
  double err = 0;
  for (int t = 0; t < 1000; ++t) {
    Eigen::Matrix<double, 6, 1> q;
    for (int i = 0; i < 6; ++i) q(i) = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
    robot::update_kinematics(r.chain, a, q);
    robot::update_kinematics(ref, b, q);
    err = std::max({err, max_abs_diff(a.world_M_tool.matrix4(), b.world_M_tool.matrix4()), max_abs_diff(a.world_J_q, b.world_J_q),
                    max_abs_diff(a.tool_J_q, b.tool_J_q)});
  }
  CHECK(err < 1e-12);

  robot::UrdfOptions o;
  o.tip_link = "fr3_link8";
  const auto fr3 = robot::load_urdf_file<double, 7>(robots + "fr3.urdf", o);
  Eigen::Matrix<double, 7, 1> q_max, q_min, dq_max;
  q_max << 2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159;
  q_min << -2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159;
  dq_max << 2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26;
  CHECK(fr3.chain.limits().q_max == q_max);
  CHECK(fr3.chain.limits().q_min == q_min);
  CHECK(fr3.chain.limits().dq_max == dq_max);
  for (const auto& in : fr3.inertias) CHECK(in.mass == 0.0);  // no <inertial> in fr3.urdf
}

TEST_CASE("prismatic, continuous and fixed joints with odd axes and origins equal KDL, fixed branches lumped") {
  // base -fixed(rpy)-> l0 -revolute(axis 1 1 0)-> l1 -prismatic(axis 0 0 2)-> l2 -fixed-> l3
  //   -continuous(axis 0 1 0)-> l4 -fixed-> tip; a massive fixed sub-tree hangs off l2 (as a
  //   camera would) and one off the tip (as a tool would), in a second model.
  auto inertial = [](double m, const std::string& xyz, const std::string& rpy) {
    return "<inertial><origin xyz=\"" + xyz + "\" rpy=\"" + rpy + "\"/><mass value=\"" + std::to_string(m) +
           "\"/><inertia ixx=\"0.02\" iyy=\"0.03\" izz=\"0.04\" ixy=\"0.001\" ixz=\"-0.002\" iyz=\"0.003\"/></inertial>";
  };
  auto massive = [&](const std::string& name, double m, const std::string& xyz, const std::string& rpy) {
    return "<link name=\"" + name + "\">" + inertial(m, xyz, rpy) + "</link>";
  };
  const std::string path_links = link("base") + massive("l0", 5, "0 0 0.1", "0 0 0") + massive("l1", 2, "0.1 0.02 0.3", "0.3 -0.2 0.1") +
                                 massive("l2", 1.5, "0 0.1 0", "0 0.5 0") + massive("l3", 0.5, "0.01 0 0.02", "0.1 0.2 0.3") +
                                 massive("l4", 0.8, "0 0 0.05", "0 0 0") + massive("tip", 0.2, "0 0 0.01", "0 0 0");
  const std::string path_joints =
      joint("j0", "fixed", "base", "l0", "<origin xyz=\"0.1 0 0.2\" rpy=\"0 0 0.5\"/>") +
      joint("j1", "revolute", "l0", "l1", "<origin xyz=\"0 0.1 0.3\" rpy=\"0.2 0.1 -0.4\"/><axis xyz=\"1 1 0\"/>" + lim) +
      joint("j2", "prismatic", "l1", "l2", "<origin xyz=\"0.2 0 0\" rpy=\"-0.3 0 0\"/><axis xyz=\"0 0 2\"/>" + lim) +
      joint("j3", "fixed", "l2", "l3", "<origin xyz=\"0 0 0.15\" rpy=\"0.7 0 0\"/>") +
      joint("j4", "continuous", "l3", "l4", "<origin xyz=\"0.05 0.05 0\" rpy=\"0 0 0\"/><axis xyz=\"0 1 0\"/>") +
      joint("j5", "fixed", "l4", "tip", "<origin xyz=\"0 0 0.1\" rpy=\"0 -0.6 0\"/>");
  const std::string side = massive("camera", 0.4, "0.02 0 0", "0 0 0") + joint("jc", "fixed", "l2", "camera", "<origin xyz=\"0 0.1 0\" rpy=\"0.4 0 0\"/>") +
                           massive("tool", 0.3, "0 0 0.03", "0 0 0") + joint("jt", "fixed", "tip", "tool", "<origin xyz=\"0 0 0.02\"/>");
  const auto model = urdf::parseURDF(robot_xml(path_links + path_joints));
  REQUIRE(model);
  robot::UrdfOptions o;
  o.base_link = "base";
  o.tip_link = "tip";
  const Dyn r = robot::chain_from_urdf<double>(*model, o);
  REQUIRE(r.chain.dof() == 3);
  CHECK(r.joint_names == std::vector<std::string>{"j1", "j2", "j4"});
  CHECK(std::isinf(r.chain.limits().q_max(2)));  // continuous
  CHECK(r.chain.limits().dq_max(2) == std::numeric_limits<double>::infinity());
  CHECK(r.chain.limits().q_max(1) == 1.0);
  CHECK(r.chain.limits().tau_max(1) == 3.0);
  const KdlErrors e = compare_with_kdl(*model, r, 1000, true);
  WARN("prismatic/continuous/fixed chain vs KDL: FK " << e.fk << ", J " << e.world_j << ", " << e.tool_j << ", M " << e.mass << ", g " << e.gravity);
  CHECK(e.fk < 1e-12);
  CHECK(e.world_j < 1e-12);
  CHECK(e.tool_j < 1e-12);
  CHECK(e.mass < 1e-12);
  CHECK(e.gravity < 1e-12);

  // The side branches lumped: M(q) and gravity equal KDL's for the path plus each branch's
  // contribution (KDL chains through each branch's link, less the part they share).
  const auto with_side = urdf::parseURDF(robot_xml(path_links + path_joints + side));
  REQUIRE(with_side);
  const Dyn rs = robot::chain_from_urdf<double>(*with_side, o);
  CHECK(rs.inertias[1].mass == Approx(1.5 + 0.5 + 0.4).epsilon(1e-15));  // l2 + l3 (fixed, on the path) + camera
  CHECK(rs.inertias[2].mass == Approx(0.8 + 0.2 + 0.3).epsilon(1e-15));  // l4 + tip + tool
  // The camera's KDL chain base → camera passes j1, j2 and ends with the camera as a fixed
  // segment; the tool's base → tool passes all three joints. Their gravity torques add to the
  // path-only one minus the links the chains share.
  robot::ChainData<double> data(rs.chain);
  // (KDL's solvers keep a reference to their chain.)
  const KDL::Chain path_chain = kdl_chain(*with_side, "base", "tip"), cam_chain = kdl_chain(*with_side, "base", "camera"),
                   l2_chain = kdl_chain(*with_side, "base", "l2"), tool_chain = kdl_chain(*with_side, "base", "tool");
  const KDL::Vector gravity(0, 0, -9.81);
  KDL::ChainDynParam path_dyn(path_chain, gravity), cam_dyn(cam_chain, gravity), l2_dyn(l2_chain, gravity), tool_dyn(tool_chain, gravity);
  std::mt19937 rng(5);
  double err = 0, m_err = 0;
  for (int t = 0; t < 200; ++t) {
    const Eigen::VectorXd q = random_q(rng, rs.chain.limits());
    KDL::JntArray kq(3), kq2(2), g_path(3), g_cam(2), g_l2(2), g_tool(3);
    kq.data = q;
    kq2.data = q.head(2);
    REQUIRE(path_dyn.JntToGravity(kq, g_path) >= 0);
    REQUIRE(cam_dyn.JntToGravity(kq2, g_cam) >= 0);
    REQUIRE(l2_dyn.JntToGravity(kq2, g_l2) >= 0);
    REQUIRE(tool_dyn.JntToGravity(kq, g_tool) >= 0);
    Eigen::VectorXd expected = g_path.data;
    expected.head(2) += g_cam.data - g_l2.data;   // the camera alone
    expected += g_tool.data - g_path.data;        // the tool alone
    robot::update_kinematics(rs.chain, data, q);
    Eigen::VectorXd g(3);
    robot::gravity_torque(rs.chain, data, rs.inertias, g);
    err = std::max(err, max_abs_diff(g, expected));
    // M(q) the same way.
    KDL::JntSpaceInertiaMatrix m_path(3), m_cam(2), m_l2(2), m_tool(3);
    REQUIRE(path_dyn.JntToMass(kq, m_path) >= 0);
    REQUIRE(cam_dyn.JntToMass(kq2, m_cam) >= 0);
    REQUIRE(l2_dyn.JntToMass(kq2, m_l2) >= 0);
    REQUIRE(tool_dyn.JntToMass(kq, m_tool) >= 0);
    Eigen::MatrixXd m_expected = m_tool.data;
    m_expected.topLeftCorner(2, 2) += m_cam.data - m_l2.data;
    Eigen::MatrixXd m(3, 3);
    robot::joint_space_inertia(rs.chain, data, rs.inertias, m);
    m_err = std::max(m_err, max_abs_diff(m, m_expected));
  }
  WARN("fixed side branches lumped, vs KDL sums: gravity " << err << " Nm, M(q) " << m_err);
  CHECK(err < 1e-12);
  CHECK(m_err < 1e-12);
}

TEST_CASE("URDF load errors name the problem and the input") {
  const std::string two = link("a") + link("b") + link("c");
  auto load = [](const std::string& xml, const robot::UrdfOptions& o = {}) { return robot::load_urdf_string<double>(xml, o); };
  robot::UrdfOptions ab;
  ab.base_link = "a";
  ab.tip_link = "c";

  // Files.
  CHECK_THROWS_AS(robot::load_urdf_file<double>("/nonexistent/robot.urdf"), Error);
  CHECK(error_of([] { (void)robot::load_urdf_file<double>("/nonexistent/robot.urdf"); }) ==
        "load_urdf_file: cannot open '/nonexistent/robot.urdf' for reading: No such file or directory");
  CHECK_THROWS_AS(robot::load_urdf_file<double>("/"), tec::FileError);
  CHECK(error_of([] { (void)robot::load_urdf_file<double>("/"); }).find("'/' for reading: Is a directory") != std::string::npos);
  const std::string not_xml = error_of([&] { (void)load("this is not a URDF"); });
  CHECK(not_xml.find("does not parse") != std::string::npos);
  const std::string no_limits = error_of([&] { (void)load(robot_xml(link("a") + link("b") + joint("j", "revolute", "a", "b"))); });
  CHECK(no_limits.find("does not specify limits") != std::string::npos);  // urdfdom's reason, captured
  CHECK_THROWS_AS(load("<robot"), Error);

  // Links.
  robot::UrdfOptions missing;
  missing.tip_link = "nowhere";
  const std::string xml_chain = robot_xml(two + joint("j1", "revolute", "a", "b", lim) + joint("j2", "revolute", "b", "c", lim));
  const std::string no_link = error_of([&] { (void)load(xml_chain, missing); });
  CHECK(no_link.find("no tip link 'nowhere'") != std::string::npos);
  CHECK(no_link.find("links: a, b, c") != std::string::npos);
  CHECK_THROWS_AS(load(xml_chain, missing), InvalidArgument);
  robot::UrdfOptions upside_down;
  upside_down.base_link = "c";
  upside_down.tip_link = "a";
  CHECK(error_of([&] { (void)load(xml_chain, upside_down); }).find("tip link 'a' is not below base link 'c'") != std::string::npos);
  CHECK(load(xml_chain).chain.dof() == 2);

  // Joint types on the path.
  for (const char* type : {"floating", "planar"}) {
    const std::string xml = robot_xml(two + joint("j1", "revolute", "a", "b", lim) + joint("jx", type, "b", "c", lim));
    const std::string e = error_of([&] { (void)load(xml, ab); });
    INFO(e);
    CHECK(e.find(std::string(type) + " joint 'jx'") != std::string::npos);
    CHECK_THROWS_AS(load(xml, ab), Error);
  }
  const std::string mimic = robot_xml(two + joint("j1", "revolute", "a", "b", lim) + joint("j2", "revolute", "b", "c", lim + "<mimic joint=\"j1\"/>"));
  CHECK(error_of([&] { (void)load(mimic, ab); }).find("mimics joint 'j1'") != std::string::npos);
  const std::string fixed_only = robot_xml(two + joint("j1", "fixed", "a", "b") + joint("j2", "fixed", "b", "c"));
  CHECK(error_of([&] { (void)load(fixed_only, ab); }).find("no moving joint") != std::string::npos);

  // A branch on the path: fingers below the tip's parent.
  const std::string arm = link("base") + link("l1") + link("hand") + link("tcp") +
                          "<link name=\"finger\"><inertial><mass value=\"0.1\"/><inertia ixx=\"0\" iyy=\"0\" izz=\"0\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>" +
                          joint("j1", "revolute", "base", "l1", lim) + joint("j2", "revolute", "l1", "hand", lim) +
                          joint("tcp_joint", "fixed", "hand", "tcp", "<origin xyz=\"0 0 0.1\"/>") +
                          joint("finger_joint", "prismatic", "hand", "finger", "<origin xyz=\"0 0.04 0.05\"/>" + lim);
  robot::UrdfOptions to_tcp;
  to_tcp.tip_link = "tcp";
  const std::string branch = error_of([&] { (void)load(robot_xml(arm), to_tcp); });
  INFO(branch);
  CHECK(branch.find("branch on the path") != std::string::npos);
  CHECK(branch.find("prismatic joint 'finger_joint'") != std::string::npos);
  CHECK(branch.find("lock_at_zero") != std::string::npos);
  to_tcp.off_path_joints = robot::OffPathJoints::lock_at_zero;
  const auto locked = load(robot_xml(arm), to_tcp);
  CHECK(locked.chain.dof() == 2);
  CHECK(locked.inertias[1].mass == Approx(0.1));
  CHECK(max_abs_diff(locked.inertias[1].com, Eigen::Vector3d(0, 0.04, 0.05)) < 1e-15);
  // Two leaves and no tip named.
  const std::string leaves = error_of([&] { (void)load(robot_xml(arm)); });
  CHECK(leaves.find("2 leaves (finger, tcp)") != std::string::npos);

  // Bad numbers.
  const std::string reversed = robot_xml(link("a") + link("b") + joint("j", "revolute", "a", "b", "<limit lower=\"1\" upper=\"-1\" velocity=\"1\" effort=\"1\"/>"));
  CHECK(error_of([&] { (void)load(reversed); }).find("joint 'j' has lower = 1.000000 > upper = -1.000000") != std::string::npos);
  const std::string negative_effort = robot_xml(link("a") + link("b") + joint("j", "revolute", "a", "b", "<limit lower=\"-1\" upper=\"1\" velocity=\"1\" effort=\"-5\"/>"));
  CHECK(error_of([&] { (void)load(negative_effort); }).find("effort = -5") != std::string::npos);
  const std::string negative_mass = robot_xml(link("a") + "<link name=\"b\"><inertial><mass value=\"-2\"/><inertia ixx=\"0\" iyy=\"0\" izz=\"0\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>" +
                                              joint("j", "revolute", "a", "b", lim));
  CHECK(error_of([&] { (void)load(negative_mass); }).find("link 'b' has mass -2") != std::string::npos);
  const std::string zero_axis = robot_xml(link("a") + link("b") + joint("j", "revolute", "a", "b", "<axis xyz=\"0 0 0\"/>" + lim));
  const std::string zero_axis_error = error_of([&] { (void)load(zero_axis); });
  INFO(zero_axis_error);
  CHECK((zero_axis_error.find("zero or non-finite axis") != std::string::npos || zero_axis_error.find("does not parse") != std::string::npos));

  // A fixed Dof that does not match.
  const std::string dof = error_of([&] { (void)robot::load_urdf_string<double, 7>(xml_chain); });
  CHECK(dof.find("has 2 moving joints (j1, j2), the requested chain has Dof = 7") != std::string::npos);
}
