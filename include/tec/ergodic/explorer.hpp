#pragma once
/// \file
/// The surface explorer (paper §III-A, §IV-A; docs/exploration.md): N virtual
/// agents moving continuously over a point cloud, guided by the diffused target, sharing
/// one coverage field. Per tick and agent it emits the projected point x'_a and the normal
/// line L_a⊥ (a tec::cga Line) for a robot to track; it never commands a robot.
///
/// **One tick** (method §2, for every agent a, then once for the field):
/// 1. neighbours: the nN nearest points of x_a (kd-tree);
/// 2. fit: CGA sphere/plane fit, x'_a, L_a⊥, E_a,t (Eqs. 23-29, <tec/ergodic/tangent.hpp>);
/// 3. coverage: c̃_j += φ(r_j) for the points within r_a of x'_a (Eqs. 2-3, 30-31);
/// 4. source: s = max(p̂ − ĉ, 0)², s/Σs (Eq. 1, normalised as the authors do);
/// 5. potential (`PotentialModel`): `screened` (default), Eq. 4 solved in the eigenbasis,
///    u = Φ diag(1/(1 + κλ)) Φᵀ M s, κ = screening_ticks·δt; or `accumulating`, the authors'
///    loop u ← H u + s with H = Φ diag(e^{−λδt}) Φᵀ M (Eq. 19 per tick, u₀ = p̂);
/// 6. gradient: weighted cubic fit of u at the nN neighbours, ∇u at x'_a (Eqs. 32-33);
/// 7. dynamics: Eq. 6 (second order, a_max, v_max) or first order, from x'_a, with the
///    velocity carried into the new tangent plane (`transport_tangent`, <tec/ergodic/agent.hpp>):
///    without it the velocity keeps its 3-D direction, becomes normal to the surface at convex
///    tips and the agent stalls there (the bunny's ear; docs/exploration.md, "Trapping");
///    past an open edge of a partial scan the surface leash pulls x'_a back and mirrors the
///    velocity (`surface_leash`).
///
/// **Departures from the paper's loop, each a switch** (measured on the scan set of
/// docs/exploration.md, "Real scans"): the screened potential instead of the accumulating
/// one (`potential`), the surface leash (`surface_leash = 0` is off), the unit-gradient drive
/// (`limits.drive = GradientDrive::raw` is Eq. 6 as printed), and, off by default, the
/// look-ahead drive (`lookahead`: the acceleration whose next footprint holds the most
/// residual demand, never against ∇u), and goal pursuit (`set_goal`: the dead-beat drive toward
/// a goal a caller gives between ticks, e.g. tec::OracleTour's). The footprint is the caller's:
/// the class default is the paper's Gaussian (Eq. 30); for a flat pad on a real scan
/// `DiskFootprint` was better (the Gaussian with the unit drive let 7 of 10 bunny-scan
/// starts stall, the disk none), and tec-explore uses it by default.
///
/// **Coefficient-state form** (`DiffusionMode::incremental`, the default). With
/// u_t = Φ c_t + s_t for t ≥ 1, H u_t = Φ e ⊙ (c_t + β_t), β_t = Φᵀ M s_t, so
///   c_{t+1} = e ⊙ (c_t + β_t)   (u₀ = p̂: c₀ = 0, β₀ = Φᵀ M p̂),
/// and u at a point is Φ_i c + s_i (nK work). β_t comes from `IncrementalSource`, which
/// tracks the normalised source exactly through six running sums updated only where the
/// coverage changed or a point became under-covered (see <tec/ergodic/source.hpp>). The step
/// thus reads Φ at the footprint's rows plus the nN rows of each agent, never the whole
/// cloud; it allocates nothing and throws nothing.
/// (SpectralHeatState, <tec/spectral/heat.hpp>, cannot carry this source: its persistent
/// source S is updated per point, while s = g/G changes at every covered point each tick
/// through C = Σc̃ and G; so the explorer keeps c itself with the integrator's decay e.)
///
/// Two reference modes run the *same* tick with other diffusion bookkeeping (for the screened
/// potential they differ only in how Φᵀ M s is summed: running sums, the support, a full pass):
/// - `DiffusionMode::source_support`: SpectralHeatState with the new s added as a one-shot
///   source on its whole support every tick (reads |support| rows of Φ);
/// - `DiffusionMode::dense`: the literal loop: dense ĉ, s (O(nP)), u ← H u by the two-pass
///   SpectralHeatIntegrator (two passes over Φ), u += s.
/// The tests show all three agree to round-off over hundreds of ticks.
///
/// **Frames.** The cloud, Φ and the kd-tree live in the object frame and are never
/// recomputed. `set_object_pose(world_T_object)` moves the object rigidly: agents stay
/// where they are on the surface (their state is kept in the object frame), and the
/// `*_world` outputs are transformed. `set_agent_position_world` re-seeds an agent from a
/// measured world position (e.g. the robot's contact point).
///
/// **Target update** (`set_target`, Fig. 3's outer loop: re-measured remaining dirt):
/// replaces p̂ without touching L, M or Φ; optionally resets the coverage and/or the
/// potential (u ← p̂).
///
/// Determinism: no randomness inside; `random_start_points(n, count, seed)` gives seeded
/// start indices. Not thread-safe for writes; independent explorers may run in parallel.
///
/// \code
/// tec::KdTree<double> tree(cloud);
/// auto basis = tec::compute_eigenbasis(tec::point_cloud_laplacian(cloud.positions), 200);
/// tec::SpectralHeatIntegrator<double> heat(basis, tec::diffusion_time_step(10.0, h));
/// tec::ExplorerOptions<double> opt;                       // nN = 20, nJ = 500, Table II
/// std::vector<Eigen::Vector3d> starts{cloud.positions.col(0)};
/// tec::Explorer<double> ex(tree, heat, p, tec::GaussianFootprint<double>(7.5e-3), opt, starts);
/// for (int t = 0; t < 500; ++t) {
///   ex.step();
///   robot_target = ex.output(0).normal_line_world;       // L_a⊥ (outward n), per tick
/// }
/// double e = ex.metric();
/// \endcode

#include <tec/cga/primitives.hpp>
#include <tec/cloud/kdtree.hpp>
#include <tec/core/error.hpp>
#include <tec/core/types.hpp>
#include <tec/ergodic/agent.hpp>
#include <tec/ergodic/concepts.hpp>
#include <tec/ergodic/coverage.hpp>
#include <tec/ergodic/footprint.hpp>
#include <tec/ergodic/gradient.hpp>
#include <tec/ergodic/metric.hpp>
#include <tec/ergodic/source.hpp>
#include <tec/ergodic/tangent.hpp>
#include <tec/spectral/heat.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace tec {

/// How the explorer keeps the potential u (all three give the same u to round-off).
enum class DiffusionMode {
  incremental,     ///< coefficient state + IncrementalSource (default, O(footprint·nK))
  source_support,  ///< SpectralHeatState, s added on its support each tick (O(|support|·nK))
  dense            ///< literal two-pass loop (O(nP·nK))
};

/// Which potential u the source s makes (docs/exploration.md, "Real scans").
enum class PotentialModel {
  /// The paper's stationary HEDAC equation (Eq. 4, α∆u − u + s = 0, Neumann boundary) solved
  /// in the eigenbasis at every tick: u = Φ diag(1/(1 + κλ_k)) Φᵀ M s with κ = n_κ δt
  /// (`screening_ticks`). By the maximum principle u has no maximum where s = 0, so an agent
  /// is never drawn to the centre of a covered patch (the default).
  screened,
  /// The authors' released loop: one heat step per tick, u ← Φ diag(e^{−λδt}) Φᵀ M u + s,
  /// u₀ = p̂ (Eq. 19 with the accumulating semantics). Its kernel cuts every detail finer than
  /// √δt, so a ring of uncovered target whose radius is below √δt peaks at its covered centre.
  accumulating
};

/// Parameters of an Explorer (defaults: the paper's Table II and method §2).
template <RealScalar Scalar>
struct ExplorerOptions {
  Index n_fit = 20;          ///< nN: neighbours of the tangent fit and of the gradient fit
  Index max_coverage = 500;  ///< nJ: at most this many points under a footprint
  AgentModel model = AgentModel::second_order;
  /// v_max = 3 mm, a_max = 3 mm, dt = 1 tick, and the unit-gradient drive (the authors'
  /// code): with the screened potential and the leash it stalls on none of the scan set and
  /// starts faster than Eq. 6's raw drive, which crawls where |∇u| < a_max far from the
  /// target (docs/exploration.md, "Real scans").
  AgentLimits<Scalar> limits{.drive = GradientDrive::unit};
  DiffusionMode mode = DiffusionMode::incremental;
  /// Keep the agent's velocity on the surface: after the re-projection (Eq. 27) the
  /// velocity is carried from the previous tangent plane to the new one by the minimal
  /// rotation n_prev → n (discrete parallel transport; |v| kept). `false` keeps the raw 3-D
  /// velocity (the behaviour before the trapping fix, see docs/exploration.md: at a convex
  /// tip the velocity turns into the normal and the agent stalls; kept for comparison only).
  bool transport_velocity = true;
  PotentialModel potential = PotentialModel::screened;
  /// `screened`: κ = screening_ticks · δt. (1 + κλ)⁻¹ = ∫₀^∞ e^{−τ} e^{−τκλ} dτ: the screened
  /// potential is the heat flow of the source averaged over diffusion times with mean κ, so
  /// screening_ticks is that mean in ticks of δt, and √κ the reach of the potential (the
  /// screening length). Measured on the scan set (docs/exploration.md): 10 is the best of
  /// 3, 10 and 30 (3 lets bunny starts linger at islands of the scan, 30 slows the plate).
  Scalar screening_ticks = Scalar(10);
  /// Keeps the agent on a partial scan: when the projected point x'_a is farther than this
  /// from its nearest cloud point (past a torn edge or a hole's rim), it is pulled back to
  /// this distance and the velocity's outward part is reflected (a mirror boundary, like
  /// the Neumann condition of Eq. 5). 0 switches it off (the paper's loop: the agent may
  /// fly off an open boundary along its tangent plane). Metres; about 1.5 h at 3 mm voxels.
  Scalar surface_leash = Scalar(4e-3);
  /// Look-ahead drive (a departure from Eq. 6, second-order agent only; 0 = off, the
  /// default): besides the gradient drive's acceleration a_g, the agent tries `lookahead`
  /// directions evenly spread over the tangent plane at a_max and at a_max/2, a = 0 and
  /// braking, keeps those with a·a_g ≥ 0 (never against ∇u, so the potential's reach and the
  /// way out of covered regions are kept), predicts the next applied position
  /// x'_a + v dt + ½ a dt² for each and sums the explorer's own residual demand
  /// s_j = max(p̂_j − ĉ_j, 0)² under the footprint there; it applies the candidate with the
  /// largest sum, a_g on ties and wherever no point in reach has demand. It aims at the spill
  /// of a disk that swings across strokes narrower than itself (docs/exploration.md,
  /// "ε against the ideal"; measured there with 16). Cost: one radius query of
  /// r + v_max dt + ½ a_max dt² and 2·lookahead + 3 footprint sums per agent and tick.
  Index lookahead = 0;

  void validate() const {
    if (n_fit < 3 || n_fit > static_cast<Index>(max_gradient_neighbours))
      throw InvalidArgument("ExplorerOptions: n_fit = " + std::to_string(n_fit) + " must be in [3, " +
                            std::to_string(max_gradient_neighbours) + "]");
    if (max_coverage < n_fit)
      throw InvalidArgument("ExplorerOptions: max_coverage = " + std::to_string(max_coverage) +
                            " must be at least n_fit = " + std::to_string(n_fit));
    limits.validate();
    if (!(screening_ticks > Scalar(0)) || !std::isfinite(static_cast<double>(screening_ticks)))
      throw InvalidArgument("ExplorerOptions: screening_ticks = " + std::to_string(double(screening_ticks)) +
                            " must be positive and finite");
    if (!(surface_leash >= Scalar(0)) || !std::isfinite(static_cast<double>(surface_leash)))
      throw InvalidArgument("ExplorerOptions: surface_leash = " + std::to_string(double(surface_leash)) +
                            " must be finite and >= 0 (0 = off)");
    if (lookahead < 0 || lookahead > 64)
      throw InvalidArgument("ExplorerOptions: lookahead = " + std::to_string(lookahead) + " must be in [0, 64] (0 = off)");
  }
};

/// Seconds spent in each phase (accumulated by `Explorer::step(&times)`).
struct ExplorerPhaseTimes {
  double neighbours = 0, fit = 0, coverage = 0, source = 0, diffusion = 0, gradient = 0, dynamics = 0;
  [[nodiscard]] double total() const noexcept {
    return neighbours + fit + coverage + source + diffusion + gradient + dynamics;
  }
};

/// What the explorer emits for one agent at one tick.
///
/// **Orientation.** `normal`, `normal_world` and the direction of `normal_line` /
/// `normal_line_world` are the *outward* surface normal n: out of the material, towards the
/// side the tool comes from. It is oriented once, at the start, by the constructor's
/// `normals` (or away from the cloud's centroid) and kept continuous from tick to tick. A
/// tool pressing into the surface points along −n: `control::LineImpedanceController`'s
/// default `ImpedanceGains::target_orientation = LineTarget::outward_normal` takes this line
/// as it is; with `LineTarget::tool_direction` pass `normal_line_world.flipped()`, or the arm
/// is asked to turn the tool by 180° (docs/bring-your-own-robot.md).
template <RealScalar Scalar>
struct AgentOutput {
  bool ok = false;                                   ///< the tangent fit succeeded
  Vector3<Scalar> position = Vector3<Scalar>::Zero();  ///< x'_a, object frame
  Vector3<Scalar> normal = Vector3<Scalar>::UnitZ();   ///< unit surface normal, object frame
  cga::Line<Scalar> normal_line;                     ///< L_a⊥, object frame
  Vector3<Scalar> position_world = Vector3<Scalar>::Zero();
  Vector3<Scalar> normal_world = Vector3<Scalar>::UnitZ();
  cga::Line<Scalar> normal_line_world;               ///< L_a⊥ in the world, direction n (the robot's target line)
  Vector3<Scalar> gradient = Vector3<Scalar>::Zero();  ///< ∇u at x'_a (object frame)
};

/// Seeded start points: `count` distinct point indices in [0, n) (splitmix64, deterministic).
[[nodiscard]] inline std::vector<Index> random_start_points(Index n, Index count, std::uint64_t seed) {
  if (n < 1 || count < 0 || count > n)
    throw InvalidArgument("random_start_points: cannot pick " + std::to_string(count) + " of " + std::to_string(n) +
                          " points");
  std::vector<Index> out;
  std::uint64_t s = seed;
  while (static_cast<Index>(out.size()) < count) {
    s += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = s;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    const Index i = static_cast<Index>(z % static_cast<std::uint64_t>(n));
    bool dup = false;
    for (const Index j : out) dup = dup || j == i;
    if (!dup) out.push_back(i);
  }
  return out;
}

namespace detail {
// The explorer's own integrator and the SpectralHeatState that points at it, kept together
// so that a move re-points the state at the moved integrator (Explorer's moves are then the
// defaults, whatever members it gains). Not copyable: a copy would need the same care and
// no caller needs one.
template <RealScalar Scalar>
struct ExplorerHeat {
  SpectralHeatIntegrator<Scalar> heat_;
  SpectralHeatState<Scalar> state_;

  explicit ExplorerHeat(const SpectralHeatIntegrator<Scalar>& heat) : heat_(heat), state_(heat_) {}
  ExplorerHeat(ExplorerHeat&& o) noexcept : heat_(std::move(o.heat_)), state_(std::move(o.state_)) { state_.rebind(heat_); }
  ExplorerHeat& operator=(ExplorerHeat&& o) noexcept {
    heat_ = std::move(o.heat_);
    state_ = std::move(o.state_);
    state_.rebind(heat_);
    return *this;
  }
  ExplorerHeat(const ExplorerHeat&) = delete;
  ExplorerHeat& operator=(const ExplorerHeat&) = delete;
  ~ExplorerHeat() = default;
};
}  // namespace detail

template <RealScalar Scalar_, Footprint<Scalar_> F = GaussianFootprint<Scalar_>>
class Explorer : private detail::ExplorerHeat<Scalar_> {
  using Heat = detail::ExplorerHeat<Scalar_>;
  using Heat::heat_;
  using Heat::state_;

 public:
  using Scalar = Scalar_;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Positions = Eigen::Matrix<Scalar, 3, Eigen::Dynamic>;
  using Isometry = Eigen::Transform<Scalar, 3, Eigen::Isometry>;

  /// `tree` (over the object's points, object frame) and `heat`'s eigenbasis must outlive
  /// the explorer (both are referenced; `heat` itself is copied, so a temporary integrator
  /// is fine, a temporary tree does not compile); `target` p ≥ 0 per point (any
  /// scale, normalised here); `starts` the agents' initial positions (object frame, near
  /// the surface); `normals` (optional, 3×nP) orient the first tangent fits, otherwise the
  /// direction from the cloud's centroid is used. Throws InvalidArgument for mismatched
  /// sizes, an empty or negative target, no agents, or bad options.
  Explorer(const KdTree<Scalar>& tree, const SpectralHeatIntegrator<Scalar>& heat, const Vector& target, F footprint,
           const ExplorerOptions<Scalar>& options, std::span<const Vector3<Scalar>> starts,
           const Positions* normals = nullptr);

  /// A temporary tree would dangle (the explorer keeps a pointer to it): does not compile.
  Explorer(const KdTree<Scalar>&& tree, const SpectralHeatIntegrator<Scalar>& heat, const Vector& target, F footprint,
           const ExplorerOptions<Scalar>& options, std::span<const Vector3<Scalar>> starts,
           const Positions* normals = nullptr) = delete;

  /// Movable (the moved-to explorer steps exactly as the original would have; the tree and
  /// the eigenbasis stay referenced); not copyable. A moved-from explorer may only be
  /// destroyed or assigned to.
  Explorer(Explorer&&) noexcept = default;
  Explorer& operator=(Explorer&&) noexcept = default;
  Explorer(const Explorer&) = delete;
  Explorer& operator=(const Explorer&) = delete;
  ~Explorer() = default;

  [[nodiscard]] Index n_agents() const noexcept { return static_cast<Index>(agents_.size()); }
  [[nodiscard]] Index size() const noexcept { return tree_->size(); }
  [[nodiscard]] Index ticks() const noexcept { return ticks_; }
  [[nodiscard]] const ExplorerOptions<Scalar>& options() const noexcept { return opt_; }
  [[nodiscard]] const F& footprint() const noexcept { return footprint_; }

  /// Replaces the target (p ≥ 0, any scale; normalised here) without recomputing L, M, Φ.
  /// `reset_coverage`: c̃ ← 0 (a fresh episode on re-measured dirt); `reset_potential`:
  /// u ← p̂. O(nP + |support| nK). Throws InvalidArgument for a wrong size, a negative or
  /// non-finite entry, or Σp = 0.
  void set_target(const Vector& target, bool reset_coverage = true, bool reset_potential = false);

  /// Moves the object rigidly: world_T_object. Outputs' `*_world` members follow; nothing
  /// is recomputed. O(N). A pose with a non-finite entry is refused (returns false; the
  /// previous pose stays): a tracker's NaN must not reach the agents.
  bool set_object_pose(const Isometry& world_T_object) noexcept {
    if (!world_T_object.matrix().allFinite()) return false;
    pose_ = world_T_object;
    for (Index a = 0; a < n_agents(); ++a) update_world(a);
    return true;
  }
  [[nodiscard]] const Isometry& object_pose() const noexcept { return pose_; }

  /// Re-seeds agent a at a world position (e.g. the measured contact point); velocity kept.
  /// Refused (returns false, the agent stays where it is) when a is not an agent or the
  /// position is not finite: a NaN from the robot's kinematics must not reach the kd-tree.
  bool set_agent_position_world(Index a, const Vector3<Scalar>& x_world) noexcept {
    if (a < 0 || a >= n_agents()) return false;
    const Vector3<Scalar> x = pose_.inverse() * x_world;
    if (!x.allFinite()) return false;
    agents_[static_cast<std::size_t>(a)].position = x;
    return true;
  }
  /// Goal pursuit (a departure from Eq. 6, off unless set; used by tec::OracleTour,
  /// <tec/ergodic/oracle_tour.hpp>): while agent a has a goal, its drive is the dead-beat
  /// acceleration toward it, a = 2 (g − x'_a − v dt) / dt² with the normal part removed and
  /// clipped to a_max, instead of ∇u or the look-ahead; the leash, the projection, the
  /// coverage and the potential stay as they are. Refused (false) for a bad agent index or a
  /// non-finite goal. Allocation-free.
  bool set_goal(Index a, const Vector3<Scalar>& goal) noexcept {
    if (a < 0 || a >= n_agents() || !goal.allFinite()) return false;
    goals_[static_cast<std::size_t>(a)] = goal;
    has_goal_[static_cast<std::size_t>(a)] = 1;
    return true;
  }
  /// Drops agent a's goal: the gradient (or look-ahead) drive leads again.
  void clear_goal(Index a) noexcept {
    if (a >= 0 && a < n_agents()) has_goal_[static_cast<std::size_t>(a)] = 0;
  }
  [[nodiscard]] bool has_goal(Index a) const noexcept {
    return a >= 0 && a < n_agents() && has_goal_[static_cast<std::size_t>(a)] != 0;
  }
  /// Restricts where the agents go to the points with `allowed[i] != 0` (object frame; e.g.
  /// the points a robot can serve): after the tangent fit, an x'_a farther than `leash` from
  /// the nearest allowed point is pulled back to that distance, and the velocity's outward
  /// part is reflected, as the surface leash does at an open edge. The potential, the
  /// coverage and the target keep every point (the footprint still covers beyond the
  /// domain). An empty `allowed` (or one with no allowed point) lifts the restriction.
  /// Allocates here, not in `step()`. Throws InvalidArgument for a wrong size or a leash
  /// that is not finite and positive.
  void set_domain(const std::vector<std::uint8_t>& allowed, Scalar leash) {
    if (!allowed.empty() && static_cast<Index>(allowed.size()) != size())
      throw InvalidArgument("Explorer::set_domain: " + std::to_string(allowed.size()) + " flags for " + std::to_string(size()) + " points");
    if (!(leash > Scalar(0)) || !std::isfinite(static_cast<double>(leash)))
      throw InvalidArgument("Explorer::set_domain: leash = " + std::to_string(double(leash)) + " must be positive and finite");
    Index n = 0;
    for (const auto f : allowed) n += f != 0;
    domain_.reset();
    domain_size_ = 0;
    if (n == 0) return;
    Positions P(3, n);
    Index j = 0;
    for (Index i = 0; i < size(); ++i)
      if (allowed[static_cast<std::size_t>(i)] != 0) P.col(j++) = tree_->positions().col(i);
    domain_ = std::make_unique<KdTree<Scalar>>(std::move(P));
    domain_size_ = n;
    domain_leash_ = leash;
    domain_nb_.reserve(1);
  }
  /// Allowed points of `set_domain` (0: no restriction).
  [[nodiscard]] Index domain_size() const noexcept { return domain_size_; }
  /// Ticks at which `set_domain`'s leash pulled an agent back, since construction.
  [[nodiscard]] Index domain_pulls() const noexcept { return domain_pulls_; }
  /// Agent a's (unprojected) state position and velocity, object frame.
  [[nodiscard]] const Vector3<Scalar>& agent_position(Index a) const noexcept {
    return agents_[static_cast<std::size_t>(a)].position;
  }
  [[nodiscard]] const Vector3<Scalar>& agent_velocity(Index a) const noexcept {
    return agents_[static_cast<std::size_t>(a)].velocity;
  }
  /// The last tick's output of agent a.
  [[nodiscard]] const AgentOutput<Scalar>& output(Index a) const noexcept {
    return outputs_[static_cast<std::size_t>(a)];
  }

  /// One tick for every agent (see the file comment). Allocation-free, noexcept. With
  /// `times`, adds each phase's duration (steady_clock) to it.
  ///
  /// Safe state on non-finite numbers: an agent whose position or velocity is not finite at
  /// the start of a tick (the setters refuse NaN, so this takes arithmetic overflow, e.g. a
  /// cloud with coordinates near the float limit) restarts at its last finite surface point
  /// at rest, and `non_finite_restarts()` counts it; a tangent fit whose x'_a is not finite
  /// falls back to the nearest point with `output(a).ok == false`. The kd-tree (which throws
  /// on a non-finite query) only ever sees finite points.
  void step(ExplorerPhaseTimes* times = nullptr) noexcept;

  /// Agents restarted by `step()` because their state was not finite (see `step`), since
  /// construction. 0 in every normal run.
  [[nodiscard]] Index non_finite_restarts() const noexcept { return non_finite_restarts_; }

  /// u at point i after the last tick (u₀ = p̂ before the first). O(nK) (incremental,
  /// source_support) or O(1) (dense). (Incremental mode, between `set_target` without a
  /// potential reset and the next tick: the smooth part plus the *new* target's source;
  /// the next tick diffuses the exact previous u.)
  [[nodiscard]] Scalar potential(Index i) const noexcept {
    if (screened()) return opt_.mode == DiffusionMode::dense ? u_dense_[i] : heat_.basis().phi().row(i).dot(c_);
    switch (opt_.mode) {
      case DiffusionMode::incremental:
        if (fresh_) return p_hat_[i];
        return heat_.basis().phi().row(i).dot(c_) + source_.value(i);
      case DiffusionMode::source_support: return state_.value(i);
      case DiffusionMode::dense: break;
    }
    return u_dense_[i];
  }
  /// The whole potential u (nP). O(nP·nK) except in dense mode. Allocation-free.
  void potential_field(Eigen::Ref<Vector> u) const noexcept {
    for (Index i = 0; i < size(); ++i) u[i] = potential(i);
  }
  /// Raw coverage c̃ (Eq. 3 without 1/(Nt)).
  [[nodiscard]] const CoverageField<Scalar>& coverage() const noexcept { return coverage_; }
  /// p̂ = p/Σp.
  [[nodiscard]] const Vector& target() const noexcept { return p_hat_; }
  /// ε (Eq. 48, method §4): O(1) in incremental mode (from the source's running sums),
  /// O(nP) otherwise.
  [[nodiscard]] Scalar metric() const noexcept {
    if (opt_.mode == DiffusionMode::incremental) return source_.metric();
    return ergodic_metric(p_hat_, coverage_.values());
  }
  /// The share of the target no footprint has reached yet (`untouched_fraction`). O(nP).
  [[nodiscard]] Scalar untouched() const noexcept { return untouched_fraction(p_hat_, coverage_.values()); }
  /// Rows of Φ the last tick read (the source's changed/entering points, the evaluated
  /// neighbours; 2·nP for the dense mode's two passes).
  [[nodiscard]] Index rows_read() const noexcept { return rows_; }
  /// Minimum bytes of Φ the last tick read: rows_read · nK · sizeof(Scalar).
  [[nodiscard]] double bytes_read() const noexcept {
    return double(rows_) * double(heat_.n_eigen()) * double(sizeof(Scalar));
  }
  [[nodiscard]] const SpectralHeatIntegrator<Scalar>& integrator() const noexcept { return heat_; }

 private:
  [[nodiscard]] bool screened() const noexcept { return opt_.potential == PotentialModel::screened; }

  // Eq. 4 in the eigenbasis: c = diag(1/(1 + κλ)) Φᵀ M s, u = Φ c. The three modes get Φᵀ M s
  // their own way (running sums, the support's rows, or a full pass) and agree to round-off.
  void screened_update() noexcept;

  // `surface_leash`: pulls x'_a back to that distance from the nearest of the fit's
  // neighbours and returns the unit direction it was pulled against (0 if it was not).
  template <class Indices>
  Vector3<Scalar> leash(TangentFrame<Scalar>& f, const Indices& idx) const noexcept {
    if (!(opt_.surface_leash > Scalar(0)) || idx.empty()) return Vector3<Scalar>::Zero();
    const auto& X = tree_->positions();
    Index nearest = idx[0];
    Scalar best = (X.col(idx[0]) - f.origin).squaredNorm();
    for (std::size_t j = 1; j < idx.size(); ++j) {
      const Scalar d2 = (X.col(idx[j]) - f.origin).squaredNorm();
      if (d2 < best) best = d2, nearest = idx[j];
    }
    const Scalar dist = std::sqrt(best);
    if (!(dist > opt_.surface_leash)) return Vector3<Scalar>::Zero();
    const Vector3<Scalar> d = (f.origin - X.col(nearest)) / dist;
    f.origin = X.col(nearest) + opt_.surface_leash * d;
    f.normal_line = cga::Line<Scalar>(f.origin, f.normal);
    Vector3<Scalar> along = d - f.normal * f.normal.dot(d);  // the mirror acts in the tangent plane
    const Scalar n = along.norm();
    return n > Scalar(1e-6) ? Vector3<Scalar>(along / n) : Vector3<Scalar>::Zero();
  }

  // `set_domain`: pulls x'_a back to the leash distance from the nearest allowed point and
  // returns the unit tangent direction it was pulled against (0 if it was not).
  Vector3<Scalar> domain_pull(TangentFrame<Scalar>& f) noexcept {
    if (!domain_) return Vector3<Scalar>::Zero();
    domain_->knn(f.origin, 1, domain_nb_);
    if (domain_nb_.indices.empty()) return Vector3<Scalar>::Zero();
    const Vector3<Scalar> x = domain_->positions().col(domain_nb_.indices[0]);
    const Scalar dist = (f.origin - x).norm();
    if (!(dist > domain_leash_)) return Vector3<Scalar>::Zero();
    const Vector3<Scalar> d = (f.origin - x) / dist;
    f.origin = x + domain_leash_ * d;
    f.normal_line = cga::Line<Scalar>(f.origin, f.normal);
    ++domain_pulls_;
    Vector3<Scalar> along = d - f.normal * f.normal.dot(d);
    const Scalar n = along.norm();
    return n > Scalar(1e-6) ? Vector3<Scalar>(along / n) : Vector3<Scalar>::Zero();
  }

  // `lookahead`: the acceleration to apply (see ExplorerOptions::lookahead); `drive` is the
  // gradient after the leash, `pulled` the leash's direction.
  Vector3<Scalar> lookahead_acceleration(const TangentFrame<Scalar>& f, const Vector3<Scalar>& velocity,
                                         const Vector3<Scalar>& drive, const Vector3<Scalar>& pulled) noexcept;

  // A fit whose x'_a or normal overflowed: x'_a at the nearest point, the hint (or +z) as
  // the normal, ok = false (the contract of a degenerate fit, <tec/ergodic/tangent.hpp>).
  void fall_back_to_nearest(TangentFrame<Scalar>& f, const Neighbors<Scalar>& nb, const Vector3<Scalar>& hint) const noexcept;

  void update_world(Index a) noexcept {
    auto& out = outputs_[static_cast<std::size_t>(a)];
    out.position_world = pose_ * out.position;
    out.normal_world = pose_.linear() * out.normal;
    out.normal_line_world = cga::Line<Scalar>(out.position_world, out.normal_world);
  }

  const KdTree<Scalar>* tree_;  // heat_ and state_: in the base (moved together)
  F footprint_;
  ExplorerOptions<Scalar> opt_;
  CoverageField<Scalar> coverage_;
  IncrementalSource<Scalar> source_;
  Vector p_hat_, beta_, c_, screen_, s_dense_, u_dense_, heights_;
  std::vector<SecondOrderAgent<Scalar>> agents_;
  std::vector<AgentOutput<Scalar>> outputs_;
  std::vector<TangentFrame<Scalar>> frames_;
  std::vector<Vector3<Scalar>> hints_, prev_normal_;
  std::vector<Vector3<Scalar>> last_finite_;  // each agent's last finite x'_a (a start at first)
  std::vector<Vector3<Scalar>> goals_;  // set_goal: each agent's goal (when has_goal_)
  std::vector<std::uint8_t> has_goal_;
  std::vector<Neighbors<Scalar>> fit_nb_;
  Neighbors<Scalar> cover_nb_, ahead_nb_;
  std::vector<Vector3<Scalar>> ahead_x_;  // lookahead: the points in reach with demand
  std::vector<Scalar> ahead_s_;
  std::unique_ptr<KdTree<Scalar>> domain_;  // set_domain's allowed points (null: everywhere)
  Neighbors<Scalar> domain_nb_;
  Scalar domain_leash_{0};
  Index domain_size_ = 0, domain_pulls_ = 0;
  Isometry pose_;
  Index ticks_ = 0, rows_ = 0, non_finite_restarts_ = 0;
  bool fresh_ = true;  // incremental mode: u = p̂ exactly (no tick since the potential reset)
  double dummy_ = 0;
};

// The heavy members, defined outside the class (not implicitly inline): with tec::compiled
// linked, `extern template class` in <tec/compiled/> then keeps them out of the user's
// translation unit (docs/build-time.md). Header-only, they instantiate as before.
template <RealScalar Scalar_, Footprint<Scalar_> F>
Explorer<Scalar_, F>::Explorer(const KdTree<Scalar>& tree, const SpectralHeatIntegrator<Scalar>& heat, const Vector& target, F footprint,
                               const ExplorerOptions<Scalar>& options, std::span<const Vector3<Scalar>> starts,
                               const Positions* normals)
    : Heat(heat),
      tree_(&tree),
      footprint_(std::move(footprint)),
      opt_(options),
      coverage_(tree.size()),
      source_(heat.basis()) {
  opt_.validate();
  const Index n = tree.size();
  if (heat.size() != n)
    throw InvalidArgument("Explorer: the eigenbasis has " + std::to_string(heat.size()) + " points, the tree " +
                          std::to_string(n));
  if (starts.empty()) throw InvalidArgument("Explorer: no agents (starts is empty)");
  if (normals && normals->cols() != n)
    throw InvalidArgument("Explorer: normals has " + std::to_string(normals->cols()) + " columns for " +
                          std::to_string(n) + " points");
  for (const auto& s : starts)
    if (!s.allFinite()) throw InvalidArgument("Explorer: a start position is not finite");
  const Index na = static_cast<Index>(starts.size());
  agents_.resize(static_cast<std::size_t>(na));
  outputs_.resize(static_cast<std::size_t>(na));
  frames_.resize(static_cast<std::size_t>(na));
  hints_.resize(static_cast<std::size_t>(na));
  prev_normal_.resize(static_cast<std::size_t>(na), Vector3<Scalar>::Zero());
  fit_nb_.resize(static_cast<std::size_t>(na));
  last_finite_.assign(starts.begin(), starts.end());
  goals_.assign(static_cast<std::size_t>(starts.size()), Vector3<Scalar>::Zero());
  has_goal_.assign(static_cast<std::size_t>(starts.size()), 0);
  const Vector3<Scalar> centroid = tree.positions().rowwise().mean();
  for (Index a = 0; a < na; ++a) {
    auto& ag = agents_[static_cast<std::size_t>(a)];
    ag.position = starts[static_cast<std::size_t>(a)];
    ag.velocity.setZero();
    fit_nb_[static_cast<std::size_t>(a)].reserve(opt_.n_fit);
    Neighbors<Scalar> nb;
    tree.knn(ag.position, 1, nb);
    Vector3<Scalar> h = normals ? Vector3<Scalar>(normals->col(nb.indices[0]))
                                : Vector3<Scalar>(tree.positions().col(nb.indices[0]) - centroid);
    hints_[static_cast<std::size_t>(a)] = h;
  }
  cover_nb_.reserve(opt_.max_coverage);
  if (opt_.lookahead > 0) {
    ahead_nb_.reserve(4 * opt_.max_coverage);
    ahead_x_.reserve(static_cast<std::size_t>(4 * opt_.max_coverage));
    ahead_s_.reserve(static_cast<std::size_t>(4 * opt_.max_coverage));
  }
  heights_.resize(opt_.n_fit);
  beta_.resize(heat.n_eigen());
  c_.resize(heat.n_eigen());
  screen_.resize(heat.n_eigen());
  const Scalar kappa = opt_.screening_ticks * heat.time_step();
  for (Index k = 0; k < heat.n_eigen(); ++k)
    screen_[k] = Scalar(1) / (Scalar(1) + kappa * heat.basis().eigenvalues()[k]);
  s_dense_.resize(n);
  u_dense_.resize(n);
  pose_ = Isometry::Identity();
  set_target(target, true, true);
}

template <RealScalar Scalar_, Footprint<Scalar_> F>
void Explorer<Scalar_, F>::set_target(const Vector& target, bool reset_coverage, bool reset_potential) {
  if (target.size() != size())
    throw InvalidArgument("Explorer::set_target: " + std::to_string(target.size()) + " values for " +
                          std::to_string(size()) + " points");
  Scalar sum = 0;
  for (Index i = 0; i < target.size(); ++i) {
    if (!(target[i] >= Scalar(0)) || !std::isfinite(static_cast<double>(target[i])))
      throw InvalidArgument("Explorer::set_target: p[" + std::to_string(i) + "] is negative or not finite");
    sum += target[i];
  }
  if (!(sum > Scalar(0))) throw InvalidArgument("Explorer::set_target: the target is empty (sum p = 0)");
  p_hat_ = target / sum;
  if (reset_coverage) coverage_.reset();
  coverage_.clear_changes();
  source_.reset(p_hat_, coverage_.values(), coverage_.total());
  if (screened()) {
    screened_update();  // u depends on s only: no potential to reset
    fresh_ = false;
    return;
  }
  if (reset_potential) {
    // u = p̂: c = 0 and the pending source's coefficients are Φᵀ M p̂.
    c_.setZero();
    beta_.setZero();
    const auto& phi = heat_.basis().phi();
    const auto& mass = heat_.basis().mass();
    for (const Index i : source_.support()) beta_.noalias() += (mass[i] * p_hat_[i]) * phi.row(i).transpose();
    u_dense_ = p_hat_;
    state_.assign(p_hat_);
    fresh_ = true;
  }
}

template <RealScalar Scalar_, Footprint<Scalar_> F>
void Explorer<Scalar_, F>::step(ExplorerPhaseTimes* times) noexcept {
  using Clock = std::chrono::steady_clock;
  auto t0 = Clock::now();
  auto lap = [&](double& slot) {
    if (!times) return;
    const auto t1 = Clock::now();
    slot += std::chrono::duration<double>(t1 - t0).count();
    t0 = t1;
  };
  const auto& X = tree_->positions();
  rows_ = 0;
  // 1-3: per agent: neighbours, tangent space, footprint.
  for (Index a = 0; a < n_agents(); ++a) {
    const std::size_t k = static_cast<std::size_t>(a);
    auto& ag = agents_[k];
    if (!ag.position.allFinite() || !ag.velocity.allFinite()) {
      ag.position = last_finite_[k];
      ag.velocity.setZero();
      ++non_finite_restarts_;
    }
    tree_->knn(ag.position, opt_.n_fit, fit_nb_[k]);
    lap(times ? times->neighbours : dummy_);
    frames_[k] = tangent_frame(X, fit_nb_[k].indices, ag.position, hints_[k]);
    if (!frames_[k].origin.allFinite() || !frames_[k].normal.allFinite()) fall_back_to_nearest(frames_[k], fit_nb_[k], hints_[k]);
    prev_normal_[k] = hints_[k];
    hints_[k] = frames_[k].normal;
    lap(times ? times->fit : dummy_);
    tree_->hybrid(frames_[k].origin, footprint_.support_radius(), opt_.max_coverage, opt_.n_fit, cover_nb_);
    lap(times ? times->neighbours : dummy_);
    coverage_.add_footprint(frames_[k], X, cover_nb_.indices, footprint_);
    lap(times ? times->coverage : dummy_);
  }
  // 4-5: source and diffusion (from here on u is u_t, no longer u0 = p̂).
  fresh_ = false;
  if (screened()) {
    source_.update(coverage_.changed(), coverage_.values(), coverage_.total());
    screened_update();
    lap(times ? times->source : dummy_);
  } else switch (opt_.mode) {
    case DiffusionMode::incremental: {
      c_ += beta_;  // c_t = e ⊙ (c_{t-1} + β_{t-1})
      c_.array() *= heat_.decay().array();
      lap(times ? times->diffusion : dummy_);
      source_.update(coverage_.changed(), coverage_.values(), coverage_.total());
      source_.coefficients(beta_);  // β_t, used at the next tick
      rows_ += source_.rows_read();
      lap(times ? times->source : dummy_);
      break;
    }
    case DiffusionMode::source_support: {
      state_.step();  // u ← H u
      lap(times ? times->diffusion : dummy_);
      source_.update(coverage_.changed(), coverage_.values(), coverage_.total());
      for (const Index i : source_.support()) {
        const Scalar d = p_hat_[i] - coverage_.normalized(i);
        if (d > Scalar(0)) s_dense_[i] = d * d;
        else s_dense_[i] = Scalar(0);
      }
      Scalar g = 0;
      for (const Index i : source_.support()) g += s_dense_[i];
      if (g > Scalar(0))
        for (const Index i : source_.support())
          if (s_dense_[i] > Scalar(0)) state_.add_source(i, s_dense_[i] / g);
      rows_ += static_cast<Index>(source_.support().size());
      lap(times ? times->source : dummy_);
      break;
    }
    case DiffusionMode::dense: {
      dense_source(p_hat_, coverage_.values(), coverage_.values().sum(), s_dense_);
      lap(times ? times->source : dummy_);
      heat_.step(u_dense_);
      u_dense_ += s_dense_;
      rows_ += 2 * size();
      lap(times ? times->diffusion : dummy_);
      break;
    }
  }
  coverage_.clear_changes();
  // 6-7: gradient and dynamics.
  for (Index a = 0; a < n_agents(); ++a) {
    const std::size_t k = static_cast<std::size_t>(a);
    const auto& idx = fit_nb_[k].indices;
    for (std::size_t j = 0; j < idx.size(); ++j) heights_[static_cast<Index>(j)] = potential(idx[j]);
    rows_ += static_cast<Index>(idx.size());
    const auto g = cubic_gradient(frames_[k], X, idx, heights_, footprint_);
    lap(times ? times->gradient : dummy_);
    Vector3<Scalar> pulled = leash(frames_[k], idx);
    if (domain_) {
      const Vector3<Scalar> back = domain_pull(frames_[k]);
      if (back.squaredNorm() > Scalar(0)) pulled = back;
    }
    auto& out = outputs_[k];
    out.ok = frames_[k].ok;
    out.position = frames_[k].origin;
    out.normal = frames_[k].normal;
    out.normal_line = frames_[k].normal_line;
    out.gradient = g.gradient;
    update_world(a);
    auto& ag = agents_[k];
    ag.position = frames_[k].origin;  // re-projected onto the surface
    if (opt_.transport_velocity) ag.velocity = transport_tangent<Scalar>(ag.velocity, prev_normal_[k], frames_[k].normal);
    // The leash is a mirror: the velocity's outward part is reflected and the drive may not
    // push through it (near an open edge the one-sided fit extrapolates u outwards).
    const Scalar outward = ag.velocity.dot(pulled);
    if (outward > Scalar(0)) ag.velocity -= (Scalar(2) * outward) * pulled;
    Vector3<Scalar> drive = g.gradient;
    const Scalar push = drive.dot(pulled);
    if (push > Scalar(0)) drive -= push * pulled;
    if (opt_.model == AgentModel::second_order) {
      SecondOrderAgent<Scalar> m;
      m.position = ag.position;
      m.velocity = ag.velocity;
      m.limits = opt_.limits;
      if (has_goal_[k] != 0) {
        // Dead-beat toward the goal in the tangent plane (clipped by the agent to a_max).
        const Scalar dt = opt_.limits.dt;
        Vector3<Scalar> a = (Scalar(2) / (dt * dt)) * (goals_[k] - frames_[k].origin - ag.velocity * dt);
        a -= a.dot(frames_[k].normal) * frames_[k].normal;
        const Scalar out_push = a.dot(pulled);
        if (out_push > Scalar(0)) a -= out_push * pulled;
        drive = a;
        m.limits.drive = GradientDrive::raw;
        m.limits.gain = Scalar(1);
      } else if (opt_.lookahead > 0) {
        // The chosen acceleration itself: a raw drive of gain 1 applies it as it is.
        drive = lookahead_acceleration(frames_[k], ag.velocity, drive, pulled);
        m.limits.drive = GradientDrive::raw;
        m.limits.gain = Scalar(1);
      }
      m.step(drive);
      ag.position = m.position;
      ag.velocity = m.velocity;
    } else {
      FirstOrderAgent<Scalar> m;
      m.position = ag.position;
      m.limits = opt_.limits;
      if (has_goal_[k] != 0) {  // straight at the goal, clipped to v_max
        drive = (goals_[k] - frames_[k].origin) / opt_.limits.dt;
        drive -= drive.dot(frames_[k].normal) * frames_[k].normal;
        m.limits.drive = GradientDrive::raw;
        m.limits.gain = Scalar(1);
      }
      m.step(drive);
      ag.position = m.position;
      ag.velocity = m.velocity;
    }
    if (frames_[k].origin.allFinite()) last_finite_[k] = frames_[k].origin;
    lap(times ? times->dynamics : dummy_);
  }
  ++ticks_;
}

template <RealScalar Scalar_, Footprint<Scalar_> F>
void Explorer<Scalar_, F>::screened_update() noexcept {
  const auto& phi = heat_.basis().phi();
  const auto& mass = heat_.basis().mass();
  switch (opt_.mode) {
    case DiffusionMode::incremental:
      source_.coefficients(beta_);
      rows_ += source_.rows_read();
      break;
    case DiffusionMode::source_support: {
      Scalar g = 0;
      for (const Index i : source_.support()) {
        const Scalar d = p_hat_[i] - coverage_.normalized(i);
        g += d > Scalar(0) ? d * d : Scalar(0);
      }
      beta_.setZero();
      if (g > Scalar(0))
        for (const Index i : source_.support()) {
          const Scalar d = p_hat_[i] - coverage_.normalized(i);
          if (d > Scalar(0)) beta_.noalias() += (mass[i] * d * d / g) * phi.row(i).transpose();
        }
      rows_ += static_cast<Index>(source_.support().size());
      break;
    }
    case DiffusionMode::dense:
      dense_source(p_hat_, coverage_.values(), coverage_.values().sum(), s_dense_);
      u_dense_ = mass.cwiseProduct(s_dense_);
      beta_.noalias() = phi.transpose() * u_dense_;
      rows_ += 2 * size();
      break;
  }
  c_ = screen_.cwiseProduct(beta_);
  if (opt_.mode == DiffusionMode::dense) u_dense_.noalias() = phi * c_;
}

template <RealScalar Scalar_, Footprint<Scalar_> F>
Vector3<Scalar_> Explorer<Scalar_, F>::lookahead_acceleration(const TangentFrame<Scalar>& f, const Vector3<Scalar>& velocity,
                                                              const Vector3<Scalar>& drive, const Vector3<Scalar>& pulled) noexcept {
  const auto& lim = opt_.limits;
  const Scalar dt = lim.dt, a_max = lim.a_max;
  const Vector3<Scalar> a_grad = drive_vector<Scalar>(drive, a_max, lim);
  // Every candidate's next applied position lies within this distance of x'_a.
  const Scalar reach = footprint_.support_radius() + lim.v_max * dt + Scalar(0.5) * a_max * dt * dt;
  tree_->radius(f.origin, reach, 4 * opt_.max_coverage, ahead_nb_);
  const auto& X = tree_->positions();
  // The points in reach that still have demand, and their s_j = max(p̂_j − ĉ_j, 0)².
  ahead_x_.clear();
  ahead_s_.clear();
  for (const Index j : ahead_nb_.indices) {
    const Scalar d = p_hat_[j] - coverage_.normalized(j);
    if (!(d > Scalar(0))) continue;
    ahead_x_.push_back(X.col(j));
    ahead_s_.push_back(d * d);
  }
  if (ahead_s_.empty()) return a_grad;  // nothing in reach: ∇u leads
  // The demand under the footprint at the next applied position for acceleration a.
  auto demand = [&](const Vector3<Scalar>& a) {
    const Vector3<Scalar> x1 = f.origin + velocity * dt + (Scalar(0.5) * dt * dt) * a;
    Scalar sum = 0;
    for (std::size_t j = 0; j < ahead_s_.size(); ++j)
      sum += static_cast<Scalar>(footprint_.weight((ahead_x_[j] - x1).squaredNorm())) * ahead_s_[j];
    return sum;
  };
  Scalar best = demand(a_grad);
  Vector3<Scalar> chosen = a_grad;
  auto consider = [&](Vector3<Scalar> a) {
    const Scalar push = a.dot(pulled);  // a candidate may not push through the leash either
    if (push > Scalar(0)) a -= push * pulled;
    if (a.dot(a_grad) < Scalar(0)) return;  // never against ∇u: the potential's reach is kept
    const Scalar m = demand(a);
    if (m > best) best = m, chosen = a;
  };
  const Index n = opt_.lookahead;
  const Scalar two_pi = Scalar(6.283185307179586);
  for (Index i = 0; i < n; ++i) {
    const Scalar th = two_pi * Scalar(i) / Scalar(n);
    const Vector3<Scalar> dir = std::cos(th) * f.t1 + std::sin(th) * f.t2;
    consider(a_max * dir);
    consider(Scalar(0.5) * a_max * dir);
  }
  consider(Vector3<Scalar>::Zero());
  consider(-clip_norm<Scalar>(velocity / dt, a_max));
  return chosen;
}

template <RealScalar Scalar_, Footprint<Scalar_> F>
void Explorer<Scalar_, F>::fall_back_to_nearest(TangentFrame<Scalar>& f, const Neighbors<Scalar>& nb, const Vector3<Scalar>& hint) const noexcept {
  const auto& X = tree_->positions();
  f.ok = false;
  f.origin = nb.indices.empty() ? Vector3<Scalar>(X.col(0)) : Vector3<Scalar>(X.col(nb.indices[0]));
  const Scalar n = hint.norm();
  f.normal = (n > Scalar(0) && std::isfinite(static_cast<double>(n))) ? Vector3<Scalar>(hint / n) : Vector3<Scalar>::UnitZ();
  tangent_basis(f.normal, f.t1, f.t2);
  f.normal_line = cga::Line<Scalar>(f.origin, f.normal);
}

using Explorerd = Explorer<double>;
using Explorerf = Explorer<float>;

}  // namespace tec
