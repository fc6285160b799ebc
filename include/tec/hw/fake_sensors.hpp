#pragma once
/// \file
/// Reference models of the sensor concepts: a wrench sensor whose sample the test sets
/// (`FakeWrenchSensor`), and a camera that returns a fixed world-frame cloud as seen from a
/// pose (`FakeCamera`). They document the concepts' rules by example: a wrench read never
/// blocks and returns the latest sample (its stamp tells the consumer how old it is); a camera
/// capture returns the cloud in the camera frame together with world_T_camera.
///
/// \code
/// tec::hw::FakeWrenchSensor<double> ft;
/// ft.set(wrench, now);            // a new measurement
/// tec::hw::WrenchSample<double> w;
/// ft.read(w);                     // w.valid, w.stamp == now, w.sequence incremented
/// \endcode

#include <tec/cloud/point_cloud.hpp>
#include <tec/hw/concepts.hpp>

#include <Eigen/Geometry>

namespace tec::hw {

template <RealScalar Scalar_>
class FakeWrenchSensor {
 public:
  using Scalar = Scalar_;
  using Vector6 = Eigen::Matrix<Scalar, 6, 1>;
  /// A new measurement taken at `stamp` (robot clock).
  void set(const Vector6& wrench, double stamp, WrenchFrame frame = WrenchFrame::tool) noexcept {
    sample_.wrench = wrench;
    sample_.stamp = stamp;
    sample_.frame = frame;
    sample_.valid = true;
    ++sample_.sequence;
  }
  /// The sensor reports an error (e.g. a disconnected cable) until the next set().
  void fail() noexcept { sample_.valid = false; }
  bool read(WrenchSample<Scalar>& out) noexcept {
    out = sample_;
    return sample_.sequence > 0;
  }

 private:
  WrenchSample<Scalar> sample_;
};

template <RealScalar Scalar_>
class FakeCamera {
 public:
  using Scalar = Scalar_;
  using Isometry = Eigen::Transform<Scalar, 3, Eigen::Isometry>;
  FakeCamera(PointCloud<Scalar> world_cloud, const Isometry& world_T_camera) : world_(std::move(world_cloud)), pose_(world_T_camera) {}
  void set_pose(const Isometry& world_T_camera) { pose_ = world_T_camera; }
  bool capture(PointCloud<Scalar>& cloud, Isometry& world_T_camera) {
    cloud = world_;
    const Isometry camera_T_world = pose_.inverse();
    cloud.positions = camera_T_world * world_.positions;  // Eigen applies the isometry to columns
    if (cloud.has_normals()) cloud.normals = camera_T_world.linear() * world_.normals;
    world_T_camera = pose_;
    return true;
  }

 private:
  PointCloud<Scalar> world_;
  Isometry pose_;
};

static_assert(WrenchSensor<FakeWrenchSensor<double>>, "FakeWrenchSensor must model WrenchSensor");
static_assert(PointCloudCamera<FakeCamera<double>>, "FakeCamera must model PointCloudCamera");

}  // namespace tec::hw
