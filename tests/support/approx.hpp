#pragma once
// Tolerance helpers for Eigen types, shared by every test. Always give a tolerance:
// Catch's Approx(0.0) without a margin accepts only an exact zero.

#include <catch2/catch.hpp>

#include <Eigen/Core>

#include <cmath>
#include <sstream>
#include <string>

namespace tec::test {

/// max |a - b| over all entries (infinity when shapes differ or a NaN appears).
template <class A, class B>
double max_abs_diff(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return INFINITY;
  double worst = 0;
  for (Eigen::Index j = 0; j < a.cols(); ++j)
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      const double d = std::abs(static_cast<double>(a(i, j)) - static_cast<double>(b(i, j)));
      if (!(d <= worst)) worst = std::isnan(d) ? INFINITY : d;
    }
  return worst;
}

/// Catch2 matcher: every entry within `abs_tol + rel_tol * max|expected|`.
template <class Expected>
class IsCloseMatcher : public Catch::MatcherBase<Expected> {
 public:
  IsCloseMatcher(Expected expected, double abs_tol, double rel_tol)
      : expected_(std::move(expected)), abs_tol_(abs_tol), rel_tol_(rel_tol) {}

  template <class Actual>
  bool match(const Actual& actual) const {
    const double scale = expected_.size() ? static_cast<double>(expected_.cwiseAbs().maxCoeff()) : 0.0;
    last_ = max_abs_diff(actual, expected_);
    return last_ <= abs_tol_ + rel_tol_ * scale;
  }
  bool match(const Expected& actual) const override { return match<Expected>(actual); }

  std::string describe() const override {
    std::ostringstream os;
    os << "is close (abs " << abs_tol_ << ", rel " << rel_tol_ << ") to\n"
       << expected_ << "\n(max |diff| was " << last_ << ")";
    return os.str();
  }

 private:
  Expected expected_;
  double abs_tol_, rel_tol_;
  mutable double last_ = 0;
};

template <class Derived>
auto IsClose(const Eigen::MatrixBase<Derived>& expected, double abs_tol, double rel_tol = 0) {
  using Plain = typename Derived::PlainObject;
  return IsCloseMatcher<Plain>(Plain(expected), abs_tol, rel_tol);
}

/// Tolerance for a scalar type: a multiple of its epsilon.
template <class Scalar>
constexpr double eps_tol(double ulps = 100) {
  return ulps * static_cast<double>(Eigen::NumTraits<Scalar>::epsilon());
}

}  // namespace tec::test
