#pragma once
/// \file
/// Exploration agents (paper Eq. 6 and Table II): the virtual point that moves over the
/// surface, driven by the potential's gradient.
///
/// - `SecondOrderAgent` (Eq. 6, the paper's): a = drive(∇u) (≤ a_max);
///   x ← x + v dt + ½ a dt²; v ← clip(v + a dt, v_max).
/// - `FirstOrderAgent`: v = drive(∇u) (≤ v_max); x ← x + v dt.
/// clip(w, m) = w·min(1, m/|w|) (the norm is limited, the direction kept).
///
/// **The drive** (`GradientDrive`). `raw` (the default) is Eq. 6 with a gain and the limits:
/// a = clip(gain·∇u, a_max) (first order: v = clip(gain·∇u, v_max)). `unit` is the authors'
/// code: the gradient's direction only, a = a_max ∇u/|∇u| (their unit gradient times the
/// potential at the agent, clipped to a_max, is that once u exceeds a_max). Measured on the
/// bunny (docs/exploration.md, "Trapping"): with `unit`, 3 of 10 starts stall on covered
/// plateaus of u, where a tiny gradient of noisy direction still commands full acceleration
/// and the agent turns on the spot; with `raw` the agent coasts across such plateaus on its
/// momentum and none stalls.

/// `transport_tangent` carries a velocity from one tangent plane to the next (the explorer
/// calls it after each re-projection onto the surface).
///
/// Units: the authors step once per tick, dt = 1 tick, v_max = 3 mm/tick (one voxel),
/// a_max = 3 mm/tick² (Table II); metres and ticks here.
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

/// How the gradient drives an agent (see the file comment).
enum class GradientDrive {
  raw,  ///< a = clip(gain ∇u, a_max) (first order: v = clip(gain ∇u, v_max)): Eq. 6 (default)
  unit  ///< a = a_max ∇u/|∇u| (first order: v = v_max ∇u/|∇u|): the authors' code
};

/// Limits and time step of an agent (Table II).
template <RealScalar Scalar>
struct AgentLimits {
  Scalar v_max = Scalar(3e-3);  ///< |ẋ| ≤ v_max (m per unit time)
  Scalar a_max = Scalar(3e-3);  ///< |ẍ| ≤ a_max (second-order agent)
  Scalar dt = Scalar(1);        ///< time step (1 tick)
  Scalar gain = Scalar(1);      ///< `raw` drive: ẍ (or ẋ) = gain · ∇u before clipping
  GradientDrive drive = GradientDrive::raw;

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

/// The drive vector of limit m for the gradient g: m g/|g| (`unit`; 0 if g = 0) or
/// clip(gain g, m) (`raw`).
template <RealScalar Scalar>
[[nodiscard]] Vector3<Scalar> drive_vector(const Vector3<Scalar>& g, Scalar m, const AgentLimits<Scalar>& l) noexcept {
  if (l.drive == GradientDrive::raw) return clip_norm<Scalar>(l.gain * g, m);
  const Scalar n = g.norm();
  if (!(n > Scalar(0)) || !std::isfinite(static_cast<double>(n))) return Vector3<Scalar>::Zero();
  return g * (m / n);
}

/// Carries a velocity from the tangent plane with unit normal `n_from` to the one with unit
/// normal `n_to` (the surface-bound agent after its re-projection, Eq. 27): the minimal
/// rotation taking n_from to n_to (R v = c v + w × v + w (w·v)/(1 + c), c = n_from·n_to,
/// w = n_from × n_to; a discrete parallel transport), then the remaining component along
/// n_to is removed and |v| restored. If the normals are opposite or not unit (c ≤ −1 + 1e-6,
/// e.g. no previous plane) only the projection and rescaling are done; a velocity along n_to
/// becomes 0. O(1), noexcept.
template <RealScalar Scalar>
[[nodiscard]] Vector3<Scalar> transport_tangent(const Vector3<Scalar>& v, const Vector3<Scalar>& n_from,
                                               const Vector3<Scalar>& n_to) noexcept {
  const Scalar speed = v.norm();
  if (!(speed > Scalar(0))) return Vector3<Scalar>::Zero();
  Vector3<Scalar> r = v;
  const Scalar c = n_from.dot(n_to);
  if (c > Scalar(-1) + Scalar(1e-6) && std::abs(n_from.squaredNorm() - Scalar(1)) < Scalar(1e-3)) {
    const Vector3<Scalar> w = n_from.cross(n_to);
    r = c * v + w.cross(v) + w * (w.dot(v) / (Scalar(1) + c));
  }
  r -= n_to * n_to.dot(r);
  const Scalar t = r.norm();
  if (!(t > speed * Scalar(1e-6))) return Vector3<Scalar>::Zero();
  return r * (speed / t);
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
    const Vector3<Scalar> a = drive_vector<Scalar>(gradient, limits.a_max, limits);
    position += velocity * dt + (Scalar(0.5) * dt * dt) * a;
    velocity = clip_norm<Scalar>(velocity + a * dt, limits.v_max);
  }
};

/// ẋ = drive(∇u) with limit v_max.
template <RealScalar Scalar>
struct FirstOrderAgent {
  Vector3<Scalar> position = Vector3<Scalar>::Zero();
  Vector3<Scalar> velocity = Vector3<Scalar>::Zero();
  AgentLimits<Scalar> limits;

  FirstOrderAgent() = default;
  FirstOrderAgent(const Vector3<Scalar>& x, const AgentLimits<Scalar>& l) : position(x), limits(l) { l.validate(); }

  void step(const Vector3<Scalar>& gradient) noexcept {
    velocity = drive_vector<Scalar>(gradient, limits.v_max, limits);
    position += velocity * limits.dt;
  }
};

/// Which agent model an explorer simulates.
enum class AgentModel { second_order, first_order };

}  // namespace tec
