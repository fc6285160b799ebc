#pragma once
/// \file
/// The Franka Emika Panda (the paper's robot, §V): modified DH (Craig) from Franka's
/// documentation, flange 0.107 m past joint 7, the joint limits libfranka 0.9 and the URDFs
/// use, and the link inertias of Gaz et al. 2019 (RA-L, "Dynamic identification of the Franka
/// Emika Panda robot with retrieval of feasible parameters"; same numbers in franka_ros and
/// MuJoCo Menagerie).
///
/// | joint | a (m)   | d (m) | α (rad) |
/// |-------|---------|-------|---------|
/// | 1     | 0       | 0.333 | 0       |
/// | 2     | 0       | 0     | −π/2    |
/// | 3     | 0       | 0.316 | π/2     |
/// | 4     | 0.0825  | 0     | π/2     |
/// | 5     | −0.0825 | 0.384 | −π/2    |
/// | 6     | 0       | 0     | π/2     |
/// | 7     | 0.088   | 0     | π/2     |
/// | flange| 0       | 0.107 | 0       |
///
/// Limits: q_max = [2.8973, 1.7628, 2.8973, −0.0698, 2.8973, 3.7525, 2.8973],
/// q_min = [−2.8973, −1.7628, −2.8973, −3.0718, −2.8973, −0.0175, −2.8973] rad,
/// dq_max = [2.175 ×4, 2.61 ×3] rad/s, τ_max = [87 ×4, 12 ×3] Nm, dτ/dt ≤ 1000 Nm/s.
/// The tool frame defaults to the flange (no hand rotation); pass the sensor + sponge offset
/// as `flange_M_tool`. The base is the world frame.
///
/// \code
/// auto chain = tec::robot::panda<double>(tec::cga::Motord(tec::cga::Rotord(), {0, 0, 0.12}));
/// \endcode

#include <tec/robot/inertia.hpp>
#include <tec/robot/serial_chain.hpp>

#include <vector>

namespace tec::robot {

template <RealScalar Scalar>
using PandaChain = SerialChain<Scalar, 7>;

/// The Panda's joint limits (see the file docs).
template <RealScalar Scalar>
[[nodiscard]] JointLimits<Scalar, 7> panda_limits() {
  JointLimits<Scalar, 7> l;
  l.q_max << Scalar(2.8973), Scalar(1.7628), Scalar(2.8973), Scalar(-0.0698), Scalar(2.8973), Scalar(3.7525), Scalar(2.8973);
  l.q_min << Scalar(-2.8973), Scalar(-1.7628), Scalar(-2.8973), Scalar(-3.0718), Scalar(-2.8973), Scalar(-0.0175), Scalar(-2.8973);
  l.dq_max << Scalar(2.175), Scalar(2.175), Scalar(2.175), Scalar(2.175), Scalar(2.61), Scalar(2.61), Scalar(2.61);
  l.tau_max << Scalar(87), Scalar(87), Scalar(87), Scalar(87), Scalar(12), Scalar(12), Scalar(12);
  l.dtau_max.setConstant(Scalar(1000));
  return l;
}

/// The Panda's modified DH table (see the file docs).
template <RealScalar Scalar>
[[nodiscard]] std::vector<DhRow<Scalar>> panda_dh() {
  const Scalar h = Scalar(1.57079632679489661923132169163975144L);
  return {{Scalar(0), Scalar(0.333), Scalar(0)},       {Scalar(0), Scalar(0), -h},
          {Scalar(0), Scalar(0.316), h},               {Scalar(0.0825), Scalar(0), h},
          {Scalar(-0.0825), Scalar(0.384), -h},        {Scalar(0), Scalar(0), h},
          {Scalar(0.088), Scalar(0), h}};
}

/// The Panda chain with limits, tool frame = flange · flange_M_tool.
template <RealScalar Scalar>
[[nodiscard]] PandaChain<Scalar> panda(const cga::Motor<Scalar>& flange_M_tool = cga::Motor<Scalar>()) {
  const cga::Motor<Scalar> flange(cga::Rotor<Scalar>(), Vector3<Scalar>(Scalar(0), Scalar(0), Scalar(0.107)));
  return PandaChain<Scalar>::from_modified_dh(panda_dh<Scalar>(), flange, flange_M_tool).with_limits(panda_limits<Scalar>());
}

/// Gaz et al. 2019 link inertias (links 1..7 in the DH link frames) plus the Franka hand on
/// the flange as the 8th entry (drop it when a sensor/sponge replaces the hand).
template <RealScalar Scalar>
[[nodiscard]] std::vector<LinkInertia<Scalar>> panda_inertias() {
  using L = LinkInertia<Scalar>;
  using V = Vector3<Scalar>;
  auto s = [](double x) { return Scalar(x); };
  return {
      L::from_components(s(4.970684), V(s(0.003875), s(0.002081), s(-0.04762)), s(0.70337), s(0.70661), s(0.009117), s(-0.000139), s(0.006772), s(0.019169)),
      L::from_components(s(0.646926), V(s(-0.003141), s(-0.02872), s(0.003495)), s(0.007962), s(0.02811), s(0.025995), s(-0.003925), s(0.010254), s(0.000704)),
      L::from_components(s(3.228604), V(s(0.027518), s(0.039252), s(-0.066502)), s(0.037242), s(0.036155), s(0.01083), s(-0.004761), s(-0.011396), s(-0.012805)),
      L::from_components(s(3.587895), V(s(-0.05317), s(0.104419), s(0.027454)), s(0.025853), s(0.019552), s(0.028323), s(0.007796), s(-0.001332), s(0.008641)),
      L::from_components(s(1.225946), V(s(-0.011953), s(0.041065), s(-0.038437)), s(0.035549), s(0.029474), s(0.008627), s(-0.002117), s(-0.004037), s(0.000229)),
      L::from_components(s(1.666555), V(s(0.060149), s(-0.014117), s(-0.010517)), s(0.001964), s(0.004354), s(0.005433), s(0.000109), s(-0.001158), s(0.000341)),
      L::from_components(s(0.735522), V(s(0.010517), s(-0.004252), s(0.061597)), s(0.012516), s(0.010027), s(0.004815), s(-0.000428), s(-0.001196), s(-0.000741)),
      L::from_components(s(0.73), V(s(-0.01), s(0), s(0.03)), s(0.001), s(0.0025), s(0.0017), s(0), s(0), s(0)),
  };
}

/// A comfortable configuration away from limits and singularities (the "ready" pose of
/// Franka's examples): tool pointing down in front of the robot.
template <RealScalar Scalar>
[[nodiscard]] Eigen::Matrix<Scalar, 7, 1> panda_ready_pose() {
  Eigen::Matrix<Scalar, 7, 1> q;
  const Scalar pi = Scalar(3.14159265358979323846264338327950288L);
  q << Scalar(0), -pi / Scalar(4), Scalar(0), Scalar(-3) * pi / Scalar(4), Scalar(0), pi / Scalar(2), pi / Scalar(4);
  return q;
}

}  // namespace tec::robot
