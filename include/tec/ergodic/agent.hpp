#pragma once
/// \file
/// Exploration agents (paper Eq. 6 and Table II): the virtual point that moves over the
/// surface, driven by the potential's gradient.
///
/// - `SecondOrderAgent` (Eq. 6, the paper's): a = clip(g·∇u, a_max);
///   x ← x + v dt + ½ a dt²; v ← clip(v + a dt, v_max), with g the `gain` (1: ẍ = ∇u).
/// - `FirstOrderAgent`: v = clip(g·∇u, v_max); x ← x + v dt.
/// clip(w, m) = w·min(1, m/|w|) (the norm is limited, the direction kept).
///
/// Units: the authors step once per tick, dt = 1 tick, v_max = 3 mm/tick (one voxel),
/// a_max = 3 mm/tick² (Table II; the authors' code uses 2·v_max); metres and ticks here.
/// The explorer re-projects x onto the surface at the next tick (Eq. 27).
///
/// O(1), noexcept, allocation-free.
///
/// \code
/// tec::AgentLimits<double> lim{.v_max = 3e-3, .a_max = 3e-3};
/// tec::SecondOrderAgent<double> agent(start, lim);
/// agent.step(gradient);
/// \endcode

#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <cmath>
#include <string>

namespace tec {

/// Limits and time step of an agent (Table II).
template <RealScalar Scalar>
struct AgentLimits {
  Scalar v_max = Scalar(3e-3);  ///< |ẋ| ≤ v_max (m per unit time)
  Scalar a_max = Scalar(3e-3);  ///< |ẍ| ≤ a_max (second-order agent)
  Scalar dt = Scalar(1);        ///< time step (1 tick)
  Scalar gain = Scalar(1);      ///< ẍ (or ẋ) = gain · ∇u before clipping

  /// Throws InvalidArgument unless every value is positive and finite.
  void validate() const {
    auto check = [](Scalar v, const char* name) {
      if (!(v > Scalar(0)) || !std::isfinite(static_cast<double>(v)))
        throw InvalidArgument(std::string("AgentLimits: ") + name + " = " + std::to_string(double(v)) +
                              " must be positive and finite");
    };
    check(v_max, "v_max");
    check(a_max, "a_max");
    check(dt, "dt");
    check(gain, "gain");
  }
};

/// w·min(1, m/|w|).
template <RealScalar Scalar>
[[nodiscard]] Vector3<Scalar> clip_norm(const Vector3<Scalar>& w, Scalar m) noexcept {
  const Scalar n = w.norm();
  if (!(n > m)) return w;
  return w * (m / n);
}

/// Eq. 6 with acceleration and velocity limits.
template <RealScalar Scalar>
struct SecondOrderAgent {
  Vector3<Scalar> position = Vector3<Scalar>::Zero();
  Vector3<Scalar> velocity = Vector3<Scalar>::Zero();
  AgentLimits<Scalar> limits;

  SecondOrderAgent() = default;
  SecondOrderAgent(const Vector3<Scalar>& x, const AgentLimits<Scalar>& l) : position(x), limits(l) { l.validate(); }

  /// One step driven by the gradient ∇u at the (projected) position.
  void step(const Vector3<Scalar>& gradient) noexcept {
    const Scalar dt = limits.dt;
    const Vector3<Scalar> a = clip_norm<Scalar>(limits.gain * gradient, limits.a_max);
    position += velocity * dt + (Scalar(0.5) * dt * dt) * a;
    velocity = clip_norm<Scalar>(velocity + a * dt, limits.v_max);
  }
};

/// ẋ = clip(g ∇u, v_max).
template <RealScalar Scalar>
struct FirstOrderAgent {
  Vector3<Scalar> position = Vector3<Scalar>::Zero();
  Vector3<Scalar> velocity = Vector3<Scalar>::Zero();
  AgentLimits<Scalar> limits;

  FirstOrderAgent() = default;
  FirstOrderAgent(const Vector3<Scalar>& x, const AgentLimits<Scalar>& l) : position(x), limits(l) { l.validate(); }

  void step(const Vector3<Scalar>& gradient) noexcept {
    velocity = clip_norm<Scalar>(limits.gain * gradient, limits.v_max);
    position += velocity * limits.dt;
  }
};

/// Which agent model an explorer simulates.
enum class AgentModel { second_order, first_order };

}  // namespace tec
