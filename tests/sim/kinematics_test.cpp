// The shipped Panda scene against tec::robot::panda: the MuJoCo bodies are the modified-DH
// frames (poses and Jacobians equal to round-off), the tool offset is read from the model.
#include <tec/robot/panda.hpp>
#include <tec/sim/mujoco_model.hpp>
#include <tec/sim/mujoco_robot.hpp>
#include <tec/sim/scene.hpp>

#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <cstdio>

namespace {

Eigen::Matrix<double, 7, 1> random_q(tec::Random& rng) {
  const auto lim = tec::robot::panda_limits<double>();
  Eigen::Matrix<double, 7, 1> q;
  for (int i = 0; i < 7; ++i) q(i) = lim.q_min(i) + rng.uniform<double>() * (lim.q_max(i) - lim.q_min(i));
  return q;
}

// tec::robot::panda(flange_M_tool from the model) against MuJoCo's site poses and Jacobians
// over 50 random configurations.
void check_fk_against_mujoco(tec::sim::MujocoRobot& robot) {
  const auto chain = tec::robot::panda<double>(robot.flange_M_tool());
  tec::robot::ChainData<double, 7> data(chain);
  tec::Random rng(7);
  double pos_err = 0, rot_err = 0, jac_err = 0;
  Eigen::Matrix<double, 6, 7> j_site, j_flange;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix<double, 7, 1> q = random_q(rng);
    robot.set_state(q);
    tec::robot::update_kinematics(chain, data, q);
    const Eigen::Isometry3d mj_tool = robot.world_T_tool(), mj_flange = robot.world_T_flange();
    pos_err = std::max({pos_err, tec::test::max_abs_diff(mj_tool.translation(), data.world_M_tool.translation()),
                        tec::test::max_abs_diff(mj_flange.translation(), data.world_M_flange.translation())});
    rot_err = std::max({rot_err, tec::test::max_abs_diff(mj_tool.linear(), data.world_M_tool.rotation_matrix()),
                        tec::test::max_abs_diff(mj_flange.linear(), data.world_M_flange.rotation_matrix())});
    // tec: world_J_q = [ω; v of the point at the world origin]; MuJoCo: v of the site.
    robot.site_jacobian(j_site);
    Eigen::Matrix<double, 6, 7> expected = data.world_J_q;
    const Eigen::Vector3d p = mj_tool.translation();
    for (int i = 0; i < 7; ++i) expected.block<3, 1>(3, i) += data.world_J_q.block<3, 1>(0, i).cross(p);
    jac_err = std::max(jac_err, tec::test::max_abs_diff(j_site, expected));
    // Body Jacobian in the tool frame.
    Eigen::Matrix<double, 6, 7> body;
    body.topRows<3>() = mj_tool.linear().transpose() * j_site.topRows<3>();
    body.bottomRows<3>() = mj_tool.linear().transpose() * j_site.bottomRows<3>();
    jac_err = std::max(jac_err, tec::test::max_abs_diff(body, data.tool_J_q));
    robot.site_jacobian(j_flange, robot.flange_site());
    Eigen::Matrix<double, 6, 7> expected_flange = data.world_J_q;
    for (int i = 0; i < 7; ++i) expected_flange.block<3, 1>(3, i) += data.world_J_q.block<3, 1>(0, i).cross(mj_flange.translation());
    jac_err = std::max(jac_err, tec::test::max_abs_diff(j_flange, expected_flange));
  }
  INFO("max position error " << pos_err << " m, rotation " << rot_err << ", Jacobian " << jac_err);
  WARN("FK vs MuJoCo over 50 random q: position " << pos_err << " m, rotation entries " << rot_err << ", Jacobian entries " << jac_err);
  CHECK(pos_err < 1e-9);
  CHECK(rot_err < 1e-9);
  CHECK(jac_err < 1e-9);
}

}  // namespace

TEST_CASE("the shipped Panda scene loads, with the names the API documents") {
  tec::sim::MujocoModel sim = tec::sim::MujocoModel::from_file(tec::sim::panda_scene_path());
  const mjModel* m = sim.model();
  CHECK(m->nu == 7);
  CHECK(m->nq == 8);  // 7 arm joints + sponge
  CHECK(m->opt.timestep == Approx(0.001));
  for (const char* site : {tec::sim::names::flange_site, tec::sim::names::ft_site, tec::sim::names::tool_site,
                           tec::sim::names::wrist_camera, tec::sim::names::pad_site})
    CHECK(sim.find(mjOBJ_SITE, site) >= 0);
  CHECK(sim.find(mjOBJ_GEOM, tec::sim::names::pad_geom) >= 0);
  CHECK(sim.find(mjOBJ_GEOM, tec::sim::names::table_geom) >= 0);
  CHECK(sim.find(mjOBJ_SENSOR, tec::sim::names::ft_force) >= 0);
  CHECK(sim.find(mjOBJ_KEY, tec::sim::names::home_key) >= 0);
  // ctrlrange = tau_max, joint ranges = libfranka's.
  const auto lim = tec::robot::panda_limits<double>();
  for (int i = 0; i < 7; ++i) {
    const int a = sim.id(mjOBJ_ACTUATOR, tec::sim::names::motors[static_cast<std::size_t>(i)]);
    CHECK(m->actuator_ctrlrange[2 * a + 1] == Approx(lim.tau_max(i)));
    CHECK(m->actuator_ctrlrange[2 * a] == Approx(-lim.tau_max(i)));
    const int j = sim.id(mjOBJ_JOINT, tec::sim::names::joints[static_cast<std::size_t>(i)]);
    CHECK(m->jnt_range[2 * j] == Approx(lim.q_min(i)));
    CHECK(m->jnt_range[2 * j + 1] == Approx(lim.q_max(i)));
  }
  // Gaz inertias: link masses as tec::robot::panda_inertias().
  const auto inertias = tec::robot::panda_inertias<double>();
  for (int i = 1; i <= 7; ++i) CHECK(m->body_mass[sim.id(mjOBJ_BODY, tec::sim::names::links[static_cast<std::size_t>(i)])] == Approx(inertias[static_cast<std::size_t>(i - 1)].mass));
  CHECK_THROWS_AS(sim.id(mjOBJ_SITE, "no_such_site"), tec::InvalidArgument);
}

TEST_CASE("a missing scene is a FileError, a file MuJoCo cannot load a ParseError, each naming it") {
  try {
    (void)tec::sim::MujocoModel::from_file("/nonexistent/scene.xml");
    FAIL("no exception");
  } catch (const tec::FileError& e) {
    CHECK(e.file() == "/nonexistent/scene.xml");
    CHECK_THAT(std::string(e.what()), Catch::Contains("No such file or directory"));
  }
  const char* path = "tec_sim_bad_scene.xml";
  if (std::FILE* f = std::fopen(path, "w")) {
    std::fputs("<mujoco><worldbody><geom type=\"sphere\"/></worldbody>", f);
    std::fclose(f);
  }
  try {
    (void)tec::sim::MujocoModel::from_file(path);
    FAIL("no exception");
  } catch (const tec::ParseError& e) {
    CHECK(e.file() == path);
  }
  std::remove(path);
}

TEST_CASE("MuJoCo's flange/tool poses and site Jacobians equal tec::robot::panda's FK and Jacobians") {
  tec::sim::MujocoModel sim = tec::sim::MujocoModel::from_file(tec::sim::panda_scene_path());
  tec::sim::MujocoRobot robot(sim);
  // The tool offset from the model: 0.1 m along the flange z, no rotation.
  CHECK(tec::test::max_abs_diff(robot.flange_T_tool().translation(), Eigen::Vector3d(0, 0, 0.1)) < 1e-12);
  CHECK(tec::test::max_abs_diff(robot.flange_T_tool().linear(), Eigen::Matrix3d::Identity()) < 1e-12);
  check_fk_against_mujoco(robot);
}

TEST_CASE("a longer holder (SceneOptions::tool_extension) moves the pad and the tool point out, the camera stays") {
  tec::sim::SceneOptions o;
  o.object = tec::sim::ObjectKind::none;
  tec::sim::Scene straight(o);
  const tec::sim::MujocoRobot straight_robot(straight.sim());
  o.tool_extension = 0.08;
  o.tool_mount_angle = 45.0 * 3.14159265358979323846 / 180.0;
  tec::sim::Scene scene(o);
  tec::sim::MujocoRobot robot(scene.sim());
  // With the 45° mount the tool point is 0.07 + 0.08 m along the turned axis from the mount.
  const double a = o.tool_mount_angle, l = 0.07 + o.tool_extension;
  CHECK(tec::test::max_abs_diff(robot.flange_T_tool().translation(), Eigen::Vector3d(l * std::sin(a), 0, 0.03 + l * std::cos(a))) < 1e-9);
  check_fk_against_mujoco(robot);
  const mjModel* m = scene.sim().model();
  const int holder = mj_name2id(m, mjOBJ_GEOM, tec::sim::names::sponge_holder_geom);
  const int cam = mj_name2id(m, mjOBJ_SITE, tec::sim::names::wrist_camera);
  REQUIRE(holder >= 0);
  REQUIRE(cam >= 0);
  // The holder reaches the sponge (0.04 + 0.08 m long, from the mount), its bounding sphere with it.
  CHECK(m->geom_size[3 * holder + 1] == Approx(0.06).margin(1e-12));
  CHECK(m->geom_pos[3 * holder + 2] == Approx(0.06).margin(1e-12));
  CHECK(m->geom_rbound[holder] >= 0.06);
  // The camera stays on the mount: camera to tool point grows by the extension along the tool axis.
  CHECK(m->site_pos[3 * cam + 2] == Approx(straight.sim().model()->site_pos[3 * cam + 2]).margin(1e-12));
  CHECK(straight_robot.flange_T_tool().translation().z() == Approx(0.10).margin(1e-9));
  // The pad still presses along the sponge's joint: the pad site sits at the tool point at rest.
  scene.sim().reset(tec::sim::names::home_key);
  mj_forward(scene.sim().model(), scene.sim().data());
  const int pad = mj_name2id(m, mjOBJ_SITE, tec::sim::names::pad_site), tool = mj_name2id(m, mjOBJ_SITE, tec::sim::names::tool_site);
  const double* d_pad = scene.sim().data()->site_xpos + 3 * pad;
  const double* d_tool = scene.sim().data()->site_xpos + 3 * tool;
  CHECK(std::hypot(d_pad[0] - d_tool[0], d_pad[1] - d_tool[1], d_pad[2] - d_tool[2]) < 1e-6);
  o.tool_extension = -0.01;
  CHECK_THROWS_AS(tec::sim::Scene(o), tec::InvalidArgument);
  o.tool_extension = std::nan("");
  CHECK_THROWS_AS(tec::sim::Scene(o), tec::InvalidArgument);
}

TEST_CASE("an angled tool mount (SceneOptions::tool_mount_angle) turns the tool frame, FK still equals MuJoCo") {
  tec::sim::SceneOptions o;
  o.object = tec::sim::ObjectKind::none;
  o.tool_mount_angle = 30.0 * 3.14159265358979323846 / 180.0;
  tec::sim::Scene scene(o);
  tec::sim::MujocoRobot robot(scene.sim());
  // The mount sits at the sensor face (0.03 m), the tool point 0.07 m further along the turned axis.
  const double a = o.tool_mount_angle;
  CHECK(tec::test::max_abs_diff(robot.flange_T_tool().translation(), Eigen::Vector3d(0.07 * std::sin(a), 0, 0.03 + 0.07 * std::cos(a))) < 1e-9);
  CHECK(tec::test::max_abs_diff(robot.flange_T_tool().linear(), Eigen::Matrix3d(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()))) < 1e-9);
  check_fk_against_mujoco(robot);
  o.tool_mount_angle = 2.0;  // beyond ±π/2
  CHECK_THROWS_AS(tec::sim::Scene(o), tec::InvalidArgument);
  o.tool_mount_angle = std::nan("");
  CHECK_THROWS_AS(tec::sim::Scene(o), tec::InvalidArgument);
}
