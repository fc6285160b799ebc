#pragma once
// Shared helpers of the tec/cga tests: seeded random inputs and per-scalar tolerances.

#include <tec/cga/cga.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <type_traits>

namespace tec::cga::test {

/// Tolerance for values of order 1 (double: 1e-11, float: 2e-5).
template <class Scalar>
constexpr double tol() {
  return std::is_same_v<Scalar, float> ? 2e-5 : 1e-11;
}

struct Rng {
  std::mt19937 gen;
  explicit Rng(unsigned seed) : gen(seed) {}
  double uniform(double a = -1, double b = 1) { return std::uniform_real_distribution<double>(a, b)(gen); }
  template <class Scalar>
  Vector3<Scalar> vec3(double a = -1, double b = 1) {
    return Vector3<Scalar>(Scalar(uniform(a, b)), Scalar(uniform(a, b)), Scalar(uniform(a, b)));
  }
  template <class Scalar>
  Vector3<Scalar> unit3() {
    Eigen::Vector3d v;
    do v = Eigen::Vector3d(uniform(), uniform(), uniform());
    while (v.norm() < 0.1 || v.norm() > 1);
    return v.normalized().cast<Scalar>();
  }
  /// A twist with rotation angle up to max_angle and translation up to max_t per axis.
  template <class Scalar>
  Twist<Scalar> twist(double max_angle, double max_t) {
    return Twist<Scalar>(Vector3<Scalar>(unit3<Scalar>() * Scalar(uniform(0, max_angle))), vec3<Scalar>(-max_t, max_t));
  }
  template <class Scalar>
  Motor<Scalar> motor(double max_angle = 3.0, double max_t = 1.0) {
    return Motor<Scalar>(Rotor<Scalar>(unit3<Scalar>(), Scalar(uniform(-max_angle, max_angle))), vec3<Scalar>(-max_t, max_t));
  }
  template <class Scalar, BladeSet B>
  Multivector<Scalar, B> multivector() {
    Multivector<Scalar, B> m;
    for (std::size_t k = 0; k < m.size; ++k) m[k] = Scalar(uniform());
    return m;
  }
};

/// The three input families of the property batteries.
enum class Family { identity, near_identity, random };
inline const char* family_name(Family f) {
  return f == Family::identity ? "identity" : f == Family::near_identity ? "near-identity (1e-8)" : "random";
}

template <class Scalar>
Motor<Scalar> motor_of(Family f, Rng& rng) {
  if (f == Family::identity) return Motor<Scalar>();
  if (f == Family::near_identity) return Motor<Scalar>::exp(rng.twist<Scalar>(1e-8, 1e-8));
  return rng.motor<Scalar>();
}

template <class Scalar>
Eigen::Transform<Scalar, 3, Eigen::Isometry> iso_of(const Motor<Scalar>& m) {
  return m.isometry();
}

}  // namespace tec::cga::test
