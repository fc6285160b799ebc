#pragma once
/// \file
/// The joint pose of a picture for a wrist camera (CleaningOptions::picture_q).

#include <tec/cga/motor.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>
#include <tec/robot/inverse_kinematics.hpp>
#include <tec/robot/serial_chain.hpp>

#include <Eigen/Geometry>

#include <string>

namespace tec::pipeline {

/// The joint pose of a picture: a wrist camera (`tool_T_camera`, optical axis +z) at
/// `distance` from `look_at`, looking along `view` (unit: from the camera to `look_at`), the
/// camera's x axis as close to `camera_x` (default world +x) as the view allows (world +y when
/// the view is along it). The hover pose keeps the tool's spin about its axis from here, so
/// `camera_x` also chooses the spin the tool cleans with. An oblique view sees what a camera
/// straight above cannot, e.g. a cup's vertical inner wall over the near rim. Throws Error when
/// the arm cannot reach it (the message gives the IK residual).
template <RealScalar Scalar, int Dof>
[[nodiscard]] Eigen::Matrix<Scalar, Dof, 1> picture_pose(const robot::SerialChain<Scalar, Dof>& chain,
                                                         const Eigen::Transform<Scalar, 3, Eigen::Isometry>& tool_T_camera,
                                                         const Vector3<Scalar>& look_at, const Vector3<Scalar>& view, Scalar distance,
                                                         const Eigen::Matrix<Scalar, Dof, 1>& seed,
                                                         const Vector3<Scalar>& camera_x = Vector3<Scalar>::UnitX()) {
  if (!(view.norm() > Scalar(0)) || !view.allFinite() || !(distance > Scalar(0)) || !(camera_x.norm() > Scalar(0)) || !camera_x.allFinite())
    throw InvalidArgument("picture_pose: the view direction and camera_x must be finite and non-zero, the distance > 0");
  Eigen::Transform<Scalar, 3, Eigen::Isometry> tool = Eigen::Transform<Scalar, 3, Eigen::Isometry>::Identity();
  // The camera is rotated with the tool, so aim the camera's axis: solve for the tool rotation
  // that puts camera z along the view, then place the tool so that the camera sits at
  // look_at − distance · view.
  const Eigen::Matrix<Scalar, 3, 3> r_tc = tool_T_camera.linear();
  Eigen::Matrix<Scalar, 3, 3> r_wc;
  r_wc.col(2) = view.normalized();
  const Vector3<Scalar> cx = camera_x.normalized();
  Vector3<Scalar> x = cx - r_wc.col(2).dot(cx) * r_wc.col(2);
  if (x.norm() < Scalar(1e-3)) {
    const Vector3<Scalar> cy = Vector3<Scalar>::UnitZ().cross(cx).norm() > Scalar(1e-3) ? Vector3<Scalar>(Vector3<Scalar>::UnitZ().cross(cx))
                                                                                         : Vector3<Scalar>(Vector3<Scalar>::UnitY());
    x = cy - r_wc.col(2).dot(cy) * r_wc.col(2);
  }
  r_wc.col(0) = x.normalized();
  r_wc.col(1) = r_wc.col(2).cross(r_wc.col(0));
  tool.linear() = r_wc * r_tc.transpose();
  const Vector3<Scalar> camera = look_at - distance * r_wc.col(2);
  tool.translation() = camera - tool.linear() * tool_T_camera.translation();
  const auto ik = robot::inverse_kinematics(chain, cga::Motor<Scalar>::from_isometry(tool), seed);
  if (!ik.converged)
    throw RuntimeError("picture_pose: the arm cannot put the camera at (" + std::to_string(double(camera.x())) + ", " +
                std::to_string(double(camera.y())) + ", " + std::to_string(double(camera.z())) + ") looking at (" +
                std::to_string(double(look_at.x())) + ", " + std::to_string(double(look_at.y())) + ", " +
                std::to_string(double(look_at.z())) + ") (IK residual " + std::to_string(double(ik.linear_error)) + " m)");
  return ik.q;
}

/// The joint pose of a picture straight above `look_at` at `height`, looking down (world −z),
/// the camera's x axis along world +x.
template <RealScalar Scalar, int Dof>
[[nodiscard]] Eigen::Matrix<Scalar, Dof, 1> picture_pose(const robot::SerialChain<Scalar, Dof>& chain,
                                                         const Eigen::Transform<Scalar, 3, Eigen::Isometry>& tool_T_camera,
                                                         const Vector3<Scalar>& look_at, Scalar height,
                                                         const Eigen::Matrix<Scalar, Dof, 1>& seed) {
  return picture_pose(chain, tool_T_camera, look_at, Vector3<Scalar>(-Vector3<Scalar>::UnitZ()), height, seed);
}

}  // namespace tec::pipeline
