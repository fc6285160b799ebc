// Damped-least-squares IK on motors: reaches poses the arm can reach, says so when it cannot.
#include <tec/robot/robot.hpp>

#include <catch2/catch.hpp>

#include <random>

using namespace tec;
using Vec7 = Eigen::Matrix<double, 7, 1>;

TEST_CASE("IK reaches random reachable Panda poses from a nearby seed") {
  const auto chain = robot::panda<double>(cga::Motord(cga::Rotord(), Eigen::Vector3d(0, 0, 0.15)));
  robot::ChainData<double, 7> data(chain);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const auto& lim = chain.limits();
  int converged = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Vec7 q_true;
    for (int i = 0; i < 7; ++i) {
      const double mid = 0.5 * (lim.q_min(i) + lim.q_max(i)), half = 0.5 * (lim.q_max(i) - lim.q_min(i));
      q_true(i) = mid + 0.6 * half * u(rng);
    }
    robot::update_kinematics(chain, data, q_true);
    const cga::Motord target = data.world_M_tool;
    Vec7 seed = q_true;
    for (int i = 0; i < 7; ++i) seed(i) += 0.3 * u(rng);
    const auto r = robot::inverse_kinematics(chain, target, seed);
    INFO("trial " << trial << " iterations " << r.iterations << " errors " << r.linear_error << " m, " << r.angular_error << " rad");
    if (r.converged) {
      ++converged;
      robot::update_kinematics(chain, data, r.q);
      CHECK((data.world_M_tool.translation() - target.translation()).norm() < 2e-5);
      const Eigen::Matrix3d dr = data.world_M_tool.rotation_matrix().transpose() * target.rotation_matrix();
      CHECK(Eigen::AngleAxisd(dr).angle() < 2e-4);
      for (int i = 0; i < 7; ++i) {
        CHECK(r.q(i) >= lim.q_min(i));
        CHECK(r.q(i) <= lim.q_max(i));
      }
    }
  }
  CHECK(converged >= 18);
}

TEST_CASE("IK on an unreachable pose stops with a finite answer and converged == false") {
  const auto chain = robot::panda<double>();
  const cga::Motord far(cga::Rotord(), Eigen::Vector3d(2.0, 0, 0.5));  // 2 m away: out of reach
  const auto r = robot::inverse_kinematics(chain, far, robot::panda_ready_pose<double>());
  CHECK_FALSE(r.converged);
  CHECK(r.q.allFinite());
  CHECK(r.linear_error > 0.5);
  Vec7 bad = robot::panda_ready_pose<double>();
  bad(2) = std::nan("");
  CHECK_THROWS_AS(robot::inverse_kinematics(chain, far, bad), InvalidArgument);
}
