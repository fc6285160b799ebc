#pragma once
/// \file
/// The simulated cleaning world (opt-in: needs `tec::sim`): one object that owns and wires
/// what the closed loop needs on MuJoCo — the scene (Panda with sponge and F/T sensor, table,
/// plate/bowl/cup, scene.hpp), the robot and wrench-sensor adapters (mujoco_robot.hpp), the
/// wrist RGB-D camera (camera.hpp, on site "wrist_camera", the robot itself invisible to it)
/// and the dirt on the object's cleanable surface (dirt.hpp) that the camera sees and the
/// pad removes. After every physics step it updates the dirt and records the ground truth
/// that no real robot has: the pad–object normal force and the force-weighted contact normal,
/// so a demo or a test can score the controller against the true surface.
///
/// The dirt is the procedural object's target (cloud/shapes.hpp: the `Dirt` blob or band of
/// the object's parameters), sampled at `dirt_spacing` in the object frame.
///
/// \code
/// tec::sim::CleaningWorld world;                                     // plate, defaults
/// auto chain = tec::robot::panda<double>(world.robot().flange_M_tool());
/// tec::pipeline::CleaningTask<7, tec::sim::MujocoWrenchSensor, tec::sim::RayCastCamera<double>> task(
///     chain, world.sensor(), world.camera(), options);
/// tec::hw::run(world.robot(), task);
/// std::printf("%.1f %% of the dirt left\n", 100 * world.dirt().remaining_fraction());
/// \endcode

#include <tec/cloud/shapes.hpp>
#include <tec/sim/camera.hpp>
#include <tec/sim/dirt.hpp>
#include <tec/sim/mujoco_model.hpp>
#include <tec/sim/mujoco_robot.hpp>
#include <tec/sim/scene.hpp>

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>
#include <algorithm>

namespace tec::sim {

struct CleaningWorldOptions {
  SceneOptions scene{};
  /// RealSense-like noise and drop-out, 320 × 240 at a 58° vertical field of view.
  CameraOptions<double> camera = [] {
    CameraOptions<double> c = CameraOptions<double>::realsense_like();
    c.intrinsics = PinholeIntrinsics<double>::from_fovy(320, 240, 58.0);
    return c;
  }();
  WrenchSensorOptions sensor{};
  double dirt_spacing = 0.002;  ///< m between dirt particles
  double wipe_radius = 0.012;   ///< m: the pad's cleaning disk (the 15 mm sphere's flattened patch)
  double wipe_tolerance = 0.003;
  double min_wipe_force = 1.0;  ///< N: below it the pad removes nothing
};

/// Ground truth of the last physics step (pad against the object).
struct ContactTruth {
  double time = 0;
  double normal_force = 0;                              ///< N, Σ over pad–object contacts
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();     ///< unit, force-weighted, out of the object
  Eigen::Vector3d point = Eigen::Vector3d::Zero();      ///< force-weighted contact point (world)
  bool contact = false;
  /// N, Σ over contacts of the tool's rigid parts (names::tool_colliders: holder, sensor,
  /// camera, flange) with the object: a collision, never cleaning.
  double tool_object_force = 0;
  int tool_object_geom = -1;  ///< the tool geom of the strongest such contact (−1: none)
  /// N, Σ over contacts of the pad with anything but the object (the table): the sponge
  /// pressing where there is nothing to clean, read by the F/T sensor as if it were the object.
  double pad_off_object_force = 0;
};

/// What the tool's rigid parts hit during a run (see `CleaningWorld::tool_collisions`).
struct ToolCollisions {
  std::uint64_t object_steps = 0;  ///< physics steps with a tool–object contact (rigid parts, not the pad)
  std::uint64_t table_steps = 0;   ///< physics steps with a tool–table contact (rigid parts)
  double max_object_force = 0;     ///< N, largest Σ tool–object normal force in one step
  double first_time = -1;          ///< s, first tool–object contact (−1: none)
  std::string first_geom;          ///< its tool geom's name (a copy: the report may outlive the model)
  Eigen::Vector3d first_point = Eigen::Vector3d::Constant(std::nan(""));  ///< m, world: where it touched first
  /// Physics steps with a contact of the pad with anything but the object (the table, or any
  /// other environment geom): the pad is then not cleaning but pushing on the scene, and the
  /// F/T sensor's force is partly that push (the upright cup low on its wall: 34.5 N on the
  /// sensor while the pad–cup force was 6-8 N).
  std::uint64_t pad_off_object_steps = 0;
  double max_pad_off_object_force = 0;  ///< N, largest Σ such pad normal force in one step
  double pad_first_time = -1;           ///< s, the first such contact (−1: none)
  std::string pad_first_geom;           ///< the geom the pad touched first (e.g. "table"; a copy)
  /// Physics steps with any tool contact off the object: a rigid part on the table, or the pad
  /// on anything but the object. Like object_steps, any of them makes a run not clean.
  std::uint64_t off_object_steps = 0;
};

class CleaningWorld {
 public:
  explicit CleaningWorld(const CleaningWorldOptions& options = {})
      : options_(options), scene_(std::make_unique<Scene>(options.scene)), robot_(std::make_unique<MujocoRobot>(scene_->sim())),
        sensor_(std::make_unique<MujocoWrenchSensor>(*robot_, options.sensor)) {
    const mjModel* m = scene_->model();
    mjData* d = scene_->data();
    pad_geom_ = scene_->sim().id(mjOBJ_GEOM, names::pad_geom);
    table_geom_ = scene_->sim().find(mjOBJ_GEOM, names::table_geom);
    // A robot file without the tool colliders (an older or user scene) has none to watch.
    for (const char* name : names::tool_colliders)
      if (const int g = scene_->sim().find(mjOBJ_GEOM, name); g >= 0) tool_geoms_.push_back(g);
    CameraOptions<double> co = options.camera;
    co.exclude_subtrees.push_back(scene_->sim().id(mjOBJ_BODY, names::links[0]));  // the robot does not see itself
    camera_ = std::make_unique<RayCastCamera<double>>(m, d, co);
    camera_->attach_to_site(scene_->sim().id(mjOBJ_SITE, names::wrist_camera));
    if (scene_->object_body() >= 0) {
      PadGeometry<double> pad;
      pad.geom = pad_geom_;
      pad.site = scene_->sim().id(mjOBJ_SITE, names::pad_site);
      pad.radius = options.wipe_radius;
      pad.tolerance = options.wipe_tolerance;
      DirtOptions<double> dopt;
      dopt.min_normal_force = options.min_wipe_force;
      dirt_ = std::make_unique<DirtModel<double>>(DirtModel<double>::from_cloud(m, scene_->object_body(), object_frame_cloud(), pad, dopt));
      camera_->set_color_hook(dirt_->color_hook());
    }
    robot_->set_after_step([this] { after_step(); });
  }
  CleaningWorld(const CleaningWorld&) = delete;
  CleaningWorld& operator=(const CleaningWorld&) = delete;

  [[nodiscard]] Scene& scene() noexcept { return *scene_; }
  [[nodiscard]] MujocoRobot& robot() noexcept { return *robot_; }
  [[nodiscard]] MujocoWrenchSensor& sensor() noexcept { return *sensor_; }
  [[nodiscard]] RayCastCamera<double>& camera() noexcept { return *camera_; }
  [[nodiscard]] DirtModel<double>& dirt() noexcept { return *dirt_; }
  [[nodiscard]] const DirtModel<double>& dirt() const noexcept { return *dirt_; }
  [[nodiscard]] const ContactTruth& truth() const noexcept { return truth_; }
  /// Contacts of the tool's rigid parts with the object and the table, and of the pad with
  /// anything but the object, since construction (or `clear_tool_collisions`): a run with
  /// object_steps > 0 drove the holder or the flange into the object, one with
  /// off_object_steps > 0 put the tool on the table; neither is a clean run, whatever the
  /// dirt says.
  [[nodiscard]] const ToolCollisions& tool_collisions() const noexcept { return collisions_; }
  void clear_tool_collisions() { collisions_ = ToolCollisions{}; }
  [[nodiscard]] const CleaningWorldOptions& options() const noexcept { return options_; }
  /// The wrist camera's pose in the tool frame (tool_T_camera), from the model.
  [[nodiscard]] Eigen::Isometry3d tool_T_camera() const {
    const int site = scene_->sim().id(mjOBJ_SITE, names::wrist_camera);
    return robot_->world_T_tool().inverse() * detail::site_pose(scene_->data(), site);
  }
  /// Called after every physics step, after the dirt update (e.g. a demo's logger, or a
  /// test moving the object mid-run). Set-up only.
  void set_observer(std::function<void()> f) { observer_ = std::move(f); }
  /// The object's cloud in the object frame, with field "target" (the dirt).
  [[nodiscard]] PointCloud<double> object_frame_cloud(double spacing = 0) const {
    return scene_->object_frame_cloud(spacing > 0 ? spacing : options_.dirt_spacing);
  }

 private:
  void after_step() noexcept {
    const mjModel* m = scene_->model();
    const mjData* d = scene_->data();
    if (dirt_) dirt_->update(m, d);
    ContactTruth t;
    t.time = d->time;
    mjtNum f[6];
    bool table_hit = false;
    double strongest = 0;
    int pad_other = -1;
    Eigen::Vector3d hit_point = Eigen::Vector3d::Zero();
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      if (c.efc_address < 0) continue;
      const int rigid = is_tool_geom(c.geom1) ? c.geom1 : is_tool_geom(c.geom2) ? c.geom2 : -1;
      if (rigid >= 0) {
        const int other = rigid == c.geom1 ? c.geom2 : c.geom1;
        if (other == table_geom_) {
          table_hit = true;
        } else if (dirt_ && dirt_->is_object_geom(other)) {
          mj_contactForce(m, d, i, f);
          const double fn = std::max(0.0, f[0]);
          t.tool_object_force += fn;
          if (t.tool_object_geom < 0 || fn > strongest) {
            t.tool_object_geom = rigid, strongest = fn;
            hit_point = Eigen::Vector3d(c.pos[0], c.pos[1], c.pos[2]);
          }
        }
        continue;
      }
      const bool pad1 = c.geom1 == pad_geom_, pad2 = c.geom2 == pad_geom_;
      if (pad1 == pad2) continue;
      const int other = pad1 ? c.geom2 : c.geom1;
      if (!dirt_ || !dirt_->is_object_geom(other)) {
        // The pad on the table (or anything but the object): a collision, not cleaning.
        mj_contactForce(m, d, i, f);
        t.pad_off_object_force += std::max(0.0, f[0]);
        if (pad_other < 0) pad_other = other;
        continue;
      }
      mj_contactForce(m, d, i, f);
      if (f[0] <= 0) continue;
      // frame[0..2] points from geom1 to geom2: out of the object when the pad is geom2.
      Eigen::Vector3d n(c.frame[0], c.frame[1], c.frame[2]);
      if (pad1) n = -n;
      t.normal += f[0] * n;
      t.point += f[0] * Eigen::Vector3d(c.pos[0], c.pos[1], c.pos[2]);
      t.normal_force += f[0];
    }
    if (t.normal_force > 0) {
      t.contact = true;
      t.point /= t.normal_force;
      t.normal.normalize();
    }
    if (table_hit) ++collisions_.table_steps;
    if (table_hit || pad_other >= 0) ++collisions_.off_object_steps;
    if (pad_other >= 0) {
      ++collisions_.pad_off_object_steps;
      collisions_.max_pad_off_object_force = std::max(collisions_.max_pad_off_object_force, t.pad_off_object_force);
      if (collisions_.pad_first_time < 0) {
        collisions_.pad_first_time = t.time;
        const char* name = mj_id2name(m, mjOBJ_GEOM, pad_other);
        collisions_.pad_first_geom = name ? name : "(unnamed geom)";
      }
    }
    if (t.tool_object_geom >= 0) {
      ++collisions_.object_steps;
      collisions_.max_object_force = std::max(collisions_.max_object_force, t.tool_object_force);
      if (collisions_.first_time < 0) {
        collisions_.first_time = t.time;
        const char* name = mj_id2name(m, mjOBJ_GEOM, t.tool_object_geom);
        collisions_.first_geom = name ? name : "(unnamed tool geom)";
        collisions_.first_point = hit_point;
      }
    }
    truth_ = t;
    if (observer_) observer_();
  }

  CleaningWorldOptions options_;
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<MujocoRobot> robot_;
  std::unique_ptr<MujocoWrenchSensor> sensor_;
  std::unique_ptr<RayCastCamera<double>> camera_;
  std::unique_ptr<DirtModel<double>> dirt_;
  std::function<void()> observer_;
  [[nodiscard]] bool is_tool_geom(int g) const noexcept {
    return std::find(tool_geoms_.begin(), tool_geoms_.end(), g) != tool_geoms_.end();
  }

  ContactTruth truth_{};
  ToolCollisions collisions_{};
  std::vector<int> tool_geoms_;
  int pad_geom_ = -1, table_geom_ = -1;
};

}  // namespace tec::sim
