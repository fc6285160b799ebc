#pragma once
/// \file
/// The receding oracle tour (docs/exploration.md, "The receding oracle tour"; a departure from
/// the paper's drive, off unless a caller builds one): the explorer runs its own drive (∇u,
/// the look-ahead) for the first `start_tick` ticks, then follows goals chosen from the
/// teleporting oracle's disk centres, with the oracle **re-solved for the remaining ticks given
/// the coverage already made**.
///
/// The coverage it plans for is the flat disk of radius r_a at every applied position, +1 per
/// tick (the scan study's evaluator); the tour records it itself (`record`), whatever
/// footprint the explorer uses. At a re-plan after t of T ticks, with c the coverage so far
/// (Σc = C), R = T − t and A the disk matrix scaled to unit columns (A_ij = D_ij / n_j, n_j the
/// points of disk j), it solves
///
///   min_z  Σ_i max(p̂_i − ĉ_i(z), 0)²,  ĉ(z) = (c t / C + R A z) / (t + R),  z on the simplex,
///
/// (the past in units of ticks, so that past and future weigh by their time; convex) by the
/// accelerated projected gradient of `deconvolve_target`, warm-started from the last plan's z.
/// Centre j is then owed R·((1 − μ) w_j + μ r_j) ticks, w_j ∝ z_j / n_j the oracle's time
/// shares and r the residual max(p̂ − ĉ_now, 0) normalised (μ = `mix`). Per tick (`record`):
/// one tick at the applied point's nearest cloud point pays the centres within `rho` of it,
/// in proportion to what each is still owed; a goal is kept for `dwell` ticks within `rho` of
/// it or until its neighbourhood is paid, and the next goal maximises what is owed within
/// `rho` of a centre over 1 + distance / `reach`. When nothing is owed, there is no goal and
/// the explorer's own drive leads.
///
/// **Cost.** The constructor builds the disks (one radius query per point) and `replan` runs
/// the solve: 0.9 s cold on the 6883-point plate at r_a = 15 mm, a few hundred ms warm. Both
/// allocate and are NOT for the control tick: a caller runs `replan` between ticks (when
/// `replan_due()`), and times it apart from the step. `record` and `goal` allocate nothing:
/// `record` costs one radius query of r_a, one of `rho` and, when a goal is released, a pass
/// over the centres still owed.
///
/// \code
/// tec::OracleTour<double> tour(tree, p, {.radius = 15e-3, .ticks = 500});
/// for (int t = 0; t < 500; ++t) {
///   explorer.step();
///   tour.record(explorer.output(0).position);
///   if (tour.replan_due()) tour.replan();          // outside the 1 kHz step
///   if (tour.has_goal()) explorer.set_goal(0, tour.goal()); else explorer.clear_goal(0);
/// }
/// \endcode

#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/target.hpp>
#include <tec/cloud/target_deconvolution.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace tec {

/// Options of `OracleTour` (defaults: the settings measured in docs/exploration.md).
template <RealScalar Scalar>
struct OracleTourOptions {
  Scalar radius = Scalar(0);      ///< r_a of the scoring disk (> 0, required)
  Index ticks = 0;                ///< T: the episode's length in ticks (> start_tick, required)
  Index start_tick = 200;         ///< the explorer's own drive leads until this tick (its early spread)
  Index replan_every = 50;        ///< re-solve every this many ticks after start_tick (0 = once)
  Scalar rho = Scalar(3e-3);      ///< a centre's neighbourhood: paid by ticks within it, the goal's reach
  Index dwell = 2;                ///< release a goal after this many ticks within rho of it (0 = when paid)
  Scalar mix = Scalar(0.1);       ///< μ: share of the budget given to the residual demand
  Scalar reach = Scalar(6e-3);    ///< travel per tick in the goal's score (v_max dt + ½ a_max dt²)
  int iterations = 1500;          ///< iterations of the first solve
  int replan_iterations = 300;    ///< iterations of a warm-started re-solve
  Scalar tolerance = Scalar(1e-10);  ///< stop when G falls by less than tolerance · G over 50 iterations

  void validate() const {
    auto positive = [](Scalar v) { return v > Scalar(0) && std::isfinite(static_cast<double>(v)); };
    if (!positive(radius)) throw InvalidArgument("OracleTourOptions: radius = " + std::to_string(double(radius)) + " must be > 0");
    if (!positive(rho)) throw InvalidArgument("OracleTourOptions: rho = " + std::to_string(double(rho)) + " must be > 0");
    if (!positive(reach)) throw InvalidArgument("OracleTourOptions: reach = " + std::to_string(double(reach)) + " must be > 0");
    if (start_tick < 0 || ticks <= start_tick)
      throw InvalidArgument("OracleTourOptions: ticks = " + std::to_string(ticks) + " must exceed start_tick = " +
                            std::to_string(start_tick) + " >= 0");
    if (replan_every < 0 || dwell < 0)
      throw InvalidArgument("OracleTourOptions: replan_every = " + std::to_string(replan_every) + " and dwell = " +
                            std::to_string(dwell) + " must be >= 0");
    if (!(mix >= Scalar(0) && mix <= Scalar(1)))
      throw InvalidArgument("OracleTourOptions: mix = " + std::to_string(double(mix)) + " must be in [0, 1]");
    if (iterations < 1 || replan_iterations < 1)
      throw InvalidArgument("OracleTourOptions: iterations = " + std::to_string(iterations) + " and replan_iterations = " +
                            std::to_string(replan_iterations) + " must be >= 1");
  }
};

/// What one `replan` did.
struct OracleReplan {
  Index tick = 0;         ///< ticks recorded when it ran
  int iterations = 0;     ///< solver iterations
  double seconds = 0;     ///< wall time of the call
  double epsilon = 0;     ///< ε at T if the rest were the oracle's teleporting time-sharing (a bound)
  double epsilon_now = 0; ///< ε of the coverage recorded so far
};

template <RealScalar Scalar>
class OracleTour {
 public:
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  /// `tree` (the cloud) must outlive the tour; `p` ≥ 0 the target (any scale). Builds the
  /// disks of the candidate centres (the points whose r_a disk holds target) and each
  /// centre's rho neighbourhood. Throws InvalidArgument for a size mismatch, a bad target or
  /// bad options.
  template <class Derived>
  OracleTour(const KdTree<Scalar>& tree, const Eigen::MatrixBase<Derived>& p, const OracleTourOptions<Scalar>& options)
      : tree_(&tree), opt_(options) {
    opt_.validate();
    const Index n = tree.size();
    if (p.size() != n)
      throw InvalidArgument("OracleTour: " + std::to_string(p.size()) + " target weights for " + std::to_string(n) + " points");
    p_hat_ = normalize_target(TargetVector<Scalar>(p));
    disks_ = detail::target_disks(tree, p_hat_, opt_.radius);
    Neighbors<Scalar> nb;
    near_start_.push_back(0);
    for (const Index j : disks_.centre) {
      tree.radius(tree.positions().col(j), opt_.rho, n, nb);
      near_.insert(near_.end(), nb.indices.begin(), nb.indices.end());
      near_start_.push_back(static_cast<Index>(near_.size()));
    }
    const std::size_t m = disks_.size();
    {  // the median target share of a disk centred on a target point (the guide's rule)
      std::vector<Scalar> share;
      for (std::size_t k = 0; k < m; ++k) {
        if (!(p_hat_[disks_.centre[k]] > Scalar(0))) continue;
        Index hits = 0;
        for (Index e = disks_.start[k]; e < disks_.start[k + 1]; ++e) hits += p_hat_[disks_.members[static_cast<std::size_t>(e)]] > Scalar(0);
        share.push_back(Scalar(hits) / Scalar(disks_.start[k + 1] - disks_.start[k]));
      }
      if (!share.empty()) {
        std::nth_element(share.begin(), share.begin() + static_cast<std::ptrdiff_t>(share.size() / 2), share.end());
        median_share_ = share[share.size() / 2];
      }
    }
    z_ = detail::held_target_shares(disks_, p_hat_);
    coverage_ = Vector::Zero(n);
    owed_ = Vector::Zero(n);
    spent_ = Vector::Zero(n);
    active_.reserve(m);
    rec_nb_.reserve(n);
    nn_.reserve(1);
  }

  OracleTour(const KdTree<Scalar>&& tree, const Vector& p, const OracleTourOptions<Scalar>& options) = delete;

  [[nodiscard]] const OracleTourOptions<Scalar>& options() const noexcept { return opt_; }
  [[nodiscard]] Index centres() const noexcept { return static_cast<Index>(disks_.centre.size()); }
  [[nodiscard]] Index ticks() const noexcept { return ticks_; }
  /// The median share of target points in an r_a disk centred on a target point. Below 0.5 the
  /// target is narrower than the disk, where the tour helped (docs/exploration.md, the parameter
  /// guide: 0.41 on the plate at 15 mm, 0.57-0.67 at 7.5 mm).
  [[nodiscard]] Scalar median_target_share() const noexcept { return median_share_; }
  /// The disk coverage recorded so far (+1 within r_a of each applied position).
  [[nodiscard]] const Vector& coverage() const noexcept { return coverage_; }
  /// ε = ‖max(p̂ − ĉ, 0)‖ / ‖p̂‖ of `coverage()` (1 before the first tick). O(nP).
  [[nodiscard]] Scalar epsilon() const noexcept {
    if (!(total_ > Scalar(0))) return Scalar(1);
    Scalar g(0);
    for (Index i = 0; i < p_hat_.size(); ++i) {
      const Scalar r = std::max(p_hat_[i] - coverage_[i] / total_, Scalar(0));
      g += r * r;
    }
    return std::sqrt(g) / p_hat_.norm();
  }
  /// True when `replan` should run before the next tick (at start_tick, then every replan_every).
  [[nodiscard]] bool replan_due() const noexcept {
    if (ticks_ < opt_.start_tick || ticks_ >= opt_.ticks) return false;
    if (!planned_) return true;
    return opt_.replan_every > 0 && ticks_ - last_plan_ >= opt_.replan_every;
  }
  [[nodiscard]] bool has_goal() const noexcept { return goal_ >= 0; }
  /// The current goal (a cloud point, object frame); valid while `has_goal()`.
  [[nodiscard]] Vector3<Scalar> goal() const noexcept {
    return has_goal() ? Vector3<Scalar>(tree_->positions().col(disks_.centre[static_cast<std::size_t>(goal_)])) : Vector3<Scalar>::Zero();
  }
  /// The oracle's current time shares w (per point, Σ = 1 once planned).
  [[nodiscard]] Vector weights() const {
    Vector w = Vector::Zero(p_hat_.size());
    Scalar s(0);
    for (std::size_t k = 0; k < disks_.centre.size(); ++k) s += z_[k] * disks_.inv_n[k];
    for (std::size_t k = 0; k < disks_.centre.size(); ++k) w[disks_.centre[k]] = s > Scalar(0) ? z_[k] * disks_.inv_n[k] / s : Scalar(0);
    return w;
  }

  /// One tick applied at `x` (object frame; e.g. the explorer's output position): adds the r_a
  /// disk to the coverage and, once planned, pays the centres near x and moves the goal on.
  /// Allocation-free; a non-finite x is ignored.
  void record(const Vector3<Scalar>& x) noexcept {
    if (!x.allFinite()) return;
    const auto& X = tree_->positions();
    const Index n = tree_->size();
    tree_->radius(x, opt_.radius, n, rec_nb_);
    for (const Index i : rec_nb_.indices) coverage_[i] += Scalar(1);
    total_ += static_cast<Scalar>(rec_nb_.indices.size());
    ++ticks_;
    last_x_ = x;
    if (!planned_) return;
    tree_->knn(x, 1, nn_);
    const Index at = nn_.indices[0];
    tree_->radius(X.col(at), opt_.rho, n, rec_nb_);
    Scalar pos(0);
    for (const Index i : rec_nb_.indices) pos += std::max(owed_[i] - spent_[i], Scalar(0));
    if (pos > Scalar(0))
      for (const Index i : rec_nb_.indices) spent_[i] += std::max(owed_[i] - spent_[i], Scalar(0)) * std::min(Scalar(1), Scalar(1) / pos);
    if (goal_ >= 0 && (X.col(at) - X.col(disks_.centre[static_cast<std::size_t>(goal_)])).norm() <= opt_.rho) ++at_goal_;
    if (goal_ < 0 || left(static_cast<std::size_t>(goal_)) <= Scalar(1e-9) || (opt_.dwell > 0 && at_goal_ >= opt_.dwell))
      choose_goal(X.col(at));
  }

  /// Re-solves the oracle for the remaining ticks given the coverage recorded so far
  /// (warm-started) and resets the budgets. Allocates; not for the control tick.
  OracleReplan replan() {
    const auto t0 = std::chrono::steady_clock::now();
    OracleReplan rep;
    rep.tick = ticks_;
    rep.epsilon_now = static_cast<double>(epsilon());
    const Index n = tree_->size();
    const std::size_t m = disks_.centre.size();
    const Scalar t = static_cast<Scalar>(ticks_), R = static_cast<Scalar>(opt_.ticks - ticks_);
    const Scalar beta = R / (t + R);
    Vector base = Vector::Zero(n);  // the past, in ticks, over t + R
    if (total_ > Scalar(0)) base = coverage_ * (t / total_ / (t + R));
    const int iters = planned_ ? opt_.replan_iterations : opt_.iterations;
    const detail::DiskShareSolve<Scalar> solve = detail::solve_disk_shares(disks_, p_hat_, base, beta, z_, iters, opt_.tolerance);
    rep.iterations = solve.iterations;
    rep.epsilon = static_cast<double>(std::sqrt(solve.objective) / p_hat_.norm());
    // Budgets for the remaining R ticks: (1 − μ) the oracle's time shares + μ the residual demand.
    Scalar ws(0);
    for (std::size_t k = 0; k < m; ++k) ws += z_[k] * disks_.inv_n[k];
    owed_.setZero();
    if (ws > Scalar(0))
      for (std::size_t k = 0; k < m; ++k) owed_[disks_.centre[k]] = (Scalar(1) - opt_.mix) * R * z_[k] * disks_.inv_n[k] / ws;
    if (opt_.mix > Scalar(0)) {
      Vector r(n);
      for (Index i = 0; i < n; ++i) r[i] = std::max(p_hat_[i] - (total_ > Scalar(0) ? coverage_[i] / total_ : Scalar(0)), Scalar(0));
      const Scalar rs = r.sum();
      if (rs > Scalar(0)) owed_ += (opt_.mix * R / rs) * r;
    }
    spent_.setZero();
    active_.clear();
    for (std::size_t k = 0; k < m; ++k)
      if (left(k) > Scalar(0)) active_.push_back(static_cast<Index>(k));
    planned_ = true;
    last_plan_ = ticks_;
    goal_ = -1;
    at_goal_ = 0;
    if (ticks_ > 0) {
      tree_->knn(last_x_or_centroid(), 1, nn_);
      choose_goal(tree_->positions().col(nn_.indices[0]));
    }
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  }

 private:
  // what is still owed within rho of centre k
  [[nodiscard]] Scalar left(std::size_t k) const noexcept {
    Scalar s(0);
    for (Index e = near_start_[k]; e < near_start_[k + 1]; ++e) {
      const Index i = near_[static_cast<std::size_t>(e)];
      s += std::max(owed_[i] - spent_[i], Scalar(0));
    }
    return s;
  }
  void choose_goal(const Eigen::Ref<const Vector3<Scalar>>& x) noexcept {
    const long previous = goal_;
    at_goal_ = 0;
    goal_ = -1;
    Scalar best(0);
    const auto& X = tree_->positions();
    for (const Index k : active_) {
      if (static_cast<long>(k) == previous) continue;
      const Scalar l = left(static_cast<std::size_t>(k));
      if (!(l > Scalar(0))) continue;
      const Scalar sc = l / (Scalar(1) + (X.col(disks_.centre[static_cast<std::size_t>(k)]) - x).norm() / opt_.reach);
      if (sc > best) best = sc, goal_ = static_cast<long>(k);
    }
    if (goal_ < 0 && previous >= 0 && left(static_cast<std::size_t>(previous)) > Scalar(0)) goal_ = previous;
  }
  [[nodiscard]] Vector3<Scalar> last_x_or_centroid() const {
    return last_x_.allFinite() && ticks_ > 0 ? last_x_ : Vector3<Scalar>(tree_->positions().rowwise().mean());
  }

  const KdTree<Scalar>* tree_;
  OracleTourOptions<Scalar> opt_;
  TargetVector<Scalar> p_hat_;
  detail::TargetDisks<Scalar> disks_;                // the candidate centres' r_a disks
  std::vector<Index> near_start_, near_;             // CSR: each centre's rho neighbourhood
  std::vector<Scalar> z_;                            // the oracle's shares over the centres
  Vector coverage_, owed_, spent_;
  std::vector<Index> active_;  // centres owed something at the last plan
  Neighbors<Scalar> rec_nb_, nn_;
  Vector3<Scalar> last_x_ = Vector3<Scalar>::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  Scalar total_ = Scalar(0), median_share_ = Scalar(1);
  Index ticks_ = 0, last_plan_ = 0;
  long goal_ = -1;
  Index at_goal_ = 0;
  bool planned_ = false;
};

}  // namespace tec
