// Composed scenes: the object's collision primitives match the procedural clouds of
// cloud/shapes.hpp (measured with MuJoCo's ray caster), the object moves rigidly, and
// MuJoCo's parser errors surface as tec::ParseError.
#include <tec/sim/mujoco_robot.hpp>
#include <tec/sim/scene.hpp>

#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace {

tec::sim::SurfaceDeviation measure(tec::sim::ObjectKind kind, bool outer, bool handle = false, double probe = 0.005) {
  tec::sim::SceneOptions o;
  o.object = kind;
  o.bowl.outer_surface = outer;
  o.cup.outer_surface = outer;
  o.cup.handle = handle;
  o.world_T_object = Eigen::Translation3d(0.5, -0.05, 0) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ());
  tec::sim::Scene scene(o);
  tec::PointCloudd cloud = scene.object_cloud(0.003);
  if (handle) {
    // The cup's outer wall points under the handle's foot lie inside the handle's solid
    // (shapes.hpp drops the handle inside the wall, not the wall inside the handle): skip them.
    std::vector<tec::Index> keep;
    const Eigen::Isometry3d inv = o.world_T_object.inverse();
    for (tec::Index i = 0; i < cloud.size(); ++i) {
      const Eigen::Vector3d x = inv * Eigen::Vector3d(cloud.positions.col(i));
      const Eigen::Vector3d c(o.cup.diameter / 2, 0, o.cup.handle_height);
      const Eigen::Vector3d rel = x - c;
      const double in_plane = std::hypot(rel.x(), rel.z());
      const double tube = std::hypot(in_plane - o.cup.handle_radius, rel.y());
      const bool wall = std::abs(std::hypot(x.x(), x.y()) - o.cup.diameter / 2) < 1e-9;
      if (!(wall && tube < o.cup.handle_tube_radius)) keep.push_back(i);
    }
    cloud = cloud.select(keep);
  }
  const tec::sim::SurfaceDeviation dev = tec::sim::collision_deviation(scene, cloud, probe);
  const char* name = kind == tec::sim::ObjectKind::plate ? "plate" : kind == tec::sim::ObjectKind::bowl ? "bowl" : "cup";
  WARN(name << (outer ? " (with outer surface)" : "") << (handle ? " + handle" : "") << ": " << scene.object_geoms().size()
            << " primitives, " << cloud.size() << " cloud points, max |dev| " << dev.max_abs * 1e3 << " mm, rms " << dev.rms * 1e3
            << " mm, outward " << dev.max_outward * 1e3 << " mm, inward " << dev.max_inward * 1e3 << " mm, misses " << dev.misses);
  return dev;
}

}  // namespace

TEST_CASE("the plate's collision surface matches plate_cloud") {
  const auto dev = measure(tec::sim::ObjectKind::plate, false);
  CHECK(dev.misses == 0);
  CHECK(dev.max_abs < 0.3e-3);
}

TEST_CASE("the bowl's collision surface matches bowl_cloud") {
  const auto dev = measure(tec::sim::ObjectKind::bowl, false);
  CHECK(dev.misses == 0);
  CHECK(dev.max_abs < 0.3e-3);
}

TEST_CASE("the cup's collision surface matches cup_cloud") {
  const auto dev = measure(tec::sim::ObjectKind::cup, false);
  CHECK(dev.misses == 0);
  CHECK(dev.max_abs < 0.3e-3);
}

TEST_CASE("outer surfaces and the handle are covered too (looser: not cleaned)") {
  // A 2 mm probe: near the handle's foot a 5 mm probe would start inside the handle.
  const auto cup = measure(tec::sim::ObjectKind::cup, true, true, 0.002);
  CHECK(cup.misses < cup.hits / 100);
  CHECK(cup.max_abs < 1.5e-3);
  const auto bowl = measure(tec::sim::ObjectKind::bowl, true);
  CHECK(bowl.misses < bowl.hits / 100);
  CHECK(bowl.max_abs < 1.5e-3);
}

TEST_CASE("set_object_pose moves the collision geometry rigidly") {
  tec::sim::SceneOptions o;
  o.object = tec::sim::ObjectKind::plate;
  tec::sim::Scene scene(o);
  REQUIRE(scene.object_body() >= 0);
  REQUIRE(scene.object_geoms().size() > 10);
  const Eigen::Isometry3d moved = Eigen::Translation3d(0.55, 0.1, 0) * Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitZ());
  scene.set_object_pose(moved);
  const auto dev = tec::sim::collision_deviation(scene, scene.object_cloud(0.004));
  CHECK(dev.misses == 0);
  CHECK(dev.max_abs < 0.3e-3);
  // A ray from above at the old centre now misses the plate (table only), at the new one it hits z = t.
  const mjtByte groups[mjNGROUP] = {1, 0, 0, 0, 0, 0};
  int geom = -1;
  const double up[3] = {0.55, 0.1, 0.3}, down[3] = {0, 0, -1};
  const double dist = mj_ray(scene.model(), scene.data(), up, down, groups, 1, -1, &geom);
  REQUIRE(geom >= 0);
  CHECK(scene.model()->geom_bodyid[geom] == scene.object_body());
  CHECK(dist == Approx(0.3 - o.plate.thickness).margin(1e-9));
  scene.reset();  // keeps the moved pose
  CHECK(scene.data()->mocap_pos[0] == Approx(0.55));
}

TEST_CASE("scene options are checked and MuJoCo errors are ParseErrors") {
  tec::sim::SceneOptions o;
  o.facet_angle = 0;
  CHECK_THROWS_AS(tec::sim::Scene(o), tec::InvalidArgument);
  o = {};
  o.plate.base_diameter = 0.3;  // wider than the plate
  CHECK_THROWS_AS(tec::sim::Scene(o), tec::InvalidArgument);
  o = {};
  o.robot_file = "/nonexistent/panda.xml";
  CHECK_THROWS_AS(tec::sim::Scene(o), tec::InvalidArgument);
  // A robot file MuJoCo rejects.
  const std::filesystem::path bad = std::filesystem::temp_directory_path() / "tec_sim_bad_robot.xml";
  {
    std::ofstream f(bad);
    f << "<mujoco><worldbody><body><joint type=\"bogus\"/></body></worldbody></mujoco>\n";
  }
  o.robot_file = bad.string();
  CHECK_THROWS_AS(tec::sim::Scene(o), tec::ParseError);
  std::filesystem::remove(bad);
  // The composed text is kept on request and loads again.
  const std::filesystem::path keep = std::filesystem::temp_directory_path() / "tec_sim_keep_scene";
  o = {};
  o.object = tec::sim::ObjectKind::cup;
  o.keep_mjcf_in = keep.string();
  tec::sim::Scene scene(o);
  CHECK(std::filesystem::exists(keep / "scene.xml"));
  CHECK(scene.mjcf().find("object_0") != std::string::npos);
  CHECK(tec::sim::MujocoModel::from_file((keep / "scene.xml").string()).model()->ngeom == scene.model()->ngeom);
  std::filesystem::remove_all(keep);
}
