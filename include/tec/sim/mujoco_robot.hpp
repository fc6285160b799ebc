#pragma once
/// \file
/// The MuJoCo adapter (opt-in: needs `tec::sim`): `MujocoRobot` models `hw::ReadWriteRobot`
/// for the shipped Panda (data/scenes/panda_sponge.xml or any scene that includes it), and
/// `MujocoWrenchSensor` models `hw::WrenchSensor` from the F/T sensor sites.
///
/// ## MujocoRobot: the library-driven loop at 1 kHz
/// - `read(state)`: q, q̇ of joint1..7, `tau_measured` = the motor torques applied in the last
///   step (`qfrc_actuator`, after ctrlrange clamping; 0 before the first step),
///   `tau_gravity` = g(q), `time` = mjData::time, `period` = time since the previous read
///   (0 on the first), `sequence` +1 per read. All at the current state (after the last step).
/// - `write(command)`: `ctrl` ← command.tau (the motors clamp at τ_max = 87/12 Nm, MuJoCo's
///   ctrlrange; a non-finite entry is sent as 0), then one physics step (timestep of the
///   model, 1 ms). Returns false if MuJoCo reports a bad acceleration or the state turns
///   non-finite (MuJoCo resets its data then; the loop must stop).
/// - `commands_include_gravity = true`: unlike libfranka (which adds gravity itself and whose
///   commanded torques exclude it), the simulated motors produce exactly the commanded
///   torque, so `hw::run()` adds `tau_gravity` through `tau_offset`. With that, a law written
///   for libfranka (τ = Jᵀ(…) + coriolis-free terms) behaves the same on both.
///
/// **Gravity torque.** g(q) = Σ_b J_b(q)ᵀ m_b (−g⃗) over every body b (links, sensor, sponge
/// pad: everything distal to each joint), J_b the 3×nv Jacobian of b's centre of mass
/// (`mj_jacBodyCom`), g⃗ = model gravity, restricted to the 7 arm dofs. Exact: equals
/// `qfrc_bias` at q̇ = 0 (tests). MuJoCo 2.2.2 has no gravcomp; this is the same number.
/// `coriolis()` = qfrc_bias − g(q) (the C(q, q̇) q̇ of libfranka's `coriolis`), `mass_matrix()`
/// = the arm block of `mj_fullM` (includes the joint armature: the simulated rotor inertia).
/// The sponge's slide dof is passive (spring/damper), not commanded.
///
/// **Stepping order.** write = { ctrl; mj_step2; after-step hook; mj_step1 }: after a write
/// mjData holds positions/velocities/kinematics/contacts at the new state, while the
/// acceleration-stage results (`efc_force`, the force/torque sensors) belong to the step just
/// taken (its start state). The hook runs between the two, where `d->contact` and
/// `efc_force` (and so `mj_contactForce`) are consistent with each other: the place for a
/// dirt model. It must not allocate if the loop is to stay allocation-free; it may read
/// anything, and must not change qpos/qvel. Euler integration (implicit joint damping);
/// RK4 cannot be split this way.
///
/// `tau_measured` plays the role of libfranka's `tau_J` (it includes the gravity part);
/// `tau_gravity`, `coriolis()` and `mass_matrix()` play `franka::Model::gravity/coriolis/
/// mass` (mass with the simulated rotor inertia, joint armature 0.1 kg m²). Joint damping
/// 0.5 Nms/rad stands in for friction. Contacts: only the pad collides (sphere r = 15 mm,
/// friction 0.4, condim 3, solref 0.005 s).
///
/// **For a control law.** Call `law.reset(state.tau_gravity)` (or pass the first sample's
/// gravity to the rate limiter) before the first tick: `LineImpedanceController`'s torque
/// rate limit starts from zero otherwise, and the arm sags for the ~30 ticks it needs to
/// reach the gravity torque. With this sponge (k = 2000 N/m), the paper's wrench-PID
/// Kd = 0.5 s makes the force loop chatter on the 1000 Nm/s rate limit (Kd·k = 1000 Ns/m of
/// force-derivative damping against the 1 ms sensor delay: RMS error ≈ 0.6 N at 5 N);
/// Kd = 0.1 s gives ≈ 0.04 N (tests/sim/closed_loop_test.cpp).
///
/// Real time: `real_time_factor()` = simulated seconds / wall seconds spent inside write()
/// (options.measure_time); `options.pace = true` sleeps so the simulation runs no faster
/// than real time (for a viewer or hardware-in-the-loop).
///
/// ## MujocoWrenchSensor
/// MuJoCo's <force>/<torque> sensors at "ft_site" give the force f_s and torque τ_s that the
/// parent (link7) exerts on the tool sub-tree, in the site frame, about the site origin
/// (measured: hanging, R f_s = −m_sub g⃗, i.e. +m g upward). With R, p the site's rotation and
/// position, c and m the tool sub-tree's centre of mass and mass (sensor, holder, camera,
/// sponge pad; `subtree_com`, `body_subtreemass`), the wrench the tool exerts ON the
/// environment (tec's convention, control::MeasuredWrench) is, quasi-statically,
///   f_env = R f_s + m g⃗,   τ_env(p) = R τ_s + (c − p) × m g⃗,
///   τ_env(t) = τ_env(p) + (p − t) × f_env           (moved to the tool point t),
/// expressed in the tool frame ([τ; f] = [R_tᵀ τ_env(t); R_tᵀ f_env]). The weight terms are
/// the known-mass compensation (options.compensate_weight, on by default; a real sensor
/// needs the tool's mass and CoM from a calibration). The tool's own acceleration (m a) is
/// not removed, as on the real sensor. `tare()` stores the current reading as a bias that is
/// subtracted from then on. Pressing the pad along the tool +z onto a surface reads f_z > 0.
/// Samples come from the acceleration stage of the last step: `stamp` = time at the start of
/// that step (one period behind `MujocoRobot::read`'s time; age ≈ 1 ms, as a real sensor's
/// latency), `sequence` = number of steps taken (a new sample per step).
///
/// Robustness injection (seeded, tec::Random): white noise on force and torque, a constant
/// bias, drop-outs (read returns false, the sample is not delivered), `set_fault(true)`
/// (valid = false).
///
/// \code
/// tec::sim::Scene scene(tec::sim::SceneOptions{});          // scene.hpp: Panda + table + plate
/// tec::sim::MujocoRobot robot(scene.sim());
/// tec::sim::MujocoWrenchSensor sensor(robot);
/// auto chain = tec::robot::panda<double>(robot.flange_M_tool());
/// tec::control::LineImpedanceController<double, 7> ctrl(chain);
/// auto law = [&](const tec::hw::RobotState<double, 7>& s, tec::hw::TorqueCommand<double, 7>& c) {
///   tec::hw::WrenchSample<double> w;
///   sensor.read(w);
///   ctrl.step(s.q, s.dq, target_line, tec::control::measured_wrench(w, s.time), s.period, c.tau, s.tau_offset);
/// };
/// tec::hw::run(robot, law, {.max_ticks = 2000});
/// \endcode
/// Lifetime: the `MujocoModel` (or Scene) must outlive the robot and sensor, which keep its
/// mjModel*/mjData*. Per tick: no allocation, no throw (set-up throws InvalidArgument when a
/// name of the shipped scene is missing).

#include <tec/cga/motor.hpp>
#include <tec/cloud/sampling.hpp>
#include <tec/core/error.hpp>
#include <tec/hw/concepts.hpp>
#include <tec/sim/mujoco_model.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <mujoco/mujoco.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace tec::sim {

/// Settings of MujocoRobot.
struct MujocoRobotOptions {
  bool reset_to_home = true;  ///< reset to keyframe "home" at construction (else keep the data)
  bool measure_time = true;   ///< accumulate wall time in write() for real_time_factor()
  bool pace = false;          ///< sleep in write() so simulated time never runs ahead of wall time
};

namespace detail {
inline Eigen::Matrix3d mat3(const mjtNum* xmat) {
  Eigen::Matrix3d r;
  r << xmat[0], xmat[1], xmat[2], xmat[3], xmat[4], xmat[5], xmat[6], xmat[7], xmat[8];
  return r;
}
inline Eigen::Vector3d vec3(const mjtNum* v) { return Eigen::Vector3d(v[0], v[1], v[2]); }
inline Eigen::Isometry3d site_pose(const mjData* d, int site) {
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.linear() = mat3(d->site_xmat + 9 * site);
  x.translation() = vec3(d->site_xpos + 3 * site);
  return x;
}
}  // namespace detail

/// The simulated Panda, see the file docs.
class MujocoRobot {
 public:
  using Scalar = double;
  static constexpr int dof = 7;
  static constexpr bool commands_include_gravity = true;
  using Vector = Eigen::Matrix<double, 7, 1>;
  using Matrix = Eigen::Matrix<double, 7, 7>;
  using Jacobian = Eigen::Matrix<double, 6, 7>;

  explicit MujocoRobot(MujocoModel& sim, const MujocoRobotOptions& options = {}) : m_(sim.model()), d_(sim.data()), options_(options) {
    if (!sim.valid()) throw InvalidArgument("tec::sim::MujocoRobot: the MujocoModel owns no model");
    for (int i = 0; i < dof; ++i) {
      const int j = sim.id(mjOBJ_JOINT, names::joints[static_cast<std::size_t>(i)]);
      if (m_->jnt_type[j] != mjJNT_HINGE) throw InvalidArgument(std::string("tec::sim::MujocoRobot: ") + names::joints[static_cast<std::size_t>(i)] + " is not a hinge");
      qadr_[static_cast<std::size_t>(i)] = m_->jnt_qposadr[j];
      vadr_[static_cast<std::size_t>(i)] = m_->jnt_dofadr[j];
      const int a = sim.id(mjOBJ_ACTUATOR, names::motors[static_cast<std::size_t>(i)]);
      aadr_[static_cast<std::size_t>(i)] = a;
    }
    flange_site_ = sim.id(mjOBJ_SITE, names::flange_site);
    tool_site_ = sim.id(mjOBJ_SITE, names::tool_site);
    sponge_qadr_ = -1;
    if (const int s = sim.find(mjOBJ_JOINT, names::sponge_joint); s >= 0) sponge_qadr_ = m_->jnt_qposadr[s];
    for (int b = 1; b < m_->nbody; ++b)
      if (m_->body_mass[b] > 0 && m_->body_weldid[b] != 0) massive_.push_back(b);  // welded to the world: no torque
    jac_.assign(static_cast<std::size_t>(3 * m_->nv), 0.0);
    jacr_.assign(static_cast<std::size_t>(3 * m_->nv), 0.0);
    full_m_.assign(static_cast<std::size_t>(m_->nv * m_->nv), 0.0);
    if (options_.reset_to_home) sim.reset(names::home_key);
    settle_sensors();
    // flange → tool point, from the model itself (one source of truth: the XML).
    const Eigen::Isometry3d world_T_flange = detail::site_pose(d_, flange_site_);
    const Eigen::Isometry3d world_T_tool = detail::site_pose(d_, tool_site_);
    Eigen::Isometry3d flange_T_tool = world_T_flange.inverse() * world_T_tool;
    // Orthonormalise (round-off in xmat; the rotation is the tool mount's turn, identity by default).
    flange_T_tool.linear() = Eigen::Quaterniond(flange_T_tool.linear()).normalized().toRotationMatrix();
    flange_T_tool_ = flange_T_tool;
    last_read_time_ = d_->time;
  }

  [[nodiscard]] Index joint_count() const noexcept { return dof; }

  /// The current state (see the file docs). Always true.
  bool read(hw::RobotState<double, 7>& s) noexcept {
    for (int i = 0; i < dof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      s.q(i) = d_->qpos[qadr_[k]];
      s.dq(i) = d_->qvel[vadr_[k]];
      s.tau_measured(i) = d_->qfrc_actuator[vadr_[k]];
    }
    gravity_torque(s.tau_gravity);
    s.time = d_->time;
    s.period = reads_ == 0 ? 0.0 : d_->time - last_read_time_;
    s.sequence = reads_;
    last_read_time_ = d_->time;
    ++reads_;
    return true;
  }

  /// Torques → ctrl, one step (see the file docs).
  bool write(const hw::TorqueCommand<double, 7>& c) noexcept {
    const auto t0 = options_.measure_time || options_.pace ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
    for (int i = 0; i < dof; ++i) {
      const double t = c.tau(i);
      d_->ctrl[aadr_[static_cast<std::size_t>(i)]] = std::isfinite(t) ? t : 0.0;
    }
    const int bad_before = d_->warning[mjWARN_BADQACC].number;
    mj_step2(m_, d_);
    ++steps_;
    if (after_step_) after_step_();
    mj_step1(m_, d_);
    bool ok = d_->warning[mjWARN_BADQACC].number == bad_before;
    for (int i = 0; i < m_->nq && ok; ++i) ok = std::isfinite(d_->qpos[i]);
    if (options_.measure_time || options_.pace) {
      if (options_.pace) {
        if (steps_ == 1) pace_start_ = t0;
        const auto due = pace_start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                          std::chrono::duration<double>(static_cast<double>(steps_) * m_->opt.timestep));
        std::this_thread::sleep_until(due);
      }
      wall_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      simulated_ += m_->opt.timestep;
    }
    return ok;
  }

  /// g(q) for the current state (the arm dofs), see the file docs. No allocation.
  void gravity_torque(Vector& tau) noexcept {
    tau.setZero();
    const mjtNum* g = m_->opt.gravity;
    const int nv = m_->nv;
    for (const int b : massive_) {
      mj_jacBodyCom(m_, d_, jac_.data(), nullptr, b);
      const double mass = m_->body_mass[b];
      for (int i = 0; i < dof; ++i) {
        const int c = vadr_[static_cast<std::size_t>(i)];
        tau(i) -= mass * (jac_[static_cast<std::size_t>(c)] * g[0] + jac_[static_cast<std::size_t>(nv + c)] * g[1] +
                          jac_[static_cast<std::size_t>(2 * nv + c)] * g[2]);
      }
    }
  }
  /// C(q, q̇) q̇ = qfrc_bias − g(q) on the arm dofs.
  void coriolis(Vector& tau) noexcept {
    gravity_torque(tau);
    for (int i = 0; i < dof; ++i) tau(i) = d_->qfrc_bias[vadr_[static_cast<std::size_t>(i)]] - tau(i);
  }
  /// The arm block of the joint-space inertia (mj_fullM; with armature).
  void mass_matrix(Matrix& mass) noexcept {
    mj_fullM(m_, full_m_.data(), d_->qM);
    for (int i = 0; i < dof; ++i)
      for (int j = 0; j < dof; ++j)
        mass(i, j) = full_m_[static_cast<std::size_t>(vadr_[static_cast<std::size_t>(i)] * m_->nv + vadr_[static_cast<std::size_t>(j)])];
  }
  /// Jacobian of a site, twists [ω; v] in world axes, v the velocity of the site's origin
  /// (mj_jacSite), on the arm dofs. Default: the tool site.
  void site_jacobian(Jacobian& j, int site = -1) noexcept {
    if (site < 0) site = tool_site_;
    mj_jacSite(m_, d_, jac_.data(), jacr_.data(), site);
    const int nv = m_->nv;
    for (int i = 0; i < dof; ++i) {
      const auto c = static_cast<std::size_t>(vadr_[static_cast<std::size_t>(i)]);
      for (int r = 0; r < 3; ++r) {
        j(r, i) = jacr_[static_cast<std::size_t>(r * nv) + c];
        j(3 + r, i) = jac_[static_cast<std::size_t>(r * nv) + c];
      }
    }
  }

  /// Sets q, q̇ (arm) and recomputes every position/velocity quantity (mj_forward). Set-up
  /// and tests only; the sponge and the time are kept.
  void set_state(const Vector& q, const Vector& dq = Vector::Zero()) noexcept {
    for (int i = 0; i < dof; ++i) {
      d_->qpos[qadr_[static_cast<std::size_t>(i)]] = q(i);
      d_->qvel[vadr_[static_cast<std::size_t>(i)]] = dq(i);
    }
    settle_sensors();
  }

  /// ctrl ← g(q) and mj_forward: the acceleration-stage quantities (the F/T sensor) then
  /// describe an arm held still at the current state instead of one falling with the last
  /// command. Called at construction and by set_state.
  void settle_sensors() noexcept {
    mj_forward(m_, d_);
    Vector g;
    gravity_torque(g);
    for (int i = 0; i < dof; ++i) d_->ctrl[aadr_[static_cast<std::size_t>(i)]] = g(i);
    mj_forward(m_, d_);
  }

  /// Called after each physics step, see the file docs (empty function: none).
  void set_after_step(std::function<void()> hook) { after_step_ = std::move(hook); }

  /// Pose of the tool point (site "tool_site") and of the flange, world frame, now.
  [[nodiscard]] Eigen::Isometry3d world_T_tool() const noexcept { return detail::site_pose(d_, tool_site_); }
  [[nodiscard]] Eigen::Isometry3d world_T_flange() const noexcept { return detail::site_pose(d_, flange_site_); }
  /// flange → tool point, read from the model (what `tec::robot::panda(flange_M_tool)` needs).
  [[nodiscard]] const Eigen::Isometry3d& flange_T_tool() const noexcept { return flange_T_tool_; }
  [[nodiscard]] cga::Motor<double> flange_M_tool() const { return cga::Motor<double>::from_isometry(flange_T_tool_); }
  /// Sponge compression (m, ≥ 0 when pressed): −qpos of the slide joint (0 without one).
  [[nodiscard]] double sponge_compression() const noexcept { return sponge_qadr_ < 0 ? 0.0 : -d_->qpos[sponge_qadr_]; }

  [[nodiscard]] double time() const noexcept { return d_->time; }
  [[nodiscard]] double period() const noexcept { return m_->opt.timestep; }
  [[nodiscard]] std::uint64_t steps() const noexcept { return steps_; }
  /// Simulated seconds per wall second spent in write() (0 before any timed step).
  [[nodiscard]] double real_time_factor() const noexcept { return wall_ > 0 ? simulated_ / wall_ : 0.0; }
  void reset_timing() noexcept { wall_ = simulated_ = 0; }

  [[nodiscard]] const mjModel* model() const noexcept { return m_; }
  [[nodiscard]] mjData* data() const noexcept { return d_; }
  [[nodiscard]] int tool_site() const noexcept { return tool_site_; }
  [[nodiscard]] int flange_site() const noexcept { return flange_site_; }
  /// qvel/qfrc index of arm joint i (0-based), qpos index, actuator id.
  [[nodiscard]] int dof_address(int i) const noexcept { return vadr_[static_cast<std::size_t>(i)]; }
  [[nodiscard]] int qpos_address(int i) const noexcept { return qadr_[static_cast<std::size_t>(i)]; }
  [[nodiscard]] int actuator(int i) const noexcept { return aadr_[static_cast<std::size_t>(i)]; }

 private:
  const mjModel* m_;
  mjData* d_;
  MujocoRobotOptions options_;
  std::array<int, 7> qadr_{}, vadr_{}, aadr_{};
  int flange_site_ = -1, tool_site_ = -1, sponge_qadr_ = -1;
  std::vector<int> massive_;
  std::vector<mjtNum> jac_, jacr_, full_m_;
  Eigen::Isometry3d flange_T_tool_ = Eigen::Isometry3d::Identity();
  std::function<void()> after_step_;
  std::uint64_t reads_ = 0, steps_ = 0;
  double last_read_time_ = 0, wall_ = 0, simulated_ = 0;
  std::chrono::steady_clock::time_point pace_start_{};
};

static_assert(hw::ReadWriteRobot<MujocoRobot>, "MujocoRobot must model tec::hw::ReadWriteRobot");

/// Fault injection of MujocoWrenchSensor (all off by default).
struct WrenchSensorNoise {
  double force_sigma = 0;   ///< N, white Gaussian noise per axis
  double torque_sigma = 0;  ///< Nm
  Eigen::Matrix<double, 6, 1> bias = Eigen::Matrix<double, 6, 1>::Zero();  ///< added [τ; f], tool frame
  /// Per second of simulated time: the bias at time t is bias + bias_drift · t (a reading that
  /// drifts with temperature; [Nm/s; N/s], tool frame). Only a tare in free air removes it.
  Eigen::Matrix<double, 6, 1> bias_drift = Eigen::Matrix<double, 6, 1>::Zero();
  double drop_probability = 0;  ///< per sample: read() returns false, nothing delivered
  std::uint64_t seed = 1;
};

/// Settings of MujocoWrenchSensor.
struct WrenchSensorOptions {
  bool compensate_weight = true;  ///< remove the tool sub-tree's weight (known mass and CoM)
  WrenchSensorNoise noise{};
};

/// The wrist F/T sensor, see the file docs.
class MujocoWrenchSensor {
 public:
  using Scalar = double;
  using Vector6 = Eigen::Matrix<double, 6, 1>;

  MujocoWrenchSensor(const MujocoRobot& robot, const WrenchSensorOptions& options = {})
      : m_(robot.model()), d_(robot.data()), robot_(&robot), options_(options), rng_(options.noise.seed) {
    site_ = mj_name2id(m_, mjOBJ_SITE, names::ft_site);
    const int fs = mj_name2id(m_, mjOBJ_SENSOR, names::ft_force), ts = mj_name2id(m_, mjOBJ_SENSOR, names::ft_torque);
    if (site_ < 0 || fs < 0 || ts < 0)
      throw InvalidArgument("tec::sim::MujocoWrenchSensor: the model needs site 'ft_site' and sensors 'ft_force', 'ft_torque'");
    if (m_->sensor_type[fs] != mjSENS_FORCE || m_->sensor_type[ts] != mjSENS_TORQUE || m_->sensor_objid[fs] != site_ ||
        m_->sensor_objid[ts] != site_)
      throw InvalidArgument("tec::sim::MujocoWrenchSensor: 'ft_force'/'ft_torque' must be force/torque sensors at 'ft_site'");
    force_adr_ = m_->sensor_adr[fs];
    torque_adr_ = m_->sensor_adr[ts];
    body_ = m_->site_bodyid[site_];
    if (!(options.noise.force_sigma >= 0 && options.noise.torque_sigma >= 0 && options.noise.drop_probability >= 0 &&
          options.noise.drop_probability <= 1) || !options.noise.bias.allFinite() || !options.noise.bias_drift.allFinite())
      throw InvalidArgument("tec::sim::MujocoWrenchSensor: noise sigmas must be >= 0, drop_probability in [0, 1], bias and "
                            "bias_drift finite");
  }

  /// The latest sample (see the file docs): false when it is dropped (w untouched).
  bool read(hw::WrenchSample<double>& w) noexcept {
    const std::uint64_t seq = robot_->steps();
    if (seq != last_seq_ || !have_) {
      // A new physics sample: roll the fault injection once per sample.
      last_seq_ = seq;
      have_ = true;
      dropped_ = options_.noise.drop_probability > 0 && rng_.uniform<double>() < options_.noise.drop_probability;
      noise_.setZero();
      if (options_.noise.torque_sigma > 0)
        for (int i = 0; i < 3; ++i) noise_(i) = options_.noise.torque_sigma * rng_.normal<double>();
      if (options_.noise.force_sigma > 0)
        for (int i = 3; i < 6; ++i) noise_(i) = options_.noise.force_sigma * rng_.normal<double>();
    }
    if (dropped_) return false;
    w.wrench = true_wrench() - tare_ + options_.noise.bias + d_->time * options_.noise.bias_drift + noise_;
    w.frame = WrenchFrame::tool;
    w.stamp = seq == 0 ? d_->time : d_->time - m_->opt.timestep;
    w.sequence = seq;
    w.valid = !fault_;
    return true;
  }

  /// The noise-free wrench [τ; f] (tool frame, at the tool point, weight removed if so
  /// configured, before tare) from the current sensor data.
  [[nodiscard]] Vector6 true_wrench() const noexcept {
    const Eigen::Matrix3d r = detail::mat3(d_->site_xmat + 9 * site_);
    const Eigen::Vector3d p = detail::vec3(d_->site_xpos + 3 * site_);
    Eigen::Vector3d f = r * detail::vec3(d_->sensordata + force_adr_);
    Eigen::Vector3d tau = r * detail::vec3(d_->sensordata + torque_adr_);
    if (options_.compensate_weight) {
      const Eigen::Vector3d weight = m_->body_subtreemass[body_] * detail::vec3(m_->opt.gravity);
      f += weight;
      tau += (detail::vec3(d_->subtree_com + 3 * body_) - p).cross(weight);
    }
    const Eigen::Isometry3d tool = detail::site_pose(d_, robot_->tool_site());
    tau += (p - tool.translation()).cross(f);
    Vector6 out;
    out.head<3>() = tool.linear().transpose() * tau;
    out.tail<3>() = tool.linear().transpose() * f;
    return out;
  }

  /// Stores the current noise-free reading as the bias subtracted from now on.
  void tare() noexcept { tare_ = true_wrench(); }
  void clear_tare() noexcept { tare_.setZero(); }
  [[nodiscard]] const Vector6& tare_bias() const noexcept { return tare_; }
  /// Simulates a sensor error: samples are delivered with valid = false while set.
  void set_fault(bool on) noexcept { fault_ = on; }
  /// Change the fault injection between ticks.
  void set_noise(const WrenchSensorNoise& n) noexcept {
    options_.noise = n;
    rng_ = Random(n.seed);
  }
  [[nodiscard]] const WrenchSensorOptions& options() const noexcept { return options_; }

 private:
  const mjModel* m_;
  const mjData* d_;
  const MujocoRobot* robot_;
  WrenchSensorOptions options_;
  Random rng_;
  int site_ = -1, body_ = -1, force_adr_ = -1, torque_adr_ = -1;
  std::uint64_t last_seq_ = 0;
  bool have_ = false, dropped_ = false, fault_ = false;
  Vector6 tare_ = Vector6::Zero(), noise_ = Vector6::Zero();
};

static_assert(hw::WrenchSensor<MujocoWrenchSensor>, "MujocoWrenchSensor must model tec::hw::WrenchSensor");

}  // namespace tec::sim
