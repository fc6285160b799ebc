// Explorer<float> runs (every header is generic over Scalar) and agrees with Explorer<double>
// on the same scene: the double eigenbasis, tree and target cast to float, both explorers
// stepped in lock-step (the float agents are put where the double agents are at the start
// of each tick), 300 ticks. Own file so that the float instantiation's compile time is not
// added to explorer_test.
#include <tec/ergodic/ergodic.hpp>

#include "ergodic/ergodic_fixture.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

using tec::Index;

TEST_CASE("Explorer<float> follows Explorer<double> over 300 lock-step ticks") {
  const auto& sc = tec::test::sphere_scene();
  // float copies of the scene
  const Eigen::Matrix3Xf Xf = sc.X.cast<float>();
  tec::KdTree<float> tree_f(Xf);
  const tec::Eigenbasisf basis_f(tec::Eigenbasisf::Matrix(sc.basis.phi().cast<float>()),
                                 Eigen::VectorXf(sc.basis.eigenvalues().cast<float>()),
                                 Eigen::VectorXf(sc.basis.mass().cast<float>()));
  const double dt = tec::diffusion_time_step(10.0, sc.h);
  tec::SpectralHeatIntegratord heat_d(sc.basis, dt);
  tec::SpectralHeatIntegratorf heat_f(basis_f, static_cast<float>(dt));
  const Eigen::Matrix3Xf normals_f = sc.normals.cast<float>();

  std::vector<Eigen::Vector3d> starts_d;
  std::vector<Eigen::Vector3f> starts_f;
  for (const Index i : tec::random_start_points(sc.X.cols(), 2, 11)) {
    starts_d.push_back(sc.X.col(i));
    starts_f.push_back(Xf.col(i));
  }
  tec::Explorerd ed(sc.tree, heat_d, sc.target, tec::GaussianFootprintd(0.0075), tec::ExplorerOptions<double>{}, starts_d,
                    &sc.normals);
  tec::Explorerf ef(tree_f, heat_f, Eigen::VectorXf(sc.target.cast<float>()), tec::GaussianFootprintf(0.0075f),
                    tec::ExplorerOptions<float>{}, starts_f, &normals_f);

  double worst_u = 0, worst_metric = 0, worst_pos = 0, worst_dir = 0, worst_cov = 0;
  Eigen::VectorXd ud(sc.X.cols());
  Eigen::VectorXf uf(sc.X.cols());
  for (int t = 1; t <= 300; ++t) {
    for (Index a = 0; a < ed.n_agents(); ++a) ef.set_agent_position_world(a, ed.agent_position(a).cast<float>());
    ed.step();
    ef.step();
    REQUIRE(std::isfinite(ef.metric()));
    worst_metric = std::max(worst_metric, std::abs(double(ef.metric()) - ed.metric()));
    for (Index a = 0; a < ed.n_agents(); ++a) {
      worst_pos = std::max(worst_pos, (ef.output(a).position.cast<double>() - ed.output(a).position).norm());
      // the drive uses the gradient's direction: compare directions where the gradient is not tiny
      const Eigen::Vector3d gd = ed.output(a).gradient, gf = ef.output(a).gradient.cast<double>();
      if (gd.norm() > 1e-3) worst_dir = std::max(worst_dir, (gf.normalized() - gd.normalized()).norm());
    }
    worst_cov = std::max(worst_cov, (ef.coverage().values().cast<double>() - ed.coverage().values()).cwiseAbs().maxCoeff());
    if (t % 50 == 0) {
      ed.potential_field(ud);
      ef.potential_field(uf);
      worst_u = std::max(worst_u, (uf.cast<double>() - ud).cwiseAbs().maxCoeff() / ud.cwiseAbs().maxCoeff());
    }
  }
  INFO("float vs double over 300 ticks: potential " << worst_u << " (relative to max |u|), epsilon " << worst_metric
                                                    << ", projected position " << worst_pos << " m, gradient direction "
                                                    << worst_dir << ", raw coverage " << worst_cov);
  CHECK(worst_u < 1e-4);       // float round-off (~6e-8) times the accumulated ticks
  CHECK(worst_metric < 1e-4);  // ε from the running sums
  CHECK(worst_pos < 1e-5);     // 10 µm: the fit and the projection in float
  CHECK(worst_dir < 1e-2);     // gradient direction to 0.6°
  CHECK(worst_cov < 1e-4);     // coverage weights agree
  CHECK(ed.metric() < 0.95);   // and both explore
}
