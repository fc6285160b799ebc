#pragma once
/// \file
/// Plug-in contracts of tec/spectral, as checked concepts.
///
/// `HeatIntegrator`: one step of the heat (diffusion) equation M ∂u/∂t = −L u on a cloud,
/// u ← H u with H the step operator of length `time_step()` (paper Eq. 19 for the spectral
/// model, implicit Euler for the exact baseline). Models, each with a static_assert beside
/// it in <tec/spectral/heat.hpp>:
/// - `SpectralHeatIntegrator`  H = Φ diag(e^{−λ δt}) Φᵀ M   (Eq. 19, δt = αh², Eq. 21)
/// - `ImplicitHeatIntegrator`  H = (M + δt L)⁻¹ M           (implicit Euler, factored once)
///
/// Semantic rules a model must keep (not checkable by the compiler):
/// - `step(u)` works in place on a vector of `size()` entries (precondition, asserted in
///   debug builds only), is linear in u and applies exactly one step of length `time_step()`;
/// - it neither allocates nor throws (all workspace is allocated at construction), so it
///   may run inside the exploration tick; it is not re-entrant on one object (the workspace
///   is shared): use one integrator per thread;
/// - the total heat 1ᵀMu is conserved, up to what each model documents;
/// - units: u is a density per point; `time_step()` has units length² (diffusivity 1).
///
/// \code
/// template <tec::HeatIntegrator H>
/// void diffuse(H& h, Eigen::VectorXd& u, int steps) { for (int i = 0; i < steps; ++i) h.step(u); }
/// \endcode

#include <tec/core/types.hpp>

#include <Eigen/Core>

#include <concepts>

namespace tec {

template <class T>
concept HeatIntegrator = RealScalar<typename T::Scalar> &&
    requires(T& integrator, const T& const_integrator, Eigen::Matrix<typename T::Scalar, Eigen::Dynamic, 1>& u) {
      { const_integrator.size() } -> std::convertible_to<Index>;
      { const_integrator.time_step() } -> std::convertible_to<typename T::Scalar>;
      integrator.step(u);
    };

}  // namespace tec
