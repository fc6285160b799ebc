#pragma once
/// \file
/// tec::compiled's instantiations for <tec/cga/>: the sphere/plane fit and the tangent space
/// at kNN indices of a 3×n matrix (see <tec/compiled/compiled.hpp>).

#include <tec/cga/fit.hpp>
#include <tec/cga/tangent_space.hpp>

#include <vector>

#define TEC_COMPILED_CGA(PREFIX, S)                                                                             \
  PREFIX template ::tec::cga::SurfaceFit<S>                                                                     \
  tec::cga::fit_sphere_or_plane_at<Eigen::Matrix<S, 3, Eigen::Dynamic>, std::vector<::tec::Index>>(            \
      const Eigen::MatrixBase<Eigen::Matrix<S, 3, Eigen::Dynamic>>&, const std::vector<::tec::Index>&,          \
      const ::tec::cga::FitOptions<S>&);                                                                        \
  PREFIX template ::tec::cga::TangentSpace<S>                                                                   \
  tec::cga::tangent_space_at<Eigen::Matrix<S, 3, Eigen::Dynamic>, std::vector<::tec::Index>>(                  \
      const Eigen::MatrixBase<Eigen::Matrix<S, 3, Eigen::Dynamic>>&, const std::vector<::tec::Index>&,          \
      const ::tec::Vector3<S>&, const ::tec::Vector3<S>&, const ::tec::cga::FitOptions<S>&);

#if defined(TEC_COMPILED)
TEC_COMPILED_CGA(extern, double)
TEC_COMPILED_CGA(extern, float)
#endif
