// Regression tests for the trapping of the agent (docs/exploration.md, "Trapping"):
// - the velocity is carried from tangent plane to tangent plane (before the fix it kept its
//   3-D direction, turned into the surface normal at convex tips, and the agent stalled
//   there with |v| ≈ v_max along the normal);
// - on the bunny with the X target the agent does not stall: over the sweep's 10 starts the
//   untouched fraction after 1000 ticks is low (before the fix 9 of 10 starts froze near
//   0.8, the first one from tick 250 on).
#include <tec/cloud/cloud.hpp>
#include <tec/ergodic/ergodic.hpp>
#include <tec/spectral/spectral.hpp>

#include "ergodic/ergodic_fixture.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

using tec::Index;

TEST_CASE("transport_tangent: minimal rotation between tangent planes, speed kept") {
  const double th = 0.3;
  const Eigen::Vector3d nz = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d n2(0.0, -std::sin(th), std::cos(th));  // z rotated by th about x
  // a tangent vector along y turns with the plane; one along x (the rotation axis) stays
  const Eigen::Vector3d vy = tec::transport_tangent<double>(Eigen::Vector3d(0, 2, 0), nz, n2);
  CHECK((vy - 2.0 * Eigen::Vector3d(0, std::cos(th), std::sin(th))).norm() < 1e-14);
  const Eigen::Vector3d vx = tec::transport_tangent<double>(Eigen::Vector3d(1.5, 0, 0), nz, n2);
  CHECK((vx - Eigen::Vector3d(1.5, 0, 0)).norm() < 1e-14);
  // the result is tangent to the new plane and keeps |v| even for a non-tangent input
  const Eigen::Vector3d w = tec::transport_tangent<double>(Eigen::Vector3d(0.3, 0.4, 0.5), nz, n2);
  CHECK(std::abs(w.dot(n2)) < 1e-14);
  CHECK(w.norm() == Approx(Eigen::Vector3d(0.3, 0.4, 0.5).norm()).epsilon(1e-14));
  // no previous plane (zero normal): projection and rescaling; a normal velocity becomes 0
  const Eigen::Vector3d p = tec::transport_tangent<double>(Eigen::Vector3d(3, 0, 4), Eigen::Vector3d::Zero(), nz);
  CHECK((p - Eigen::Vector3d(5, 0, 0)).norm() < 1e-14);
  CHECK(tec::transport_tangent<double>(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::Zero(), nz).norm() == 0.0);
}

TEST_CASE("the explorer keeps the agent's velocity tangent to the surface") {
  const auto& sc = tec::test::sphere_scene();
  tec::SpectralHeatIntegratord heat(sc.basis, tec::diffusion_time_step(10.0, sc.h));
  std::vector<Eigen::Vector3d> starts{sc.X.col(tec::random_start_points(sc.X.cols(), 1, 3)[0])};
  for (const bool transport : {true, false}) {
    tec::ExplorerOptions<double> opt;
    opt.transport_velocity = transport;
    tec::Explorerd ex(sc.tree, heat, sc.target, tec::GaussianFootprintd(0.0075), opt, starts, &sc.normals);
    double worst = 0, speed = 0;
    for (int t = 0; t < 200; ++t) {
      ex.step();
      const Eigen::Vector3d v = ex.agent_velocity(0);
      // v was built in the plane of this tick's frame: v = clip(transported v + a), a tangent
      worst = std::max(worst, std::abs(v.dot(ex.output(0).normal)));
      speed = std::max(speed, v.norm());
    }
    INFO((transport ? "transported" : "raw 3-D") << " velocity: max |v.n| = " << worst << " m/tick, max |v| = " << speed);
    CHECK(speed == Approx(3e-3).epsilon(1e-9));  // the agent does move at v_max
    if (transport) CHECK(worst < 1e-12);
    else CHECK(worst > 1e-5);  // the old behaviour: |v.n| ≈ |v|·(step / sphere radius) and more
  }
}

TEST_CASE("bunny + X (nK = 200, alpha = 10): the agent leaves the ear, coverage keeps growing") {
  const auto bunny = tec::bunny_cloud<double>(TEC_DATA_DIR, 2996);
  const Eigen::VectorXd p = tec::spherical_target(bunny, tec::x_mask(256, 256, 40.0, 0.25));
  const tec::KdTree<double> tree(bunny);
  const auto basis = tec::compute_eigenbasis(tec::point_cloud_laplacian(bunny.positions, {.n_neighbors = 40}), 200);
  tec::SpectralHeatIntegratord heat(basis, tec::diffusion_time_step(10.0, tec::point_spacing(tree)));
  const Eigen::Matrix3Xd* normals = bunny.has_normals() ? &bunny.normals : nullptr;
  // the sweep's 10 starts (seed 1; the first one is explore_bunny's). The exploration is
  // chaotic (any change of L moves every trajectory), so the criteria are over all starts.
  const auto starts = tec::random_start_points(bunny.size(), 10, 1);
  // The library's drive (lookahead 0) and the look-ahead drive of the tools (16 directions).
  for (const Index lookahead : {Index(0), Index(16)}) {
    double mean_untouched = 0, mean_eps = 0;
    int stalled = 0;
    for (const Index s : starts) {
      std::vector<Eigen::Vector3d> x0{bunny.positions.col(s)};
      tec::ExplorerOptions<double> opt;
      opt.lookahead = lookahead;
      tec::Explorerd ex(tree, heat, p, tec::GaussianFootprintd(7.5e-3), opt, x0, normals);
      for (int t = 1; t <= 1000; ++t) ex.step();
      const double u = ex.untouched();
      mean_untouched += u / double(starts.size());
      mean_eps += ex.metric() / double(starts.size());
      stalled += u > 0.36;
    }
    // The untouched fraction is the share of the target no footprint reached. Until issue 13
    // it was the authors' 2-norm residual, its square root for this target: the thresholds
    // were 0.45 (mean) and 0.6 (stalled) on that, measured (2026-12-14): mean 0.24, mean epsilon
    // 0.54, 1 start above 0.6; before the fix (raw 3-D velocity, sharpness 2): 0.75, 0.88 and
    // 9 of 10 stalled. On the fraction: 0.2 and 0.36 = 0.6²; measured (2026-12-21): mean 0.034,
    // mean epsilon 0.47, none above 0.36. With Eq. 4's screened potential, the unit drive and the
    // surface leash (the defaults since 2026-12-21): mean 0.0023, mean epsilon 0.36, none. The old behaviour's 9 starts at 0.59-0.87 (square
    // root) are fractions of 0.35-0.76, a mean of at least 0.75² = 0.56: it still fails here.
    // With lookahead = 16 (measured 2026-12-25): see docs/exploration.md, "Real scans".
    INFO("lookahead " << lookahead << ", after 1000 ticks over 10 starts: mean untouched fraction " << mean_untouched
                      << ", mean epsilon " << mean_eps << ", starts with untouched > 0.36: " << stalled);
    CHECK(mean_untouched < 0.2);
    CHECK(mean_eps < 0.7);
    CHECK(stalled <= 3);
  }
}

namespace {

// The sweep's evaluator (docs/exploration.md, "Real scans"): a flat disk of radius r_a at
// each applied position, +1 per tick; eps = ||max(p̂ - ĉ, 0)|| / ||p̂||.
struct DiskEvaluator {
  const tec::KdTree<double>& tree;
  Eigen::VectorXd p_hat, c;
  double radius;
  tec::Neighbors<double> nb;
  DiskEvaluator(const tec::KdTree<double>& t, const Eigen::VectorXd& p, double r)
      : tree(t), p_hat(p / p.sum()), c(Eigen::VectorXd::Zero(p.size())), radius(r) {}
  void add(const Eigen::Vector3d& x) {
    tree.radius(x, radius, tree.size(), nb);
    for (const Index j : nb.indices) c[j] += 1;
  }
  [[nodiscard]] double epsilon() const {
    const Eigen::VectorXd d = (p_hat - c / c.sum()).cwiseMax(0.0);
    return d.norm() / p_hat.norm();
  }
};

}  // namespace

TEST_CASE("half-cylinder scan, documented defaults: Eq. 4's potential covers the patch from every start") {
  // data/scans/halfcyl.ply: a simulated single-view scan (4074 points, h = 2.3 mm) with a
  // 339-point red patch. With the authors' accumulating potential the agent circles the
  // covered centre of the patch (docs/exploration.md, "Real scans": 9 of 10 starts stalled,
  // eps 0.85 at tick 500); the screened potential of Eq. 4 has no maximum where s = 0.
  auto cloud = tec::read_ply(std::string(TEC_DATA_DIR) + "/scans/halfcyl.ply");
  const Eigen::VectorXd p = tec::target_from_colors(cloud, tec::rules::pure_red());
  const tec::KdTree<double> tree(cloud);
  const auto basis = tec::compute_eigenbasis(tec::point_cloud_laplacian(cloud.positions), 200);
  tec::SpectralHeatIntegratord heat(basis, tec::diffusion_time_step(10.0, tec::point_spacing(tree)));
  const auto starts = tec::random_start_points(cloud.size(), 10, 1);
  auto run = [&](tec::PotentialModel potential, double& worst, double& mean, Index lookahead = 0) {
    worst = 0, mean = 0;
    for (const Index s : starts) {
      std::vector<Eigen::Vector3d> x0{cloud.positions.col(s)};
      tec::ExplorerOptions<double> opt;  // Table II, v_max = a_max = 3 mm/tick
      opt.potential = potential;
      opt.lookahead = lookahead;
      tec::Explorerd ex(tree, heat, p, tec::GaussianFootprintd(7.5e-3), opt, x0);
      DiskEvaluator ev(tree, p, 7.5e-3);
      for (int t = 1; t <= 500; ++t) {
        ex.step();
        ev.add(ex.output(0).position);
      }
      worst = std::max(worst, ev.epsilon());
      mean += ev.epsilon() / double(starts.size());
    }
  };
  double worst = 0, mean = 0, worst_acc = 0, mean_acc = 0, worst_la = 0, mean_la = 0;
  run(tec::PotentialModel::screened, worst, mean);
  run(tec::PotentialModel::accumulating, worst_acc, mean_acc);
  run(tec::PotentialModel::screened, worst_la, mean_la, 16);  // the tools' look-ahead drive
  INFO("eps(500) over 10 starts: screened mean " << mean << ", worst " << worst << "; accumulating mean " << mean_acc
                                                 << ", worst " << worst_acc << "; screened with lookahead 16 mean "
                                                 << mean_la << ", worst " << worst_la);
  CHECK(worst <= 0.4);       // issue 13's goal, from every start
  CHECK(worst_la <= 0.4);    // the same with the look-ahead drive
  CHECK(mean_acc > 0.6);     // the failure this guards against is still the accumulating one's
}

TEST_CASE("the surface leash keeps the agent on a torn edge, the paper's loop flies off") {
  // A flat 60 x 60 mm patch (3 mm grid, z = 0) whose target is a strip along its open edge
  // x = 60 mm: the one-sided fits there extrapolate u outwards.
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j) pts.emplace_back(3e-3 * i + 1e-4 * std::sin(7.0 * j), 3e-3 * j, 0.0);
  tec::PointCloud<double> cloud;
  cloud.positions.resize(3, Index(pts.size()));
  for (std::size_t k = 0; k < pts.size(); ++k) cloud.positions.col(Index(k)) = pts[k];
  Eigen::VectorXd p = Eigen::VectorXd::Zero(cloud.size());
  for (Index k = 0; k < cloud.size(); ++k) p[k] = cloud.positions(0, k) > 51e-3 ? 1.0 : 0.0;
  const tec::KdTree<double> tree(cloud);
  const auto basis = tec::compute_eigenbasis(tec::point_cloud_laplacian(cloud.positions), 60);
  tec::SpectralHeatIntegratord heat(basis, tec::diffusion_time_step(10.0, tec::point_spacing(tree)));
  auto max_off = [&](double leash) {
    tec::ExplorerOptions<double> opt;
    opt.surface_leash = leash;
    std::vector<Eigen::Vector3d> x0{Eigen::Vector3d(30e-3, 30e-3, 0)};
    tec::Explorerd ex(tree, heat, p, tec::GaussianFootprintd(7.5e-3), opt, x0);
    tec::Neighbors<double> nb;
    double worst = 0;
    for (int t = 1; t <= 300; ++t) {
      ex.step();
      tree.knn(ex.output(0).position, 1, nb);
      worst = std::max(worst, std::sqrt(nb.sq_distances[0]));
    }
    return worst;
  };
  const double with_leash = max_off(4e-3), without = max_off(0.0);
  INFO("largest distance of the applied point from the cloud: leash 4 mm " << with_leash << " m, off " << without << " m");
  CHECK(with_leash <= 4e-3 + 1e-9);
  CHECK(without > 6e-3);
}
