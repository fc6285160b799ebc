#pragma once
/// \file
/// The pre-processing of §V-A1/§IV-A as one immutable value: from the acquired surface, the
/// kd-tree T(P), the point spacing h, the Laplacian (L, M), the eigenbasis (λ, Φ) and the
/// spectral heat integrator with δt = α h² (Eq. 21). Built once per object; rigid motions
/// and target changes never rebuild it (the explorer takes the object's pose and the new
/// target). The build is the slow part of the pipeline (tens to hundreds of ms), so the
/// cleaning task runs it while the robot waits at the hover pose, as the paper does.
///
/// Non-copyable and non-movable: the integrator references the basis, the explorer the tree.
///
/// \code
/// tec::pipeline::SurfaceModel<double> model(surface.cloud, {.n_eigen = 100, .alpha = 10});
/// tec::Explorer<double> ex(model.tree(), model.heat(), surface.target, footprint, opt, starts);
/// \endcode

#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/point_cloud.hpp>
#include <tec/core/error.hpp>
#include <tec/spectral/eigenbasis.hpp>
#include <tec/spectral/heat.hpp>
#include <tec/spectral/laplacian.hpp>

#include <chrono>
#include <memory>
#include <string>

namespace tec::pipeline {

template <RealScalar Scalar>
struct SurfaceModelOptions {
  Index n_eigen = 100;                  ///< nK (the paper recommends 100)
  Scalar alpha{10};                     ///< δt = α h² (Eq. 21; the paper recommends 10)
  PointCloudLaplacianOptions laplacian{};  ///< neighbours (30), mollification, mode
  EigenbasisOptions eigen{};
};

template <RealScalar Scalar>
class SurfaceModel {
 public:
  /// Builds everything (see the file docs). Throws what the stages throw (too few points,
  /// a non-converging eigensolver: each names the stage), plus InvalidArgument for
  /// n_eigen ≥ the point count.
  SurfaceModel(PointCloud<Scalar> cloud, const SurfaceModelOptions<Scalar>& options)
      : cloud_(std::move(cloud)), tree_(cloud_), options_(options) {
    if (options.n_eigen < 2 || options.n_eigen >= cloud_.size())
      throw InvalidArgument("SurfaceModel: n_eigen = " + std::to_string(options.n_eigen) + " needs 2 <= n_eigen < points (" +
                            std::to_string(cloud_.size()) + ")");
    using clock = std::chrono::steady_clock;
    spacing_ = point_spacing(tree_);
    const auto t0 = clock::now();
    const LaplacianMatrices<Scalar> lm = point_cloud_laplacian(cloud_.positions, options.laplacian);
    const auto t1 = clock::now();
    basis_ = std::make_unique<Eigenbasis<Scalar>>(compute_eigenbasis(lm, options.n_eigen, options.eigen));
    const auto t2 = clock::now();
    heat_ = std::make_unique<SpectralHeatIntegrator<Scalar>>(*basis_, diffusion_time_step(options.alpha, spacing_));
    laplacian_seconds_ = std::chrono::duration<double>(t1 - t0).count();
    eigen_seconds_ = std::chrono::duration<double>(t2 - t1).count();
    degenerate_points_ = lm.degenerate_points;
  }
  SurfaceModel(const SurfaceModel&) = delete;
  SurfaceModel& operator=(const SurfaceModel&) = delete;

  [[nodiscard]] const PointCloud<Scalar>& cloud() const noexcept { return cloud_; }
  [[nodiscard]] const KdTree<Scalar>& tree() const noexcept { return tree_; }
  [[nodiscard]] const Eigenbasis<Scalar>& basis() const noexcept { return *basis_; }
  [[nodiscard]] const SpectralHeatIntegrator<Scalar>& heat() const noexcept { return *heat_; }
  [[nodiscard]] Scalar spacing() const noexcept { return spacing_; }
  [[nodiscard]] const SurfaceModelOptions<Scalar>& options() const noexcept { return options_; }
  [[nodiscard]] double laplacian_seconds() const noexcept { return laplacian_seconds_; }
  [[nodiscard]] double eigen_seconds() const noexcept { return eigen_seconds_; }
  [[nodiscard]] Index degenerate_points() const noexcept { return degenerate_points_; }

 private:
  PointCloud<Scalar> cloud_;
  KdTree<Scalar> tree_;
  SurfaceModelOptions<Scalar> options_;
  Scalar spacing_{0};
  std::unique_ptr<Eigenbasis<Scalar>> basis_;
  std::unique_ptr<SpectralHeatIntegrator<Scalar>> heat_;
  double laplacian_seconds_ = 0, eigen_seconds_ = 0;
  Index degenerate_points_ = 0;
};

}  // namespace tec::pipeline
