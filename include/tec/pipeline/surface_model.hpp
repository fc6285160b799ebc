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
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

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
      : SurfaceModel(std::move(cloud), options, std::span<const std::uint8_t>{}) {}
  /// As above, with the heat diffusing over the points flagged in `domain` only (nonzero: in;
  /// empty or all set: every point). L, M and Φ are built on the flagged points, so the
  /// potential flows round the rest instead of through it. Each other point takes Φ's row of
  /// its nearest flagged point (u is defined everywhere, flat across the domain's edge) and
  /// 10⁻⁶ of its mass: the source there (dirt outside the domain) adds nothing to u. Given that
  /// point's full mass, all the dirt of the bowl's steep band landed on the domain's edge, and
  /// the agent sat there for the rest of the run. The kd-tree, the spacing h and δt stay those
  /// of the whole cloud. Throws InvalidArgument for a mask of the wrong size or with no more
  /// than n_eigen points.
  SurfaceModel(PointCloud<Scalar> cloud, const SurfaceModelOptions<Scalar>& options, std::span<const std::uint8_t> domain)
      : cloud_(std::move(cloud)), tree_(cloud_), options_(options) {
    if (options.n_eigen < 2 || options.n_eigen >= cloud_.size())
      throw InvalidArgument("SurfaceModel: n_eigen = " + std::to_string(options.n_eigen) + " needs 2 <= n_eigen < points (" +
                            std::to_string(cloud_.size()) + ")");
    if (!domain.empty() && Index(domain.size()) != cloud_.size())
      throw InvalidArgument("SurfaceModel: the domain has " + std::to_string(domain.size()) + " flags for " + std::to_string(cloud_.size()) +
                            " points");
    std::vector<Index> in;  // the domain's points, in cloud order
    for (std::size_t i = 0; i < domain.size(); ++i)
      if (domain[i]) in.push_back(Index(i));
    const bool restricted = !domain.empty() && Index(in.size()) < cloud_.size();
    if (restricted && Index(in.size()) <= options.n_eigen)
      throw InvalidArgument("SurfaceModel: the domain holds " + std::to_string(in.size()) + " points, n_eigen = " +
                            std::to_string(options.n_eigen) + " needs more");
    using clock = std::chrono::steady_clock;
    spacing_ = point_spacing(tree_);
    const auto t0 = clock::now();
    Eigen::Matrix<Scalar, 3, Eigen::Dynamic> sub;
    if (restricted) {
      sub.resize(3, Index(in.size()));
      for (std::size_t j = 0; j < in.size(); ++j) sub.col(Index(j)) = cloud_.positions.col(in[j]);
    }
    const LaplacianMatrices<Scalar> lm = point_cloud_laplacian(restricted ? sub : cloud_.positions, options.laplacian);
    const auto t1 = clock::now();
    basis_ = std::make_unique<Eigenbasis<Scalar>>(compute_eigenbasis(lm, options.n_eigen, options.eigen));
    if (restricted) {
      // Every point outside the domain reads its nearest domain point's row, and a negligible mass.
      std::vector<Index> row(static_cast<std::size_t>(cloud_.size()), Index(-1));
      for (std::size_t j = 0; j < in.size(); ++j) row[static_cast<std::size_t>(in[j])] = Index(j);
      const KdTree<Scalar> inside(sub);
      Neighbors<Scalar> nb;
      typename Eigenbasis<Scalar>::Matrix phi(cloud_.size(), basis_->n_eigen());
      typename Eigenbasis<Scalar>::Vector mass(cloud_.size());
      for (Index i = 0; i < cloud_.size(); ++i) {
        Index j = row[static_cast<std::size_t>(i)];
        if (j < 0) {
          inside.knn(Vector3<Scalar>(cloud_.positions.col(i)), 1, nb);
          j = nb.indices[0];
        }
        phi.row(i) = basis_->phi().row(j);
        mass[i] = row[static_cast<std::size_t>(i)] < 0 ? Scalar(1e-6) * basis_->mass()[j] : basis_->mass()[j];
      }
      basis_ = std::make_unique<Eigenbasis<Scalar>>(std::move(phi), basis_->eigenvalues(), std::move(mass), basis_->info());
    }
    const auto t2 = clock::now();
    heat_ = std::make_unique<SpectralHeatIntegrator<Scalar>>(*basis_, diffusion_time_step(options.alpha, spacing_));
    laplacian_seconds_ = std::chrono::duration<double>(t1 - t0).count();
    eigen_seconds_ = std::chrono::duration<double>(t2 - t1).count();
    degenerate_points_ = lm.degenerate_points;
    domain_points_ = restricted ? Index(in.size()) : cloud_.size();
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
  /// Points the heat diffuses over (the domain's; the cloud's size without one).
  [[nodiscard]] Index domain_points() const noexcept { return domain_points_; }

 private:
  PointCloud<Scalar> cloud_;
  KdTree<Scalar> tree_;
  SurfaceModelOptions<Scalar> options_;
  Scalar spacing_{0};
  std::unique_ptr<Eigenbasis<Scalar>> basis_;
  std::unique_ptr<SpectralHeatIntegrator<Scalar>> heat_;
  double laplacian_seconds_ = 0, eigen_seconds_ = 0;
  Index degenerate_points_ = 0, domain_points_ = 0;
};

}  // namespace tec::pipeline
