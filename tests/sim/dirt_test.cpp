// The dirt model on a small inline scene: a slab on a mocap body, a pad on a vertical slide
// joint pushed down by a motor. Removal exactly by the stated rule above the force threshold,
// nothing below it, facing rule, bookkeeping, rigid motion of the object, what the camera
// sees, no allocation per update.
#include "inline_mjcf.hpp"

#include <tec/sim/dirt.hpp>  // first: the header compiles on its own

#include "support/allocation_counter.hpp"
#include "support/approx.hpp"

#include <tec/cloud/shapes.hpp>
#include <tec/cloud/target.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

namespace {

using Scene = tec::test::InlineMjcf;

// Slab top at z = 0.02 in the slab body's frame; pad (radius 2 cm, face 5 mm below the pad
// body's origin, 5 mm above the slab) over (0.0205, 0.0105), off the particle grid's nodes so
// that no particle lies exactly on the disk's edge; falling/pushed along z. Pad mass 0.01 kg.
const char* kScene = R"(
<mujoco>
  <option timestep="0.001"/>
  <worldbody>
    <geom name="table" type="plane" size="0 0 1"/>
    <body name="slab" mocap="true" pos="0 0 0">
      <geom name="slab" type="box" pos="0 0 0.01" size="0.1 0.1 0.01" rgba="0.9 0.9 0.9 1"/>
    </body>
    <body name="pad" pos="0.0205 0.0105 0.03">
      <joint name="press" type="slide" axis="0 0 1" damping="5"/>
      <geom name="pad" type="cylinder" size="0.02 0.005" mass="0.01" rgba="1 1 0 1"/>
      <site name="face" pos="0 0 -0.005"/>
    </body>
  </worldbody>
  <actuator><motor name="push" joint="press" gear="1" ctrllimited="true" ctrlrange="-50 50"/></actuator>
</mujoco>)";

constexpr double kSpacing = 0.002;
constexpr double kTop = 0.02;

/// Top-surface particles (normal +z) on a 2 mm grid, then 25 "far side of a thin wall"
/// particles 2 mm below the top under the pad, facing down.
void slab_particles(Eigen::Matrix3Xd& p, Eigen::Matrix3Xd& n, tec::Index& top_count) {
  const int side = 81;
  top_count = side * side;
  p.resize(3, top_count + 25);
  n.resize(3, top_count + 25);
  tec::Index k = 0;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j, ++k) {
      p.col(k) = Eigen::Vector3d(-0.08 + kSpacing * i, -0.08 + kSpacing * j, kTop);
      n.col(k) = Eigen::Vector3d::UnitZ();
    }
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j, ++k) {
      p.col(k) = Eigen::Vector3d(0.02 + 0.003 * (i - 2), 0.01 + 0.003 * (j - 2), kTop - 0.002);
      n.col(k) = -Eigen::Vector3d::UnitZ();
    }
}

tec::sim::PadGeometry<double> pad_of(const Scene& s) {
  tec::sim::PadGeometry<double> pad;
  pad.geom = s.id(mjOBJ_GEOM, "pad");
  pad.site = s.id(mjOBJ_SITE, "face");
  pad.radius = 0.02;
  pad.tolerance = 0.003;
  return pad;
}

/// Steps with the motor pushing down with `push` newtons, updating the dirt every step.
/// Returns the sum of removed_last_update() over the steps.
tec::Index press(Scene& s, tec::sim::DirtModeld& dirt, double push, int steps, double* first_press_time = nullptr) {
  s.d->ctrl[0] = -push;
  tec::Index removed = 0;
  for (int k = 0; k < steps; ++k) {
    mj_step(s.m, s.d);
    const tec::Index now = dirt.update(s.m, s.d);
    CHECK(now == dirt.removed_last_update());
    removed += now;
    if (first_press_time && dirt.last_pressed() && *first_press_time < 0) *first_press_time = s.d->time;
  }
  return removed;
}

/// The rule of the header applied by brute force to particle k at the state in d.
bool rule_removes(const tec::sim::DirtModeld& dirt, const Scene& s, tec::Index k, bool facing = true) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero(), a = c;
  dirt.pad_face(s.d, c, a);
  const int b = dirt.object_body();
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int q = 0; q < 3; ++q) R(r, q) = s.d->xmat[9 * b + 3 * r + q];
  const Eigen::Vector3d t(s.d->xpos[3 * b], s.d->xpos[3 * b + 1], s.d->xpos[3 * b + 2]);
  const Eigen::Vector3d x = R * dirt.object_positions().col(k) + t;
  const Eigen::Vector3d n = R * dirt.object_normals().col(k);
  const int g = dirt.pad().geom;
  const Eigen::Vector3d gp(s.d->geom_xpos[3 * g], s.d->geom_xpos[3 * g + 1], s.d->geom_xpos[3 * g + 2]);
  const double along = (x - c).dot(a);
  const double radial = ((x - c) - along * a).norm();
  return std::abs(along) <= dirt.pad().tolerance && radial <= dirt.pad().radius && (!facing || n.dot(gp - x) > 0);
}

}  // namespace

TEST_CASE("dirt: below the force threshold nothing is removed", "[sim][dirt]") {
  Scene s(kScene);
  Eigen::Matrix3Xd p, n;
  tec::Index top = 0;
  slab_particles(p, n, top);
  tec::sim::DirtOptions<double> opt;
  opt.particle_radius = 0.0015;
  tec::sim::DirtModeld dirt(s.m, s.id(mjOBJ_BODY, "slab"), p, n, pad_of(s), opt);
  CHECK(press(s, dirt, 0.5, 600) == 0);
  // At rest on the slab: F = push + m g = 0.5 + 0.0981 N < 1 N.
  CHECK(dirt.last_normal_force() == Approx(0.5981).epsilon(0.02));
  CHECK_FALSE(dirt.last_pressed());
  CHECK(dirt.live_count() == dirt.size());
  CHECK(dirt.remaining_fraction() == 1.0);
  for (tec::Index k = 0; k < dirt.size(); ++k) CHECK(dirt.removal_time(k) == std::numeric_limits<double>::infinity());
}

TEST_CASE("dirt: pressed above the threshold, exactly the particles of the rule go, bookkeeping", "[sim][dirt]") {
  Scene s(kScene);
  Eigen::Matrix3Xd p, n;
  tec::Index top = 0;
  slab_particles(p, n, top);
  tec::sim::DirtOptions<double> opt;
  opt.particle_radius = 0.0015;
  tec::sim::DirtModeld dirt(s.m, s.id(mjOBJ_BODY, "slab"), p, n, pad_of(s), opt);
  double t_first = -1;
  const long allocations = tec::test::allocation_count();
  const tec::Index removed = press(s, dirt, 3.0, 300, &t_first);
  CHECK(tec::test::allocation_count() == allocations);  // update() (and mj_step) allocate nothing
  CHECK(dirt.last_normal_force() == Approx(3.0981).epsilon(0.02));
  CHECK(dirt.last_pressed());
  REQUIRE(t_first > 0);

  // Exactly the rule, evaluated at the final (settled) state: the disk does not move in x, y.
  tec::Index expected = 0, far_side_kept = 0;
  for (tec::Index k = 0; k < dirt.size(); ++k) {
    const bool want = rule_removes(dirt, s, k);
    expected += want;
    CHECK(dirt.alive(k) == !want);
    if (k >= top) far_side_kept += dirt.alive(k);
    if (k < top) {
      // Geometric sanity: inside the radius (1 mm margin) removed, outside kept.
      const double r = std::hypot(p(0, k) - 0.0205, p(1, k) - 0.0105);
      if (r < 0.019) CHECK_FALSE(dirt.alive(k));
      if (r > 0.021) CHECK(dirt.alive(k));
      if (!dirt.alive(k)) CHECK(dirt.removal_time(k) == Approx(t_first).margin(1e-12));  // all at the first press
    }
  }
  CHECK(far_side_kept == 25);  // facing away from the pad: kept
  CHECK(expected > 300);       // π (20 mm)² / (2 mm)² ≈ 314
  CHECK(removed == expected);
  CHECK(dirt.removed_count() == expected);
  CHECK(dirt.live_count() == dirt.size() - expected);
  CHECK(dirt.remaining_fraction() == Approx(double(dirt.size() - expected) / double(dirt.size())).epsilon(1e-12));
  CHECK(dirt.removed_last_update() == 0);  // nothing new once the disk is clean

  dirt.reset();
  CHECK(dirt.live_count() == dirt.size());
  CHECK(dirt.removal_time(0) == std::numeric_limits<double>::infinity());
  // After a reset the same press removes the same set again (the grid is restored).
  CHECK(press(s, dirt, 3.0, 5) == expected);
}

TEST_CASE("dirt: without the facing rule the far side of a thin wall goes too", "[sim][dirt]") {
  Scene s(kScene);
  Eigen::Matrix3Xd p, n;
  tec::Index top = 0;
  slab_particles(p, n, top);
  tec::sim::DirtOptions<double> opt;
  opt.particle_radius = 0.0015;
  opt.require_facing = false;
  tec::sim::DirtModeld dirt(s.m, s.id(mjOBJ_BODY, "slab"), p, n, pad_of(s), opt);
  press(s, dirt, 3.0, 300);
  tec::Index far_side_removed = 0;
  for (tec::Index k = 0; k < dirt.size(); ++k) {
    CHECK(dirt.alive(k) == !rule_removes(dirt, s, k, false));
    if (k >= top) far_side_removed += !dirt.alive(k);
  }
  CHECK(far_side_removed == 25);
}

TEST_CASE("dirt: moving the object body moves the particles, a second press cleans elsewhere", "[sim][dirt]") {
  Scene s(kScene);
  Eigen::Matrix3Xd p, n;
  tec::Index top = 0;
  slab_particles(p, n, top);
  p.conservativeResize(3, top);  // top surface only
  n.conservativeResize(3, top);
  tec::sim::DirtOptions<double> opt;
  opt.particle_radius = 0.0015;
  tec::sim::DirtModeld dirt(s.m, s.id(mjOBJ_BODY, "slab"), p, n, pad_of(s), opt);
  press(s, dirt, 3.0, 300);
  const tec::Index first = dirt.removed_count();
  REQUIRE(first > 300);

  // Move the slab: 4 cm along x and a quarter turn about z.
  const int mocap = s.m->body_mocapid[s.id(mjOBJ_BODY, "slab")];
  REQUIRE(mocap >= 0);
  s.d->mocap_pos[3 * mocap] = 0.04;
  const double h = std::sqrt(0.5);
  s.d->mocap_quat[4 * mocap] = h;
  s.d->mocap_quat[4 * mocap + 3] = h;
  s.d->qpos[0] = 0;  // pad back up
  s.d->qvel[0] = 0;
  mj_forward(s.m, s.d);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d t(0.04, 0, 0);
  const tec::PointCloudd live = dirt.world_cloud(s.d);
  REQUIRE(live.size() == dirt.live_count());
  tec::Index j = 0;
  for (tec::Index k = 0; k < dirt.size(); ++k) {
    if (!dirt.alive(k)) continue;
    CHECK(tec::test::max_abs_diff(live.point(j), R * p.col(k) + t) < 1e-12);
    CHECK(tec::test::max_abs_diff(live.normals.col(j), R * n.col(k)) < 1e-12);
    CHECK(int(live.colors(0, j)) == 255);
    ++j;
  }
  const tec::PointCloudd all = dirt.world_cloud(s.d, false);
  CHECK(all.size() == dirt.size());
  REQUIRE(all.field("alive") != nullptr);
  CHECK(all.field("alive")->values.sum() == Approx(double(dirt.live_count())));

  // Press again: the pad is now over another part of the slab (object frame).
  press(s, dirt, 3.0, 300);
  const tec::Index second = dirt.removed_count() - first;
  CHECK(second > 100);  // the lens outside the first disk: ≈ 138 particles
  for (tec::Index k = 0; k < dirt.size(); ++k) {
    const bool removed_now = !dirt.alive(k) && dirt.removal_time(k) > 0.3 + 1e-9;
    if (removed_now) CHECK(rule_removes(dirt, s, k));
    if (dirt.alive(k)) CHECK_FALSE(rule_removes(dirt, s, k));
  }
  // Pad centre in the moved slab's frame: Rᵀ((0.0205, 0.0105) − (0.04, 0)) = (0.0105, 0.0195).
  for (tec::Index k = 0; k < dirt.size(); ++k) {
    const double r_new = std::hypot(p(0, k) - 0.0105, p(1, k) - 0.0195);
    const double r_old = std::hypot(p(0, k) - 0.0205, p(1, k) - 0.0105);
    if (r_new < 0.019 || r_old < 0.019) CHECK_FALSE(dirt.alive(k));
    if (r_new > 0.021 && r_old > 0.021) CHECK(dirt.alive(k));
  }
}

TEST_CASE("dirt: the camera sees red exactly where live dirt remains", "[sim][dirt][camera]") {
  Scene s(kScene);
  Eigen::Matrix3Xd p, n;
  tec::Index top = 0;
  slab_particles(p, n, top);
  // Dirt only on a 12 cm square of the top (the particles of the grid with |x|, |y| ≤ 0.06).
  std::vector<tec::Index> keep;
  for (tec::Index k = 0; k < top; ++k)
    if (std::abs(p(0, k)) <= 0.06 + 1e-12 && std::abs(p(1, k)) <= 0.06 + 1e-12) keep.push_back(k);
  Eigen::Matrix3Xd dp(3, static_cast<tec::Index>(keep.size())), dn(3, static_cast<tec::Index>(keep.size()));
  for (std::size_t i = 0; i < keep.size(); ++i) {
    dp.col(static_cast<tec::Index>(i)) = p.col(keep[i]);
    dn.col(static_cast<tec::Index>(i)) = n.col(keep[i]);
  }
  tec::sim::DirtModeld dirt(s.m, s.id(mjOBJ_BODY, "slab"), dp, dn, pad_of(s));
  // Automatic radius: 0.8 × mean distance to the 3 nearest = 0.8 × 2 mm on this grid.
  CHECK(dirt.particle_radius() == Approx(0.0016).epsilon(1e-3));  // edges: slightly more
  press(s, dirt, 3.0, 300);
  REQUIRE(dirt.removed_count() > 300);

  tec::sim::CameraOptions<double> copt;
  copt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(160, 120, 40.0);
  copt.exclude_body = s.id(mjOBJ_BODY, "pad");  // see past the pad
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  pose.translation() = Eigen::Vector3d(0, 0, 0.35);
  tec::sim::RayCastCamerad cam(s.m, s.d, copt, pose);
  cam.set_color_hook(dirt.color_hook());
  tec::PointCloudd cloud;
  Eigen::Isometry3d T;
  cam.capture(cloud, T);
  const int slab = s.id(mjOBJ_GEOM, "slab");
  const double r = dirt.particle_radius();
  tec::Index red = 0, red_in_clean_disk = 0, checked = 0;
  const tec::TargetVector<double> target = tec::target_from_colors(cloud, tec::rules::pure_red());
  for (tec::Index i = 0; i < cloud.size(); ++i) {
    const bool is_red = target(i) > 0.5;
    red += is_red;
    const Eigen::Vector3d w = T * cloud.point(i);
    if (cam.point_geoms()[static_cast<std::size_t>(i)] != slab) {
      CHECK_FALSE(is_red);
      continue;
    }
    // Brute force: a live particle within r (the slab body sits at the origin, unrotated).
    double nearest = std::numeric_limits<double>::infinity();
    for (tec::Index k = 0; k < dirt.size(); ++k)
      if (dirt.alive(k)) nearest = std::min(nearest, (dirt.object_positions().col(k) - w).norm());
    if (std::abs(nearest - r) > 1e-9) {
      ++checked;
      CHECK(is_red == (nearest < r));
    }
    if (std::hypot(w.x() - 0.0205, w.y() - 0.0105) < 0.02 - r - 1e-6) red_in_clean_disk += is_red;
  }
  CHECK(red_in_clean_disk == 0);
  CHECK(red > 1000);
  CHECK(checked > 5000);
  // Fewer red pixels than before cleaning, in proportion to the area cleaned.
  dirt.reset();
  cam.capture(cloud, T);
  const tec::TargetVector<double> before = tec::target_from_colors(cloud, tec::rules::pure_red());
  CHECK(before.sum() > red + 100);
}

TEST_CASE("dirt: from a procedural cloud's target, errors", "[sim][dirt]") {
  Scene s(R"(
<mujoco>
  <worldbody>
    <body name="plate" pos="0.3 0 0">
      <geom name="plate" type="cylinder" size="0.13 0.002" pos="0 0 0.002"/>
    </body>
    <body name="pad" pos="0.3 0 0.1">
      <joint type="slide" axis="0 0 1"/>
      <geom name="pad" type="cylinder" size="0.02 0.005" mass="0.1"/>
    </body>
  </worldbody>
</mujoco>)");
  const tec::PointCloudd plate = tec::plate_cloud<double>({}, 0.003);
  const auto* target = plate.field("target");
  REQUIRE(target != nullptr);
  tec::sim::PadGeometry<double> pad;
  pad.geom = s.id(mjOBJ_GEOM, "pad");
  pad.face_offset = -0.005;  // no site: the face is 5 mm below the pad geom's centre
  const int body = s.id(mjOBJ_BODY, "plate");
  const auto dirt = tec::sim::DirtModeld::from_cloud(s.m, body, plate, pad);
  CHECK(dirt.size() == static_cast<tec::Index>(target->values.sum()));
  CHECK(dirt.object_normals().cols() == dirt.size());
  CHECK(dirt.particle_radius() > 0.4 * 0.003);
  CHECK(dirt.particle_radius() < 0.9 * 0.003);
  Eigen::Vector3d c = Eigen::Vector3d::Zero(), a = c;
  dirt.pad_face(s.d, c, a);
  CHECK(tec::test::max_abs_diff(c, Eigen::Vector3d(0.3, 0, 0.095)) < 1e-12);
  CHECK(std::abs(a.z()) == Approx(1.0));
  // The world cloud is the target points moved by the body's pose.
  const tec::PointCloudd w = dirt.world_cloud(s.d);
  CHECK(w.size() == dirt.size());
  CHECK(w.positions.row(0).minCoeff() > 0.3 - 0.13);

  Eigen::Matrix3Xd pts = Eigen::Matrix3Xd::Zero(3, 2), none;
  pts(0, 1) = 0.01;
  tec::sim::PadGeometry<double> bad = pad;
  bad.radius = 0;
  CHECK_THROWS_AS(tec::sim::DirtModeld(s.m, body, pts, none, bad), tec::InvalidArgument);
  bad = pad;
  bad.geom = s.id(mjOBJ_GEOM, "plate");  // the pad among the object's geoms
  CHECK_THROWS_AS(tec::sim::DirtModeld(s.m, body, pts, none, bad), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::sim::DirtModeld(s.m, 99, pts, none, pad), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::sim::DirtModeld(s.m, body, Eigen::Matrix3Xd(3, 0), none, pad), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::sim::DirtModeld(s.m, body, pts, Eigen::Matrix3Xd::Zero(3, 2), pad), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::sim::DirtModeld(s.m, 0, pts, none, pad), tec::InvalidArgument);  // the world has no geoms here
  // Without normals, the facing rule is skipped and the dirt still works (float scalar too).
  const Eigen::Matrix3Xf ptsf = pts.cast<float>();
  tec::sim::PadGeometry<float> padf;
  padf.geom = pad.geom;
  tec::sim::DirtModelf dirtf(s.m, body, ptsf, Eigen::Matrix3Xf(), padf);
  CHECK(dirtf.update(s.m, s.d) == 0);
  CHECK(dirtf.remaining_fraction() == 1.0f);
}
