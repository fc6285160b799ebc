// explore_bunny: the paper's method running (§III-A, §IV-A, Figs. 6-11's setting) on the
// bundled Stanford bunny with an X target, as a kinematic simulation:
//
//   1. bunny voxel-filtered to 2996 points (Table I's smallest size), spacing h;
//   2. the X mask painted by spherical texture mapping, p̂ = p/Σp;
//   3. robust point-cloud Laplacian (L, M; 40 neighbours like the authors) and the nK = 200
//      smallest eigenpairs (Eq. 20), δt = α h² with α = 10 (Eq. 21);
//   4. one second-order agent (Eq. 6; Table II: v_max = 3 mm/tick, a_max = 3 mm/tick²,
//      nN = 20), Gaussian footprint (Eq. 30, sharpness 1) of radius r_a = 7.5 mm, 500 ticks of
//      neighbours → CGA fit → coverage → source (Eq. 1) → diffusion (Eq. 19, coefficient
//      state) → gradient (Eqs. 32-33) → dynamics;
//   5. writes the trajectory, the final potential and coverage as coloured PLYs, ε(t) as CSV,
//      exploration.png (trajectory over the surface and ε(t)) and view.html (the run in 3-D,
//      replayed over time: open it in a browser).
//
//   explore_bunny --data DIR --out DIR [--steps N] [--nk K] [--alpha A] [--seed S] [--agents N]
//                 [--sharpness S | --disk] [--unit-gradient] [--no-transport]

#include "explore_common.hpp"
#include "view_common.hpp"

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
            << "                     [--sharpness S | --disk] [--unit-gradient] [--no-transport]\n"
            << "  --data DIR   tec's data folder (holds bunny.ply)\n"
            << "  --out DIR    output folder (created)\n"
            << "  --steps N    ticks to simulate (default 500)\n"
            << "  --nk K       eigenpairs nK (default 200)\n"
            << "  --alpha A    diffusion coefficient alpha, dt = alpha h^2 (default 10)\n"
            << "  --seed S     seed of the agents' start points (default 1)\n"
            << "  --agents N   number of agents sharing the coverage (default 1)\n"
            << "  --sharpness S  Gaussian footprint exp(-(S r / r_a)^2) (default 1)\n"
            << "  --disk       flat disk footprint of radius r_a instead\n"
            << "  --unit-gradient a = a_max grad/|grad| (the authors' code) instead of Eq. 6, a = clip(grad u, a_max)\n"
            << "  --no-transport  keep the raw 3-D velocity after the re-projection (before the trapping fix)\n";
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) try {
  std::string data = TEC_DATA_DIR, out;
  int steps = 500, agents = 1;
  tec::Index nK = 200;
  double alpha = 10.0, sharpness = 1.0;
  unsigned long long seed = 1;
  bool transport = true, unit = false, disk = false;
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
      else if (a == "--sharpness") sharpness = std::stod(value());
      else if (a == "--disk") disk = true;
      else if (a == "--unit-gradient") unit = true;
      else if (a == "--no-transport") transport = false;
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
  opt.transport_velocity = transport;
  opt.limits.drive = unit ? tec::GradientDrive::unit : tec::GradientDrive::raw;
  const Eigen::Matrix3Xd* normals = bunny.has_normals() ? &bunny.normals : nullptr;
  std::printf("exploring: %d agent(s), %d ticks, nK = %ld, alpha = %g, r_a = 7.5 mm, %s footprint, %s drive, %s velocity\n",
              agents, steps, static_cast<long>(nK), alpha,
              disk ? "disk" : ("Gaussian (sharpness " + std::to_string(sharpness) + ")").c_str(),
              unit ? "unit-gradient" : "raw-gradient", transport ? "transported" : "raw 3-D");
  auto go = [&](auto footprint) {
    tec::Explorer<double, decltype(footprint)> ex(tree, heat, p, footprint, opt, starts, normals);
    tec::examples::FieldFrames frames;  // heat, coverage and source every 10 ticks for view.html
    const auto rec = tec::examples::run(ex, steps, "exploring", frames);
    std::printf("done: %.1f us per tick; epsilon %.4f -> %.4f, untouched fraction %.4f -> %.4f\n",
                1e6 * rec.seconds / steps, rec.epsilon.front(), rec.epsilon.back(), rec.untouched.front(),
                rec.untouched.back());
    for (const int t : {100, 200, 500, 1000, 2000})
      if (t <= steps)
        std::printf("  tick %4d: epsilon %.4f, untouched fraction %.4f\n", t, rec.epsilon[std::size_t(t)],
                    rec.untouched[std::size_t(t)]);
    for (const auto& f : tec::examples::write_outputs(out, bunny.positions, ex, rec)) std::printf("  wrote %s\n", f.c_str());
    (void)tec::examples::write_exploration_view(
        out, bunny.positions, ex, rec, frames, "explore_bunny: the X on the bunny",
        {{"nK", std::to_string(nK)}, {"alpha", std::to_string(alpha)}, {"agents", std::to_string(agents)},
         {"ticks", std::to_string(steps)}, {"seed", std::to_string(seed)}, {"footprint", disk ? "disk" : "Gaussian"}},
        h);
  };
  if (disk) go(tec::DiskFootprintd(7.5e-3));
  else go(tec::GaussianFootprintd(7.5e-3, sharpness));
  return 0;
} catch (const std::exception& e) {
  std::cerr << "explore_bunny: " << e.what() << "\n";
  return 1;
}
