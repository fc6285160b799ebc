#pragma once
/// \file
/// The task-space impedance law of §IV-B3 (Eq. 47) with line tracking (Eqs. 35-38), damping
/// (Eq. 46), the wrench PID (Eqs. 39-41), a null-space posture term and the safety limits of
/// safety.hpp: one control tick, a function of the robot state (q, q̇), the target line and the
/// measured wrench, plus the controller's own state (PID, previous torque, latched fault).
///
/// **The law.** With M = world_M_tool(q), J = tool_J_q(q) (Eqs. 42-45, twists [ω; v] in the
/// tool frame) and every wrench [τ; f] in the tool frame:
///   V   = log(motor_between_lines(L_ee, L_t))             (Eqs. 35-37, line_tracking.hpp)
///   W_L = K_L ⊙ V                                          (Eq. 38, see line_tracking.hpp)
///   W_V = J q̇                                              (Eq. 46, the tool's body twist)
///   W_C = PID(W_d − M̃ W_m M)                               (Eqs. 39-41, wrench_pid.hpp)
///   τ   = Jᵀ (W_L − D_V ⊙ W_V + W_C + W_ff) + τ_null + τ_limits + τ_offset   (Eq. 47)
/// (W_ff: an optional feed-forward wrench, zero unless set; see `set_feedforward_wrench`.)
/// With `force_damping` D_f > 0, W_C also gets −D_f S W_V while the force loop is on: the
/// damping a force derivative Kd ḟ gives on a contact of stiffness k (≈ Kd k v), taken from
/// J q̇ instead of the sensor, whose derivative carries the pad's ringing and the noise
/// (docs/closed-loop.md, "Force loop"). Off by default, as the paper.
/// Sign: the paper writes τ = −J_eeᵀ·(…) with the geometric-algebra inner product, whose
/// bivector pairing is V·W = −(ω·τ + v·f); with the Euclidean pairing of Vector6 the minus
/// disappears. Checks in tests/control: zero error → zero task wrench; each line-error
/// component is reduced by the torque; the force loop converges on a spring wall; pushing
/// along the line changes no line error.
///
/// **Gains** (defaults are the paper's): K_L = diag(30, 30, 30, 750, 750, 300) on
/// [ωx ωy ωz vx vy vz] of the error twist (Nm/rad, N/m), D_V = diag(10, 10, 10, 150, 150, 50)
/// on the tool twist (Nms/rad, Ns/m). The line error has ωz = vz = 0 (file docs of
/// line_tracking.hpp), so K_L's z entries never act; D_V's z entries do. The PID acts on f_z
/// only (the force along the tool axis) with Kp = 0.5, Ki = 5 /s, Kd = 0.5 s, and the desired
/// wrench W_d = (0, 0, 0, 0, 0, 5 N): the tool presses with 5 N along its +z (the paper gives
/// no value; set `desired_wrench`).
///
/// **Target line.** By default (`target_orientation = LineTarget::outward_normal`) the
/// target is an outward surface normal line, as `Explorer` emits it: the tool's +z is driven
/// to the line's −direction, into the surface (line_tracking.hpp, "Orientation").
///
/// **Null space.** A 7-DoF arm under a 6-D task keeps a 1-D self-motion (and the line task
/// leaves rotation about the tool axis to damping only). tec adds the posture torque
/// τ₀ = K_n (q_rest − q) − D_n q̇ through the *static* projector
///   τ_null = (I − Jᵀ (J Jᵀ + λ² I)⁻¹ J) τ₀,
/// which removes the part of τ₀ that produces a tool wrench (Jᵀ w) exactly when λ = 0. Why not
/// the dynamically consistent projector (Khatib's, with J̄ = M⁻¹ Jᵀ (J M⁻¹ Jᵀ)⁻¹): it needs an
/// accurate M(q) every tick, which not every adapter has (libfranka's model does, a
/// kinematic simulator does not), and with the small posture gains used (5 Nm/rad, 0.5 Nms/rad)
/// the residual task acceleration it leaves is small. λ = 0.001 keeps the projector bounded
/// near singularities. q_rest defaults to the chain's `rest_pose()` (the middle of the joint
/// range unless the model sets one, as `ur5()` does).
///
/// Per tick: FK + 2 Jacobians + line error + 6×6 LDLT; no allocation (the workspace is
/// preallocated at construction, also for `Eigen::Dynamic`), no throw.
///
/// \code
/// auto chain = tec::robot::panda<double>(flange_M_tool);
/// tec::control::LineImpedanceController<double, 7> ctrl(chain);
/// tec::control::MeasuredWrench<double> w;   // from the F/T sensor: tool frame, age, valid
/// // or, from an hw::WrenchSensor's sample: w = tec::control::measured_wrench(sample, state.time);
/// Eigen::Matrix<double, 7, 1> tau;
/// auto status = ctrl.step(q, dq, target_line, w, 0.001, tau);
/// \endcode

#include <tec/cga/motor.hpp>
#include <tec/cga/primitives.hpp>
#include <tec/cga/twist.hpp>
#include <tec/control/line_tracking.hpp>
#include <tec/control/safety.hpp>
#include <tec/control/wrench_pid.hpp>
#include <tec/core/wrench.hpp>
#include <tec/robot/serial_chain.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <cmath>
#include <concepts>
#include <optional>
#include <type_traits>

namespace tec::control {

/// A measured wrench [τ; f]: the wrench the tool exerts ON the environment (pressing the
/// sponge along tool +z reads f_z > 0). Adapters convert their sensor's convention.
template <RealScalar Scalar>
struct MeasuredWrench {
  cga::Vector6<Scalar> wrench = cga::Vector6<Scalar>::Zero();
  WrenchFrame frame = WrenchFrame::tool;
  Scalar age{0};       ///< seconds since the sample was taken (now − stamp)
  bool valid = false;  ///< false: no sensor / driver reports an error (force loop off)
};

/// A stamped wrench sample as a sensor adapter gives it: `hw::WrenchSample` is one (control
/// does not include hw, so the shape is checked here and `hw` needs nothing of control).
template <class S>
concept StampedWrench = requires(const S& s) {
  typename std::remove_cvref_t<decltype(s.wrench)>::Scalar;
  requires std::same_as<std::remove_cvref_t<decltype(s.wrench)>, cga::Vector6<typename std::remove_cvref_t<decltype(s.wrench)>::Scalar>>;
  { s.frame } -> std::convertible_to<WrenchFrame>;
  { s.stamp } -> std::convertible_to<double>;
  { s.valid } -> std::convertible_to<bool>;
};

/// The law's input from a sensor sample at the tick's robot time `now` (`RobotState::time`):
/// wrench, frame and validity copied, age = now − stamp (both on the robot's clock), which
/// the law compares with `SafetyParams::max_wrench_age` (a NaN stamp reads as stale).
template <StampedWrench Sample>
[[nodiscard]] auto measured_wrench(const Sample& sample, double now) noexcept {
  using Scalar = typename std::remove_cvref_t<decltype(sample.wrench)>::Scalar;
  MeasuredWrench<Scalar> m;
  m.wrench = sample.wrench;
  m.frame = sample.frame;
  m.age = Scalar(now - double(sample.stamp));
  m.valid = bool(sample.valid);
  return m;
}

/// Gains of the law; defaults are the paper's (see the file docs).
template <RealScalar Scalar, int Dof>
struct ImpedanceGains {
  using Vector6 = cga::Vector6<Scalar>;
  using Vector = Eigen::Matrix<Scalar, Dof, 1>;
  Vector6 stiffness = (Vector6() << 30, 30, 30, 750, 750, 300).finished();  ///< K_L on [ω; v]
  Vector6 damping = (Vector6() << 10, 10, 10, 150, 150, 50).finished();     ///< D_V on [ω; v]
  WrenchPidGains<Scalar> pid{};
  /// Damping on the PID's axes of the tool twist, added to W_C while the force loop is on
  /// (Ns/m on f axes; 0 = off, as the paper). See the file docs.
  Scalar force_damping{0};
  Vector6 desired_wrench = (Vector6() << 0, 0, 0, 0, 0, 5).finished();      ///< W_d, tool frame
  /// How the target line is read (line_tracking.hpp): by default an outward surface normal
  /// line, as `Explorer` emits (`AgentOutput::normal_line_world`), so the tool's +z is driven
  /// to −n, into the surface. Set `LineTarget::tool_direction` for a line that is the tool
  /// axis itself (e.g. `robot::tool_z_line`); the wrong choice is a 180° error.
  LineTarget target_orientation = LineTarget::outward_normal;
  Scalar nullspace_stiffness{5};  ///< K_n (Nm/rad)
  Scalar nullspace_damping{0.5};  ///< D_n (Nms/rad)
  Scalar pinv_damping{0.001};     ///< λ
  std::optional<Vector> q_rest;   ///< unset: the chain's rest_pose()
};

/// The controller, see the file docs.
template <RealScalar Scalar, int Dof>
class LineImpedanceController {
 public:
  using Chain = robot::SerialChain<Scalar, Dof>;
  using Data = robot::ChainData<Scalar, Dof>;
  using Vector = Eigen::Matrix<Scalar, Dof, 1>;
  using Vector6 = cga::Vector6<Scalar>;
  using Gains = ImpedanceGains<Scalar, Dof>;
  using Safety = SafetyParams<Scalar, Dof>;

  explicit LineImpedanceController(const Chain& chain, const Gains& gains = Gains{})
      : LineImpedanceController(chain, gains, Safety::from_limits(chain.limits())) {}
  LineImpedanceController(const Chain& chain, const Gains& gains, const Safety& safety);

  /// One tick without a torque offset (adapters whose commands exclude gravity).
  ControlStatus step(const Vector& q, const Vector& dq, const cga::Line<Scalar>& world_target, const MeasuredWrench<Scalar>& wrench,
                     Scalar dt, Vector& tau_out) noexcept {
    return step(q, dq, world_target, wrench, dt, tau_out, zero_);
  }

  /// One tick. `tau_offset` is added before the limits (the gravity torque for adapters whose
  /// commands include gravity); `tau_out` must have dof() entries.
  ControlStatus step(const Vector& q, const Vector& dq, const cga::Line<Scalar>& world_target, const MeasuredWrench<Scalar>& wrench,
                     Scalar dt, Vector& tau_out, const Vector& tau_offset) noexcept;

  /// Clear a latched fault and the PID; `tau_current` is the torque the robot applies now
  /// (the rate limit starts from it).
  void reset(const Vector& tau_current) noexcept {
    fault_ = Fault::none;
    pid_.reset();
    // No temporary (a Dynamic-size Vector would allocate here) and no resize.
    if (tau_current.size() == tau_prev_.size() && detail::all_finite(tau_current))
      tau_prev_ = tau_current;
    else
      tau_prev_.setZero();
  }
  void reset() noexcept { reset(zero_); }
  /// Change W_d (tool frame [τ; f]) between ticks, e.g. to ramp the pressing force up or down.
  void set_desired_wrench(const Vector6& w) noexcept { gains_.desired_wrench = w; }
  /// Switch the wrench PID on or off between ticks (off: W_C = 0 and the PID is reset; the
  /// measured wrench is still transformed, checked against the force ceiling and reported).
  /// A pipeline turns it off while it approaches a surface in free air, where a force loop
  /// would only wind up.
  /// Switching it on is bumpless: the PID's integral starts at the feed-forward wrench of the
  /// moment (on the PID's axes), so the push an approach had does not drop when the caller then
  /// clears the feed-forward.
  /// With the PID's `desired_feedforward` c the integral starts at the feed-forward minus
  /// c W_d, W_d taken at the first tick of the loop (a caller may set W_d after this call).
  void set_force_loop(bool on) noexcept {
    if (on && !force_loop_enabled_) {
      pid_.reset();
      preload_ = feedforward_;
      preload_pending_ = true;
    }
    force_loop_enabled_ = on;
  }
  [[nodiscard]] bool force_loop() const noexcept { return force_loop_enabled_; }
  /// A constant task wrench W_ff (tool frame [τ; f]) added to Eq. 47's bracket, outside the
  /// PID: e.g. f_z = D_V,z · v to approach a surface at speed v along the tool axis against
  /// the damping. Zero by default; non-finite values are ignored.
  void set_feedforward_wrench(const Vector6& w) noexcept {
    if (detail::all_finite(w)) feedforward_ = w;
  }
  [[nodiscard]] const Vector6& feedforward_wrench() const noexcept { return feedforward_; }
  /// Change the posture the null-space term pulls towards.
  void set_rest_posture(const Vector& q_rest) noexcept {
    if (q_rest.size() == q_rest_.size() && detail::all_finite(q_rest)) q_rest_ = q_rest;
  }

  [[nodiscard]] const Chain& chain() const noexcept { return chain_; }
  [[nodiscard]] const Data& data() const noexcept { return data_; }
  [[nodiscard]] const Gains& gains() const noexcept { return gains_; }
  [[nodiscard]] const Safety& safety() const noexcept { return safety_; }
  [[nodiscard]] const WrenchPid<Scalar>& pid() const noexcept { return pid_; }
  [[nodiscard]] Fault fault() const noexcept { return fault_; }
  /// Values of the last tick (tool frame): line error twist V, tool twist J q̇, measured
  /// wrench M̃ W_m M, W_C, and the total task wrench W_L − D_V W_V + W_C.
  [[nodiscard]] const Vector6& last_line_error() const noexcept { return line_error_; }
  [[nodiscard]] const Vector6& last_tool_twist() const noexcept { return twist_; }
  [[nodiscard]] const Vector6& last_measured_wrench() const noexcept { return measured_tool_; }
  [[nodiscard]] const Vector6& last_control_wrench() const noexcept { return control_wrench_; }
  [[nodiscard]] const Vector6& last_task_wrench() const noexcept { return wrench_; }

 private:
  void latch(Fault f) noexcept {
    if (fault_ == Fault::none) fault_ = f;
  }
  WrenchIssue classify(const MeasuredWrench<Scalar>& w) const noexcept {
    if (!safety_.check_wrench) return w.valid && detail::all_finite(w.wrench) ? WrenchIssue::none : WrenchIssue::invalid;
    if (!w.valid) return WrenchIssue::invalid;
    if (!detail::all_finite(w.wrench)) return WrenchIssue::non_finite;
    if (!(w.age >= Scalar(0) && w.age <= safety_.max_wrench_age)) return WrenchIssue::stale;
    return WrenchIssue::none;
  }
  void finalize(Scalar dt, ControlStatus& st) noexcept { detail::limit_torques(tau_, tau_prev_, safety_, dt, st); }

  Chain chain_;
  Data data_;
  Gains gains_;
  Safety safety_;
  WrenchPid<Scalar> pid_;
  Fault fault_ = Fault::none;
  bool force_loop_enabled_ = true, preload_pending_ = false;
  Vector6 feedforward_ = Vector6::Zero(), preload_ = Vector6::Zero();
  Vector q_rest_, tau_prev_, tau_, tau0_, zero_;
  Vector6 line_error_ = Vector6::Zero(), twist_ = Vector6::Zero(), wrench_ = Vector6::Zero();
  Vector6 measured_tool_ = Vector6::Zero(), control_wrench_ = Vector6::Zero(), y_ = Vector6::Zero();
  Eigen::Matrix<Scalar, 6, 6> jjt_;
  Eigen::LDLT<Eigen::Matrix<Scalar, 6, 6>> ldlt_;
};

// The heavy members, defined outside the class (not implicitly inline): with tec::compiled
// linked, `extern template class` in <tec/compiled/> then keeps them out of the user's
// translation unit (docs/build-time.md). Header-only, they instantiate as before.
template <RealScalar Scalar, int Dof>
LineImpedanceController<Scalar, Dof>::LineImpedanceController(const Chain& chain, const Gains& gains, const Safety& safety)
    : chain_(chain), data_(chain_), gains_(gains), safety_(safety), pid_(gains.pid) {
  const Index n = chain_.dof();
  if (!gains_.q_rest) gains_.q_rest = chain_.rest_pose();
  q_rest_ = *gains_.q_rest;
  if (q_rest_.size() != n || !detail::all_finite(q_rest_) || safety_.tau_max.size() != n || safety_.dtau_max.size() != n || safety_.q_min.size() != n ||
      safety_.q_max.size() != n || safety_.dq_max.size() != n || safety_.stop_damping.size() != n || safety_.limit_gain.size() != n)
    throw InvalidArgument("LineImpedanceController: q_rest (finite) and every safety vector need dof() entries");
  if (!(safety_.limit_margin > Scalar(0)) || !(safety_.nominal_dt > Scalar(0)) || !(gains_.pinv_damping >= Scalar(0)))
    throw InvalidArgument("LineImpedanceController: limit_margin and nominal_dt must be > 0, pinv_damping >= 0");
  tau_prev_ = Vector::Zero(n);
  tau_ = Vector::Zero(n);
  tau0_ = Vector::Zero(n);
  zero_ = Vector::Zero(n);
}

template <RealScalar Scalar, int Dof>
ControlStatus LineImpedanceController<Scalar, Dof>::step(const Vector& q, const Vector& dq, const cga::Line<Scalar>& world_target, const MeasuredWrench<Scalar>& wrench,
                                                         Scalar dt, Vector& tau_out, const Vector& tau_offset) noexcept {
  using std::isfinite;
  ControlStatus st;
  if (!(dt > Scalar(0) && dt < Scalar(1))) dt = safety_.nominal_dt;
  const bool dq_ok = detail::all_finite(dq);
  const bool offset_ok = detail::all_finite(tau_offset);
  if (!detail::all_finite(q) || !dq_ok) latch(Fault::non_finite_state);
  if (!offset_ok) latch(Fault::non_finite_offset);
  {
    const Vector3<Scalar> d = world_target.direction(), m = world_target.moment();
    if (!detail::all_finite(d) || !detail::all_finite(m) || !(d.squaredNorm() > Scalar(0))) latch(Fault::non_finite_target);
  }
  if (safety_.limit_joint_velocity && dq_ok && fault_ == Fault::none) {
    for (Index i = 0; i < dq.size(); ++i)
      if (std::abs(dq(i)) > safety_.dq_max(i)) latch(Fault::joint_velocity);
  }

  if (fault_ == Fault::none) {
    robot::update_kinematics(chain_, data_, q);
    const auto& m = data_.world_M_tool;
    const auto& j = data_.tool_J_q;
    // Line tracking and damping (Eqs. 35-38, 46).
    line_error_ = line_error(m, world_target, gains_.target_orientation);
    twist_ = j * dq;
    wrench_ = stiffness_wrench(gains_.stiffness, line_error_) - gains_.damping.cwiseProduct(twist_);
    // Wrench PID (Eqs. 39-41).
    st.wrench_issue = classify(wrench);
    if (st.wrench_issue == WrenchIssue::none) {
      measured_tool_ = wrench.frame == WrenchFrame::tool
                           ? wrench.wrench
                           : Vector6(m.inverse().apply(cga::Wrench<Scalar>::from_vector6(wrench.wrench)).vector6());  // Eq. 39
      if (safety_.limit_contact_force && measured_tool_.template tail<3>().norm() > safety_.max_contact_force)
        latch(Fault::contact_force);
      if (force_loop_enabled_) {
        if (preload_pending_) {
          pid_.preload(preload_ - gains_.pid.desired_feedforward * gains_.desired_wrench);
          preload_pending_ = false;
        }
        control_wrench_ = pid_.update(gains_.desired_wrench, measured_tool_, dt);
        if (gains_.force_damping != Scalar(0)) control_wrench_ -= gains_.force_damping * gains_.pid.axes.cwiseProduct(twist_);
      } else {
        pid_.reset();
        control_wrench_.setZero();
      }
    } else {
      pid_.reset();
      control_wrench_.setZero();
    }
    wrench_ += control_wrench_ + feedforward_;
    tau_.noalias() = j.transpose() * wrench_;  // Eq. 47
    // Null-space posture.
    if (gains_.nullspace_stiffness != Scalar(0) || gains_.nullspace_damping != Scalar(0)) {
      tau0_ = gains_.nullspace_stiffness * (q_rest_ - q) - gains_.nullspace_damping * dq;
      jjt_.noalias() = j * j.transpose();
      jjt_.diagonal().array() += gains_.pinv_damping * gains_.pinv_damping;
      ldlt_.compute(jjt_);
      y_.noalias() = j * tau0_;
      ldlt_.solveInPlace(y_);
      tau_ += tau0_;
      tau_.noalias() -= j.transpose() * y_;
    }
    // Joint-limit avoidance.
    if (safety_.avoid_joint_limits) {
      for (Index i = 0; i < tau_.size(); ++i) {
        const Scalar up = safety_.q_max(i) - q(i), lo = q(i) - safety_.q_min(i);
        if (up < safety_.limit_margin) {
          const Scalar s = std::min(Scalar(1), (safety_.limit_margin - up) / safety_.limit_margin);
          tau_(i) -= safety_.limit_gain(i) * s * s + (dq(i) > Scalar(0) ? safety_.stop_damping(i) * s * dq(i) : Scalar(0));
          st.joint_limit_active = true;
        }
        if (lo < safety_.limit_margin) {
          const Scalar s = std::min(Scalar(1), (safety_.limit_margin - lo) / safety_.limit_margin);
          tau_(i) += safety_.limit_gain(i) * s * s - (dq(i) < Scalar(0) ? safety_.stop_damping(i) * s * dq(i) : Scalar(0));
          st.joint_limit_active = true;
        }
      }
    }
    if (!detail::all_finite(tau_)) latch(Fault::non_finite_command);
  }
  if (!safety_.guard_non_finite && (fault_ == Fault::non_finite_state || fault_ == Fault::non_finite_command ||
                                    fault_ == Fault::non_finite_target || fault_ == Fault::non_finite_offset)) {
    // Guard switched off: do not latch, but never emit a NaN either (zero this tick).
    fault_ = Fault::none;
    tau_.setZero();
  } else if (fault_ != Fault::none) {
    // Safe stop: damping only (zero if q̇ is not finite), plus the offset.
    if (dq_ok)
      tau_ = -safety_.stop_damping.cwiseProduct(dq);
    else
      tau_.setZero();
    st.safe_stop = true;
    pid_.reset();
  }
  st.fault = fault_;
  if (offset_ok) tau_ += tau_offset;
  finalize(dt, st);
  tau_out = tau_;
  return st;
}

}  // namespace tec::control
