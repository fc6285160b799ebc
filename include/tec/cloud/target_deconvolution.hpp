#pragma once
/// \file
/// The deconvolved target (docs/exploration.md, "The plate at 15 mm"): where an agent with a
/// flat disk footprint of radius r_a should *be*, so that the coverage it leaves matches the
/// target p̂ as well as any time-sharing of disks can.
///
/// The evaluator of the scan study scores the coverage c = D w, the agent's time-at-position
/// histogram w convolved with the r_a disk (D_ij = 1 if |x_i − x_j| ≤ r_a), by
/// ε = ‖max(p̂ − ĉ, 0)‖₂ / ‖p̂‖₂, ĉ = c / Σc. HEDAC's source compares the footprint's coverage
/// with p̂ directly; where the target is narrower than the disk (a stroke thinner than 2 r_a)
/// the disk that best serves it is not centred where p̂ is largest. This solves, once at
/// set-up, the teleporting oracle's problem over the disk centres j (the cloud points whose
/// disk holds target):
///
///   min_z  G(z) = Σ_i max(p̂_i − Σ_j z_j D_ij / n_j, 0)²   over the simplex z ≥ 0, Σ z = 1,
///
/// with n_j the points in disk j and z_j the share of the coverage that disk j lays down (so
/// ĉ = Σ_j z_j D_j / n_j sums to 1 and G = ε² ‖p̂‖²; G is convex in z). Accelerated projected
/// gradient (FISTA with adaptive restart) with step 1/L, L = 2 ‖A‖₁‖A‖_∞ ≥ 2 ‖A‖₂²
/// (A = D diag(1/n)). The time share of centre j is w_j ∝ z_j / n_j.
///
/// The explorer is then given, instead of p̂, the target q = (1 − μ) S w / Σ(S w) + μ p̂:
/// the centre weights spread by a disk S of radius `spread_radius` (so that q is reachable
/// and smooth enough for the eigenbasis; use the explorer's own footprint radius r_e, so that
/// HEDAC's match S·hist ≈ S·w makes its time-at-position hist ≈ w) and mixed with a little of
/// p̂ so that every target point still draws the agent. With spread_radius = r_a, q is the
/// oracle's own coverage field.
///
/// Complexity: O(nnz · iterations) with nnz = Σ_j n_j (one radius query per point at set-up;
/// 6883 points with r_a = 15 mm: ~0.9 M entries). Not for the control tick.
///
/// \code
/// tec::KdTree<double> tree(cloud);
/// auto dec = tec::deconvolve_target(tree, p, {.radius = 15e-3, .spread_radius = 7.5e-3});
/// tec::Explorer<double, tec::DiskFootprintd> ex(tree, heat, dec.target, tec::DiskFootprintd(7.5e-3), options, starts);
/// // dec.epsilon: the oracle's ε; dec.epsilon_plain: ε of disks placed ∝ p̂ itself
/// \endcode

#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/target.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <string>
#include <vector>

namespace tec {

/// Options of `deconvolve_target`.
template <RealScalar Scalar>
struct TargetDeconvolutionOptions {
  Scalar radius = Scalar(0);         ///< r_a of the disk that scores the coverage (> 0, required)
  Scalar spread_radius = Scalar(0);  ///< radius of the disk that spreads the centre weights into q (0 = none)
  Scalar mix = Scalar(0.1);          ///< μ: share of p̂ mixed into q, in [0, 1]
  int iterations = 1500;             ///< projected-gradient iterations (≥ 1)
  Scalar tolerance = Scalar(1e-12);  ///< stop when G falls by less than tolerance · G over 50 iterations
};

/// The result of `deconvolve_target`.
template <RealScalar Scalar>
struct TargetDeconvolution {
  TargetVector<Scalar> weights;  ///< w: the time share of a disk centred at each point (≥ 0, Σ = 1)
  TargetVector<Scalar> target;   ///< q: what to give the explorer (≥ 0, Σ = 1)
  Scalar epsilon = Scalar(0);        ///< ε of the disk coverage D w (the oracle's bound)
  Scalar epsilon_plain = Scalar(0);  ///< ε of D p̂: disks placed in proportion to the target itself
  Index centres = 0;                 ///< candidate centres (points whose disk holds target)
  int iterations = 0;                ///< iterations run
};

namespace detail {

// ε = ‖max(p̂ − c/Σc, 0)‖ / ‖p̂‖ for a coverage c (≥ 0, Σ > 0)
template <RealScalar Scalar>
Scalar deconvolution_eps(const TargetVector<Scalar>& p_hat, const TargetVector<Scalar>& c) {
  const Scalar sum = c.sum();
  Scalar g(0);
  for (Index i = 0; i < p_hat.size(); ++i) {
    const Scalar r = std::max(p_hat[i] - c[i] / sum, Scalar(0));
    g += r * r;
  }
  return std::sqrt(g) / p_hat.norm();
}

// Euclidean projection onto the simplex {z ≥ 0, Σ z = 1} (sort-based, O(m log m)).
template <RealScalar Scalar>
void project_to_simplex(std::vector<Scalar>& z, std::vector<Scalar>& sorted) {
  sorted = z;
  std::sort(sorted.begin(), sorted.end(), std::greater<Scalar>());
  Scalar cum(0), theta(0);
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    cum += sorted[k];
    const Scalar t = (cum - Scalar(1)) / Scalar(k + 1);
    if (sorted[k] - t > Scalar(0)) theta = t;
  }
  for (Scalar& v : z) v = std::max(v - theta, Scalar(0));
}

// The oracle's candidate centres: the points whose `radius` disk holds target (a disk without
// target only adds spill), each disk's points in CSR (centre k's are members[start[k] ..
// start[k+1])), 1/n_k, and the row sums Σ_{k ∋ i} 1/n_k that bound the gradient's Lipschitz
// constant. Shared by deconvolve_target and OracleTour.
template <RealScalar Scalar>
struct TargetDisks {
  std::vector<Index> centre, start{0}, members;
  std::vector<Scalar> inv_n;
  TargetVector<Scalar> row;
  [[nodiscard]] std::size_t size() const noexcept { return centre.size(); }
};

template <RealScalar Scalar>
[[nodiscard]] TargetDisks<Scalar> target_disks(const KdTree<Scalar>& tree, const TargetVector<Scalar>& p_hat, Scalar radius) {
  const Index n = tree.size();
  TargetDisks<Scalar> d;
  Neighbors<Scalar> nb;
  for (Index j = 0; j < n; ++j) {
    tree.radius(tree.positions().col(j), radius, n, nb);
    bool holds = false;
    for (const Index i : nb.indices) holds = holds || p_hat[i] > Scalar(0);
    if (!holds) continue;
    d.centre.push_back(j);
    d.members.insert(d.members.end(), nb.indices.begin(), nb.indices.end());
    d.start.push_back(static_cast<Index>(d.members.size()));
  }
  const std::size_t m = d.size();
  d.inv_n.resize(m);
  for (std::size_t k = 0; k < m; ++k) d.inv_n[k] = Scalar(1) / Scalar(d.start[k + 1] - d.start[k]);
  d.row = TargetVector<Scalar>::Zero(n);
  for (std::size_t k = 0; k < m; ++k)
    for (Index e = d.start[k]; e < d.start[k + 1]; ++e) d.row[d.members[static_cast<std::size_t>(e)]] += d.inv_n[k];
  return d;
}

// The solve's start: disks in proportion to the target they hold, on the simplex.
template <RealScalar Scalar>
[[nodiscard]] std::vector<Scalar> held_target_shares(const TargetDisks<Scalar>& d, const TargetVector<Scalar>& p_hat) {
  std::vector<Scalar> z(d.size(), Scalar(0)), sorted;
  for (std::size_t k = 0; k < d.size(); ++k)
    for (Index e = d.start[k]; e < d.start[k + 1]; ++e) z[k] += p_hat[d.members[static_cast<std::size_t>(e)]];
  project_to_simplex(z, sorted);
  return z;
}

template <RealScalar Scalar>
struct DiskShareSolve {
  int iterations = 0;          ///< iterations run
  Scalar objective = Scalar(0);  ///< G at the returned z
};

// min over the simplex of G(z) = Σ_i max(p̂_i − c_i(z), 0)², c(z) = base + β Σ_k z_k D_k / n_k
// (convex; ∇G is Lipschitz with 2β²·max_i row_i, hence the step): accelerated projected
// gradient with adaptive restart. z is the start (on the simplex) and, on return, the result.
// Stops after `iterations` or when G falls by less than tolerance·G over 50 iterations.
template <RealScalar Scalar>
DiskShareSolve<Scalar> solve_disk_shares(const TargetDisks<Scalar>& d, const TargetVector<Scalar>& p_hat,
                                         const TargetVector<Scalar>& base, Scalar beta, std::vector<Scalar>& z,
                                         int iterations, Scalar tolerance) {
  const Index n = p_hat.size();
  const std::size_t m = d.size();
  const Scalar step = Scalar(1) / (Scalar(2) * beta * beta * std::max(d.row.maxCoeff(), Scalar(1e-300)));
  TargetVector<Scalar> c(n);
  auto cover = [&](const std::vector<Scalar>& v) {  // c = base + β A v
    c = base;
    for (std::size_t k = 0; k < m; ++k) {
      if (v[k] == Scalar(0)) continue;
      const Scalar a = beta * v[k] * d.inv_n[k];
      for (Index e = d.start[k]; e < d.start[k + 1]; ++e) c[d.members[static_cast<std::size_t>(e)]] += a;
    }
  };
  auto objective = [&](const std::vector<Scalar>& v) {
    cover(v);
    Scalar g(0);
    for (Index i = 0; i < n; ++i) {
      const Scalar r = std::max(p_hat[i] - c[i], Scalar(0));
      g += r * r;
    }
    return g;
  };
  std::vector<Scalar> y = z, z_prev = z, grad(m), sorted;
  Scalar t(1), g_now = objective(z), g_check = g_now;
  int it = 0;
  for (; it < iterations; ++it) {
    cover(y);  // gradient at y: ∂G/∂z_k = −2β/n_k Σ_{i ∈ k} max(p̂_i − c_i, 0)
    for (Index i = 0; i < n; ++i) c[i] = std::max(p_hat[i] - c[i], Scalar(0));
    for (std::size_t k = 0; k < m; ++k) {
      Scalar s(0);
      for (Index e = d.start[k]; e < d.start[k + 1]; ++e) s += c[d.members[static_cast<std::size_t>(e)]];
      grad[k] = Scalar(-2) * beta * d.inv_n[k] * s;
    }
    z_prev = z;
    for (std::size_t k = 0; k < m; ++k) z[k] = y[k] - step * grad[k];
    project_to_simplex(z, sorted);
    const Scalar g_new = objective(z);
    const Scalar t_next = (Scalar(1) + std::sqrt(Scalar(1) + Scalar(4) * t * t)) / Scalar(2);
    if (g_new > g_now) {  // adaptive restart: drop the momentum
      t = Scalar(1);
      y = z;
    } else {
      for (std::size_t k = 0; k < m; ++k) y[k] = z[k] + (t - Scalar(1)) / t_next * (z[k] - z_prev[k]);
      t = t_next;
    }
    g_now = g_new;
    if ((it + 1) % 50 == 0) {
      if (g_check - g_now <= tolerance * g_check) {
        ++it;
        break;
      }
      g_check = g_now;
    }
  }
  return {it, g_now};
}

}  // namespace detail

/// Solves the oracle's time-sharing over disk centres for the target p (see the file's
/// documentation) and returns the centre weights w and the explorer's target q.
/// \throws InvalidArgument if p's size differs from the tree's, an entry is negative or not
///         finite, radius ≤ 0, spread_radius < 0, mix outside [0, 1] or iterations < 1;
///         RuntimeError (via normalize_target) if no point is target.
template <RealScalar Scalar, class Derived>
[[nodiscard]] TargetDeconvolution<Scalar> deconvolve_target(const KdTree<Scalar>& tree, const Eigen::MatrixBase<Derived>& p,
                                                            const TargetDeconvolutionOptions<Scalar>& options) {
  const Index n = tree.size();
  if (p.size() != n)
    throw InvalidArgument("deconvolve_target: " + std::to_string(p.size()) + " target weights for " + std::to_string(n) +
                          " points");
  if (!(options.radius > Scalar(0)) || !std::isfinite(options.radius))
    throw InvalidArgument("deconvolve_target: radius " + std::to_string(double(options.radius)) + " is not > 0");
  if (!(options.spread_radius >= Scalar(0)) || !std::isfinite(options.spread_radius))
    throw InvalidArgument("deconvolve_target: spread_radius " + std::to_string(double(options.spread_radius)) +
                          " is not >= 0");
  if (!(options.mix >= Scalar(0) && options.mix <= Scalar(1)))
    throw InvalidArgument("deconvolve_target: mix " + std::to_string(double(options.mix)) + " is not in [0, 1]");
  if (options.iterations < 1)
    throw InvalidArgument("deconvolve_target: iterations " + std::to_string(options.iterations) + " is not >= 1");
  const TargetVector<Scalar> p_hat = normalize_target(TargetVector<Scalar>(p));  // checks entries, Σ > 0

  TargetDeconvolution<Scalar> out;
  const detail::TargetDisks<Scalar> disks = detail::target_disks(tree, p_hat, options.radius);
  const std::size_t m = disks.size();
  out.centres = static_cast<Index>(m);
  std::vector<Scalar> z = detail::held_target_shares(disks, p_hat);
  const TargetVector<Scalar> none = TargetVector<Scalar>::Zero(n);
  out.iterations = detail::solve_disk_shares(disks, p_hat, none, Scalar(1), z, options.iterations, options.tolerance).iterations;

  // Time shares w_j ∝ z_j / n_j; ε of the oracle's coverage and of disks ∝ p̂.
  out.weights.setZero(n);
  TargetVector<Scalar> c = TargetVector<Scalar>::Zero(n);  // the oracle's coverage A z
  for (std::size_t k = 0; k < m; ++k) {
    if (z[k] == Scalar(0)) continue;
    const Scalar a = z[k] * disks.inv_n[k];
    out.weights[disks.centre[k]] = a;
    for (Index e = disks.start[k]; e < disks.start[k + 1]; ++e) c[disks.members[static_cast<std::size_t>(e)]] += a;
  }
  out.weights /= out.weights.sum();
  out.epsilon = detail::deconvolution_eps(p_hat, c);
  Neighbors<Scalar> nb;
  {
    TargetVector<Scalar> cp = TargetVector<Scalar>::Zero(n);
    for (Index j = 0; j < n; ++j) {
      if (p_hat[j] == Scalar(0)) continue;
      tree.radius(tree.positions().col(j), options.radius, n, nb);
      for (const Index i : nb.indices) cp[i] += p_hat[j];
    }
    out.epsilon_plain = detail::deconvolution_eps(p_hat, cp);
  }

  // q = (1 − μ) S w / Σ(S w) + μ p̂.
  TargetVector<Scalar> spread = TargetVector<Scalar>::Zero(n);
  if (options.spread_radius > Scalar(0)) {
    for (Index j = 0; j < n; ++j) {
      if (out.weights[j] == Scalar(0)) continue;
      tree.radius(tree.positions().col(j), options.spread_radius, n, nb);
      for (const Index i : nb.indices) spread[i] += out.weights[j];
    }
  } else {
    spread = out.weights;
  }
  out.target = (Scalar(1) - options.mix) * spread / spread.sum() + options.mix * p_hat;
  out.target /= out.target.sum();
  return out;
}

}  // namespace tec
