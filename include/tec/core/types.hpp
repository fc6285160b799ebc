#pragma once
/// \file
/// Small types and scalar concepts shared by every module.

#include <Eigen/Core>

#include <concepts>
#include <type_traits>

namespace tec {

/// Index type of every container in tec (Eigen's signed index).
using Index = Eigen::Index;

/// A real scalar tec's numerics can be instantiated with: float, double, long double, or
/// a user type (e.g. an autodiff scalar) that Eigen knows through `NumTraits`.
template <class T>
concept RealScalar = requires(T a, T b) {
  { a + b } -> std::convertible_to<T>;
  { a * b } -> std::convertible_to<T>;
  { a < b } -> std::convertible_to<bool>;
  typename Eigen::NumTraits<T>::Real;
} && !std::is_integral_v<T>;

template <class Scalar>
using Vector3 = Eigen::Matrix<Scalar, 3, 1>;

}  // namespace tec
