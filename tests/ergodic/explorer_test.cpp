// The Explorer: the coefficient-state loop equals the literal two-pass loop (and the
// SpectralHeatState form) over hundreds of ticks; no allocation per tick; determinism;
// target update; rigid motion of the object; several agents.
#define EIGEN_RUNTIME_NO_MALLOC
#include <tec/control/control.hpp>
#include <tec/ergodic/ergodic.hpp>
#include <tec/hw/hw.hpp>
#include <tec/robot/robot.hpp>

#include "ergodic/ergodic_fixture.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <numbers>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include "support/allocation_counter.hpp"

using tec::Index;
using Vec = Eigen::VectorXd;

namespace {

struct Setup {
  const tec::test::SphereScene& sc = tec::test::sphere_scene();
  tec::SpectralHeatIntegratord heat{sc.basis, tec::diffusion_time_step(10.0, sc.h)};
  std::vector<Eigen::Vector3d> starts;
  explicit Setup(Index n_agents, std::uint64_t seed = 11) {
    for (const Index i : tec::random_start_points(sc.X.cols(), n_agents, seed)) starts.push_back(sc.X.col(i));
  }
  std::unique_ptr<tec::Explorerd> make(tec::DiffusionMode mode, const Vec* target = nullptr,
                                       tec::PotentialModel potential = tec::PotentialModel::screened) const {
    tec::ExplorerOptions<double> opt;
    opt.mode = mode;
    opt.potential = potential;
    return std::make_unique<tec::Explorerd>(sc.tree, heat, target ? *target : sc.target,
                                            tec::GaussianFootprintd(0.0075), opt, starts, &sc.normals);
  }
};

double max_position_diff(const tec::Explorerd& a, const tec::Explorerd& b) {
  double d = 0;
  for (Index k = 0; k < a.n_agents(); ++k) d = std::max(d, (a.agent_position(k) - b.agent_position(k)).norm());
  return d;
}

// One tick of both explorers from the same agent positions (the follower's agents are put
// where the leader's are). The exploration is chaotic (a clipped gradient ascent whose
// neighbour sets switch discretely), so closed-loop trajectories of two round-off-equal
// loops separate after some ticks; in lock-step every difference left is the diffusion's.
void lockstep(tec::Explorerd& lead, tec::Explorerd& follow) {
  for (Index k = 0; k < lead.n_agents(); ++k) follow.set_agent_position_world(k, lead.agent_position(k));
  lead.step();
  follow.step();
}

double gradient_rel_diff(const tec::Explorerd& a, const tec::Explorerd& b) {
  double d = 0;
  for (Index k = 0; k < a.n_agents(); ++k)
    d = std::max(d, (a.output(k).gradient - b.output(k).gradient).norm() / b.output(k).gradient.norm());
  return d;
}

double field_rel_diff(const tec::Explorerd& a, const tec::Explorerd& b) {
  Vec ua(a.size()), ub(b.size());
  a.potential_field(ua);
  b.potential_field(ub);
  return (ua - ub).cwiseAbs().maxCoeff() / ub.cwiseAbs().maxCoeff();
}

// A flat 61 x 31 grid of spacing sp (2 mm: 120 x 60 mm) whose target is a straight stroke of
// 3 rows (6 mm wide, 80 mm long) along its middle: narrower than the disks of the cases below.
constexpr Index stroke_nx = 61, stroke_ny = 31;
std::pair<Eigen::Matrix3Xd, Vec> stroke_grid(double sp) {
  Eigen::Matrix3Xd X(3, stroke_nx * stroke_ny);
  Vec p = Vec::Zero(stroke_nx * stroke_ny);
  for (Index iy = 0; iy < stroke_ny; ++iy)
    for (Index ix = 0; ix < stroke_nx; ++ix) {
      const Index i = iy * stroke_nx + ix;
      X.col(i) = Eigen::Vector3d(sp * double(ix), sp * double(iy), 0.0);
      if (ix >= 10 && ix <= 50 && std::abs(iy - 15) <= 1) p[i] = 1.0;
    }
  return {X, p};
}
// That sheet with what the explorer needs of it: normals (+z), kd-tree, 80 eigenfunctions and
// the heat integrator at α = 10. Built in place (the integrator refers to the basis).
struct StrokeSheet {
  explicit StrokeSheet(std::pair<Eigen::Matrix3Xd, Vec> grid)
      : X(std::move(grid.first)), p(std::move(grid.second)), normals(Eigen::Vector3d::UnitZ().replicate(1, X.cols())), tree(X),
        basis(tec::compute_eigenbasis(tec::point_cloud_laplacian(X), 80)),
        heat(basis, tec::diffusion_time_step(10.0, tec::point_spacing(tree))) {}
  explicit StrokeSheet(double sp) : StrokeSheet(stroke_grid(sp)) {}
  StrokeSheet(const StrokeSheet&) = delete;
  StrokeSheet& operator=(const StrokeSheet&) = delete;
  const Eigen::Matrix3Xd X;
  const Vec p;
  const Eigen::Matrix3Xd normals;
  const tec::KdTree<double> tree;
  const tec::Eigenbasisd basis;
  const tec::SpectralHeatIntegratord heat;
};

}  // namespace

TEST_CASE("incremental, SpectralHeatState and literal two-pass loops agree over 300 ticks") {
  const auto potential = GENERATE(tec::PotentialModel::screened, tec::PotentialModel::accumulating);
  INFO("potential " << (potential == tec::PotentialModel::screened ? "screened (Eq. 4)" : "accumulating"));
  Setup s(2);
  auto fast = s.make(tec::DiffusionMode::incremental, nullptr, potential);
  auto state = s.make(tec::DiffusionMode::source_support, nullptr, potential);
  auto naive = s.make(tec::DiffusionMode::dense, nullptr, potential);
  if (potential == tec::PotentialModel::accumulating) CHECK(field_rel_diff(*fast, *naive) == 0.0);  // u0 = p̂ exactly
  else CHECK(field_rel_diff(*fast, *naive) < 1e-12);  // u0 = Eq. 4's potential of the first source
  double worst_grad = 0, worst_grad_state = 0, worst_field = 0, worst_field_state = 0, worst_metric = 0;
  Index max_rows = 0;
  for (int t = 1; t <= 300; ++t) {
    for (Index k = 0; k < naive->n_agents(); ++k) state->set_agent_position_world(k, naive->agent_position(k));
    state->step();
    lockstep(*naive, *fast);
    max_rows = std::max(max_rows, fast->rows_read());
    worst_grad = std::max(worst_grad, gradient_rel_diff(*fast, *naive));
    worst_grad_state = std::max(worst_grad_state, gradient_rel_diff(*state, *naive));
    worst_metric = std::max(worst_metric, std::abs(fast->metric() - naive->metric()));
    REQUIRE((fast->coverage().values() - naive->coverage().values()).cwiseAbs().maxCoeff() == 0.0);
    if (t % 25 == 0) {
      worst_field = std::max(worst_field, field_rel_diff(*fast, *naive));
      worst_field_state = std::max(worst_field_state, field_rel_diff(*state, *naive));
    }
  }
  INFO("gradients: incremental " << worst_grad << ", state " << worst_grad_state << "; fields: incremental "
                                 << worst_field << ", state " << worst_field_state << "; metric " << worst_metric
                                 << "; rows read per tick at most " << max_rows << " of " << fast->size());
  CHECK(worst_field < 1e-10);
  CHECK(worst_field_state < 1e-10);
  CHECK(worst_grad < 1e-8);
  CHECK(worst_grad_state < 1e-8);
  CHECK(worst_metric < 1e-10);
  CHECK(max_rows < fast->size() / 4);  // never a pass over the cloud
  CHECK(naive->metric() < 0.95);       // and the exploration does cover the target
}

TEST_CASE("closed loop: the three loops separate only through the dynamics' sensitivity") {
  const auto potential = GENERATE(tec::PotentialModel::screened, tec::PotentialModel::accumulating);
  Setup s(1);
  auto fast = s.make(tec::DiffusionMode::incremental, nullptr, potential);
  auto naive = s.make(tec::DiffusionMode::dense, nullptr, potential);
  double early = 0;
  for (int t = 1; t <= 10; ++t) {
    fast->step();
    naive->step();
    early = std::max(early, max_position_diff(*fast, *naive));
  }
  INFO("closed-loop position difference over the first 10 ticks: " << early << " m");
  CHECK(early < 1e-9);
}

TEST_CASE("a tick allocates nothing (operator new and EIGEN_RUNTIME_NO_MALLOC)") {
  for (const auto potential : {tec::PotentialModel::screened, tec::PotentialModel::accumulating})
  for (const auto mode : {tec::DiffusionMode::incremental, tec::DiffusionMode::source_support, tec::DiffusionMode::dense}) {
    Setup s(3);
    auto ex = s.make(mode, nullptr, potential);
    for (int t = 0; t < 5; ++t) ex->step();  // warm up (nothing should be needed)
    tec::ExplorerPhaseTimes times;
    const long before = tec::test::allocation_count();
    Eigen::internal::set_is_malloc_allowed(false);
    for (int t = 0; t < 100; ++t) ex->step(&times);
    Eigen::internal::set_is_malloc_allowed(true);
    CHECK(tec::test::allocation_count() - before == 0);
    CHECK(times.total() > 0.0);
  }
}

// Explorer::set_domain (the closed loop's servable points): the pull back to the domain runs a
// kd-tree query per agent and tick, which must not allocate either. The allowed cap stops short
// of the target's cap around +x, so the agents keep pressing against its edge and get pulled.
TEST_CASE("a domain-restricted tick (set_domain) allocates nothing and keeps the agents within the leash") {
  Setup s(3);
  tec::ExplorerOptions<double> opt;
  opt.potential = tec::PotentialModel::accumulating;
  opt.lookahead = 16;  // as the closed loop runs it
  tec::Explorerd ex(s.sc.tree, s.heat, s.sc.target, tec::GaussianFootprintd(0.0075), opt, s.starts, &s.sc.normals);
  std::vector<std::uint8_t> allowed(static_cast<std::size_t>(s.sc.X.cols()), 0);
  std::vector<Index> allowed_idx;
  for (Index i = 0; i < s.sc.X.cols(); ++i)
    if (s.sc.X(0, i) < 0.3 * s.sc.radius) allowed[static_cast<std::size_t>(i)] = 1, allowed_idx.push_back(i);
  const double leash = 0.003;
  ex.set_domain(allowed, leash);
  for (int t = 0; t < 5; ++t) ex.step();
  const Index pulls_before = ex.domain_pulls();
  const long before = tec::test::allocation_count();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int t = 0; t < 200; ++t) ex.step();
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(tec::test::allocation_count() - before == 0);
  CHECK(ex.domain_pulls() > pulls_before);  // the pull path ran in the counted ticks
  for (Index a = 0; a < ex.n_agents(); ++a) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const Index i : allowed_idx) nearest = std::min(nearest, (ex.output(a).position - s.sc.X.col(i)).norm());
    INFO("agent " << a << ": " << nearest << " m from the nearest allowed point");
    CHECK(nearest <= leash + 1e-9);
  }
}

TEST_CASE("NaN and inf positions and poses are refused: the step neither throws nor allocates, the agents stay put") {
  // Before: set_agent_position_world stored a NaN and the next step()'s kd-tree query threw
  // inside a noexcept function (std::terminate).
  Setup s(2);
  auto ex = s.make(tec::DiffusionMode::incremental);
  for (int t = 0; t < 5; ++t) ex->step();
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d before = ex->agent_position(0);
  const long allocations = tec::test::allocation_count();
  CHECK_FALSE(ex->set_agent_position_world(0, Eigen::Vector3d(nan, 0, 0)));
  CHECK_FALSE(ex->set_agent_position_world(0, Eigen::Vector3d(0, inf, 0)));
  CHECK_FALSE(ex->set_agent_position_world(0, Eigen::Vector3d(0, 0, -inf)));
  CHECK_FALSE(ex->set_agent_position_world(2, s.sc.X.col(0)));   // not an agent
  CHECK_FALSE(ex->set_agent_position_world(-1, s.sc.X.col(0)));
  CHECK(ex->agent_position(0) == before);
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = nan;
  CHECK_FALSE(ex->set_object_pose(bad));
  bad = Eigen::Isometry3d::Identity();
  bad.linear()(1, 1) = inf;
  CHECK_FALSE(ex->set_object_pose(bad));
  CHECK(ex->object_pose().matrix() == Eigen::Isometry3d::Identity().matrix());
  for (int t = 0; t < 20; ++t) ex->step();
  CHECK(tec::test::allocation_count() - allocations == 0);
  for (Index k = 0; k < ex->n_agents(); ++k) {
    CHECK(ex->agent_position(k).allFinite());
    CHECK(ex->output(k).position_world.allFinite());
  }
  CHECK(ex->non_finite_restarts() == 0);
  CHECK(ex->set_agent_position_world(0, s.sc.X.col(4)));   // finite: accepted
  CHECK((ex->agent_position(0) - s.sc.X.col(4)).norm() < 1e-15);
}

// The explorer keeps a pointer to the tree: a temporary tree must not compile. Movable, not copyable.
static_assert(std::is_constructible_v<tec::Explorerd, const tec::KdTree<double>&, const tec::SpectralHeatIntegratord&,
                                      const Vec&, tec::GaussianFootprintd, const tec::ExplorerOptions<double>&,
                                      std::span<const Eigen::Vector3d>>);
static_assert(!std::is_constructible_v<tec::Explorerd, tec::KdTree<double>, const tec::SpectralHeatIntegratord&, const Vec&,
                                       tec::GaussianFootprintd, const tec::ExplorerOptions<double>&,
                                       std::span<const Eigen::Vector3d>>,
              "a temporary kd-tree would dangle");
static_assert(std::is_nothrow_move_constructible_v<tec::Explorerd> && std::is_nothrow_move_assignable_v<tec::Explorerd>);
static_assert(!std::is_copy_constructible_v<tec::Explorerd> && !std::is_copy_assignable_v<tec::Explorerd>);

TEST_CASE("a moved-to explorer steps identically to an unmoved one (every diffusion mode)") {
  for (const auto mode : {tec::DiffusionMode::incremental, tec::DiffusionMode::source_support, tec::DiffusionMode::dense}) {
    INFO("mode " << int(mode));
    Setup s(2);
    auto ref = s.make(mode);
    auto src = s.make(mode), donor = s.make(mode), other = s.make(mode), relocated = s.make(mode);
    for (int t = 0; t < 20; ++t) {
      ref->step();
      src->step();
      donor->step();
      relocated->step();
    }
    for (int t = 0; t < 27; ++t) other->step();  // its own, different history
    // Move construction; the moved-from explorer is destroyed, so a state still pointing
    // into it would read freed memory.
    tec::Explorerd constructed(std::move(*src));
    src.reset();
    // Move assignment over an explorer with another history.
    *other = std::move(*donor);
    donor.reset();
    // A vector that relocates its elements on growth (uses the noexcept move).
    std::vector<tec::Explorerd> held;
    held.push_back(std::move(*relocated));
    relocated.reset();
    held.push_back(std::move(*s.make(mode)));
    for (int t = 0; t < 60; ++t) {
      ref->step();
      constructed.step();
      other->step();
      held.front().step();
    }
    for (const tec::Explorerd* e : {&constructed, other.get(), &held.front()}) {
      CHECK(e->ticks() == ref->ticks());
      CHECK(max_position_diff(*ref, *e) == 0.0);
      CHECK(field_rel_diff(*e, *ref) == 0.0);
      CHECK(e->metric() == ref->metric());
    }
  }
}

TEST_CASE("exploration is deterministic for a given seed") {
  Setup s1(2, 5), s2(2, 5), s3(2, 6);
  auto a = s1.make(tec::DiffusionMode::incremental);
  auto b = s2.make(tec::DiffusionMode::incremental);
  auto c = s3.make(tec::DiffusionMode::incremental);
  for (int t = 0; t < 150; ++t) {
    a->step();
    b->step();
    c->step();
  }
  CHECK(max_position_diff(*a, *b) == 0.0);
  CHECK(a->metric() == b->metric());
  CHECK(max_position_diff(*a, *c) > 1e-3);  // another seed, another run
}

TEST_CASE("the target can change while exploring, without recomputing L, M, Φ") {
  Setup s(1);
  auto fast = s.make(tec::DiffusionMode::incremental);
  auto naive = s.make(tec::DiffusionMode::dense);
  for (int t = 0; t < 120; ++t) lockstep(*naive, *fast);
  // "re-measured dirt": keep the part of the target the coverage has not reached yet
  Vec remaining = s.sc.target;
  for (Index i = 0; i < remaining.size(); ++i)
    if (fast->coverage()[i] > 0.05) remaining[i] = 0;
  REQUIRE(remaining.sum() > 0);
  fast->set_target(remaining, true, false);
  naive->set_target(remaining, true, false);
  CHECK(fast->metric() == Approx(1.0).epsilon(1e-12));
  CHECK(naive->metric() == Approx(1.0).epsilon(1e-12));
  CHECK(fast->target().sum() == Approx(1.0).epsilon(1e-14));
  double worst = 0;
  for (int t = 0; t < 150; ++t) {
    lockstep(*naive, *fast);
    worst = std::max(worst, gradient_rel_diff(*fast, *naive));
  }
  CHECK(worst < 1e-8);
  CHECK(field_rel_diff(*fast, *naive) < 1e-10);
  CHECK(fast->metric() < 0.99);
  // keeping the coverage, and resetting the potential, also agree
  fast->set_target(s.sc.target, false, true);
  naive->set_target(s.sc.target, false, true);
  // screened (the default): u is Eq. 4's potential of the new source, summed two ways
  CHECK(field_rel_diff(*fast, *naive) < 1e-12);
  for (int t = 0; t < 50; ++t) lockstep(*naive, *fast);
  CHECK(field_rel_diff(*fast, *naive) < 1e-10);
  CHECK_THROWS_AS(fast->set_target(Vec::Zero(s.sc.X.cols())), tec::InvalidArgument);
  CHECK_THROWS_AS(fast->set_target(Vec::Ones(3)), tec::InvalidArgument);
}

TEST_CASE("rigid motion of the object moves the outputs, nothing else") {
  Setup s(2);
  auto ref = s.make(tec::DiffusionMode::incremental);
  auto moved = s.make(tec::DiffusionMode::incremental);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.4, -0.1, 0.25);
  moved->set_object_pose(T);
  double worst = 0;
  for (int t = 0; t < 200; ++t) {
    if (t == 100) {  // the object moves again mid-run
      T.linear() = Eigen::AngleAxisd(-1.2, Eigen::Vector3d::UnitZ()).toRotationMatrix() * T.linear();
      T.translation() += Eigen::Vector3d(0.0, 0.3, -0.05);
      moved->set_object_pose(T);
    }
    ref->step();
    moved->step();
    for (Index k = 0; k < ref->n_agents(); ++k) {
      const auto& a = ref->output(k);
      const auto& b = moved->output(k);
      CHECK(a.position == b.position);  // object-frame state untouched
      worst = std::max(worst, (T * a.position - b.position_world).norm());
      worst = std::max(worst, (T.linear() * a.normal - b.normal_world).norm());
      // the world normal line passes through the world point along the world normal
      const Eigen::Vector3d d = b.normal_line_world.direction();
      const Eigen::Vector3d m = b.normal_line_world.moment();
      worst = std::max(worst, (d.normalized() - b.normal_world).norm());
      worst = std::max(worst, (m - b.position_world.cross(d)).norm());
    }
  }
  CHECK(worst < 1e-12);
  // re-seeding an agent from a measured world position
  const Eigen::Vector3d p_obj = s.sc.X.col(3);
  moved->set_agent_position_world(0, T * p_obj);
  CHECK((moved->agent_position(0) - p_obj).norm() < 1e-14);
}

TEST_CASE("several agents share one coverage field") {
  Setup one(1, 21), three(3, 21);
  auto a = one.make(tec::DiffusionMode::incremental);
  auto b = three.make(tec::DiffusionMode::incremental);
  auto b_naive = three.make(tec::DiffusionMode::dense);
  for (int t = 0; t < 150; ++t) {
    a->step();
    lockstep(*b_naive, *b);
  }
  CHECK(b->n_agents() == 3);
  CHECK(field_rel_diff(*b, *b_naive) < 1e-10);
  CHECK(gradient_rel_diff(*b, *b_naive) < 1e-8);
  CHECK(b->coverage().total() > 2.5 * a->coverage().total());
  CHECK(b->metric() < a->metric());
  for (Index k = 0; k < 3; ++k) CHECK(b->output(k).ok);
}


// ---- docs/bring-your-own-robot.md: the end-to-end example, compiled and run here -----------
// [guide-begin]
// explorer (object frame, ~20 Hz) → outward normal line in the world → LineImpedanceController
// (1 kHz) → your adapter (here hw::IdealRobot; a real one is a ReadWriteRobot or CallbackRobot).
namespace {
struct GuideResult {
  bool safe_stop = false;
  double worst_alignment = 1;  // min over the run of (tool +z)·(−n): 1 = pressing straight in
  double final_force = 0;      // N along tool +z (the tool on the surface)
  double first_rotation_error = 0;  // |ω| of the first tick's line error (rad)
  std::uint64_t ticks = 0;
};
GuideResult bring_your_own_robot(tec::control::LineTarget orientation) {
  namespace control = tec::control;
  namespace hw = tec::hw;
  namespace robot = tec::robot;
  using Vec7 = Eigen::Matrix<double, 7, 1>;
  // 1. Set-up (allocates, may throw tec::Error): the object's model and the explorer.
  const auto& sc = tec::test::sphere_scene();  // cloud, kd-tree, eigenbasis (object frame, m)
  const tec::SpectralHeatIntegratord heat(sc.basis, tec::diffusion_time_step(10.0, sc.h));
  const std::vector<Eigen::Vector3d> starts{sc.X.col(0)};
  // The agent's speed is the robot's speed: v_max per explorer tick × explorer ticks per
  // second. 1 mm per tick at 20 Hz is 2 cm/s, which turns the normal by at most 0.4 rad/s
  // on this 5 cm sphere (the default 3 mm, 6 cm/s, outran the arm's orientation loop).
  tec::ExplorerOptions<double> eopt;
  eopt.limits.v_max = 1e-3;
  eopt.limits.a_max = 1e-3;
  tec::Explorerd explorer(sc.tree, heat, sc.target, tec::GaussianFootprintd(0.0075), eopt, starts, &sc.normals);
  explorer.step();
  // 2. The robot: kinematics with the tool (flange → sponge tip, m), the law, the adapter.
  const auto chain = robot::panda<double>(tec::cga::Motord(tec::cga::Rotord(), Eigen::Vector3d(0, 0, 0.15)));
  robot::ChainData<double, 7> data(chain);
  const Vec7 q0 = robot::panda_ready_pose<double>();
  robot::update_kinematics(chain, data, q0);
  // Place the object so that the agent's point is under the tool tip, its outward normal
  // against the tool axis (a camera would measure world_T_object instead).
  const Eigen::Vector3d z_tool = robot::tool_z_line(data.world_M_tool).normalized().direction();
  Eigen::Isometry3d world_T_object = Eigen::Isometry3d::Identity();
  world_T_object.linear() = Eigen::Quaterniond::FromTwoVectors(explorer.output(0).normal, -z_tool).toRotationMatrix();
  world_T_object.translation() = data.world_M_tool.translation() - world_T_object.linear() * explorer.output(0).position;
  explorer.set_object_pose(world_T_object);
  control::ImpedanceGains<double, 7> gains;  // the paper's; W_d = 5 N along tool +z
  gains.target_orientation = orientation;     // default: LineTarget::outward_normal
  control::LineImpedanceController<double, 7> ctrl(chain, gains);
  hw::IdealRobot<double, 7> arm(Eigen::Matrix<double, 7, 7>::Identity() * 0.5, q0);  // your adapter
  arm.set_friction(Vec7::Constant(0.05));
  hw::FakeWrenchSensor<double> ft;  // your F/T sensor: the wrench the tool exerts ON the surface
  // 3. The loop: one explorer tick per 50 control ticks (20 Hz at 1 kHz); the line is held
  // between explorer ticks (the agent moves ≤ v_max = 1 mm per explorer tick).
  constexpr int control_ticks_per_explorer_tick = 50;
  tec::cga::Lined line = explorer.output(0).normal_line_world;  // outward normal line, world, m
  GuideResult r;
  std::uint64_t tick = 0;
  const double k_surface = 2000;  // N/m: the simulated sponge (stands in for the real contact)
  auto law = [&](const hw::RobotState<double, 7>& s, hw::TorqueCommand<double, 7>& c) {
    if (tick % control_ticks_per_explorer_tick == 0 && tick > 0) {
      explorer.step();  // allocation-free, noexcept, ~0.1 ms here: fine inline; else run it on its own thread
      line = explorer.output(0).normal_line_world;
    }
    // (Simulation of the world: contact force of the surface, which the sensor measures.)
    robot::update_kinematics(chain, data, s.q);
    const Eigen::Vector3d tip = data.world_M_tool.translation(), n = line.normalized().direction();
    const double depth = std::max(0.0, -(tip - explorer.output(0).position_world).dot(n));
    const Eigen::Vector3d f_on_tool = k_surface * depth * n;
    tec::cga::Vector6d w_on_tool;
    w_on_tool << tip.cross(f_on_tool), f_on_tool;
    arm.set_external_torque(data.world_J_q.transpose() * w_on_tool);
    ft.set(-w_on_tool, s.time, tec::WrenchFrame::world);
    // Your sensor's sample → the law's MeasuredWrench (frame, age in s, validity).
    hw::WrenchSample<double> sample;
    ft.read(sample);
    const control::MeasuredWrench<double> m = control::measured_wrench(sample, s.time);
    const control::ControlStatus st = ctrl.step(s.q, s.dq, line, m, s.period, c.tau, s.tau_offset);
    if (tick == 0) r.first_rotation_error = ctrl.last_line_error().head<3>().norm();
    r.safe_stop = r.safe_stop || st.safe_stop;
    if (st.safe_stop) c.finished = true;  // a latched fault: stop and tell the operator (st.fault)
    r.worst_alignment = std::min(r.worst_alignment, robot::tool_z_line(data.world_M_tool).normalized().direction().dot(-n));
    r.final_force = ctrl.last_measured_wrench()(5);
    ++tick;
  };
  const hw::RunResult run = hw::run(arm, law, hw::RunOptions{3000});
  r.ticks = run.ticks;
  return r;
}
}  // namespace
// [guide-end]

TEST_CASE("bring your own robot: explorer → LineImpedanceController → adapter, the default takes the explorer's line") {
  const GuideResult ok = bring_your_own_robot(tec::control::ImpedanceGains<double, 7>{}.target_orientation);
  INFO("default: alignment " << ok.worst_alignment << ", force " << ok.final_force << " N, first |w| "
                             << ok.first_rotation_error << ", ticks " << ok.ticks);
  CHECK_FALSE(ok.safe_stop);
  CHECK(ok.ticks == 3000);
  CHECK(ok.first_rotation_error < 1e-9);  // the tool already points into the surface: no flip
  // The tool lags the normal on this 5 cm sphere, but never turns away from the surface.
  CHECK(ok.worst_alignment > 0.7);
  CHECK(ok.final_force == Approx(5.0).margin(1.0));
  // Read as the tool direction, the explorer's line asks for a half turn of the tool.
  const GuideResult flipped = bring_your_own_robot(tec::control::LineTarget::tool_direction);
  INFO("tool_direction: alignment " << flipped.worst_alignment << ", first |w| " << flipped.first_rotation_error);
  CHECK(flipped.first_rotation_error == Approx(std::numbers::pi).margin(1e-6));
}

// ExplorerOptions::lookahead (docs/exploration.md, "ε against the ideal"): on a flat sheet
// whose target is a straight stroke 6 mm wide, narrower than the 15 mm disk, the unit drive
// swings the disk across the stroke; the look-ahead drive puts more of each footprint on the
// stroke. Spill = the share of the explorer's coverage that falls off the target.
TEST_CASE("look-ahead drive: less spill on a stroke narrower than the disk and no allocation") {
  const double sp = 2e-3;
  const Index nx = stroke_nx;
  const StrokeSheet sheet(sp);
  const Eigen::Matrix3Xd &X = sheet.X, &normals = sheet.normals;
  const Vec& p = sheet.p;
  const tec::KdTree<double>& tree = sheet.tree;
  const tec::SpectralHeatIntegratord& heat = sheet.heat;
  auto spill = [&](Index lookahead, bool check_allocation) {
    double sum = 0;
    for (const Index start : {Index(15 * nx + 12), Index(15 * nx + 30), Index(5 * nx + 30)}) {
      tec::ExplorerOptions<double> opt;
      opt.limits.a_max = 6e-3;  // the scan protocol's limits (v_max 3 mm per tick)
      opt.lookahead = lookahead;
      const std::vector<Eigen::Vector3d> starts{X.col(start)};
      tec::Explorer<double, tec::DiskFootprintd> ex(tree, heat, p, tec::DiskFootprintd(7.5e-3), opt, starts, &normals);
      for (int t = 0; t < 20; ++t) ex.step();
      const long before = tec::test::allocation_count();
      if (check_allocation) Eigen::internal::set_is_malloc_allowed(false);
      for (int t = 20; t < 300; ++t) ex.step();
      Eigen::internal::set_is_malloc_allowed(true);
      if (check_allocation) CHECK(tec::test::allocation_count() - before == 0);
      const Vec& c = ex.coverage().values();
      sum += 1.0 - c.dot((p.array() > 0).cast<double>().matrix()) / c.sum();
    }
    return sum / 3.0;
  };
  const double plain = spill(0, false), ahead = spill(16, true);
  INFO("spill, unit drive " << plain << ", look-ahead " << ahead);
  CHECK(ahead < plain - 0.03);  // measured 0.486 against 0.539 (2026-12-24)
}

// tec::OracleTour (docs/exploration.md, "The receding oracle tour"): on a sheet with a stroke
// narrower than the disk, after 40 ticks that served only the stroke's left end, the oracle
// re-solved for the remaining ticks given that coverage promises a lower final ε than the
// one-shot plan (solved at set-up, blind to the coverage) followed from there; a steered
// episode's ticks and the tour's record allocate nothing; bad options and goals are refused.
TEST_CASE("oracle tour: the receding re-solve beats the one-shot plan given the same coverage, no allocation") {
  const double sp = 2e-3, r_a = 5e-3;
  const Index nx = stroke_nx;
  const StrokeSheet sheet(sp);
  const Eigen::Matrix3Xd &X = sheet.X, &normals = sheet.normals;
  const Vec& p = sheet.p;
  const tec::KdTree<double>& tree = sheet.tree;
  const tec::SpectralHeatIntegratord& heat = sheet.heat;
  const Index T = 200, t0 = 40;
  const tec::OracleTourOptions<double> tour_opt{.radius = r_a, .ticks = T, .start_tick = t0, .replan_every = 40, .reach = 6e-3};
  const Vec p_hat = p / p.sum();
  auto eps_of = [&](const Vec& c) { return (p_hat - c / c.sum()).cwiseMax(0.0).norm() / p_hat.norm(); };

  {  // the mechanism: re-solved against the one-shot plan, same past
    tec::OracleTour<double> tour(tree, p, tour_opt);
    for (Index t = 0; t < t0; ++t) tour.record(X.col(15 * nx + 13 + (t % 3)));  // the left end only
    REQUIRE(tour.replan_due());
    const auto once = tec::deconvolve_target(tree, p, tec::TargetDeconvolutionOptions<double>{.radius = r_a, .mix = 0});
    Vec future = Vec::Zero(p.size());  // the one-shot plan's coverage per tick: Σ_j w_j D_j
    tec::Neighbors<double> nb;
    for (Index j = 0; j < p.size(); ++j) {
      if (once.weights[j] == 0) continue;
      tree.radius(X.col(j), r_a, p.size(), nb);
      for (const Index i : nb.indices) future[i] += once.weights[j];
    }
    const Vec& past = tour.coverage();
    const double R = double(T - t0), past_n = past.sum() / double(t0), future_n = future.sum();  // points per tick
    const double eps_once = eps_of(past + (R * past_n / future_n) * future);
    const auto rep = tour.replan();
    INFO("receding bound " << rep.epsilon << ", one-shot plan " << eps_once << ", from scratch " << once.epsilon << ", now "
                           << rep.epsilon_now);
    CHECK(rep.epsilon_now == Approx(eps_of(past)).epsilon(1e-12));
    CHECK(rep.epsilon >= once.epsilon - 1e-6);  // the past can only cost here: the oracle from scratch is the floor
    CHECK(rep.epsilon < eps_once - 0.01);
    REQUIRE(tour.has_goal());
    CHECK(tour.goal().x() > X(0, 15 * nx + 15) + r_a);  // it sends the agent off the served disks
    // the guide's rule: the median target share of a disk centred on a target point, by brute force
    std::vector<double> share;
    for (Index j = 0; j < p.size(); ++j) {
      if (p[j] == 0) continue;
      double in = 0, all = 0;
      for (Index i = 0; i < p.size(); ++i)
        if ((X.col(i) - X.col(j)).norm() <= r_a) all += 1, in += p[i] > 0;
      share.push_back(in / all);
    }
    std::nth_element(share.begin(), share.begin() + static_cast<std::ptrdiff_t>(share.size() / 2), share.end());
    CHECK(tour.median_target_share() == Approx(share[share.size() / 2]).epsilon(1e-12));
    CHECK(tour.median_target_share() < 0.65);  // a 6 mm stroke under a 10 mm disk: 13 of 21 points (0.619)
  }

  // A steered episode: the explorer's own drive for t0 ticks, then the tour; no allocation per tick.
  tec::ExplorerOptions<double> opt;
  opt.limits.a_max = 6e-3;  // the scan protocol's limits (v_max 3 mm per tick)
  opt.lookahead = 16;
  const std::vector<Eigen::Vector3d> starts{X.col(15 * nx + 12)};
  tec::Explorer<double, tec::DiskFootprintd> ex(tree, heat, p, tec::DiskFootprintd(r_a), opt, starts, &normals);
  tec::OracleTour<double> tour(tree, p, tour_opt);
  long allocations = 0, steered = 0;
  double eps_t0 = 1;
  for (Index t = 0; t < T; ++t) {
    if (tour.replan_due()) {
      if (t == t0) eps_t0 = tour.epsilon();
      (void)tour.replan();
    }
    if (tour.has_goal()) REQUIRE(ex.set_goal(0, tour.goal()));
    else ex.clear_goal(0);
    steered += ex.has_goal(0);
    const long before = tec::test::allocation_count();
    Eigen::internal::set_is_malloc_allowed(false);
    ex.step();
    tour.record(ex.output(0).position);
    Eigen::internal::set_is_malloc_allowed(true);
    allocations += tec::test::allocation_count() - before;
  }
  INFO("protocol eps at t0 " << eps_t0 << ", at T " << tour.epsilon() << "; " << steered << " steered ticks");
  CHECK(allocations == 0);
  CHECK(tour.ticks() == T);
  CHECK(steered > (T - t0) / 2);
  CHECK(tour.epsilon() < eps_t0);
  CHECK(tour.epsilon() == Approx(eps_of(tour.coverage())).epsilon(1e-12));

  // refusals, by name
  auto bad = [&](auto change) {
    auto o = tour_opt;
    change(o);
    return tec::OracleTour<double>(tree, p, o);
  };
  REQUIRE_THROWS_WITH(bad([](auto& o) { o.radius = 0; }), Catch::Contains("radius"));
  REQUIRE_THROWS_WITH(bad([](auto& o) { o.start_tick = o.ticks; }), Catch::Contains("start_tick"));
  REQUIRE_THROWS_WITH(bad([](auto& o) { o.mix = 2; }), Catch::Contains("mix"));
  REQUIRE_THROWS_WITH(tec::OracleTour<double>(tree, Vec::Ones(5), tour_opt), Catch::Contains("5 target weights"));
  CHECK_FALSE(ex.set_goal(0, Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN())));
  CHECK_FALSE(ex.set_goal(1, Eigen::Vector3d::Zero()));
  ex.clear_goal(0);
  CHECK_FALSE(ex.has_goal(0));
}

// OracleTour's path executor (docs/exploration.md, "The optimised path"): on the same sheet and
// thin stroke, from the same explorer ticks and the same re-solved plan, the path optimised on
// the protocol's ε ends lower than the greedy goals; the planned path keeps the agent's limits,
// its re-plan never ends worse than its warm start, and the steered ticks allocate nothing.
TEST_CASE("oracle tour: the optimised path beats the greedy executor given the same plan, no allocation") {
  const double sp = 2e-3, r_a = 5e-3;
  const Index nx = stroke_nx;
  const StrokeSheet sheet(sp);
  const Eigen::Matrix3Xd &X = sheet.X, &normals = sheet.normals;
  const Vec& p = sheet.p;
  const tec::KdTree<double>& tree = sheet.tree;
  const tec::SpectralHeatIntegratord& heat = sheet.heat;
  const Index T = 200, t0 = 40;
  tec::ExplorerOptions<double> opt;
  opt.limits.a_max = 6e-3;  // the scan protocol's limits (v_max 3 mm per tick)
  opt.lookahead = 16;
  struct Episode {
    double eps = 1;
    long allocations = 0, steered = 0;
    std::vector<tec::OracleReplan> replans;
    double max_step = 0;  // the largest step between consecutive planned positions
  };
  auto episode = [&](tec::OracleExecutor executor) {
    const std::vector<Eigen::Vector3d> starts{X.col(15 * nx + 12)};
    tec::Explorer<double, tec::DiskFootprintd> ex(tree, heat, p, tec::DiskFootprintd(r_a), opt, starts, &normals);
    tec::OracleTour<double> tour(tree, p,
                                 {.radius = r_a, .ticks = T, .start_tick = t0, .replan_every = 40, .reach = 6e-3, .executor = executor,
                                  .v_max = opt.limits.v_max, .a_max = opt.limits.a_max});
    Episode e;
    for (Index t = 0; t < T; ++t) {
      if (tour.replan_due()) {
        tour.set_agent_state(ex.agent_position(0), ex.agent_velocity(0));
        e.replans.push_back(tour.replan());
        for (std::size_t j = 1; j < tour.path().size(); ++j)
          e.max_step = std::max(e.max_step, (tour.path()[j] - tour.path()[j - 1]).norm());
      }
      if (tour.has_goal()) REQUIRE(ex.set_goal(0, tour.goal()));
      else ex.clear_goal(0);
      e.steered += ex.has_goal(0);
      const long before = tec::test::allocation_count();
      Eigen::internal::set_is_malloc_allowed(false);
      ex.step();
      tour.record(ex.output(0).position);
      tour.set_agent_state(ex.agent_position(0), ex.agent_velocity(0));
      Eigen::internal::set_is_malloc_allowed(true);
      e.allocations += tec::test::allocation_count() - before;
    }
    e.eps = tour.epsilon();
    return e;
  };
  const Episode greedy = episode(tec::OracleExecutor::greedy), path = episode(tec::OracleExecutor::path);
  INFO("protocol eps at T: greedy " << greedy.eps << ", path " << path.eps << "; first re-plan: bound " << path.replans[0].epsilon
                                    << ", warm start " << path.replans[0].path_start << ", optimised " << path.replans[0].path_epsilon);
  CHECK(greedy.allocations == 0);
  CHECK(path.allocations == 0);
  CHECK(path.steered > (T - t0) / 2);
  REQUIRE(path.replans.size() == greedy.replans.size());
  CHECK(path.replans[0].epsilon == Approx(greedy.replans[0].epsilon).epsilon(1e-12));  // the same plan
  for (const auto& r : path.replans) {
    CHECK(r.path_epsilon <= r.path_start + 1e-12);
    CHECK(r.path_epsilon >= r.epsilon - 0.02);  // a path cannot beat the teleporting oracle by much
  }
  CHECK(path.replans[0].path_epsilon < path.replans[0].path_start - 0.003);  // the descent works: 0.315 -> 0.309 (2026-12-25)
  CHECK(path.max_step <= opt.limits.v_max + 0.5 * opt.limits.a_max + 1e-9);
  CHECK(path.eps < greedy.eps - 0.01);  // measured 0.303 against 0.323 (2026-12-25)

  auto bad = [&](auto change) {
    tec::OracleTourOptions<double> o{.radius = r_a, .ticks = T, .start_tick = t0, .executor = tec::OracleExecutor::path};
    change(o);
    return tec::OracleTour<double>(tree, p, o);
  };
  REQUIRE_THROWS_WITH(bad([](auto& o) { o.sigma = 0; }), Catch::Contains("sigma"));
  REQUIRE_THROWS_WITH(bad([](auto& o) { o.a_max = -1; }), Catch::Contains("a_max"));
  REQUIRE_THROWS_WITH(bad([](auto& o) { o.path_iterations = -1; }), Catch::Contains("path_iterations"));
}
