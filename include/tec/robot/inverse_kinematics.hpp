#pragma once
/// \file
/// Inverse kinematics of a serial chain by damped least squares on motors: find q with
/// world_M_tool(q) = target, used to turn a Cartesian pose (the hover pose above the first
/// agent position, §V-A3) into a joint goal for a joint-space move.
///
/// **Iteration.** With the body error twist V = log(world_M_tool(q)⁻¹ · target) ([ω; v], tool
/// frame, so world_M_tool(q) exp(V) = target; serial_chain.hpp's Jacobian convention) and
/// J = tool_J_q(q):
///   Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ V + (I − J⁺J) k (q_rest − q),    q ← clamp(q + s Δq, q_min, q_max),
/// with the step s ≤ 1 shortened so that no joint moves more than `max_step` per iteration.
/// The null-space term pulls a redundant arm (7-DoF Panda) towards `q_rest` (default: the
/// seed), so the solution stays near the posture the arm is in; the pull fades out as the pose
/// error vanishes (the damped projector is not exact). Stops when |ω| ≤
/// `angular_tolerance` and |v| ≤ `linear_tolerance`, or after `max_iterations`.
///
/// Not for the 1 kHz tick (it allocates nothing but iterates up to max_iterations FK +
/// Jacobian evaluations); use it in set-up or between stages. Returns a status instead of
/// throwing when it does not converge (a pose out of reach is a normal answer).
///
/// \code
/// auto chain = tec::robot::panda<double>(flange_M_tool);
/// auto ik = tec::robot::inverse_kinematics(chain, hover_pose, q_now);
/// if (!ik.converged) { /* out of reach: ik.angular_error, ik.linear_error say how far */ }
/// \endcode

#include <tec/cga/motor.hpp>
#include <tec/core/error.hpp>
#include <tec/robot/serial_chain.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <optional>

namespace tec::robot {

template <RealScalar Scalar, int Dof>
struct IkOptions {
  using Vector = Eigen::Matrix<Scalar, Dof, 1>;
  int max_iterations = 200;
  Scalar linear_tolerance{1e-5};   ///< m
  Scalar angular_tolerance{1e-4};  ///< rad
  Scalar damping{0.01};            ///< λ of the damped pseudo-inverse
  Scalar max_step{0.2};            ///< rad (or m) per joint per iteration
  Scalar nullspace_gain{0.1};      ///< k, per iteration
  std::optional<Vector> q_rest;    ///< unset: the seed
  Scalar limit_margin{0.02};       ///< keep this far inside the joint limits
};

template <RealScalar Scalar, int Dof>
struct IkResult {
  Eigen::Matrix<Scalar, Dof, 1> q;
  bool converged = false;
  int iterations = 0;
  Scalar linear_error{0};   ///< |v| of the last error twist (m)
  Scalar angular_error{0};  ///< |ω| of the last error twist (rad)
};

/// Solve world_M_tool(q) = target from `seed` (see the file docs). Throws InvalidArgument on a
/// seed of the wrong size or with non-finite entries.
template <RealScalar Scalar, int Dof>
[[nodiscard]] IkResult<Scalar, Dof> inverse_kinematics(const SerialChain<Scalar, Dof>& chain, const cga::Motor<Scalar>& target,
                                                       const Eigen::Matrix<Scalar, Dof, 1>& seed, const IkOptions<Scalar, Dof>& options = {}) {
  using Vector = Eigen::Matrix<Scalar, Dof, 1>;
  const Index n = chain.dof();
  if (seed.size() != n || !seed.allFinite()) throw InvalidArgument("inverse_kinematics: the seed needs dof() finite entries");
  const Vector q_rest = options.q_rest ? *options.q_rest : seed;
  if (q_rest.size() != n) throw InvalidArgument("inverse_kinematics: q_rest needs dof() entries");
  const auto& lim = chain.limits();
  ChainData<Scalar, Dof> data(chain);
  IkResult<Scalar, Dof> r;
  r.q = seed;
  for (Index i = 0; i < n; ++i) r.q(i) = std::clamp(r.q(i), lim.q_min(i) + options.limit_margin, lim.q_max(i) - options.limit_margin);
  Eigen::Matrix<Scalar, 6, 6> jjt;
  for (r.iterations = 0; r.iterations <= options.max_iterations; ++r.iterations) {
    update_kinematics(chain, data, r.q);
    const cga::Vector6<Scalar> v = cga::log(cga::Motor<Scalar>(data.world_M_tool.inverse() * target)).vector6();
    r.angular_error = v.template head<3>().norm();
    r.linear_error = v.template tail<3>().norm();
    if (r.angular_error <= options.angular_tolerance && r.linear_error <= options.linear_tolerance) {
      r.converged = true;
      break;
    }
    if (r.iterations == options.max_iterations) break;
    const auto& j = data.tool_J_q;
    jjt.noalias() = j * j.transpose();
    jjt.diagonal().array() += options.damping * options.damping;
    const Eigen::LDLT<Eigen::Matrix<Scalar, 6, 6>> ldlt(jjt);
    Vector dq = j.transpose() * ldlt.solve(v);
    // The damped projector is not exact, so the posture pull would leave a residual task error:
    // fade it out as the pose error vanishes (full strength above 1 mm / 10 mrad).
    const Scalar fade = std::min(Scalar(1), std::max(r.linear_error / Scalar(1e-3), r.angular_error / Scalar(1e-2)));
    const Vector dq0 = (options.nullspace_gain * fade) * (q_rest - r.q);
    dq += dq0 - j.transpose() * ldlt.solve(j * dq0);
    const Scalar biggest = dq.cwiseAbs().maxCoeff();
    if (biggest > options.max_step) dq *= options.max_step / biggest;
    r.q += dq;
    for (Index i = 0; i < n; ++i) r.q(i) = std::clamp(r.q(i), lim.q_min(i) + options.limit_margin, lim.q_max(i) - options.limit_margin);
  }
  return r;
}

}  // namespace tec::robot
