#pragma once
/// \file
/// Scene composition (opt-in: needs `tec::sim`): the shipped Panda with sponge and F/T sensor
/// on its table (data/scenes/panda_sponge.xml) plus one piece of kitchenware — plate, bowl or
/// cup with the exact geometry of `tec::plate_cloud` / `bowl_cloud` / `cup_cloud`
/// (cloud/shapes.hpp) — as collision shapes on a mocap body that can be moved rigidly during
/// a run (`set_object_pose`).
///
/// ## Why primitives, not meshes or height fields
/// MuJoCo collides meshes as their convex hulls, so a plate or a bowl mesh would be solid to
/// the rim. Height fields are 2.5-D and exact in the flat parts, but MuJoCo 2.2.2 collides a
/// convex geom with every triangular prism under its bounding box (a 15 mm pad on a 1 mm grid:
/// ~1800 MPR calls per step), which would cost most of the 1 ms budget. Every surface of the
/// three objects is instead covered by convex primitives whose boundary equals the exact
/// surface where it is flat and cylindrical, and is a polyhedron tangent to it where it is
/// curved, with a deviation bounded by the facet angle δ (`SceneOptions::facet_angle`,
/// default 6°):
/// - **Plate**: a cylinder r ≤ D/2, 0 ≤ z ≤ t (the flat top z = t is exact) and a ring of
///   N = ⌈2π/δ⌉ thin boxes, each tangent to the rim cone z = t + s (r − B/2) along one
///   generator (s = (h − t)/(D/2 − B/2)). A tangent plane lies below the cone off its
///   generator, so the union is the cone's polyhedral under-approximation; the gap is
///   s r (1 − cos(π/N)) vertically (≤ 0.07 mm at the defaults).
/// - **Bowl**: the spherical shell R_i ≤ |x − c| ≤ R_o as tiles (boxes of thickness
///   w = R_o − R_i) tangent to the inner sphere at their centres, on latitude rings of
///   angular pitch ≈ δ from the bottom up to the rim plane z_r (no tile rises above it), plus
///   a ring of flat boxes for the lip z = z_r. Inside, the free space is the intersection of
///   the tiles' half-spaces: it contains the exact cap and exceeds it by at most
///   R_i (1/cos(θ) − 1) at tile corners, θ ≈ δ/√2 (≈ 0.2 mm at the defaults).
/// - **Cup**: a cylinder r ≤ D/2, 0 ≤ z ≤ b (the inner bottom z = b is exact) and a ring of
///   N boxes of thickness w whose inner faces touch the inner wall r = D/2 − w at their
///   centres (polygon error (D/2 − w)(1/cos(π/N) − 1) ≈ 0.05 mm); with `handle`, capsules of
///   radius `handle_tube_radius` along the handle's centre half-circle (chord sagitta
///   ≈ R_h (1 − cos(δ/2))), trimmed so that no cap enters the cavity.
/// `collision_deviation()` measures the result with MuJoCo's own ray caster (tests/sim/
/// scene_test, 3 mm clouds, default 6°): plate 61 primitives, max 0.065 mm; bowl 558
/// primitives, max 0.20 mm (0.43 mm with the outer surface); cup 61 primitives, max 0.051 mm
/// (0.18 mm with outer wall, lip and handle); every ray hits the object.
///
/// **Cost.** Every primitive costs in MuJoCo's broad phase and kinematics each step. Panda
/// holding still, this machine (2 shared cores, noisy): 17 µs/step without an object, 20-22 µs
/// with the plate or the cup, 55-85 µs with the bowl at 6° (bowl at 4°: 1230 geoms, 0.085 mm,
/// 136 µs; 8°: 349, 0.33 mm, 49 µs; 10°: 237, 0.46 mm, 33 µs). Choose `facet_angle`
/// accordingly; the closed-loop tests ran 16-29× real time (table, plate, cup) and 6× (bowl).
///
/// The collision surface models what a sponge and a camera meet from the cleanable side;
/// the plate's underside is a flat cylinder and the bowl's outside is the tiles' faceted
/// back faces (nothing the sponge presses on). Object geoms are named "object_<i>", are in
/// geom group 0 with the "environment" class (contype 2: only the pad collides with them;
/// table-object pairs never collide), and carry the object's colour.
///
/// ## Composition
/// The top-level MJCF includes the robot file and adds the object body; it is written to a
/// fresh temporary folder (MuJoCo 2.2.2 resolves <include> relative to the including file
/// and rejects absolute paths, so the include path is made relative), loaded, and the folder
/// removed (`SceneOptions::keep_mjcf_in` keeps it). `mjcf()` returns the text. Parser errors
/// become tec::ParseError(file, "", message).
///
/// Frames: the object frame is the one of cloud/shapes.hpp (axis of revolution = z, standing
/// on z = 0); `world_T_object` places it (default (0.45, 0, 0): on the table top z = 0,
/// 0.45 m in front of the robot base, inside the Panda's comfortable reach).
///
/// \code
/// tec::sim::SceneOptions opt;
/// opt.object = tec::sim::ObjectKind::bowl;
/// tec::sim::Scene scene(opt);
/// tec::PointCloudd cloud = scene.object_cloud();            // world frame, matches the collision model
/// tec::sim::MujocoRobot robot(scene.sim());
/// scene.set_object_pose(Eigen::Translation3d(0.5, 0.05, 0) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
/// \endcode

#include <tec/cloud/point_cloud.hpp>
#include <tec/cloud/shapes.hpp>
#include <tec/core/error.hpp>
#include <tec/sim/mujoco_model.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

namespace tec::sim {

enum class ObjectKind { none, plate, bowl, cup };

/// One convex collision primitive of an object, in the object frame (MuJoCo conventions:
/// box size = half-extents, cylinder size = (radius, half-height), capsule (radius, half-length
/// along its local z), sphere (radius)).
struct PrimitiveGeom {
  enum class Type { box, cylinder, capsule, sphere };
  Type type = Type::box;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Quaterniond quat = Eigen::Quaterniond::Identity();
};

namespace detail::scene {

constexpr double pi = 3.14159265358979323846;

inline Eigen::Quaterniond frame(const Eigen::Vector3d& x, const Eigen::Vector3d& y, const Eigen::Vector3d& z) {
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return Eigen::Quaterniond(r).normalized();
}

inline void check_facet(double facet) {
  if (!(facet > 0.005 && facet <= 0.5))
    throw InvalidArgument("tec::sim: facet_angle = " + std::to_string(facet) + " rad must be in (0.005, 0.5]");
}

}  // namespace detail::scene

/// The plate's collision primitives (see the file docs). Throws as plate_cloud for bad params.
[[nodiscard]] inline std::vector<PrimitiveGeom> plate_geoms(const PlateParams<double>& p, double facet_angle) {
  using detail::scene::pi;
  detail::scene::check_facet(facet_angle);
  (void)plate_cloud(p, 0.05);  // validates the parameters exactly as the cloud does
  const double R = p.diameter / 2, rb = p.base_diameter / 2, t = p.thickness, h = p.rim_height;
  std::vector<PrimitiveGeom> g;
  PrimitiveGeom base;
  base.type = PrimitiveGeom::Type::cylinder;
  base.size = Eigen::Vector3d(R, t / 2, 0);
  base.pos = Eigen::Vector3d(0, 0, t / 2);
  g.push_back(base);
  const double s = (h - t) / (R - rb), beta = std::atan(s);
  const int n = std::max(8, static_cast<int>(std::ceil(2 * pi / facet_angle)));
  const double e = std::min(0.002, rb);  // tiles start 2 mm inside the flat part (hidden below z = t)
  const double r0 = rb - e, z0 = t - s * e;
  const double len = std::hypot(R - r0, h - z0);
  const double thick = std::min(0.003, h - t);
  const double half_w = 1.25 * R * std::tan(pi / n);
  for (int k = 0; k < n; ++k) {
    const double phi = 2 * pi * k / n;
    const Eigen::Vector3d u(std::cos(phi), std::sin(phi), 0);
    const Eigen::Vector3d x = std::cos(beta) * u + std::sin(beta) * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d y(-std::sin(phi), std::cos(phi), 0);
    const Eigen::Vector3d nz = x.cross(y);  // up and towards the axis
    const Eigen::Vector3d mid = (r0 + R) / 2 * u + Eigen::Vector3d(0, 0, (z0 + h) / 2);
    PrimitiveGeom b;
    b.size = Eigen::Vector3d(len / 2, half_w, thick / 2);
    b.pos = mid - nz * (thick / 2);
    b.quat = detail::scene::frame(x, y, nz);
    g.push_back(b);
  }
  return g;
}

/// The bowl's collision primitives (see the file docs). Throws as bowl_geometry.
[[nodiscard]] inline std::vector<PrimitiveGeom> bowl_geoms(const BowlParams<double>& p, double facet_angle) {
  using detail::scene::pi;
  detail::scene::check_facet(facet_angle);
  const BowlGeometry<double> bg = bowl_geometry(p);
  const double Ri = bg.inner_radius, w = p.wall_thickness, zc = bg.center_z;
  const double psi_rim = std::asin(std::min(1.0, bg.rim_radius / Ri));
  std::vector<PrimitiveGeom> g;
  auto tile = [&](double psi, double phi, double lower, double upper, double half_w) {
    const Eigen::Vector3d ex(std::cos(psi) * std::cos(phi), std::cos(psi) * std::sin(phi), std::sin(psi));  // up the meridian
    const Eigen::Vector3d ey(-std::sin(phi), std::cos(phi), 0);
    const Eigen::Vector3d nz = ex.cross(ey);  // towards the centre
    const Eigen::Vector3d contact = Eigen::Vector3d(0, 0, zc) - Ri * nz;
    PrimitiveGeom b;
    b.size = Eigen::Vector3d((lower + upper) / 2, half_w, w / 2);
    b.pos = contact + ex * ((upper - lower) / 2) - nz * (w / 2);
    b.quat = detail::scene::frame(ex, ey, nz);
    g.push_back(b);
  };
  // Bottom tile around ψ = 0, then rings up to the rim.
  const double cap = facet_angle / 2;
  const double bottom_half = 1.3 * Ri * std::tan(cap);
  tile(0, 0, bottom_half, bottom_half, bottom_half);
  const int rings = std::max(1, static_cast<int>(std::ceil((psi_rim - cap) / facet_angle)));
  const double band = (psi_rim - cap) / rings;
  for (int k = 0; k < rings; ++k) {
    const double psi = cap + (k + 0.5) * band;
    const double half = Ri * std::tan(band / 2);
    const double lower = 1.3 * half, upper = k + 1 == rings ? half : 1.3 * half;  // never above the rim plane
    const int count = std::max(6, static_cast<int>(std::ceil(2 * pi * std::sin(psi) / band)));
    const double half_w = 1.3 * Ri * std::sin(std::min(pi / 2, psi + band / 2)) * std::tan(pi / count);
    const double turn = (k % 2 == 0) ? 0.0 : 0.5;  // stagger neighbouring rings
    for (int j = 0; j < count; ++j) tile(psi, 2 * pi * (j + turn) / count, lower, upper, half_w);
  }
  // Lip: flat boxes, top face z = z_r, from the rim radius to the outer rim radius.
  const int n = std::max(8, static_cast<int>(std::ceil(2 * pi / facet_angle)));
  const double r_in = bg.rim_radius, r_out = bg.outer_rim_radius, lip_t = std::min(0.003, bg.rim_z);
  for (int j = 0; j < n; ++j) {
    const double phi = 2 * pi * j / n;
    PrimitiveGeom b;
    b.size = Eigen::Vector3d((r_out - r_in) / 2, 1.05 * r_out * std::tan(pi / n), lip_t / 2);
    b.pos = Eigen::Vector3d((r_in + r_out) / 2 * std::cos(phi), (r_in + r_out) / 2 * std::sin(phi), bg.rim_z - lip_t / 2);
    b.quat = Eigen::Quaterniond(Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitZ()));
    g.push_back(b);
  }
  return g;
}

/// The cup's collision primitives (see the file docs). Throws as cup_cloud.
[[nodiscard]] inline std::vector<PrimitiveGeom> cup_geoms(const CupParams<double>& p, double facet_angle) {
  using detail::scene::pi;
  detail::scene::check_facet(facet_angle);
  (void)cup_cloud(p, 0.05);  // validates the parameters exactly as the cloud does
  const double R = p.diameter / 2, w = p.wall_thickness, ri = R - w, H = p.height, b = p.bottom_thickness;
  std::vector<PrimitiveGeom> g;
  PrimitiveGeom bottom;
  bottom.type = PrimitiveGeom::Type::cylinder;
  bottom.size = Eigen::Vector3d(R, b / 2, 0);
  bottom.pos = Eigen::Vector3d(0, 0, b / 2);
  g.push_back(bottom);
  const int n = std::max(8, static_cast<int>(std::ceil(2 * pi / facet_angle)));
  for (int j = 0; j < n; ++j) {
    const double phi = 2 * pi * j / n;
    PrimitiveGeom wall;
    wall.size = Eigen::Vector3d(w / 2, 1.02 * R * std::tan(pi / n), H / 2);
    wall.pos = Eigen::Vector3d((ri + w / 2) * std::cos(phi), (ri + w / 2) * std::sin(phi), H / 2);
    wall.quat = Eigen::Quaterniond(Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitZ()));
    g.push_back(wall);
  }
  if (p.handle) {
    const double Rh = p.handle_radius, rh = p.handle_tube_radius;
    // Trim the ends so that a capsule cap (radius rh) never reaches r < ri (the cavity).
    const double c = std::clamp((rh - w + 0.0005) / Rh, 0.0, 1.0);
    const double a_max = std::acos(c);
    const int segs = std::max(4, static_cast<int>(std::ceil(2 * a_max / facet_angle)));
    for (int k = 0; k < segs; ++k) {
      const double a0 = -a_max + 2 * a_max * k / segs, a1 = -a_max + 2 * a_max * (k + 1) / segs;
      const Eigen::Vector3d p0(R + Rh * std::cos(a0), 0, p.handle_height + Rh * std::sin(a0));
      const Eigen::Vector3d p1(R + Rh * std::cos(a1), 0, p.handle_height + Rh * std::sin(a1));
      PrimitiveGeom cap;
      cap.type = PrimitiveGeom::Type::capsule;
      cap.size = Eigen::Vector3d(rh, (p1 - p0).norm() / 2, 0);
      cap.pos = (p0 + p1) / 2;
      cap.quat = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), (p1 - p0).normalized());
      g.push_back(cap);
    }
  }
  return g;
}

/// The cup of the paper's experiment (§V-C, Fig. 12), as a real single-view scan of it shows
/// it: lying on its side, its outer wall a cylinder of radius 36 mm, an X on the wall that
/// faces up (object +y; `lying_cup_pose`), the handle out to one side. The X: two strokes of
/// half-width 3.5 mm (narrower than the pad) from 15° on one side of the top line to 15° on
/// the other (so the dirt's normals lie within 15° + 3.5 mm / 36 mm = 20.6° of vertical, as
/// the scan's ≈ 20°), from 20 mm to 75 mm along the 95 mm cup. On the simulated camera's first
/// frame at the default placement the X is about 11 % of the model's points, as in the scan
/// (docs/closed-loop.md, "Cup").
[[nodiscard]] inline CupParams<double> lying_cup_params() {
  CupParams<double> c;
  c.diameter = 0.072;
  c.outer_surface = true;
  c.handle = true;
  c.dirt_outside = true;
  const double deg = detail::scene::pi / 180;
  c.dirt = Dirt<double>::strokes(cup_x_strokes<double>(c.diameter / 2, 90 * deg, 15 * deg, 0.020, 0.075), 0.0035);
  return c;
}

/// The plate of the paper's experiment (§V-C, Fig. 12): drawn shapes on its flat part, two
/// blobs and two strokes, some narrower than the pad (`plate_shape_strokes`).
[[nodiscard]] inline PlateParams<double> drawn_plate_params() {
  PlateParams<double> p;
  p.dirt = Dirt<double>::strokes(plate_shape_strokes(p), 0.0);
  return p;
}

/// The bowl of the paper's experiment: the letters "RLI" on its inner wall, from 18 to 37 mm
/// high (the wall 35-54° from vertical), centred on the object's +x wall (the one facing the
/// robot at yaw 0), 7 mm strokes on 4 mm font cells (`bowl_text_strokes`).
[[nodiscard]] inline BowlParams<double> lettered_bowl_params() {
  BowlParams<double> b;
  b.dirt = Dirt<double>::strokes(bowl_text_strokes<double>(b, "RLI", 0.0, 0.018, 0.037), 0.0035);
  return b;
}

/// The harder case: the same cup standing, the X on its side wall facing world −x (towards
/// the robot at yaw 0), the handle on the far side (object +x). The tool must then lie almost
/// horizontal, pointing away from the robot.
[[nodiscard]] inline CupParams<double> upright_cup_params() {
  CupParams<double> c = lying_cup_params();
  const double deg = detail::scene::pi / 180;
  c.dirt = Dirt<double>::strokes(cup_x_strokes<double>(c.diameter / 2, 180 * deg, 15 * deg, 0.020, 0.075), 0.0035);
  return c;
}

/// world_T_object of a cup lying on its side on the table (z = 0) with its object +y up: its
/// axis horizontal, the middle of the axis at (x, y, D/2), the axis along world x turned by
/// `yaw` (rad) about the vertical, the opening towards +x (yaw 0: away from the robot), the
/// handle (object +x) towards world +y turned by `yaw`.
[[nodiscard]] inline Eigen::Isometry3d lying_cup_pose(const CupParams<double>& cup, double x, double y, double yaw) {
  Eigen::Matrix3d lie;
  lie.col(0) = Eigen::Vector3d::UnitY();  // handle side
  lie.col(1) = Eigen::Vector3d::UnitZ();  // up: the wall with the X
  lie.col(2) = Eigen::Vector3d::UnitX();  // axis, bottom → opening
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * lie;
  t.translation() = Eigen::Vector3d(x, y, cup.diameter / 2) - t.linear() * Eigen::Vector3d(0, 0, cup.height / 2);
  return t;
}

/// What to build, see the file docs.
struct SceneOptions {
  std::string robot_file;  ///< empty: panda_scene_path()
  ObjectKind object = ObjectKind::plate;
  PlateParams<double> plate{};
  BowlParams<double> bowl{};
  CupParams<double> cup{};
  Eigen::Isometry3d world_T_object = Eigen::Isometry3d(Eigen::Translation3d(0.45, 0, 0));
  double facet_angle = 6.0 * detail::scene::pi / 180.0;  ///< rad, see the file docs
  std::string keep_mjcf_in;  ///< non-empty: write scene.xml into this folder and keep it
  /// Turn of the tool mount (body "tool_mount" at the sensor face) about the flange y axis,
  /// rad: an angled sponge holder. 0 = the straight tool of the shipped file. It is applied to
  /// the loaded model, so the tool point, the sponge axis and the wrist camera turn together;
  /// MujocoRobot reads the turned flange → tool transform from it. Why a bowl wants it:
  /// docs/closed-loop.md. Must be finite and within ±π/2.
  double tool_mount_angle = 0.0;
  /// m: the sponge holder made this much longer (the sponge, the pad and the tool point move
  /// out along the holder's axis; the F/T sensor, the camera and the flange stay). 0 = the
  /// shipped 40 mm holder. A deep object wants it: in a bowl the flange and the camera body
  /// stay above the rim while the pad presses on the lower wall (docs/closed-loop.md, "Set-up
  /// per object"). Applied to the loaded model like tool_mount_angle; MujocoRobot reads the
  /// longer flange → tool transform. Must be finite, in [0, 0.3].
  double tool_extension = 0.0;
  /// false: only the pad collides, as in the shipped file. true: the tool's rigid parts near
  /// the surface (names::tool_colliders: F/T housing, sponge holder, camera body, flange end)
  /// collide with the table and the object too, so a run that drives them into the object is
  /// seen (CleaningWorld::tool_collisions) and check_reach can test them. tec-clean turns it on
  /// for every object (the bowl with an 80 mm longer holder, tool_extension: with the shipped
  /// one the camera body and the flange hit the rim; docs/closed-loop.md).
  bool tool_collides = false;
};

/// Deviation of a cloud from the collision surface (see `collision_deviation`).
struct SurfaceDeviation {
  double max_abs = 0;      ///< m, max |δ| over the points hit
  double rms = 0;          ///< m
  double max_outward = 0;  ///< m, max δ (collision surface in front of the point, on its normal's side)
  double max_inward = 0;   ///< m, max −δ (collision surface behind the point)
  Index hits = 0;
  Index misses = 0;        ///< rays that met nothing, or a geom not of the object, within the probe range
};

/// A composed scene: owns the MuJoCo model and data (see the file docs).
class Scene {
 public:
  explicit Scene(const SceneOptions& options = {}) : options_(options), sim_(load(options_, mjcf_)) {
    if (options_.tool_extension != 0.0) extend_tool(options_.tool_extension);
    if (options_.tool_mount_angle != 0.0) turn_tool_mount(options_.tool_mount_angle);
    if (options_.tool_collides) make_tool_collide();
    object_body_ = sim_.find(mjOBJ_BODY, names::object_body);
    if (object_body_ >= 0) {
      mocap_ = sim_.model()->body_mocapid[object_body_];
      for (int g = 0; g < sim_.model()->ngeom; ++g)
        if (sim_.model()->geom_bodyid[g] == object_body_) object_geoms_.push_back(g);
    }
    set_object_pose(options_.world_T_object);
  }

  [[nodiscard]] MujocoModel& sim() noexcept { return sim_; }
  [[nodiscard]] const mjModel* model() const noexcept { return sim_.model(); }
  [[nodiscard]] mjData* data() const noexcept { return sim_.data(); }
  [[nodiscard]] const SceneOptions& options() const noexcept { return options_; }
  [[nodiscard]] ObjectKind object() const noexcept { return options_.object; }
  [[nodiscard]] const std::string& mjcf() const noexcept { return mjcf_; }
  /// The object's body id (−1 without an object) and its geom ids.
  [[nodiscard]] int object_body() const noexcept { return object_body_; }
  [[nodiscard]] const std::vector<int>& object_geoms() const noexcept { return object_geoms_; }

  /// Moves the object (mocap body) rigidly and recomputes positions and contacts
  /// (mj_step1), so the next physics step and every ray query see it there. The pad does
  /// not teleport with it: a move into the pad makes a deep contact.
  void set_object_pose(const Eigen::Isometry3d& world_T_object) {
    options_.world_T_object = world_T_object;
    if (mocap_ < 0) return;
    mjData* d = sim_.data();
    const Eigen::Quaterniond q(world_T_object.linear());
    for (int i = 0; i < 3; ++i) d->mocap_pos[3 * mocap_ + i] = world_T_object.translation()(i);
    d->mocap_quat[4 * mocap_ + 0] = q.w();
    d->mocap_quat[4 * mocap_ + 1] = q.x();
    d->mocap_quat[4 * mocap_ + 2] = q.y();
    d->mocap_quat[4 * mocap_ + 3] = q.z();
    mj_step1(sim_.model(), d);
  }
  [[nodiscard]] const Eigen::Isometry3d& object_pose() const noexcept { return options_.world_T_object; }

  /// Back to keyframe "home", object where it was last put.
  void reset() {
    sim_.reset(names::home_key);
    set_object_pose(options_.world_T_object);
  }

  /// The procedural cloud that the collision model matches (plate_cloud / bowl_cloud /
  /// cup_cloud of the options' parameters) in the world frame at the current object pose.
  [[nodiscard]] PointCloud<double> object_cloud(double spacing = 0.003) const {
    PointCloud<double> c = object_frame_cloud(spacing);
    if (c.empty()) return c;
    const Eigen::Isometry3d& x = options_.world_T_object;
    c.positions = (x.linear() * c.positions).colwise() + x.translation();
    if (c.has_normals()) c.normals = x.linear() * c.normals;
    return c;
  }

  /// The same cloud in the object frame (empty without an object).
  [[nodiscard]] PointCloud<double> object_frame_cloud(double spacing = 0.003) const {
    switch (options_.object) {
      case ObjectKind::plate: return plate_cloud(options_.plate, spacing);
      case ObjectKind::bowl: return bowl_cloud(options_.bowl, spacing);
      case ObjectKind::cup: return cup_cloud(options_.cup, spacing);
      case ObjectKind::none: break;
    }
    return {};
  }

  /// The primitives of the configured object (object frame).
  [[nodiscard]] static std::vector<PrimitiveGeom> geoms_of(const SceneOptions& o) {
    switch (o.object) {
      case ObjectKind::plate: return plate_geoms(o.plate, o.facet_angle);
      case ObjectKind::bowl: return bowl_geoms(o.bowl, o.facet_angle);
      case ObjectKind::cup: return cup_geoms(o.cup, o.facet_angle);
      case ObjectKind::none: break;
    }
    return {};
  }

  /// The top-level MJCF text for these options (include path relative to `folder`).
  [[nodiscard]] static std::string compose(const SceneOptions& o, const std::filesystem::path& folder) {
    const std::filesystem::path robot = std::filesystem::absolute(o.robot_file.empty() ? panda_scene_path() : o.robot_file);
    if (!std::filesystem::exists(robot)) throw InvalidArgument("tec::sim::Scene: robot file " + robot.string() + " does not exist");
    std::ostringstream x;
    x.precision(17);
    x << "<mujoco model=\"tec_scene\">\n  <include file=\"" << std::filesystem::relative(robot, std::filesystem::absolute(folder)).generic_string()
      << "\"/>\n";
    const std::vector<PrimitiveGeom> geoms = geoms_of(o);
    if (!geoms.empty()) {
      Rgb color = o.object == ObjectKind::plate ? o.plate.color : o.object == ObjectKind::bowl ? o.bowl.color : o.cup.color;
      const Eigen::Quaterniond q(o.world_T_object.linear());
      const Eigen::Vector3d t = o.world_T_object.translation();
      x << "  <worldbody>\n    <body name=\"" << names::object_body << "\" mocap=\"true\" pos=\"" << t.x() << ' ' << t.y() << ' ' << t.z()
        << "\" quat=\"" << q.w() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << "\">\n";
      for (std::size_t i = 0; i < geoms.size(); ++i) {
        const PrimitiveGeom& g = geoms[i];
        const char* type = g.type == PrimitiveGeom::Type::box        ? "box"
                           : g.type == PrimitiveGeom::Type::cylinder ? "cylinder"
                           : g.type == PrimitiveGeom::Type::capsule  ? "capsule"
                                                                     : "sphere";
        x << "      <geom name=\"" << names::object_geom_prefix << i << "\" class=\"environment\" type=\"" << type << "\" size=\"";
        if (g.type == PrimitiveGeom::Type::box)
          x << g.size.x() << ' ' << g.size.y() << ' ' << g.size.z();
        else if (g.type == PrimitiveGeom::Type::sphere)
          x << g.size.x();
        else
          x << g.size.x() << ' ' << g.size.y();
        x << "\" pos=\"" << g.pos.x() << ' ' << g.pos.y() << ' ' << g.pos.z() << "\" quat=\"" << g.quat.w() << ' ' << g.quat.x() << ' '
          << g.quat.y() << ' ' << g.quat.z() << "\" rgba=\"" << color.r / 255.0 << ' ' << color.g / 255.0 << ' ' << color.b / 255.0
          << " 1\"/>\n";
      }
      x << "    </body>\n  </worldbody>\n";
    }
    x << "</mujoco>\n";
    return x.str();
  }

 private:
  // body_quat of the mount (fixed to ft_sensor, no joint) is read by every kinematics pass,
  // so changing it in the loaded model turns the whole tool sub-tree; reset recomputes.
  // The pad's collision bits for the tool's rigid parts (see SceneOptions::tool_collides).
  void make_tool_collide() {
    mjModel* m = sim_.model();
    for (const char* name : names::tool_colliders) {
      const int g = mj_name2id(m, mjOBJ_GEOM, name);
      if (g < 0) throw InvalidArgument(std::string("tec::sim::Scene: tool_collides needs a geom \"") + name + "\" in the robot file");
      m->geom_contype[g] = 0;
      m->geom_conaffinity[g] = pad_conaffinity;
    }
  }

  // Every model quantity the holder's length enters: the sponge body's and the tool point's
  // offsets on the mount, the holder cylinder's half-length, centre and bounding sphere (the
  // broad phase reads geom_rbound); mj_setConst then recomputes what the compiler derived from
  // the old tree (the constraint solver's inverse weights at qpos0).
  void extend_tool(double extension) {
    if (!std::isfinite(extension) || extension < 0 || extension > 0.3)
      throw InvalidArgument("tec::sim::Scene: tool_extension = " + std::to_string(extension) + " m must be finite and in [0, 0.3]");
    mjModel* m = sim_.model();
    const auto need = [&](mjtObj type, const char* name) {
      const int id = mj_name2id(m, type, name);
      if (id < 0)
        throw InvalidArgument(std::string("tec::sim::Scene: tool_extension needs \"") + name + "\" in the robot file " +
                              (options_.robot_file.empty() ? panda_scene_path() : options_.robot_file));
      return id;
    };
    const int sponge = need(mjOBJ_BODY, names::sponge_body), tool = need(mjOBJ_SITE, names::tool_site),
              holder = need(mjOBJ_GEOM, names::sponge_holder_geom);
    m->body_pos[3 * sponge + 2] += extension;
    m->site_pos[3 * tool + 2] += extension;
    m->geom_size[3 * holder + 1] += extension / 2;
    m->geom_pos[3 * holder + 2] += extension / 2;
    m->geom_rbound[holder] = std::hypot(m->geom_size[3 * holder + 0], m->geom_size[3 * holder + 1]);
    mj_setConst(m, sim_.data());
    sim_.reset(names::home_key);
  }

  void turn_tool_mount(double angle) {
    if (!std::isfinite(angle) || std::abs(angle) > detail::scene::pi / 2)
      throw InvalidArgument("tec::sim::Scene: tool_mount_angle = " + std::to_string(angle) +
                            " rad must be finite and within ±π/2");
    const int mount = sim_.find(mjOBJ_BODY, names::tool_mount);
    if (mount < 0)
      throw InvalidArgument("tec::sim::Scene: tool_mount_angle needs a body \"" + std::string(names::tool_mount) +
                            "\" in the robot file " + (options_.robot_file.empty() ? panda_scene_path() : options_.robot_file));
    mjModel* m = sim_.model();
    m->body_quat[4 * mount + 0] = std::cos(angle / 2);
    m->body_quat[4 * mount + 1] = 0.0;
    m->body_quat[4 * mount + 2] = std::sin(angle / 2);
    m->body_quat[4 * mount + 3] = 0.0;
    sim_.reset(names::home_key);
  }

  static MujocoModel load(const SceneOptions& o, std::string& text) {
    namespace fs = std::filesystem;
    fs::path folder;
    const bool keep = !o.keep_mjcf_in.empty();
    if (keep) {
      folder = o.keep_mjcf_in;
      fs::create_directories(folder);
    } else {
      std::string tmpl = (fs::temp_directory_path() / "tec_scene_XXXXXX").string();
      if (mkdtemp(tmpl.data()) == nullptr) throw RuntimeError("tec::sim::Scene: cannot create a temporary folder in " + fs::temp_directory_path().string());
      folder = tmpl;
    }
    const fs::path file = folder / "scene.xml";
    try {
      text = compose(o, folder);
      {
        std::ofstream out(file);
        out << text;
        if (!out) throw RuntimeError("tec::sim::Scene: cannot write " + file.string());
      }
      MujocoModel sim = MujocoModel::from_file(file.string());
      if (!keep) {
        std::error_code ec;
        fs::remove_all(folder, ec);
      }
      return sim;
    } catch (...) {
      if (!keep) {
        std::error_code ec;
        fs::remove_all(folder, ec);
      }
      throw;
    }
  }

  SceneOptions options_;
  std::string mjcf_;
  MujocoModel sim_;
  int object_body_ = -1, mocap_ = -1;
  std::vector<int> object_geoms_;
};

/// Signed distance δ from each cloud point to the object's collision surface along the
/// point's normal, measured with mj_ray (geom group 0) from x + probe·n towards −n:
/// δ = probe − hit distance (δ > 0: the collision surface lies on the normal's side, i.e.
/// the sponge meets it δ early; δ < 0: behind the point). Needs normals (world frame, as
/// `Scene::object_cloud()` gives). World-body geoms (the table) are ignored. Rays that hit no
/// object geom within 2·probe are misses.
[[nodiscard]] inline SurfaceDeviation collision_deviation(const Scene& scene, const PointCloud<double>& cloud, double probe = 0.005) {
  if (!cloud.has_normals()) throw InvalidArgument("tec::sim::collision_deviation: the cloud needs normals");
  if (!(probe > 0)) throw InvalidArgument("tec::sim::collision_deviation: probe must be > 0");
  SurfaceDeviation out;
  const mjtByte groups[mjNGROUP] = {1, 0, 0, 0, 0, 0};
  double sum2 = 0;
  for (Index i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d n = cloud.normals.col(i).normalized();
    const Eigen::Vector3d start = cloud.positions.col(i) + probe * n;
    const Eigen::Vector3d dir = -n;
    int geom = -1;
    const double dist = mj_ray(scene.model(), scene.data(), start.data(), dir.data(), groups, 1, 0, &geom);  // not the table (world body)
    if (geom < 0 || dist < 0 || dist > 2 * probe || scene.model()->geom_bodyid[geom] != scene.object_body()) {
      ++out.misses;
      continue;
    }
    const double delta = probe - dist;
    ++out.hits;
    sum2 += delta * delta;
    out.max_abs = std::max(out.max_abs, std::abs(delta));
    out.max_outward = std::max(out.max_outward, delta);
    out.max_inward = std::max(out.max_inward, -delta);
  }
  out.rms = out.hits > 0 ? std::sqrt(sum2 / static_cast<double>(out.hits)) : 0.0;
  return out;
}

}  // namespace tec::sim
