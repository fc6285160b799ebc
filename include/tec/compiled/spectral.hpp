#pragma once
/// \file
/// tec::compiled's instantiations for <tec/spectral/>: the point-cloud and mesh Laplacians,
/// the eigenbasis and the spectral heat integrator (see <tec/compiled/compiled.hpp>).

#include <tec/spectral/eigenbasis.hpp>
#include <tec/spectral/heat.hpp>
#include <tec/spectral/laplacian.hpp>

#define TEC_COMPILED_SPECTRAL(PREFIX, S)                                                                        \
  PREFIX template ::tec::LaplacianMatrices<S> tec::point_cloud_laplacian<S>(                                   \
      const Eigen::Matrix<S, 3, Eigen::Dynamic>&, const ::tec::PointCloudLaplacianOptions&,                     \
      ::tec::LaplacianWorkspace<S>&);                                                                           \
  PREFIX template ::tec::LaplacianMatrices<S> tec::point_cloud_laplacian<S>(                                   \
      const Eigen::Matrix<S, 3, Eigen::Dynamic>&, const ::tec::PointCloudLaplacianOptions&);                    \
  PREFIX template ::tec::LaplacianMatrices<S> tec::point_cloud_laplacian<S>(const ::tec::PointCloud<S>&,       \
                                                                            const ::tec::PointCloudLaplacianOptions&); \
  PREFIX template ::tec::LaplacianMatrices<S> tec::mesh_laplacian<S>(const ::tec::TriangleMesh<S>&, double,    \
                                                                     ::tec::LaplacianWorkspace<S>&);            \
  PREFIX template ::tec::LaplacianMatrices<S> tec::mesh_laplacian<S>(const ::tec::TriangleMesh<S>&, double);   \
  PREFIX template ::tec::Eigenbasis<S> tec::compute_eigenbasis<S>(                                             \
      const Eigen::SparseMatrix<S>&, const Eigen::Matrix<S, Eigen::Dynamic, 1>&, ::tec::Index,                  \
      const ::tec::EigenbasisOptions&);                                                                        \
  PREFIX template class tec::SpectralHeatIntegrator<S>;

#if defined(TEC_COMPILED)
TEC_COMPILED_SPECTRAL(extern, double)
TEC_COMPILED_SPECTRAL(extern, float)
#endif
