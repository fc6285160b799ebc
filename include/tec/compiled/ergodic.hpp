#pragma once
/// \file
/// tec::compiled's instantiations for <tec/ergodic/>: the explorer (constructor, target,
/// tick) and its incremental source, the per-agent tangent frame and cubic gradient fit, for
/// the Gaussian and the disk footprints (see <tec/compiled/compiled.hpp>).

#include <tec/ergodic/explorer.hpp>
#include <tec/ergodic/footprint.hpp>
#include <tec/ergodic/gradient.hpp>
#include <tec/ergodic/source.hpp>
#include <tec/ergodic/tangent.hpp>

#include <vector>

#define TEC_COMPILED_ERGODIC_GRADIENT(PREFIX, S, F)                                                              \
  PREFIX template ::tec::GradientFit<S> tec::cubic_gradient<S, std::vector<::tec::Index>,                       \
                                                            Eigen::Matrix<S, Eigen::Dynamic, 1>, F>(           \
      const ::tec::TangentFrame<S>&, const Eigen::Matrix<S, 3, Eigen::Dynamic>&, const std::vector<::tec::Index>&, \
      const Eigen::Matrix<S, Eigen::Dynamic, 1>&, const F&) noexcept;

#define TEC_COMPILED_ERGODIC(PREFIX, S)                                                                         \
  PREFIX template ::tec::TangentFrame<S> tec::tangent_frame<S, std::vector<::tec::Index>>(                      \
      const Eigen::Matrix<S, 3, Eigen::Dynamic>&, const std::vector<::tec::Index>&, const ::tec::Vector3<S>&,  \
      const ::tec::Vector3<S>&);                                                                                \
  TEC_COMPILED_ERGODIC_GRADIENT(PREFIX, S, ::tec::GaussianFootprint<S>)                                         \
  TEC_COMPILED_ERGODIC_GRADIENT(PREFIX, S, ::tec::DiskFootprint<S>)                                           \
  PREFIX template class tec::IncrementalSource<S>;                                                            \
  PREFIX template class tec::Explorer<S, ::tec::GaussianFootprint<S>>;                                        \
  PREFIX template class tec::Explorer<S, ::tec::DiskFootprint<S>>;

#if defined(TEC_COMPILED)
TEC_COMPILED_ERGODIC(extern, double)
TEC_COMPILED_ERGODIC(extern, float)
#endif
