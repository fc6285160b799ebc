#pragma once
/// \file
/// Reference models of the robot concepts: an ideal torque-controlled robot that integrates
/// M q̈ = τ_applied + τ_ext − b q̇ with a constant SPD mass matrix M (semi-implicit Euler at
/// a fixed period), in both loop shapes (`IdealRobot`: read/write, `IdealCallbackRobot`:
/// callback). With `IncludesGravity = true` the robot has a constant gravity load g that the
/// command must cancel (τ_applied = τ_cmd − g, `tau_gravity = g` in every sample); with false
/// it compensates gravity itself as libfranka does (τ_applied = τ_cmd). Tests inject contact
/// or other external torques with `set_external_torque`. It shapes like a simulator stepping
/// at 1 kHz: `write` steps once, `read` returns the state after the last step.
///
/// Preconditions: M symmetric positive definite (checked: InvalidArgument), period > 0.
/// Per tick: one Dof×Dof LLT solve (precomputed factor), no allocation.
///
/// \code
/// tec::hw::IdealRobot<double, 7> robot(Eigen::Matrix<double, 7, 7>::Identity(), q0);
/// auto result = tec::hw::run(robot, law);
/// \endcode

#include <tec/core/error.hpp>
#include <tec/hw/concepts.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <utility>

namespace tec::hw {

template <RealScalar Scalar_, int Dof_, bool IncludesGravity = false>
class IdealRobot {
 public:
  using Scalar = Scalar_;
  static constexpr int dof = Dof_;
  static constexpr bool commands_include_gravity = IncludesGravity;
  using Vector = Eigen::Matrix<Scalar, Dof_, 1>;
  using Matrix = Eigen::Matrix<Scalar, Dof_, Dof_>;

  IdealRobot(const Matrix& mass, const Vector& q0, double period = 0.001)
      : mass_(mass), llt_(mass), q_(q0), dq_(Vector::Zero(q0.size())), tau_ext_(Vector::Zero(q0.size())),
        gravity_(Vector::Zero(q0.size())), tau_applied_(Vector::Zero(q0.size())), friction_(Vector::Zero(q0.size())), period_(period) {
    if (mass.rows() != q0.size() || mass.cols() != q0.size())
      throw InvalidArgument("IdealRobot: the mass matrix must be " + std::to_string(q0.size()) + " x " + std::to_string(q0.size()));
    if (llt_.info() != Eigen::Success || !mass.isApprox(mass.transpose()))
      throw InvalidArgument("IdealRobot: the mass matrix must be symmetric positive definite");
    if (!(period > 0)) throw InvalidArgument("IdealRobot: period must be > 0 s");
  }

  [[nodiscard]] Index joint_count() const noexcept { return q_.size(); }
  bool read(RobotState<Scalar, Dof_>& s) noexcept {
    if (max_ticks_ != 0 && ticks_ >= max_ticks_) return false;
    s.q = q_;
    s.dq = dq_;
    s.tau_measured = tau_applied_;
    if constexpr (IncludesGravity)
      s.tau_gravity = gravity_;
    else
      s.tau_gravity.setZero();
    s.period = ticks_ == 0 ? 0.0 : period_;
    s.time = static_cast<double>(ticks_) * period_;
    s.sequence = ticks_;
    return true;
  }
  bool write(const TorqueCommand<Scalar, Dof_>& c) noexcept {
    tau_applied_ = c.tau;
    if constexpr (IncludesGravity) tau_applied_ -= gravity_;
    tau_applied_ += tau_ext_;
    tau_applied_ -= friction_.cwiseProduct(dq_);
    dq_ += Scalar(period_) * llt_.solve(tau_applied_);
    q_ += Scalar(period_) * dq_;
    ++ticks_;
    return true;
  }

  /// External torque (e.g. Jᵀ of a contact wrench) applied from the next write on.
  void set_external_torque(const Vector& tau) { tau_ext_ = tau; }
  /// The constant gravity load (only acts with IncludesGravity).
  void set_gravity(const Vector& g) { gravity_ = g; }
  void set_friction(const Vector& b) { friction_ = b; }
  /// read() returns false after this many writes (0: never).
  void stop_after(std::uint64_t ticks) { max_ticks_ = ticks; }
  [[nodiscard]] const Vector& q() const noexcept { return q_; }
  [[nodiscard]] const Vector& dq() const noexcept { return dq_; }
  [[nodiscard]] std::uint64_t ticks() const noexcept { return ticks_; }
  [[nodiscard]] double period() const noexcept { return period_; }

 private:
  Matrix mass_;
  Eigen::LLT<Matrix> llt_;
  Vector q_, dq_, tau_ext_, gravity_, tau_applied_, friction_;
  double period_;
  std::uint64_t ticks_ = 0, max_ticks_ = 0;
};

/// The same robot behind a driver-owned loop (the shape of libfranka's Robot::control).
template <RealScalar Scalar_, int Dof_, bool IncludesGravity = false>
class IdealCallbackRobot {
 public:
  using Scalar = Scalar_;
  static constexpr int dof = Dof_;
  static constexpr bool commands_include_gravity = IncludesGravity;
  using Inner = IdealRobot<Scalar_, Dof_, IncludesGravity>;

  template <class... Args>
  explicit IdealCallbackRobot(Args&&... args) : robot_(std::forward<Args>(args)...), state_(robot_.joint_count()), command_(robot_.joint_count()) {}
  [[nodiscard]] Index joint_count() const noexcept { return robot_.joint_count(); }

  /// Calls f(state, command) each tick until the command is finished or the robot stops.
  template <class F>
  void run_callback(F&& f) {
    while (robot_.read(state_)) {
      command_.finished = false;
      f(static_cast<const RobotState<Scalar, Dof_>&>(state_), command_);
      robot_.write(command_);
      if (command_.finished) break;
    }
  }
  [[nodiscard]] Inner& robot() noexcept { return robot_; }

 private:
  Inner robot_;
  RobotState<Scalar, Dof_> state_;
  TorqueCommand<Scalar, Dof_> command_;
};

static_assert(ReadWriteRobot<IdealRobot<double, 7>>, "IdealRobot must model ReadWriteRobot");
static_assert(ReadWriteRobot<IdealRobot<double, Eigen::Dynamic, true>>, "IdealRobot must model ReadWriteRobot");
static_assert(CallbackRobot<IdealCallbackRobot<double, 7>>, "IdealCallbackRobot must model CallbackRobot");
static_assert(!CallbackRobot<IdealRobot<double, 7>> && !ReadWriteRobot<IdealCallbackRobot<double, 7>>,
              "the two shapes are distinct");

}  // namespace tec::hw
