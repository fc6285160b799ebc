#pragma once
// Helpers of the sim tests: a damped least-squares IK on tec's own Panda chain, and the
// contact wrench on the pad summed from MuJoCo's contacts (mj_contactForce).
#include <tec/robot/panda.hpp>
#include <tec/sim/mujoco_robot.hpp>

#include <Eigen/Cholesky>

namespace tec::test {

/// q with world_M_tool(q) ≈ target (body-twist DLS from `q0`, projected onto the joint
/// ranges), via tec::robot. Check the result: an unreachable target returns the closest try.
inline Eigen::Matrix<double, 7, 1> panda_ik(const robot::PandaChain<double>& chain, const cga::Motor<double>& target,
                                            Eigen::Matrix<double, 7, 1> q) {
  robot::ChainData<double, 7> data(chain);
  for (int it = 0; it < 200; ++it) {
    robot::update_kinematics(chain, data, q);
    const cga::Vector6<double> e = cga::log(cga::Motor<double>(data.world_M_tool.inverse() * target)).vector6();
    if (e.norm() < 1e-12) break;
    const Eigen::Matrix<double, 6, 6> jjt = data.tool_J_q * data.tool_J_q.transpose() + 1e-6 * Eigen::Matrix<double, 6, 6>::Identity();
    q += data.tool_J_q.transpose() * jjt.ldlt().solve(e);
    q = q.cwiseMax(chain.limits().q_min).cwiseMin(chain.limits().q_max);  // projected onto the joint ranges
  }
  return q;
}

/// Tool pointing straight down (tool +z = world −z) with the tool point at p.
inline cga::Motor<double> tool_down_at(const Eigen::Vector3d& p, double yaw = 0) {
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(3.14159265358979323846, Eigen::Vector3d::UnitX())).toRotationMatrix();
  return cga::Motor<double>(cga::Rotor<double>::from_matrix(r), p);
}

/// Wrench the pad exerts on the environment, [τ about `point`; f], world frame, from the
/// current contacts (call where d->contact and efc_force agree: in the after-step hook).
inline Eigen::Matrix<double, 6, 1> pad_contact_wrench(const mjModel* m, const mjData* d, int pad, const Eigen::Vector3d& point) {
  Eigen::Matrix<double, 6, 1> w = Eigen::Matrix<double, 6, 1>::Zero();
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if (c.geom1 != pad && c.geom2 != pad) continue;
    mjtNum local[6];
    mj_contactForce(m, d, i, local);
    // Contact frame rows: normal (from geom1 to geom2), two tangents; force on geom2.
    Eigen::Matrix3d frame;
    frame << c.frame[0], c.frame[1], c.frame[2], c.frame[3], c.frame[4], c.frame[5], c.frame[6], c.frame[7], c.frame[8];
    Eigen::Vector3d on_geom2 = frame.transpose() * Eigen::Vector3d(local[0], local[1], local[2]);
    const Eigen::Vector3d by_pad = c.geom1 == pad ? on_geom2 : Eigen::Vector3d(-on_geom2);
    w.tail<3>() += by_pad;
    w.head<3>() += (Eigen::Vector3d(c.pos[0], c.pos[1], c.pos[2]) - point).cross(by_pad);
  }
  return w;
}

}  // namespace tec::test
