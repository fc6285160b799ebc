// A user's control loop, fixed for the build-time benchmark (benchmarks/build_time.cpp):
// the Panda chain and the line-tracking impedance law, double only (as a robot driver is).
#include <tec/control/control.hpp>
#include <tec/robot/robot.hpp>

#include <cstdio>

int main() {
  const auto chain = tec::robot::panda<double>(tec::cga::Motord(tec::cga::Rotord(), Eigen::Vector3d(0, 0, 0.15)));
  tec::robot::ChainData<double, 7> data(chain);
  tec::control::LineImpedanceController<double, 7> controller(chain);
  const Eigen::Matrix<double, 7, 1> q = tec::robot::panda_ready_pose<double>();
  const Eigen::Matrix<double, 7, 1> dq = Eigen::Matrix<double, 7, 1>::Zero();
  tec::robot::update_kinematics(chain, data, q);
  const tec::cga::Lined target = tec::robot::tool_z_line(tec::cga::Motord(data.world_M_tool)).flipped();
  tec::control::MeasuredWrench<double> wrench;
  wrench.valid = true;
  wrench.wrench << 0, 0, 0, 0, 0, 5;
  Eigen::Matrix<double, 7, 1> tau;
  for (int t = 0; t < 1000; ++t) controller.step(q, dq, target, wrench, 0.001, tau);
  std::printf("tau0 = %g\n", tau(0));
  return 0;
}
