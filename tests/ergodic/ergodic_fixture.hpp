#pragma once
// Shared by the ergodic tests: a small Fibonacci sphere with a cap target, its Laplacian,
// eigenbasis and kd-tree (built once per executable).
#include <tec/cloud/kdtree.hpp>
#include <tec/spectral/eigenbasis.hpp>
#include <tec/spectral/heat.hpp>
#include <tec/spectral/laplacian.hpp>

#include <Eigen/Core>

#include <cmath>
#include <numbers>

namespace tec::test {

/// n points on a sphere of radius R (Fibonacci lattice), columns.
inline Eigen::Matrix3Xd fibonacci_sphere(Index n, double R) {
  Eigen::Matrix3Xd X(3, n);
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (Index i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (double(i) + 0.5) / double(n);
    const double r = std::sqrt(1.0 - z * z);
    const double t = golden * double(i);
    X.col(i) = R * Eigen::Vector3d(r * std::cos(t), r * std::sin(t), z);
  }
  return X;
}

struct SphereScene {
  static constexpr double radius = 0.05;
  Eigen::Matrix3Xd X;
  KdTree<double> tree;
  double h;
  Eigenbasisd basis;
  Eigen::VectorXd target;  // a cap around +x plus a band: p ∈ {0, 1, 2}
  Eigen::Matrix3Xd normals;

  SphereScene(Index n, Index nK)
      : X(fibonacci_sphere(n, radius)),
        tree(X),
        h(point_spacing(tree)),
        basis(compute_eigenbasis(point_cloud_laplacian(X), nK)),
        target(Eigen::VectorXd::Zero(n)),
        normals(X / radius) {
    for (Index i = 0; i < n; ++i) {
      if (X(0, i) > 0.6 * radius) target[i] = 1.0;
      if (std::abs(X(2, i)) < 0.15 * radius && X(1, i) > 0) target[i] = 2.0;
    }
  }
};

inline const SphereScene& sphere_scene() {
  static const SphereScene scene(1500, 40);
  return scene;
}

}  // namespace tec::test
