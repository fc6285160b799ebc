// The simulated RGB-D camera on small inline MJCF scenes: points on the analytic surfaces,
// hit counts against analytic ray tests, pose and pixel conventions, site and MuJoCo-camera
// mounts, noise and drop-out statistics, colours, exclusions, no allocation when repeated.
#include "inline_mjcf.hpp"

#include <tec/sim/camera.hpp>  // first: the header compiles on its own

#include "support/allocation_counter.hpp"
#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

namespace {

using Isometry = Eigen::Isometry3d;

using Scene = tec::test::InlineMjcf;

/// A camera at `eye` looking straight down (optical z = world −z, image right = world +x,
/// image down = world −y).
Isometry looking_down(const Eigen::Vector3d& eye) {
  Isometry T = Isometry::Identity();
  T.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  T.translation() = eye;
  return T;
}

/// Analytic ray–sphere: smallest t ≥ 0 with |o + t·v − c| = r, or −1.
double ray_sphere(const Eigen::Vector3d& o, const Eigen::Vector3d& v, const Eigen::Vector3d& c, double r) {
  const Eigen::Vector3d f = o - c;
  const double a = v.squaredNorm(), b = f.dot(v), cc = f.squaredNorm() - r * r;
  const double disc = b * b - a * cc;
  if (disc < 0) return -1;
  const double t0 = (-b - std::sqrt(disc)) / a;
  return t0 >= 0 ? t0 : -1;
}

const char* kPlaneScene = R"(
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" rgba="0.2 0.4 0.6 1"/>
  </worldbody>
</mujoco>)";

const char* kSphereBoxScene = R"(
<mujoco>
  <asset><material name="mat" rgba="0 0 1 1"/></asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" rgba="0.8 0.8 0.8 1"/>
    <body name="ball" pos="0.1 0 0.05">
      <geom name="ball" type="sphere" size="0.05" rgba="0 1 0 1"/>
    </body>
    <body name="block" pos="-0.12 0.02 0.03">
      <geom name="block" type="box" size="0.04 0.03 0.03" material="mat"/>
    </body>
  </worldbody>
</mujoco>)";

}  // namespace

TEST_CASE("camera: plane seen from above, every pixel on z = 0, pixel and pose conventions", "[sim][camera]") {
  Scene s(kPlaneScene);
  tec::sim::CameraOptions<double> opt;
  opt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(64, 48, 60.0);
  const Isometry pose = looking_down(Eigen::Vector3d(0.1, -0.2, 0.8));
  tec::sim::RayCastCamerad cam(s.m, s.d, opt, pose);
  tec::PointCloudd cloud;
  Isometry world_T_camera;
  REQUIRE(cam.capture(cloud, world_T_camera));
  CHECK(world_T_camera.isApprox(pose));
  REQUIRE(cloud.size() == 64 * 48);  // an infinite plane fills the view
  CHECK(cam.stats().hits == 64 * 48);
  CHECK(cloud.has_colors());
  CHECK_FALSE(cloud.has_normals());
  for (tec::Index i = 0; i < cloud.size(); ++i) {
    CHECK(cloud.positions(2, i) == Approx(0.8).margin(1e-12));  // +z forward: depth = height
    const Eigen::Vector3d world = world_T_camera * cloud.point(i);
    CHECK(std::abs(world.z()) < 1e-12);
    CHECK(int(cloud.colors(0, i)) == 51);  // round(255 · 0.2)
    CHECK(int(cloud.colors(1, i)) == 102);
    CHECK(int(cloud.colors(2, i)) == 153);
  }
  // Pixel (u, v) sees x_cam = (u − cx)/fx · z, y_cam = (v − cy)/fy · z; the last pixel is
  // bottom-right: +x right, +y down.
  const auto& k = cam.intrinsics();
  const tec::Index last = cloud.size() - 1;
  REQUIRE(cam.point_pixels()[static_cast<std::size_t>(last)] == 64 * 48 - 1);
  CHECK(cloud.positions(0, last) == Approx((63 - k.cx) / k.fx * 0.8).epsilon(1e-12));
  CHECK(cloud.positions(1, last) == Approx((47 - k.cy) / k.fy * 0.8).epsilon(1e-12));
  CHECK(cloud.positions(0, last) > 0);
  CHECK(cloud.positions(1, last) > 0);
  // Looking down with image-right = world +x, image-down = world −y.
  const Eigen::Vector3d w_last = world_T_camera * cloud.point(last);
  CHECK(w_last.x() > 0.1);
  CHECK(w_last.y() < -0.2);
}

TEST_CASE("camera: sphere and box, hits exactly where the analytic rays hit, on the surfaces", "[sim][camera]") {
  Scene s(kSphereBoxScene);
  tec::sim::CameraOptions<double> opt;
  opt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(120, 90, 50.0);
  opt.with_normals = true;
  // Oblique view from the front-right, looking at the origin.
  const Eigen::Vector3d eye(0.35, -0.45, 0.4), target(0, 0, 0.03);
  Isometry pose = Isometry::Identity();
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();  // image right
  const Eigen::Vector3d y = z.cross(x);                                       // image down
  pose.linear().col(0) = x;
  pose.linear().col(1) = y;
  pose.linear().col(2) = z;
  pose.translation() = eye;
  tec::sim::RayCastCamerad cam(s.m, s.d, opt, pose);
  tec::PointCloudd cloud;
  Isometry world_T_camera;
  cam.capture(cloud, world_T_camera);
  const int ball = s.id(mjOBJ_GEOM, "ball"), block = s.id(mjOBJ_GEOM, "block"), floor = s.id(mjOBJ_GEOM, "floor");
  const Eigen::Vector3d c(0.1, 0, 0.05), bc(-0.12, 0.02, 0.03), bs(0.04, 0.03, 0.03);

  // Every pixel whose analytic ray hits the sphere first (before the box, which is far
  // away from the sphere's silhouette here) is a sphere point and vice versa.
  tec::Index expected_ball = 0, got_ball = 0, got_block = 0;
  for (tec::Index v = 0; v < 90; ++v)
    for (tec::Index u = 0; u < 120; ++u) {
      const Eigen::Vector3d dir = pose.linear() * cam.pixel_ray(u, v);
      const double tb = ray_sphere(eye, dir, c, 0.05);
      const int g = cam.geom_image()[static_cast<std::size_t>(v * 120 + u)];
      if (tb >= 0) {
        ++expected_ball;
        CHECK(g == ball);
        CHECK(cam.depth_image()[static_cast<std::size_t>(v * 120 + u)] == Approx(tb).epsilon(1e-9));
      } else {
        CHECK(g != ball);
      }
    }
  REQUIRE(expected_ball > 150);
  const Eigen::Matrix3d R = world_T_camera.linear();
  for (tec::Index i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = world_T_camera * cloud.point(i);
    const Eigen::Vector3d n = R * cloud.normals.col(i);
    const int g = cam.point_geoms()[static_cast<std::size_t>(i)];
    CHECK(n.norm() == Approx(1).epsilon(1e-9));
    CHECK(n.dot(p - eye) < 0);  // normals face the camera
    if (g == ball) {
      ++got_ball;
      CHECK(std::abs((p - c).norm() - 0.05) < 1e-9);
      CHECK(tec::test::max_abs_diff(n, (p - c).normalized()) < 1e-9);
      CHECK(int(cloud.colors(1, i)) == 255);
    } else if (g == block) {
      ++got_block;
      const Eigen::Vector3d l = (p - bc).cwiseAbs();
      CHECK((l.array() <= bs.array() + 1e-9).all());         // inside or on the box …
      CHECK(((bs - l).array().abs() < 1e-9).any());          // … and on a face
      CHECK(int(cloud.colors(2, i)) == 255);                 // the material's blue
      CHECK(int(cloud.colors(0, i)) == 0);
    } else {
      CHECK(g == floor);
      CHECK(std::abs(p.z()) < 1e-9);
      CHECK(tec::test::max_abs_diff(n, Eigen::Vector3d::UnitZ()) < 1e-12);
    }
  }
  CHECK(got_ball == expected_ball);
  CHECK(got_block > 100);
  CHECK(cloud.size() == 120 * 90);  // the floor fills the rest
}

TEST_CASE("camera: range limits and pose convention (a point in front is at +z)", "[sim][camera]") {
  Scene s(kSphereBoxScene);
  tec::sim::CameraOptions<double> opt;
  opt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(40, 30, 30.0);
  // Looking down at the ball from 0.5 m above its top; the floor is beyond max_range.
  opt.max_range = 0.52;
  tec::sim::RayCastCamerad cam(s.m, s.d, opt, looking_down(Eigen::Vector3d(0.1, 0, 0.6)));
  tec::PointCloudd cloud;
  Isometry T;
  cam.capture(cloud, T);
  REQUIRE(cloud.size() > 0);
  CHECK(cam.stats().out_of_range > 0);
  CHECK(cam.stats().points + cam.stats().out_of_range == cam.stats().hits);
  for (tec::Index i = 0; i < cloud.size(); ++i) {
    CHECK(cloud.positions(2, i) >= 0.5 - 1e-12);
    CHECK(cloud.positions(2, i) <= 0.52);
    CHECK(cam.point_geoms()[static_cast<std::size_t>(i)] == s.id(mjOBJ_GEOM, "ball"));
  }
  // The centre pixel looks at the top of the ball: (≈0, ≈0, 0.5).
  tec::Index centre = -1;
  for (tec::Index i = 0; i < cloud.size(); ++i)
    if (cam.point_pixels()[static_cast<std::size_t>(i)] == 15 * 40 + 20) centre = i;
  REQUIRE(centre >= 0);
  CHECK(cloud.positions(2, centre) == Approx(0.5).margin(1e-3));  // half a pixel off the top
  CHECK(std::abs(cloud.positions(0, centre)) < 0.01);
}

TEST_CASE("camera: attached to a site follows it, MuJoCo camera mount", "[sim][camera]") {
  Scene s(R"(
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1"/>
    <geom name="wall" type="box" pos="2 0 0.5" size="0.01 1 0.5"/>
    <body name="arm" pos="0 0 0.5">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <joint name="turn" type="hinge" axis="0 1 0"/>
      <geom type="sphere" size="0.01" contype="0" conaffinity="0" rgba="1 1 1 0"/>
      <site name="eye" pos="0 0 0" zaxis="0 0 -1"/>
      <camera name="mjcam" pos="0 0 0" xyaxes="1 0 0 0 1 0"/>
    </body>
  </worldbody>
</mujoco>)");
  tec::sim::CameraOptions<double> opt;
  opt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(32, 24, 40.0);
  tec::sim::RayCastCamerad cam(s.m, s.d, opt);
  cam.attach_to_site(s.id(mjOBJ_SITE, "eye"));
  tec::PointCloudd cloud;
  Isometry T;
  cam.capture(cloud, T);
  REQUIRE(cloud.size() == 32 * 24);
  for (tec::Index i = 0; i < cloud.size(); ++i) CHECK(cloud.positions(2, i) == Approx(0.5).epsilon(1e-12));
  CHECK(T.translation().isApprox(Eigen::Vector3d(0, 0, 0.5)));
  CHECK(T.linear().col(2).isApprox(Eigen::Vector3d(0, 0, -1)));

  // Move the arm: 0.3 m along x and tilt 90° about y so the site's z axis points at +x (the wall).
  s.d->qpos[0] = 0.3;
  s.d->qpos[1] = -M_PI / 2;
  mj_forward(s.m, s.d);
  cam.capture(cloud, T);
  CHECK(T.translation().isApprox(Eigen::Vector3d(0.3, 0, 0.5), 1e-12));
  CHECK(T.linear().col(2).isApprox(Eigen::Vector3d(1, 0, 0), 1e-9));
  REQUIRE(cloud.size() > 0);
  const int wall = s.id(mjOBJ_GEOM, "wall");
  tec::Index on_wall = 0;
  for (tec::Index i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = T * cloud.point(i);
    if (cam.point_geoms()[static_cast<std::size_t>(i)] == wall) {
      ++on_wall;
      CHECK(p.x() == Approx(1.99).margin(1e-9));
      CHECK(cloud.positions(2, i) == Approx(1.69).margin(1e-9));
    }
  }
  CHECK(on_wall > 32 * 24 / 2);
  // With an offset site_T_camera.
  Isometry offset = Isometry::Identity();
  offset.translation() = Eigen::Vector3d(0, 0, 0.19);
  cam.attach_to_site(s.id(mjOBJ_SITE, "eye"), offset);
  cam.capture(cloud, T);
  CHECK(T.translation().isApprox(Eigen::Vector3d(0.49, 0, 0.5), 1e-12));

  // The MuJoCo camera looks along its −z: with qpos[1] = −π/2 its −z is world +x too.
  cam.attach_to_mujoco_camera(s.id(mjOBJ_CAMERA, "mjcam"));
  cam.capture(cloud, T);
  CHECK(T.linear().col(2).isApprox(Eigen::Vector3d(1, 0, 0), 1e-9));
  CHECK(T.linear().col(0).isApprox(Eigen::Vector3d(0, 0, 1), 1e-9));   // the MuJoCo camera's x
  CHECK(T.linear().col(1).isApprox(Eigen::Vector3d(0, -1, 0), 1e-9));  // minus its y (image down)
  CHECK(cloud.size() > 0);
  CHECK_THROWS_AS(cam.attach_to_site(99), tec::InvalidArgument);
}

TEST_CASE("camera: depth noise along the ray has the stated sigma, constant and quadratic", "[sim][camera]") {
  Scene s(kPlaneScene);
  for (const double height : {0.5, 1.0}) {
    tec::sim::CameraOptions<double> opt;
    opt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(160, 120, 60.0);
    opt.depth_sigma = 0.001;
    opt.depth_sigma_z2 = 0.004;  // σ = 1 mm + 4e-3 z²: 2 mm at 0.5 m, 5 mm at 1 m
    opt.seed = 7;
    tec::sim::RayCastCamerad cam(s.m, s.d, opt, looking_down(Eigen::Vector3d(0, 0, height)));
    tec::PointCloudd cloud;
    Isometry T;
    cam.capture(cloud, T);
    REQUIRE(cloud.size() == 160 * 120);
    // ε along the unit ray: (z_measured − z_true) · |(x_n, y_n, 1)|, z_true = height.
    double sum = 0, sum2 = 0;
    for (tec::Index i = 0; i < cloud.size(); ++i) {
      const tec::Index p = cam.point_pixels()[static_cast<std::size_t>(i)];
      const double len = cam.pixel_ray(p % 160, p / 160).norm();
      const double eps = (cloud.positions(2, i) - height) * len;
      // The point stays on its pixel's ray.
      CHECK(tec::test::max_abs_diff(cloud.point(i), cloud.positions(2, i) * cam.pixel_ray(p % 160, p / 160)) < 1e-12);
      sum += eps;
      sum2 += eps * eps;
    }
    const double n = double(cloud.size());
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    const double sigma = 0.001 + 0.004 * height * height;
    CHECK(std::abs(mean) < 4 * sigma / std::sqrt(n));
    CHECK(sd == Approx(sigma).epsilon(0.03));  // relative sd of sd ≈ 1/sqrt(2n) = 0.5%
  }
}

TEST_CASE("camera: random and grazing drop-out fractions", "[sim][camera]") {
  Scene s(kPlaneScene);
  SECTION("random drop-out") {
    tec::sim::CameraOptions<double> opt;
    opt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(160, 120, 60.0);
    opt.dropout = 0.3;
    tec::sim::RayCastCamerad cam(s.m, s.d, opt, looking_down(Eigen::Vector3d(0, 0, 1)));
    tec::PointCloudd cloud;
    Isometry T;
    cam.capture(cloud, T);
    const double n = 160 * 120, p = 0.3;
    const double dropped = double(cam.stats().dropped);
    CHECK(cloud.size() + cam.stats().dropped == 160 * 120);
    CHECK(std::abs(dropped - p * n) < 4 * std::sqrt(n * p * (1 - p)));
    // Another capture differs (fresh draws), a reseeded one repeats the first.
    tec::PointCloudd second, third;
    cam.capture(second, T);
    cam.reseed(opt.seed);
    cam.capture(third, T);
    REQUIRE(third.size() == cloud.size());
    CHECK(third.positions == cloud.positions);
    CHECK(second.size() != cloud.size());
  }
  SECTION("grazing angle: dropped exactly where |cos| < threshold") {
    tec::sim::CameraOptions<double> opt;
    opt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(100, 80, 70.0);
    opt.grazing_min_cos = 0.5;  // 60°
    // Tilted view of the plane: optical axis 55° from the vertical, so the incidence angle
    // spans both sides of 60° across the image.
    const double tilt = 55.0 * M_PI / 180.0;
    Isometry pose = looking_down(Eigen::Vector3d(0, 0, 0.5));
    pose.linear() = pose.linear() * Eigen::AngleAxisd(-tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
    tec::sim::RayCastCamerad cam(s.m, s.d, opt, pose);
    tec::PointCloudd cloud;
    Isometry T;
    cam.capture(cloud, T);
    tec::Index expected_kept = 0, hits = 0;
    for (tec::Index v = 0; v < 80; ++v)
      for (tec::Index u = 0; u < 100; ++u) {
        const Eigen::Vector3d dir = (pose.linear() * cam.pixel_ray(u, v)).normalized();
        if (dir.z() >= 0) continue;  // above the horizon
        const double z = 0.5 / -dir.z() / cam.pixel_ray(u, v).norm();
        if (z > opt.max_range || z < opt.min_range) continue;
        ++hits;
        if (-dir.z() >= 0.5) ++expected_kept;
      }
    REQUIRE(expected_kept > 500);
    REQUIRE(hits - expected_kept > 500);
    CHECK(cloud.size() == expected_kept);
    CHECK(cam.stats().grazing == hits - expected_kept);
  }
}

TEST_CASE("camera: geom groups, body and subtree exclusion, invisible geoms, colour hook", "[sim][camera]") {
  const char* xml = R"(
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1"/>
    <body name="robot" pos="0 0 0.3">
      <geom name="link0" type="box" size="0.5 0.5 0.01" group="1" rgba="1 0 0 1"/>
      <body name="hand" pos="0 0 0.1">
        <geom name="link1" type="box" size="0.5 0.5 0.01" group="2" rgba="0 1 0 1"/>
      </body>
    </body>
    <geom name="ghost" type="box" pos="0 0 0.6" size="0.5 0.5 0.01" rgba="1 1 1 0"/>
  </worldbody>
</mujoco>)";
  Scene s(xml);
  const int floor = s.id(mjOBJ_GEOM, "floor"), link0 = s.id(mjOBJ_GEOM, "link0"), link1 = s.id(mjOBJ_GEOM, "link1");
  auto seen = [&](tec::sim::CameraOptions<double> opt) {
    opt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(8, 6, 20.0);
    tec::sim::RayCastCamerad cam(s.m, s.d, opt, looking_down(Eigen::Vector3d(0, 0, 1)));
    tec::PointCloudd cloud;
    Isometry T;
    cam.capture(cloud, T);
    REQUIRE(cloud.size() == 48);
    const int g = cam.point_geoms()[0];
    for (tec::Index i = 0; i < cloud.size(); ++i) CHECK(cam.point_geoms()[static_cast<std::size_t>(i)] == g);
    return g;
  };
  tec::sim::CameraOptions<double> opt;
  CHECK(seen(opt) == link1);  // default: everything visible (the alpha-0 ghost is not)
  opt.geom_groups[2] = false;
  CHECK(seen(opt) == link0);
  opt.geom_groups[2] = true;
  opt.exclude_body = s.id(mjOBJ_BODY, "hand");
  CHECK(seen(opt) == link0);
  opt.exclude_body = -1;
  opt.exclude_subtrees = {s.id(mjOBJ_BODY, "robot")};
  CHECK(seen(opt) == floor);
  opt.exclude_subtrees = {s.id(mjOBJ_BODY, "hand")};
  CHECK(seen(opt) == link0);
  opt.exclude_subtrees = {s.id(mjOBJ_BODY, "robot")};
  opt.include_static = false;  // MuJoCo 2.2.2: hides the world body's own geoms (the floor)
  {
    opt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(8, 6, 20.0);
    tec::sim::RayCastCamerad cam(s.m, s.d, opt, looking_down(Eigen::Vector3d(0, 0, 1)));
    tec::PointCloudd cloud;
    Isometry T;
    cam.capture(cloud, T);
    CHECK(cloud.size() == 0);
  }
  opt.exclude_subtrees.clear();
  CHECK(seen(opt) == link1);
  opt.include_static = true;
  opt.exclude_subtrees = {42};
  CHECK_THROWS_AS(tec::sim::RayCastCamerad(s.m, s.d, opt), tec::InvalidArgument);
  opt.exclude_subtrees.clear();
  opt.dropout = 1.5;
  CHECK_THROWS_AS(tec::sim::RayCastCamerad(s.m, s.d, opt), tec::InvalidArgument);

  // Colour hook: paint the left half of the image (world x < 0) yellow.
  tec::sim::CameraOptions<double> hopt;
  hopt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(16, 12, 20.0);
  tec::sim::RayCastCamerad cam(s.m, s.d, hopt, looking_down(Eigen::Vector3d(0, 0, 1)));
  cam.set_color_hook([](const mjModel*, const mjData*, const tec::sim::RayHit& hit, tec::Rgb& c) {
    if (hit.point.x() >= 0) return false;
    c = tec::Rgb{255, 255, 0};
    return true;
  });
  tec::PointCloudd cloud;
  Isometry T;
  cam.capture(cloud, T);
  REQUIRE(cloud.size() == 16 * 12);
  for (tec::Index i = 0; i < cloud.size(); ++i) {
    const bool left = cloud.positions(0, i) < 0;  // image-left = world −x here
    CHECK(int(cloud.colors(0, i)) == (left ? 255 : 0));
    CHECK(int(cloud.colors(1, i)) == 255);
  }
}

TEST_CASE("camera: the culled casts equal one plain mj_ray per pixel", "[sim][camera]") {
  // Every geom type, rotated bodies, a material, groups, an invisible geom, nested bodies.
  std::string xml = R"(
<mujoco>
  <asset>
    <material name="blue" rgba="0 0 1 1"/>
    <material name="hidden" rgba="1 1 1 0"/>
    <mesh name="tet" vertex="0 0 0  0.08 0 0  0 0.08 0  0 0 0.08"/>
    <hfield name="bumps" nrow="4" ncol="4" size="0.08 0.08 0.03 0.005"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1"/>
    <geom name="hf" type="hfield" hfield="bumps" pos="-0.25 -0.2 0"/>
    <body name="tool" pos="0.1 0.1 0.25" euler="20 30 10">
      <geom name="tet" type="mesh" mesh="tet" group="1"/>
      <body name="finger" pos="0.05 0 -0.05">
        <geom type="capsule" size="0.01 0.04" euler="0 90 0" group="2"/>
      </body>
    </body>
    <geom type="box" pos="0 0 0.6" size="0.3 0.3 0.005" material="hidden"/>
)";
  for (int i = 0; i < 25; ++i) {
    const char* types[] = {"sphere", "capsule", "ellipsoid", "cylinder", "box"};
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "    <body pos='%.3f %.3f %.3f' euler='%d %d %d'><geom type='%s' size='0.025 0.018 0.012' group='%d'%s/></body>\n",
                  -0.3 + 0.026 * i, 0.25 * std::sin(1.7 * i), 0.02 + 0.01 * (i % 5), 13 * i, 7 * i, 29 * i, types[i % 5],
                  i % 3, i % 4 == 0 ? " material='blue'" : "");
    xml += buf;
  }
  xml += "  </worldbody>\n</mujoco>";
  Scene s(xml);
  REQUIRE(s.m->ngeom == 30);
  // MuJoCo 2.2.2 has no inline elevation: fill the height field's data here.
  const float bumps[16] = {0, 0.2f, 0.4f, 0.1f, 0.3f, 1, 0.8f, 0.2f, 0.1f, 0.6f, 0.9f, 0.3f, 0, 0.2f, 0.1f, 0};
  REQUIRE(s.m->nhfielddata == 16);
  std::copy(bumps, bumps + 16, s.m->hfield_data);
  auto look_at = [](const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
    Isometry pose = Isometry::Identity();
    const Eigen::Vector3d z = (target - eye).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
    pose.linear().col(0) = x;
    pose.linear().col(1) = z.cross(x);
    pose.linear().col(2) = z;
    pose.translation() = eye;
    return pose;
  };
  const Isometry poses[] = {look_at({0.6, -0.5, 0.5}, {0, 0, 0.05}), look_at({-0.1, 0.05, 0.9}, {0, 0, 0}),
                            look_at({0.05, -0.7, 0.12}, {0, 0.2, 0.05}), look_at({0.1, 0.1, 0.3}, {0.3, 0.3, 0})};
  std::vector<tec::sim::CameraOptions<double>> variants(4);
  variants[1].geom_groups[1] = false;
  variants[1].geom_groups[2] = false;
  variants[2].exclude_body = s.id(mjOBJ_BODY, "tool");
  variants[2].include_static = false;
  variants[3].exclude_subtrees = {s.id(mjOBJ_BODY, "tool")};
  tec::Index compared = 0;
  for (auto opt : variants)
    for (const auto& pose : poses) {
      opt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(83, 61, 55.0);  // partial tiles
      opt.culling = true;
      tec::sim::RayCastCamerad fast(s.m, s.d, opt, pose);
      opt.culling = false;
      tec::sim::RayCastCamerad plain(s.m, s.d, opt, pose);
      tec::PointCloudd a, b;
      Isometry T;
      fast.capture(a, T);
      plain.capture(b, T);
      CHECK(fast.geom_image() == plain.geom_image());
      for (std::size_t p = 0; p < fast.depth_image().size(); ++p) {
        const double x = fast.depth_image()[p], y = plain.depth_image()[p];
        CHECK(std::isnan(x) == std::isnan(y));
        if (!std::isnan(x)) CHECK(std::abs(x - y) <= 1e-9);
      }
      CHECK(a.size() == b.size());
      compared += a.size();
    }
  CHECK(compared > 30000);
  // Each geom type is seen somewhere (so every ray function was compared).
  tec::sim::CameraOptions<double> opt;
  opt.intrinsics = tec::sim::PinholeIntrinsics<double>::from_fovy(160, 120, 60.0);
  std::array<bool, 8> seen_type{};
  for (const auto& pose : poses) {
    tec::sim::RayCastCamerad cam(s.m, s.d, opt, pose);
    tec::PointCloudd c;
    Isometry T;
    cam.capture(c, T);
    for (int g : cam.geom_image())
      if (g >= 0) seen_type[static_cast<std::size_t>(s.m->geom_type[g])] = true;
  }
  for (int type : {mjGEOM_PLANE, mjGEOM_HFIELD, mjGEOM_SPHERE, mjGEOM_CAPSULE, mjGEOM_ELLIPSOID, mjGEOM_CYLINDER,
                   mjGEOM_BOX, mjGEOM_MESH})
    CHECK(seen_type[static_cast<std::size_t>(type)]);
}

TEST_CASE("camera: float scalar, and no allocation on a repeated capture", "[sim][camera]") {
  Scene s(kSphereBoxScene);
  tec::sim::CameraOptions<float> opt;
  opt.intrinsics = tec::sim::PinholeIntrinsics<float>::from_fovy(80, 60, 50.0f);
  opt.depth_sigma = 0.001f;  // noise does not change the point count
  opt.grazing_min_cos = 0.2f;
  opt.with_normals = true;
  Eigen::Isometry3f pose = looking_down(Eigen::Vector3d(0, 0, 0.7)).cast<float>();
  tec::sim::RayCastCameraf cam(s.m, s.d, opt, pose);
  int calls = 0;
  cam.set_color_hook([&calls](const mjModel*, const mjData*, const tec::sim::RayHit&, tec::Rgb&) {
    ++calls;
    return false;
  });
  tec::PointCloudf cloud;
  Eigen::Isometry3f T;
  cam.capture(cloud, T);
  REQUIRE(cloud.size() > 0);
  CHECK(calls == cloud.size());
  const long before = tec::test::allocation_count();
  for (int k = 0; k < 3; ++k) cam.capture(cloud, T);
  CHECK(tec::test::allocation_count() == before);
  for (tec::Index i = 0; i < cloud.size(); ++i) CHECK(cloud.positions(2, i) > 0.5f);
}
