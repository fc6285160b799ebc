#pragma once
/// \file
/// The wrench PID of §IV-B2 (Eqs. 39-41) in the end-effector frame, with integral
/// anti-windup (clamp) and a first-order low-pass on the derivative.
///
/// W'_m = M̃ W_m M (Eq. 39) is the measured wrench in the tool frame (the caller transforms it,
/// see impedance.hpp), W_e = W_d − W'_m (Eq. 41) and (Eq. 40)
///   W_C = Kp S W_e + I,   I ← clamp(I + Ki S W_e dt, ±I_max),   D ← D + α (Ẇ_e − D),
///   W_C += Kd S D,        α = dt / (dt + 1/(2π f_c)),
/// with the selection S = diag(axes) choosing the components the loop acts on. Component order
/// [τx τy τz fx fy fz] (tool frame). Defaults: the paper's gains Kp = 0.5, Ki = 5 (1/s),
/// Kd = 0.5 (s) on f_z only, the force along the tool axis (the line tracking owns the other
/// directions); I_max = 20 N (torques 2 Nm); f_c = 30 Hz. The derivative is of the error (so
/// it includes W_d steps, damped by the filter); the first tick after reset has no derivative.
///
/// Two additions, both off by default (then the law is exactly Eq. 40):
/// - `desired_feedforward` = c adds c S W_d to W_C: the loop then pushes with the desired
///   wrench directly and the integral only holds what the arm loses on the way (with c = 0 it
///   must hold all of W_d, so every change of W_d, e.g. a force ramp, waits for Ki).
/// - `measurement_cutoff_hz` > 0 low-passes W'_m (first order, same form as the derivative
///   filter) before the error is formed: content above the arm's force bandwidth (a sponge
///   pad ringing on its contact) cannot be controlled, and with a high Kp it would only be
///   fed through to the torques. The first tick after reset starts the filter at W'_m.
/// Sign: W_m and W_d are the wrench the tool *exerts on* the environment, so pressing harder
/// than desired gives W_e < 0 and W_C pulls back.
///
/// Per tick: O(1), no allocation, no throw.
///
/// \code
/// tec::control::WrenchPid<double> pid;            // paper gains, f_z only
/// Vector6d wc = pid.update(w_desired, w_measured_tool, 0.001);
/// \endcode

#include <tec/cga/twist.hpp>
#include <tec/core/types.hpp>

#include <algorithm>

namespace tec::control {

template <RealScalar Scalar>
struct WrenchPidGains {
  using Vector6 = cga::Vector6<Scalar>;
  Scalar kp{0.5};
  Scalar ki{5};
  Scalar kd{0.5};
  /// Components the loop acts on, [τx τy τz fx fy fz] (1 = on, 0 = off).
  Vector6 axes = (Vector6() << 0, 0, 0, 0, 0, 1).finished();
  /// Clamp of the integral term |I_k| ≤ integral_limit_k.
  Vector6 integral_limit = (Vector6() << 2, 2, 2, 20, 20, 20).finished();
  /// Derivative low-pass cutoff (Hz).
  Scalar derivative_cutoff_hz{30};
  /// Fraction of W_d fed forward into W_C (0: Eq. 40 as the paper; 1: W_C = S W_d + PID).
  Scalar desired_feedforward{0};
  /// Low-pass cutoff on the measured wrench (Hz; 0 = off, as the paper).
  Scalar measurement_cutoff_hz{0};
};

template <RealScalar Scalar>
class WrenchPid {
 public:
  using Vector6 = cga::Vector6<Scalar>;
  explicit WrenchPid(const WrenchPidGains<Scalar>& gains = {}) : gains_(gains) { reset(); }

  /// One tick (dt > 0 seconds). Returns W_C in the tool frame.
  Vector6 update(const Vector6& desired, const Vector6& measured, Scalar dt) noexcept {
    if (gains_.measurement_cutoff_hz > Scalar(0) && has_previous_)
      filtered_ += low_pass_alpha(gains_.measurement_cutoff_hz, dt) * (measured - filtered_);
    else
      filtered_ = measured;
    const Vector6 e = gains_.axes.cwiseProduct(desired - filtered_);
    integral_ = (integral_ + gains_.ki * dt * e).cwiseMax(-gains_.integral_limit).cwiseMin(gains_.integral_limit);
    if (has_previous_) derivative_ += low_pass_alpha(gains_.derivative_cutoff_hz, dt) * ((e - previous_error_) / dt - derivative_);
    previous_error_ = e;
    has_previous_ = true;
    return gains_.kp * e + integral_ + gains_.kd * derivative_ + gains_.desired_feedforward * gains_.axes.cwiseProduct(desired);
  }
  /// Clear the integral, the filters and the previous error.
  void reset() noexcept {
    integral_.setZero();
    derivative_.setZero();
    previous_error_.setZero();
    filtered_.setZero();
    has_previous_ = false;
  }
  /// Start the integral at `integral` (on the selected axes, clamped): bumpless transfer
  /// from another law that was pushing with that wrench (with `desired_feedforward` c, pass
  /// that wrench minus c W_d, see LineImpedanceController::set_force_loop).
  void preload(const Vector6& integral) noexcept {
    integral_ = gains_.axes.cwiseProduct(integral).cwiseMax(-gains_.integral_limit).cwiseMin(gains_.integral_limit);
  }
  [[nodiscard]] const Vector6& integral() const noexcept { return integral_; }
  [[nodiscard]] const Vector6& filtered_derivative() const noexcept { return derivative_; }
  /// The measured wrench as the loop used it last tick (low-passed if measurement_cutoff_hz > 0).
  [[nodiscard]] const Vector6& filtered_measurement() const noexcept { return filtered_; }
  [[nodiscard]] const WrenchPidGains<Scalar>& gains() const noexcept { return gains_; }

 private:
  static Scalar low_pass_alpha(Scalar cutoff_hz, Scalar dt) noexcept {
    const Scalar tc = Scalar(1) / (Scalar(2) * Scalar(3.14159265358979323846) * cutoff_hz);
    return dt / (dt + tc);
  }
  WrenchPidGains<Scalar> gains_;
  Vector6 integral_, derivative_, previous_error_, filtered_;
  bool has_previous_ = false;
};

}  // namespace tec::control
