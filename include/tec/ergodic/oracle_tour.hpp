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
/// **The path executor** (`executor = path`; docs/exploration.md, "The optimised path"). Instead
/// of greedy goals, each `replan` computes an explicit path x_j of the remaining ticks and
/// `goal()` is its position two ticks on (the explorer's dead-beat pull reaches it in one step).
/// The path starts at the agent's state (`set_agent_state`) and is a rollout of the explorer's
/// own second-order agent tracking a goal curve (|a| ≤ a_max in the tangent plane, |v| ≤ v_max,
/// each position put back on the plane of its nearest point), so it is feasible by construction.
/// Warm start: the best, by the protocol's ε with the true disk, of the greedy executor simulated
/// forward with 3 dwells × 3 reaches and of the last path shifted to now. Then projected gradient
/// descent on G = Σ max(p̂ − ĉ, 0)², ĉ from the past coverage plus a logistic disk
/// 1/(1 + exp((d − r_a)/σ)) at each x_j (∂G/∂x_j = −(2/C) Σ_i k'(d_ij)(x_j − y_i)/d_ij (r_i − K),
/// r = max(p̂ − ĉ, 0), K = Σ r ĉ): the goal curve moves along the tangential gradient, the
/// rollout re-tracks it, a step is kept when the surrogate falls (step ×1.5, else ×0.5), first
/// with 3σ then with σ; the path kept is the one with the lowest true-disk ε seen.
///
/// **Cost.** The constructor builds the disks (one radius query per point) and `replan` runs
/// the solve: 0.9 s cold on the 6883-point plate at r_a = 15 mm, a few hundred ms warm; the path
/// executor adds its planning (0.3-2 s a re-plan there under load) and a normal per point at
/// construction. Both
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
///   tour.set_agent_state(explorer.agent_position(0), explorer.agent_velocity(0));  // executor = path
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
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

namespace tec {

/// How the tour turns the oracle's plan into motion.
enum class OracleExecutor {
  greedy,  ///< goals one at a time: the owed centre with the best owed / (1 + distance / reach)
  path,    ///< an explicit path x_t, t = now..T, optimised on the protocol's ε at each re-plan
};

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
  /// `path`: at each re-plan the greedy goal sequence is simulated forward through the agent's
  /// dynamics and then optimised as an explicit path (docs/exploration.md, "The optimised path").
  OracleExecutor executor = OracleExecutor::greedy;
  Scalar v_max = Scalar(3e-3);    ///< path: the agent's speed limit per tick (the explorer's limits.v_max)
  Scalar a_max = Scalar(6e-3);    ///< path: the agent's acceleration limit per tick² (limits.a_max)
  Scalar sigma = Scalar(1e-3);    ///< path: width of the logistic disk 1/(1 + exp((d − r_a)/σ)) of the gradient
  int path_iterations = 60;       ///< path: projected-gradient iterations per re-plan (and per σ)
  bool path_variants = true;      ///< path: warm-start from the best of 9 greedy simulations (dwell × reach)
  bool path_continuation = true;  ///< path: descend with 3σ first, then σ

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
    if (!positive(v_max) || !positive(a_max) || !positive(sigma))
      throw InvalidArgument("OracleTourOptions: v_max = " + std::to_string(double(v_max)) + ", a_max = " + std::to_string(double(a_max)) +
                            " and sigma = " + std::to_string(double(sigma)) + " must be > 0");
    if (path_iterations < 0)
      throw InvalidArgument("OracleTourOptions: path_iterations = " + std::to_string(path_iterations) + " must be >= 0");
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
  // executor = path only (else 0): ε at T of the planned path, scored with the true disk
  double path_start = 0;  ///< of the warm start (the better of the greedy simulation and the last path)
  double path_epsilon = 0;  ///< of the optimised path (≤ path_start: a worse result is not kept)
  int path_steps = 0;       ///< accepted gradient steps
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
    if (opt_.executor == OracleExecutor::path) {  // the path's surface: each point's PCA normal and the spacing
      normals_.resize(3, n);
      const Index k = std::min<Index>(10, n);
      Scalar hs(0);
      for (Index i = 0; i < n; ++i) {
        tree.knn(tree.positions().col(i), k, nb);
        Vector3<Scalar> mean = Vector3<Scalar>::Zero();
        for (const Index j : nb.indices) mean += tree.positions().col(j);
        mean /= Scalar(nb.indices.size());
        Eigen::Matrix<Scalar, 3, 3> cov = Eigen::Matrix<Scalar, 3, 3>::Zero();
        for (const Index j : nb.indices) {
          const Vector3<Scalar> d = tree.positions().col(j) - mean;
          cov.noalias() += d * d.transpose();
        }
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix<Scalar, 3, 3>> es(cov);
        normals_.col(i) = es.eigenvectors().col(0);
        if (nb.sq_distances.size() > 1) hs += std::sqrt(nb.sq_distances[1]);
      }
      spacing_ = n > 0 ? hs / Scalar(n) : Scalar(0);
    }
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
  [[nodiscard]] bool has_goal() const noexcept {
    if (opt_.executor == OracleExecutor::path) return planned_ && path_goal() < static_cast<Index>(path_.size());
    return goal_ >= 0;
  }
  /// The current goal (object frame; greedy: a cloud point, path: the planned position two
  /// ticks on, which the explorer's dead-beat pull reaches in one step); valid while `has_goal()`.
  [[nodiscard]] Vector3<Scalar> goal() const noexcept {
    if (!has_goal()) return Vector3<Scalar>::Zero();
    if (opt_.executor == OracleExecutor::path) return path_[static_cast<std::size_t>(path_goal())];
    return Vector3<Scalar>(tree_->positions().col(disks_.centre[static_cast<std::size_t>(goal_)]));
  }
  /// The agent's state for the next `replan` of the `path` executor: its (unprojected) position
  /// and velocity after the last step (`Explorer::agent_position` / `agent_velocity`). Without
  /// it the path starts at the last recorded point at rest. Allocation-free.
  void set_agent_state(const Vector3<Scalar>& position, const Vector3<Scalar>& velocity) noexcept {
    if (position.allFinite() && velocity.allFinite()) state_x_ = position, state_v_ = velocity, state_tick_ = ticks_;
  }
  /// The planned path (executor = path): the positions of ticks path_tick()..T, 1-based.
  [[nodiscard]] const std::vector<Vector3<Scalar>>& path() const noexcept { return path_; }
  [[nodiscard]] Index path_tick() const noexcept { return path_tick0_; }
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
    if (!planned_ || opt_.executor == OracleExecutor::path) return;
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
    if (opt_.executor == OracleExecutor::path) plan_path(rep);
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  }

 private:
  // ---- executor = path (docs/exploration.md, "The optimised path") ----
  using Path = std::vector<Vector3<Scalar>>;
  [[nodiscard]] Index path_goal() const noexcept { return ticks_ + 2 - path_tick0_; }

  // onto the surface: the plane of the nearest point (its PCA normal), at most 2h from it
  Vector3<Scalar> project(const Vector3<Scalar>& x, Vector3<Scalar>& normal) const {
    Neighbors<Scalar> nb;
    tree_->knn(x, 1, nb);
    const Vector3<Scalar> y = tree_->positions().col(nb.indices[0]);
    normal = normals_.col(nb.indices[0]);
    Vector3<Scalar> d = x - y;
    d -= d.dot(normal) * normal;
    const Scalar lim = Scalar(2) * spacing_, len = d.norm();
    if (len > lim) d *= lim / len;
    return y + d;
  }
  static Vector3<Scalar> tangent(const Vector3<Scalar>& v, const Vector3<Scalar>& n) {
    const Scalar len = v.norm();
    Vector3<Scalar> t = v - v.dot(n) * n;
    const Scalar tl = t.norm();
    return tl > Scalar(0) ? Vector3<Scalar>(t * (len / tl)) : Vector3<Scalar>::Zero();
  }
  // One tick of the explorer's second-order agent with its dead-beat pull toward `goal`
  // (x ← x + v + ½a, v ← clip(v + a, v_max), |a| ≤ a_max in the tangent plane; no goal:
  // brake), then onto the plane of the nearest point along its normal (not tangentially, so
  // that tracking a path this made gives the same path up to the change of normal: the
  // projection of the optimisation is then nearly idempotent). Off the surface a ball of r_a
  // would hold less of the cloud, which the objective would exploit.
  void track(Vector3<Scalar>& x, Vector3<Scalar>& v, const Vector3<Scalar>* goal) const {
    Neighbors<Scalar> nb;
    tree_->knn(x, 1, nb);
    Vector3<Scalar> n = normals_.col(nb.indices[0]);
    Vector3<Scalar> a = goal ? Vector3<Scalar>(Scalar(2) * (*goal - x - v)) : Vector3<Scalar>(-Scalar(2) * v);
    a -= a.dot(n) * n;
    const Scalar am = opt_.a_max, vm = opt_.v_max;
    if (a.norm() > am) a *= am / a.norm();
    x += v + Scalar(0.5) * a;
    v += a;
    if (v.norm() > vm) v *= vm / v.norm();
    tree_->knn(x, 1, nb);
    n = normals_.col(nb.indices[0]);
    x -= (x - tree_->positions().col(nb.indices[0])).dot(n) * n;
    v = tangent(v, n);
  }
  void start_state(Vector3<Scalar>& x, Vector3<Scalar>& v) const {
    Vector3<Scalar> n;
    x = project(start_x_, n);
    v = tangent(start_v_, n);
  }
  // The projection: the path the agent makes from the start state tracking the curve `want`
  // (want[j] the goal of tick j); out[0] is the start.
  void follow(const Path& want, Path& out) const {
    Vector3<Scalar> x, v;
    start_state(x, v);
    out.resize(want.size());
    if (out.empty()) return;
    out[0] = x;
    for (std::size_t j = 1; j < want.size(); ++j) {
      track(x, v, &want[j]);
      out[j] = x;
    }
  }
  // the normal of the nearest point
  [[nodiscard]] Vector3<Scalar> normal_at(const Vector3<Scalar>& x) const {
    Neighbors<Scalar> nb;
    tree_->knn(x, 1, nb);
    return normals_.col(nb.indices[0]);
  }
  // G = Σ max(p̂ − ĉ, 0)² at T with the true disks of r_a along `path` after the past coverage.
  [[nodiscard]] Scalar true_objective(const Path& path) const {
    Vector q = coverage_;
    Scalar total = total_;
    Neighbors<Scalar> nb;
    for (const auto& x : path) {
      tree_->radius(x, opt_.radius, tree_->size(), nb);
      for (const Index i : nb.indices) q[i] += Scalar(1);
      total += static_cast<Scalar>(nb.indices.size());
    }
    Scalar g(0);
    for (Index i = 0; i < q.size(); ++i) {
      const Scalar r = std::max(p_hat_[i] - (total > Scalar(0) ? q[i] / total : Scalar(0)), Scalar(0));
      g += r * r;
    }
    return g;
  }
  // The surrogate: the logistic disk k(d) = 1/(1 + exp((d − r_a)/σ)); G and, with grad, ∂G/∂x_j
  // = −(2/C) Σ_i k'(d_ij) (x_j − y_i)/d_ij (r_i − K), r = max(p̂ − ĉ, 0), K = Σ r ĉ.
  Scalar surrogate(const Path& path, Path* grad, Scalar s) const {
    // cut at r_a + 6σ and shifted to 0 there: a jump at the cut would defeat the line search
    const Scalar reach = opt_.radius + Scalar(6) * s;
    const Scalar k0 = Scalar(1) / (Scalar(1) + std::exp(Scalar(6))), kscale = Scalar(1) / (Scalar(1) - k0);
    Vector q = coverage_;
    Scalar total = total_;
    Neighbors<Scalar> nb;
    std::vector<Index> start{0}, idx;
    std::vector<Scalar> dk;  // k'(d)/d
    const auto& X = tree_->positions();
    for (const auto& x : path) {
      tree_->radius(x, reach, tree_->size(), nb);
      for (std::size_t e = 0; e < nb.indices.size(); ++e) {
        const Scalar d = std::sqrt(nb.sq_distances[e]);
        const Scalar l = Scalar(1) / (Scalar(1) + std::exp((d - opt_.radius) / s)), k = std::max(l - k0, Scalar(0)) * kscale;
        q[nb.indices[e]] += k;
        total += k;
        if (grad) idx.push_back(nb.indices[e]), dk.push_back(d > Scalar(0) ? -kscale * l * (Scalar(1) - l) / (s * d) : Scalar(0));
      }
      if (grad) start.push_back(static_cast<Index>(idx.size()));
    }
    Scalar g(0), K(0);
    Vector r(q.size());
    for (Index i = 0; i < q.size(); ++i) {
      const Scalar c = total > Scalar(0) ? q[i] / total : Scalar(0);
      r[i] = std::max(p_hat_[i] - c, Scalar(0));
      g += r[i] * r[i];
      K += r[i] * c;
    }
    if (grad) {
      grad->assign(path.size(), Vector3<Scalar>::Zero());
      for (std::size_t j = 0; j < path.size(); ++j)
        for (Index e = start[j]; e < start[j + 1]; ++e) {
          const Index i = idx[static_cast<std::size_t>(e)];
          (*grad)[j] -= (Scalar(2) / total) * dk[static_cast<std::size_t>(e)] * (r[i] - K) * (path[j] - X.col(i));
        }
    }
    return g;
  }
  // The greedy executor simulated forward from the start state on a copy of the tour.
  void simulate_greedy(Path& out, Index dwell, Scalar reach) const {
    OracleTour sim = *this;
    sim.opt_.executor = OracleExecutor::greedy;
    sim.opt_.dwell = dwell;
    sim.opt_.reach = reach;
    Vector3<Scalar> x, v;
    start_state(x, v);
    for (std::size_t j = 0; j < out.size(); ++j) {
      out[j] = x;
      const Vector3<Scalar> g = sim.goal();
      track(x, v, sim.has_goal() ? &g : nullptr);
      sim.record(out[j]);
    }
  }
  // Projected gradient descent on the surrogate with disk width `sigma` from `cur`; keeps in
  // `best` the path of the lowest true G seen. Returns the accepted steps.
  int descend(Path& cur, Scalar sigma, int iterations, Path& best, Scalar& best_true) const {
    Path grad, cg, cand, want, normals(cur.size());
    Scalar cur_s = surrogate(cur, &grad, sigma);
    for (std::size_t j = 0; j < cur.size(); ++j) normals[j] = normal_at(cur[j]);
    Scalar eta = Scalar(0.5) * opt_.v_max;  // the largest move of a goal in a step
    int steps = 0;
    for (int it = 0; it < iterations && cur.size() > 1; ++it) {
      Scalar gmax(0);
      for (std::size_t j = 1; j < cur.size(); ++j) gmax = std::max(gmax, grad[j].norm());
      if (!(gmax > Scalar(0))) break;
      want = cur;  // move the goals along the tangential gradient, then re-track (the projection)
      for (std::size_t j = 1; j < cur.size(); ++j) want[j] -= (eta / gmax) * (grad[j] - grad[j].dot(normals[j]) * normals[j]);
      follow(want, cand);
      const Scalar cs = surrogate(cand, &cg, sigma);
      if (cs < cur_s) {
        cur.swap(cand), grad.swap(cg), cur_s = cs, eta *= Scalar(1.5);
        ++steps;
        for (std::size_t j = 0; j < cur.size(); ++j) normals[j] = normal_at(cur[j]);
        const Scalar t = true_objective(cur);
        if (t < best_true) best_true = t, best = cur;
      } else {
        eta *= Scalar(0.5);
        if (eta < Scalar(1e-3) * opt_.v_max) break;
      }
    }
    return steps;
  }
  void plan_path(OracleReplan& rep) {
    const Index R = opt_.ticks - ticks_;  // ticks ticks_+1..T
    // the start: the agent's state if given at this tick, else the last point at rest
    if (state_tick_ == ticks_) start_x_ = state_x_, start_v_ = state_v_;
    else start_x_ = last_x_or_centroid(), start_v_.setZero();
    // Warm starts: the greedy executor simulated forward with a few dwell / reach settings
    // (cheap: no solve), and the last path shifted to now; the best by the true disk.
    Path best, cand(static_cast<std::size_t>(R)), want;
    Scalar best_true = std::numeric_limits<Scalar>::infinity();
    const Index dwells[] = {opt_.dwell, 1, 3};
    const Scalar reaches[] = {opt_.reach, Scalar(0.5) * opt_.reach, Scalar(2) * opt_.reach};
    for (const Index dw : dwells)
      for (const Scalar re : reaches) {
        simulate_greedy(cand, dw, re);
        const Scalar t = true_objective(cand);
        if (t < best_true) best_true = t, best = cand;
        if (!opt_.path_variants) break;
      }
    if (!path_.empty()) {  // the last path, shifted to now and re-tracked from the actual state
      want.resize(static_cast<std::size_t>(R));
      for (Index j = 0; j < R; ++j) {
        const Index old = std::min<Index>(ticks_ + 1 + j - path_tick0_, static_cast<Index>(path_.size()) - 1);
        want[static_cast<std::size_t>(j)] = path_[static_cast<std::size_t>(std::max<Index>(old, 0))];
      }
      follow(want, cand);
      const Scalar t = true_objective(cand);
      if (t < best_true) best_true = t, best = cand;
    }
    const Scalar norm = p_hat_.norm();
    rep.path_start = static_cast<double>(std::sqrt(best_true) / norm);
    Path cur = best;
    if (opt_.path_continuation) rep.path_steps += descend(cur, Scalar(3) * opt_.sigma, opt_.path_iterations, best, best_true);
    rep.path_steps += descend(cur, opt_.sigma, opt_.path_iterations, best, best_true);
    rep.path_epsilon = static_cast<double>(std::sqrt(best_true) / norm);
    path_ = std::move(best);
    path_tick0_ = ticks_ + 1;
  }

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
  // executor = path
  Eigen::Matrix<Scalar, 3, Eigen::Dynamic> normals_;
  Scalar spacing_ = Scalar(0);
  Path path_;
  Index path_tick0_ = 0, state_tick_ = -1;
  Vector3<Scalar> state_x_ = Vector3<Scalar>::Zero(), state_v_ = Vector3<Scalar>::Zero();
  Vector3<Scalar> start_x_ = Vector3<Scalar>::Zero(), start_v_ = Vector3<Scalar>::Zero();
};

}  // namespace tec
