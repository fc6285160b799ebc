#pragma once
// What docs/bring-your-own-robot.md's blocks assume: the object's cloud, target, normals and
// pose, the agents' starts, the tool's mounting, an adapter (declared as docs/adapters.md
// shows) and a wrench sensor.
#include <tec/tec.hpp>

#include <vector>

inline tec::PointCloudd cloud;
inline Eigen::VectorXd target;
inline Eigen::Matrix3Xd cloud_normals;
inline std::vector<Eigen::Vector3d> starts;
inline Eigen::Isometry3d world_T_object = Eigen::Isometry3d::Identity();
inline tec::cga::Motord flange_M_tool;

struct MyRobot {
  using Scalar = double;
  static constexpr int dof = 7;
  static constexpr bool commands_include_gravity = true;
  tec::Index joint_count() const;
  bool read(tec::hw::RobotState<double, 7>& s);
  bool write(const tec::hw::TorqueCommand<double, 7>& c);
};
static_assert(tec::hw::ReadWriteRobot<MyRobot>);

struct MySensor {
  bool read(tec::hw::WrenchSample<double>& out);
};
inline MySensor sensor;
