#pragma once
/// \file
/// Safety limits of the control tick (all on by default) and the status a tick reports.
///
/// | feature | what trips it | behaviour |
/// |---|---|---|
/// | torque saturation | \|τ_i\| > τ_max,i | clamp per joint (`saturated`) |
/// | torque-rate limit | \|τ_i − τ_i,prev\| > dτ_max,i·dt (Franka 1000 Nm/s → 1 Nm per 1 ms tick) | clamp the step (`rate_limited`); applies to safe stops too, so they ramp |
/// | NaN/Inf guard | non-finite q, q̇, target line, torque offset or computed torque | latched **safe stop**: τ = offset − D_stop q̇ (damping only; zero if q̇ is non-finite), until `reset()` |
/// | stale/invalid wrench | `valid == false`, non-finite entries, age < 0 or age > max_wrench_age | the force loop is off for the tick (W_C = 0, PID reset); line tracking and damping go on, so the tool stops pressing (`wrench_issue`) |
/// | contact-force ceiling | \|f_measured\| > max_contact_force | latched safe stop |
/// | joint-velocity limit | \|q̇_i\| > dq_max,i | latched safe stop |
/// | joint-limit avoidance | q within `limit_margin` of q_min/q_max (or beyond) | repulsive torque limit_gain·s² (s = penetration of the margin / margin, ≤ 1) plus damping of motion towards the limit (`joint_limit_active`) |
///
/// With an adapter whose commands exclude gravity (libfranka), "damping only" lets the arm
/// float gravity-compensated and slow down; with gravity-including adapters the offset the
/// caller passes (its gravity torque) is kept, so the arm does not drop. The output is always
/// finite: after the limits a last check replaces any non-finite entry by the previous command.
///
/// Defaults from a chain's limits (`SafetyParams::from_limits`): τ_max, dτ_max, q, q̇ limits of
/// the chain; D_stop = ½ τ_max / q̇_max per joint (1 when either is infinite); limit margin
/// 0.1 rad, limit gain 0.3 τ_max (1 Nm when infinite), max contact force 30 N, max wrench age
/// 10 ms, nominal dt 1 ms (used when the given dt is not in (0, 1) s).

#include <tec/robot/serial_chain.hpp>
#include <tec/core/types.hpp>

#include <cmath>
#include <cstdint>

namespace tec::control {

enum class Fault : std::uint8_t {
  none,
  non_finite_state,    ///< q or q̇ not finite
  non_finite_target,   ///< target line not finite or without direction
  non_finite_offset,   ///< torque offset (gravity) not finite
  non_finite_command,  ///< the law produced a non-finite torque
  contact_force,       ///< measured force above the ceiling
  joint_velocity       ///< a joint faster than its limit
};

[[nodiscard]] inline const char* to_string(Fault f) noexcept {
  switch (f) {
    case Fault::none: return "none";
    case Fault::non_finite_state: return "non-finite joint state";
    case Fault::non_finite_target: return "non-finite target line";
    case Fault::non_finite_offset: return "non-finite torque offset";
    case Fault::non_finite_command: return "non-finite command";
    case Fault::contact_force: return "contact force above the ceiling";
    case Fault::joint_velocity: return "joint velocity above its limit";
  }
  return "?";
}

enum class WrenchIssue : std::uint8_t { none, invalid, non_finite, stale };

/// What one tick did.
struct ControlStatus {
  bool safe_stop = false;            ///< the command is the safe stop (a fault is latched)
  Fault fault = Fault::none;         ///< the latched fault (first one)
  WrenchIssue wrench_issue = WrenchIssue::none;
  bool saturated = false;            ///< some joint hit τ_max
  bool rate_limited = false;         ///< some joint hit the torque-rate limit
  bool joint_limit_active = false;   ///< joint-limit repulsion acted
  [[nodiscard]] bool force_loop_active() const { return !safe_stop && wrench_issue == WrenchIssue::none; }
};

/// Safety parameters; every feature has an on/off switch, all on by default.
template <RealScalar Scalar, int Dof>
struct SafetyParams {
  using Vector = Eigen::Matrix<Scalar, Dof, 1>;
  Vector tau_max, dtau_max, q_min, q_max, dq_max, stop_damping, limit_gain;
  Scalar limit_margin{0.1};
  Scalar max_contact_force{30};
  Scalar max_wrench_age{0.01};
  Scalar nominal_dt{0.001};
  bool saturate_torque = true;
  bool limit_torque_rate = true;
  bool guard_non_finite = true;  ///< (switching it off only skips the latch; the output is still never NaN)
  bool check_wrench = true;
  bool limit_contact_force = true;
  bool limit_joint_velocity = true;
  bool avoid_joint_limits = true;

  static SafetyParams from_limits(const robot::JointLimits<Scalar, Dof>& l) {
    using std::isfinite;
    SafetyParams p;
    p.tau_max = l.tau_max;
    p.dtau_max = l.dtau_max;
    p.q_min = l.q_min;
    p.q_max = l.q_max;
    p.dq_max = l.dq_max;
    p.stop_damping = l.tau_max;
    p.limit_gain = l.tau_max;
    for (Index i = 0; i < l.tau_max.size(); ++i) {
      const bool ok = isfinite(l.tau_max(i)) && isfinite(l.dq_max(i)) && l.dq_max(i) > Scalar(0);
      p.stop_damping(i) = ok ? Scalar(0.5) * l.tau_max(i) / l.dq_max(i) : Scalar(1);
      p.limit_gain(i) = isfinite(l.tau_max(i)) ? Scalar(0.3) * l.tau_max(i) : Scalar(1);
    }
    return p;
  }
};

namespace detail {
template <class Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& x) noexcept {
  for (Index i = 0; i < x.size(); ++i) {
    using std::isfinite;
    if (!isfinite(x.coeff(i))) return false;
  }
  return true;
}
/// The output stage every controller of this module ends with: replace non-finite entries by
/// the previous command, saturate to ±τ_max, limit the step to ±dτ_max·dt from the previous
/// command, zero anything still non-finite; then `tau_prev = tau`. One implementation, so two
/// controllers that hand over to each other (line impedance ↔ joint moves) ramp the same way.
template <class Scalar, int Dof>
void limit_torques(Eigen::Matrix<Scalar, Dof, 1>& tau, Eigen::Matrix<Scalar, Dof, 1>& tau_prev, const SafetyParams<Scalar, Dof>& safety,
                   Scalar dt, ControlStatus& st) noexcept {
  using std::isfinite;
  for (Index i = 0; i < tau.size(); ++i) {
    Scalar t = tau(i);
    if (!isfinite(t)) t = tau_prev(i);
    if (safety.saturate_torque) {
      if (t > safety.tau_max(i)) { t = safety.tau_max(i); st.saturated = true; }
      if (t < -safety.tau_max(i)) { t = -safety.tau_max(i); st.saturated = true; }
    }
    if (safety.limit_torque_rate) {
      const Scalar r = safety.dtau_max(i) * dt;
      if (t > tau_prev(i) + r) { t = tau_prev(i) + r; st.rate_limited = true; }
      if (t < tau_prev(i) - r) { t = tau_prev(i) - r; st.rate_limited = true; }
    }
    if (!isfinite(t)) t = Scalar(0);
    tau(i) = t;
  }
  tau_prev = tau;
}
}  // namespace detail

}  // namespace tec::control
