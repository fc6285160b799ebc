// explore_bunny: the paper's method running (§III-A, §IV-A, Figs. 6-11's setting) on the
// bundled Stanford bunny with an X target, as a kinematic simulation:
//
//   1. bunny voxel-filtered to 2996 points (Table I's smallest size), spacing h;
//   2. the X mask painted by spherical texture mapping, p̂ = p/Σp;
//   3. robust point-cloud Laplacian (L, M; 40 neighbours like the authors) and the nK = 200
//      smallest eigenpairs (Eq. 20), δt = α h² with α = 10 (Eq. 21);
//   4. one second-order agent (Eq. 6; Table II: v_max = 3 mm/tick, a_max = 3 mm/tick²,
//      nN = 20), Gaussian footprint (Eq. 30) of radius r_a = 7.5 mm, 500 ticks of
//      neighbours → CGA fit → coverage → source (Eq. 1) → diffusion (Eq. 19, coefficient
//      state) → gradient (Eqs. 32-33) → dynamics;
//   5. writes the trajectory, the final potential and coverage as coloured PLYs, ε(t) as CSV,
//      and exploration.png (trajectory over the surface and ε(t)).
//
//   explore_bunny --data DIR --out DIR [--steps N] [--nk K] [--alpha A] [--seed S] [--agents N]

#include "explore_common.hpp"

#include <tec/cloud/cloud.hpp>
#include <tec/ergodic/ergodic.hpp>
#include <tec/spectral/spectral.hpp>

#include <chrono>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

namespace {

[[noreturn]] void usage(const std::string& problem) {
  std::cerr << "explore_bunny: " << problem << "\n"
            << "usage: explore_bunny --data DIR --out DIR [--steps N] [--nk K] [--alpha A] [--seed S] [--agents N]\n"
            << "  --data DIR   tec's data folder (holds bunny.ply)\n"
            << "  --out DIR    output folder (created)\n"
            << "  --steps N    ticks to simulate (default 500)\n"
            << "  --nk K       eigenpairs nK (default 200)\n"
            << "  --alpha A    diffusion coefficient alpha, dt = alpha h^2 (default 10)\n"
            << "  --seed S     seed of the agents' start points (default 1)\n"
            << "  --agents N   number of agents sharing the coverage (default 1)\n";
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) try {
  std::string data = TEC_DATA_DIR, out;
  int steps = 500, agents = 1;
  tec::Index nK = 200;
  double alpha = 10.0;
  unsigned long long seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--data") data = value();
      else if (a == "--out") out = value();
      else if (a == "--steps") steps = std::stoi(value());
      else if (a == "--nk") nK = std::stol(value());
      else if (a == "--alpha") alpha = std::stod(value());
      else if (a == "--seed") seed = std::stoull(value());
      else if (a == "--agents") agents = std::stoi(value());
      else if (a == "--help" || a == "-h") usage("help");
      else usage("unknown option '" + a + "'");
    } catch (const std::logic_error&) {
      usage(a + " expects a number");
    }
  }
  if (out.empty()) usage("--out is required");
  if (steps < 1 || agents < 1) usage("--steps and --agents must be positive");
  using clock = std::chrono::steady_clock;
  auto t0 = clock::now();
  auto since = [&] { return std::chrono::duration<double>(clock::now() - t0).count(); };

  tec::PointCloud<double> bunny = tec::bunny_cloud<double>(data, 2996);
  const tec::GreyImage x = tec::x_mask(256, 256, 40.0, 0.25);
  const Eigen::VectorXd p = tec::spherical_target(bunny, x);
  tec::KdTree<double> tree(bunny);
  const double h = tec::point_spacing(tree);
  std::printf("bunny: %ld points, h = %.3f mm, X target on %.1f %% of the points (%.2f s)\n",
              static_cast<long>(bunny.size()), 1e3 * h, 100.0 * tec::target_fraction(p, 0.5), since());
  t0 = clock::now();
  const auto lm = tec::point_cloud_laplacian(bunny.positions, {.n_neighbors = 40});
  const tec::Eigenbasisd basis = tec::compute_eigenbasis(lm, nK);
  std::printf("Laplacian + %ld eigenpairs: %.2f s\n", static_cast<long>(nK), since());

  tec::SpectralHeatIntegratord heat(basis, tec::diffusion_time_step(alpha, h));
  std::vector<Eigen::Vector3d> starts;
  for (const tec::Index i : tec::random_start_points(bunny.size(), agents, seed)) starts.push_back(bunny.positions.col(i));
  tec::ExplorerOptions<double> opt;  // Table II
  const Eigen::Matrix3Xd* normals = bunny.has_normals() ? &bunny.normals : nullptr;
  tec::Explorerd ex(tree, heat, p, tec::GaussianFootprintd(7.5e-3), opt, starts, normals);
  std::printf("exploring: %d agent(s), %d ticks, nK = %ld, alpha = %g, r_a = 7.5 mm\n", agents, steps,
              static_cast<long>(nK), alpha);
  const auto rec = tec::examples::run(ex, steps);
  std::printf("done: %.1f us per tick; epsilon %.4f -> %.4f, untouched fraction %.4f -> %.4f\n",
              1e6 * rec.seconds / steps, rec.epsilon.front(), rec.epsilon.back(), rec.untouched.front(),
              rec.untouched.back());
  for (const auto& f : tec::examples::write_outputs(out, bunny.positions, ex, rec)) std::printf("  wrote %s\n", f.c_str());
  return 0;
} catch (const std::exception& e) {
  std::cerr << "explore_bunny: " << e.what() << "\n";
  return 1;
}
