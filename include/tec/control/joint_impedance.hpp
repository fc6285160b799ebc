#pragma once
/// \file
/// Joint-space moves with a joint impedance law: the paper's "simple joint impedance
/// controller" that carries the robot between its pre-recorded poses (picture pose, hover
/// pose; §V-A3), with the same output stage (saturation, rate limit, NaN guard) as the line
/// impedance law, so the two can hand over to each other without a torque jump.
///
/// **Trajectory.** A move from q₀ to q₁ follows the minimum-jerk profile
///   q_d(t) = q₀ + (q₁ − q₀) s(t/T),  s(x) = 10x³ − 15x⁴ + 6x⁵,
/// whose peak speed is 1.875 |q₁ − q₀| / T. T is the smallest duration that keeps every
/// joint below `speed_fraction` of its velocity limit (and at least `min_duration`).
///
/// **Law.** τ = K (q_d − q) + D (q̇_d − q̇) + τ_offset (gravity for adapters whose commands
/// include it), then `detail::limit_torques`. Non-finite q or q̇ latch a safe stop
/// (τ = τ_offset − D_stop q̇) until `reset`.
///
/// Defaults from the chain's limits: K_i = 7 τ_max,i (Nm/rad; 609 for the Panda's large joints,
/// 84 for the wrist), D_i = 0.5 τ_max,i (Nms/rad). `arrived()` is true once t ≥ T, every
/// |q_i − q₁,i| < `position_tolerance` and every |q̇_i| < `velocity_tolerance`.
///
/// Per tick O(dof), no allocation, no throw.
///
/// \code
/// tec::control::JointImpedanceController<double, 7> move(chain);
/// move.start(q_now, q_picture);
/// while (!move.arrived()) { robot.read(s); move.step(s.q, s.dq, s.period, cmd.tau, s.tau_gravity); robot.write(cmd); }
/// \endcode

#include <tec/control/safety.hpp>
#include <tec/core/error.hpp>
#include <tec/robot/serial_chain.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

namespace tec::control {

template <RealScalar Scalar, int Dof>
struct JointImpedanceGains {
  using Vector = Eigen::Matrix<Scalar, Dof, 1>;
  std::optional<Vector> stiffness;  ///< K (Nm/rad); unset: 7 τ_max per joint
  std::optional<Vector> damping;    ///< D (Nms/rad); unset: 0.5 τ_max per joint
  Scalar speed_fraction{0.2};       ///< peak joint speed as a fraction of q̇_max
  Scalar min_duration{0.5};         ///< s
  Scalar position_tolerance{0.01};  ///< rad, for arrived()
  Scalar velocity_tolerance{0.02};  ///< rad/s, for arrived()
};

template <RealScalar Scalar, int Dof>
class JointImpedanceController {
 public:
  using Vector = Eigen::Matrix<Scalar, Dof, 1>;
  using Gains = JointImpedanceGains<Scalar, Dof>;
  using Safety = SafetyParams<Scalar, Dof>;

  explicit JointImpedanceController(const robot::SerialChain<Scalar, Dof>& chain, Gains gains = {})
      : JointImpedanceController(chain.limits(), std::move(gains)) {}
  JointImpedanceController(const robot::JointLimits<Scalar, Dof>& limits, Gains gains = {})
      : gains_(std::move(gains)), safety_(Safety::from_limits(limits)), dq_max_(limits.dq_max) {
    const Index n = limits.tau_max.size();
    using std::isfinite;
    if (!gains_.stiffness) {
      Vector k(n);
      for (Index i = 0; i < n; ++i) k(i) = isfinite(limits.tau_max(i)) ? Scalar(7) * limits.tau_max(i) : Scalar(100);
      gains_.stiffness = k;
    }
    if (!gains_.damping) {
      Vector d(n);
      for (Index i = 0; i < n; ++i) d(i) = isfinite(limits.tau_max(i)) ? Scalar(0.5) * limits.tau_max(i) : Scalar(10);
      gains_.damping = d;
    }
    k_ = *gains_.stiffness;
    d_ = *gains_.damping;
    if (k_.size() != n || d_.size() != n || !detail::all_finite(k_) || !detail::all_finite(d_) || (k_.array() < Scalar(0)).any() ||
        (d_.array() < Scalar(0)).any())
      throw InvalidArgument("JointImpedanceController: stiffness and damping need dof() finite entries >= 0");
    if (!(gains_.speed_fraction > Scalar(0) && gains_.speed_fraction <= Scalar(1)) || !(gains_.min_duration > Scalar(0)))
      throw InvalidArgument("JointImpedanceController: speed_fraction must be in (0, 1] and min_duration > 0");
    q0_ = q1_ = qd_ = dqd_ = tau_ = tau_prev_ = Vector::Zero(n);
  }

  /// Start a move from `q_from` (usually the measured q) to `q_to`. Throws InvalidArgument on
  /// wrong sizes or non-finite goals (set-up code, not the tick).
  void start(const Vector& q_from, const Vector& q_to) {
    if (q_from.size() != q0_.size() || q_to.size() != q0_.size() || !detail::all_finite(q_from) || !detail::all_finite(q_to))
      throw InvalidArgument("JointImpedanceController::start: q_from and q_to need dof() finite entries");
    for (Index i = 0; i < q_to.size(); ++i)
      if (q_to(i) < safety_.q_min(i) || q_to(i) > safety_.q_max(i))
        throw InvalidArgument("JointImpedanceController::start: goal of joint " + std::to_string(i + 1) + " is outside its limits");
    q0_ = q_from;
    q1_ = q_to;
    duration_ = gains_.min_duration;
    for (Index i = 0; i < q0_.size(); ++i) {
      using std::isfinite;
      if (isfinite(dq_max_(i)) && dq_max_(i) > Scalar(0))
        duration_ = std::max(duration_, Scalar(1.875) * std::abs(q1_(i) - q0_(i)) / (gains_.speed_fraction * dq_max_(i)));
    }
    t_ = Scalar(0);
  }
  /// Hold `q` (a move of zero length).
  void hold(const Vector& q) { start(q, q); }

  ControlStatus step(const Vector& q, const Vector& dq, Scalar dt, Vector& tau_out, const Vector& tau_offset) noexcept {
    ControlStatus st;
    if (!(dt > Scalar(0) && dt < Scalar(1))) dt = safety_.nominal_dt;
    const bool dq_ok = detail::all_finite(dq);
    const bool offset_ok = detail::all_finite(tau_offset);
    if (!detail::all_finite(q) || !dq_ok) fault_ = fault_ == Fault::none ? Fault::non_finite_state : fault_;
    if (!offset_ok) fault_ = fault_ == Fault::none ? Fault::non_finite_offset : fault_;
    t_ = std::min(t_ + dt, duration_);
    const Scalar x = t_ / duration_;
    const Scalar s = x * x * x * (Scalar(10) + x * (Scalar(-15) + Scalar(6) * x));
    const Scalar ds = Scalar(30) * x * x * (Scalar(1) - x) * (Scalar(1) - x) / duration_;
    qd_ = q0_ + (q1_ - q0_) * s;
    dqd_ = (q1_ - q0_) * ds;
    if (fault_ == Fault::none) {
      tau_ = k_.cwiseProduct(qd_ - q) + d_.cwiseProduct(dqd_ - dq);
    } else {
      st.safe_stop = true;
      if (dq_ok)
        tau_ = -safety_.stop_damping.cwiseProduct(dq);
      else
        tau_.setZero();
    }
    st.fault = fault_;
    if (offset_ok) tau_ += tau_offset;
    detail::limit_torques(tau_, tau_prev_, safety_, dt, st);
    tau_out = tau_;
    if (fault_ == Fault::none) {
      using std::abs;
      arrived_ = t_ >= duration_ && ((q - q1_).cwiseAbs().maxCoeff() < gains_.position_tolerance) &&
                 (dq.cwiseAbs().maxCoeff() < gains_.velocity_tolerance);
    } else {
      arrived_ = false;
    }
    return st;
  }

  /// Clear a latched fault; the rate limit starts from `tau_current` (what the robot applies).
  void reset(const Vector& tau_current) noexcept {
    fault_ = Fault::none;
    // No temporary (a Dynamic-size Vector would allocate here) and no resize.
    if (tau_current.size() == tau_prev_.size() && detail::all_finite(tau_current))
      tau_prev_ = tau_current;
    else
      tau_prev_.setZero();
  }

  [[nodiscard]] bool arrived() const noexcept { return arrived_; }
  [[nodiscard]] Scalar duration() const noexcept { return duration_; }
  [[nodiscard]] Scalar elapsed() const noexcept { return t_; }
  [[nodiscard]] const Vector& goal() const noexcept { return q1_; }
  [[nodiscard]] const Vector& desired() const noexcept { return qd_; }
  [[nodiscard]] const Vector& last_torque() const noexcept { return tau_prev_; }
  [[nodiscard]] Fault fault() const noexcept { return fault_; }
  [[nodiscard]] const Gains& gains() const noexcept { return gains_; }

 private:
  Gains gains_;
  Safety safety_;
  Vector dq_max_, k_, d_;
  Vector q0_, q1_, qd_, dqd_, tau_, tau_prev_;
  Scalar duration_{1}, t_{0};
  bool arrived_ = false;
  Fault fault_ = Fault::none;
};

}  // namespace tec::control
