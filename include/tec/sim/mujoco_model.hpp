#pragma once
/// \file
/// MuJoCo ownership and the names of the shipped scene (opt-in module: include it only when
/// you link `tec::sim`, i.e. MuJoCo; nothing else in tec includes MuJoCo).
///
/// - `MujocoModel`: owns one `mjModel` and one `mjData` (RAII; non-copyable, movable; the raw
///   pointers stay the same across moves, so components holding `model()`/`data()` keep
///   working as long as some `MujocoModel` owns them). Load errors of MuJoCo's parser and
///   compiler become `tec::ParseError(file, "", message)`.
/// - `names`: every body/site/geom/joint/sensor name of data/scenes/panda_sponge.xml and of the
///   objects `scene.hpp` adds, as constants, so the camera, the dirt model and the pipeline
///   refer to them by name (`MujocoModel::id(mjOBJ_SITE, names::tool_site)`).
/// - `default_scenes_dir()`: the shipped scenes (data/scenes in the source tree,
///   share/tec/scenes when installed; the environment variable `TEC_SCENES_DIR` overrides).
///
/// **Frames and units of the shipped Panda** (data/scenes/panda_sponge.xml): SI units; the
/// world frame is the robot base; body "link<N>" is the modified-DH link frame N of
/// `tec::robot::panda_dh()`; the flange is 0.107 m along link7's z; the tool point (site
/// "tool_site") is 0.100 m further along the flange z (sensor 30 mm, holder, sponge at rest,
/// sphere pad of radius 15 mm; all of it on body "tool_mount" at the sensor face, which
/// `SceneOptions::tool_mount_angle` can turn); the table top is the plane z = 0 (x ∈ [−0.15, 1.05],
/// y ∈ [−0.6, 0.6]).
///
/// Geom groups (for `mj_ray`'s geomgroup filter): 0 environment (table, object), 1 robot
/// links, 2 tool (sensor housing, holder, camera body, pad). Collisions: the pad (geom "pad")
/// and the tool's rigid parts (`names::tool_colliders`: sensor housing, holder, camera body,
/// the flange end of link7) against environment geoms (contype/conaffinity bits, see the XML
/// header); a contact of a rigid part with the object is a collision (CleaningWorld counts it).
///
/// \code
/// tec::sim::MujocoModel sim = tec::sim::MujocoModel::from_file(tec::sim::panda_scene_path());
/// const int tool = sim.id(mjOBJ_SITE, tec::sim::names::tool_site);
/// mj_forward(sim.model(), sim.data());
/// \endcode

#include <tec/core/error.hpp>
#include <tec/core/file.hpp>

#include <mujoco/mujoco.h>

#include <array>
#include <cstdlib>
#include <string>
#include <utility>

namespace tec::sim {

/// Names in the shipped scene and in composed scenes (scene.hpp).
namespace names {
inline constexpr const char* home_key = "home";           ///< keyframe: tec::robot::panda_ready_pose()
inline constexpr std::array<const char*, 7> joints{"joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"};
inline constexpr std::array<const char*, 7> motors{"motor1", "motor2", "motor3", "motor4", "motor5", "motor6", "motor7"};
inline constexpr std::array<const char*, 8> links{"link0", "link1", "link2", "link3", "link4", "link5", "link6", "link7"};
inline constexpr const char* flange_site = "flange";      ///< on link7, 0.107 m along z
inline constexpr const char* ft_body = "ft_sensor";       ///< the F/T sensor body (tool sub-tree root)
inline constexpr const char* ft_site = "ft_site";         ///< sensor frame (= flange frame)
inline constexpr const char* ft_force = "ft_force";       ///< <force> sensor at ft_site
inline constexpr const char* ft_torque = "ft_torque";     ///< <torque> sensor at ft_site
inline constexpr const char* tool_mount = "tool_mount";   ///< body at the sensor face holding the tool
inline constexpr const char* tool_site = "tool_site";     ///< tool point, fixed on the tool mount
inline constexpr const char* wrist_camera = "wrist_camera";  ///< +z view direction, +x right, +y down
inline constexpr const char* sponge_body = "sponge";      ///< the pad's body (moves along the tool axis)
inline constexpr const char* sponge_joint = "sponge";     ///< slide joint, qpos < 0 = compressed
inline constexpr const char* sponge_holder_geom = "sponge_holder";  ///< cylinder on the mount, the sponge at its end
inline constexpr const char* pad_geom = "pad";            ///< sphere, radius 15 mm, the only robot collider
/// The tool's rigid geoms that collide with the environment besides the pad: any contact of
/// theirs with the object is a collision, not cleaning.
inline constexpr std::array<const char*, 4> tool_colliders{"ft_housing", "sponge_holder", "camera_body", "link7_flange"};
inline constexpr const char* pad_site = "pad_site";       ///< pad contact face centre (moves)
inline constexpr const char* table_geom = "table";        ///< box, top face z = 0
inline constexpr const char* object_body = "object";      ///< mocap body of the kitchenware (scene.hpp)
inline constexpr const char* object_geom_prefix = "object_";  ///< object geoms: object_0, object_1, …
}  // namespace names

/// Geom groups and collision bits of the shipped scenes (see the file docs).
inline constexpr int environment_group = 0;
inline constexpr int robot_group = 1;
inline constexpr int tool_group = 2;
inline constexpr int environment_contype = 2;  ///< environment geoms: contype 2, conaffinity 0
inline constexpr int pad_conaffinity = 2;      ///< the pad: contype 0, conaffinity 2

/// The folder of the shipped MJCF scenes: `$TEC_SCENES_DIR` if set, else the path compiled in
/// by CMake (tec::sim's TEC_SIM_SCENES_DIR), else throws tec::Error.
[[nodiscard]] inline std::string default_scenes_dir() {
  if (const char* env = std::getenv("TEC_SCENES_DIR"); env != nullptr && *env != '\0') return env;
#ifdef TEC_SIM_SCENES_DIR
  return TEC_SIM_SCENES_DIR;
#else
  throw RuntimeError("tec::sim::default_scenes_dir: no scenes folder known (set TEC_SCENES_DIR or link tec::sim)");
#endif
}

/// data/scenes/panda_sponge.xml: the Panda with F/T sensor and sponge on a table.
[[nodiscard]] inline std::string panda_scene_path() { return default_scenes_dir() + "/panda_sponge.xml"; }

/// Owns an mjModel and its mjData (see the file docs).
class MujocoModel {
 public:
  /// Loads an MJCF file; throws FileError (file and reason) when it cannot be opened,
  /// ParseError(file, "", MuJoCo's message) when it does not load.
  [[nodiscard]] static MujocoModel from_file(const std::string& path) {
    // MuJoCo's own message for a missing file does not say why; name the reason first.
    if (const auto why = tec::detail::reading_obstacle(path)) throw FileError("MujocoModel::from_file", path, "for reading", why);
    std::array<char, 1024> err{};
    mjModel* m = mj_loadXML(path.c_str(), nullptr, err.data(), static_cast<int>(err.size()));
    if (m == nullptr) throw ParseError(path, "", std::string("MuJoCo cannot load it: ") + err.data());
    mjData* d = mj_makeData(m);
    if (d == nullptr) {
      mj_deleteModel(m);
      throw RuntimeError("tec::sim::MujocoModel: mj_makeData failed for " + path);
    }
    MujocoModel out(m, d);
    out.reset();
    return out;
  }
  /// Takes ownership of a model and its data (both non-null, d made for m).
  MujocoModel(mjModel* m, mjData* d) : m_(m), d_(d) {
    if (m_ == nullptr || d_ == nullptr) {
      if (d_) mj_deleteData(d_);
      if (m_) mj_deleteModel(m_);
      throw InvalidArgument("tec::sim::MujocoModel: null mjModel or mjData");
    }
  }
  MujocoModel(const MujocoModel&) = delete;
  MujocoModel& operator=(const MujocoModel&) = delete;
  MujocoModel(MujocoModel&& o) noexcept : m_(std::exchange(o.m_, nullptr)), d_(std::exchange(o.d_, nullptr)) {}
  MujocoModel& operator=(MujocoModel&& o) noexcept {
    if (this != &o) {
      release();
      m_ = std::exchange(o.m_, nullptr);
      d_ = std::exchange(o.d_, nullptr);
    }
    return *this;
  }
  ~MujocoModel() { release(); }

  [[nodiscard]] mjModel* model() const noexcept { return m_; }
  [[nodiscard]] mjData* data() const noexcept { return d_; }
  [[nodiscard]] bool valid() const noexcept { return m_ != nullptr && d_ != nullptr; }

  /// Id of a named element; throws InvalidArgument naming it when the model has none.
  [[nodiscard]] int id(mjtObj type, const char* name) const {
    const int i = mj_name2id(m_, type, name);
    if (i < 0) throw InvalidArgument(std::string("tec::sim: the model has no ") + mju_type2Str(type) + " named '" + name + "'");
    return i;
  }
  /// Id or −1.
  [[nodiscard]] int find(mjtObj type, const char* name) const noexcept { return mj_name2id(m_, type, name); }

  /// Resets the data to keyframe `key` (if the model has it, else to qpos0) and runs
  /// mj_forward, so every derived quantity (kinematics, contacts, sensors) is valid.
  void reset(const char* key = names::home_key) {
    const int k = mj_name2id(m_, mjOBJ_KEY, key);
    if (k >= 0)
      mj_resetDataKeyframe(m_, d_, k);
    else
      mj_resetData(m_, d_);
    mj_forward(m_, d_);
  }

 private:
  void release() noexcept {
    if (d_) mj_deleteData(d_);
    if (m_) mj_deleteModel(m_);
    d_ = nullptr;
    m_ = nullptr;
  }
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
};

}  // namespace tec::sim
