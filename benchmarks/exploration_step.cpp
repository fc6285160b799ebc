// exploration_step: the cost of one exploration tick (method §2, all seven phases) on the
// bundled bunny with the X target, nK = 200, α = 10, one second-order agent (Table II),
// r_a = 7.5 mm, at 2996 and 18001 points (Table I's smallest and largest sizes).
//
// Goals (issue 5): whole tick ≤ 100 µs median at 2996 points (10 kHz) and ≤ 1 ms at 18001
// points (a 1 kHz robot tick). Per-phase medians (neighbours, fit, coverage, source,
// diffusion, gradient, dynamics). Baselines measured in the same run on the same ticks:
// the literal two-pass loop (`dense`: dense ĉ and s, u ← Φ e ⊙ ΦᵀM u, u += s) and the
// SpectralHeatState form that adds s on its whole support every tick (`source_support`).
// Memory: the tick's minimum traffic is the rows of Φ it reads (rows_read · nK · 8 bytes);
// the achieved rate is compared with the streaming-read bandwidth measured in this run on
// an array the size of Φ.
//
//   exploration_step OUT_DIR [--ticks N] [--lookahead N]

#include "bench_cli.hpp"

#include <tec/cloud/cloud.hpp>
#include <tec/ergodic/ergodic.hpp>
#include <tec/spectral/spectral.hpp>

#include <cstdio>
#include <string>
#include <vector>

namespace {

using tec::Index;

struct Scene {
  tec::PointCloud<double> cloud;
  Eigen::VectorXd p;
  tec::KdTree<double> tree;
  double h;
  tec::Eigenbasisd basis;
  Scene(Index n, Index nK)
      : cloud(tec::bunny_cloud<double>(TEC_DATA_DIR, n)),
        p(tec::spherical_target(cloud, tec::x_mask(256, 256, 40.0, 0.25))),
        tree(cloud),
        h(tec::point_spacing(tree)),
        basis(tec::compute_eigenbasis(tec::point_cloud_laplacian(cloud.positions, {.n_neighbors = 40}), nK)) {}
};

struct Result {
  double step = 0, phases[7] = {0, 0, 0, 0, 0, 0, 0}, rows = 0, bytes = 0, eps = 0;
};

Result measure(const Scene& s, tec::DiffusionMode mode, int ticks, int lookahead) {
  tec::SpectralHeatIntegratord heat(s.basis, tec::diffusion_time_step(10.0, s.h));
  std::vector<Eigen::Vector3d> starts;
  for (const Index i : tec::random_start_points(s.cloud.size(), 1, 1)) starts.push_back(s.cloud.positions.col(i));
  tec::ExplorerOptions<double> opt;
  opt.mode = mode;
  opt.lookahead = lookahead;
  tec::Explorerd ex(s.tree, heat, s.p, tec::GaussianFootprintd(7.5e-3), opt, starts, &s.cloud.normals);
  std::vector<double> total, ph[7], rows;
  for (int t = 0; t < ticks; ++t) {
    tec::ExplorerPhaseTimes pt;
    const auto t0 = tec::bench::Clock::now();
    ex.step(&pt);
    total.push_back(tec::bench::seconds_since(t0));
    const double v[7] = {pt.neighbours, pt.fit, pt.coverage, pt.source, pt.diffusion, pt.gradient, pt.dynamics};
    for (int k = 0; k < 7; ++k) ph[k].push_back(v[k]);
    rows.push_back(double(ex.rows_read()));
  }
  Result r;
  r.step = tec::bench::median(total);
  for (int k = 0; k < 7; ++k) r.phases[k] = tec::bench::median(ph[k]);
  r.rows = tec::bench::median(rows);
  r.bytes = r.rows * double(s.basis.n_eigen()) * 8.0;
  r.eps = ex.metric();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  int ticks = 500, lookahead = 0;
  tec::bench::BenchCli cli("exploration_step", "The exploration tick (bunny + X, nK = 200) in its three diffusion modes, "
                                               "per phase, against the dense two-pass loop; writes exploration_step.csv "
                                               "into OUT.");
  cli.count("--ticks", ticks, "ticks per mode (the medians are over these)", 10, 1000000);
  cli.count("--lookahead", lookahead, "ExplorerOptions::lookahead: directions of the look-ahead drive (0 = off)", 0, 64);
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  const auto dir = cli.dir();
  const Index nK = 200;
  const char* phase_names[7] = {"neighbours", "fit", "coverage", "source", "diffusion", "gradient", "dynamics"};
  tec::bench::Csv csv(dir / "exploration_step.csv",
                      {"points", "nK", "mode", "step_us", "neighbours_us", "fit_us", "coverage_us", "source_us",
                       "diffusion_us", "gradient_us", "dynamics_us", "rows_read", "bytes_read", "bandwidth_fraction",
                       "stream_GBps", "epsilon_end", "goal_us"});
  const Index sizes[2] = {2996, 18001};
  const double goals[2] = {100.0, 1000.0};
  std::printf("exploration tick, bunny + X, nK = %ld, alpha = 10, 1 agent, %d ticks (medians), look-ahead %d\n",
              static_cast<long>(nK), ticks, lookahead);
  for (int si = 0; si < 2; ++si) {
    tec::bench::progress(std::size_t(si), 2, "building the scene at " + std::to_string(sizes[si]) + " points");
    const Scene s(sizes[si], nK);
    const double phi_bytes = double(s.basis.phi().size()) * 8.0;
    const double bw = tec::bench::streaming_read_bandwidth(static_cast<std::size_t>(phi_bytes));
    const tec::DiffusionMode modes[3] = {tec::DiffusionMode::dense, tec::DiffusionMode::source_support,
                                         tec::DiffusionMode::incremental};
    const char* mode_names[3] = {"dense (two-pass, baseline)", "source_support (SpectralHeatState)", "incremental"};
    const char* mode_keys[3] = {"dense", "source_support", "incremental"};
    Result res[3];
    for (int m = 0; m < 3; ++m) {
      tec::bench::progress(std::size_t(si), 2, std::string("ticking, mode ") + mode_keys[m]);
      res[m] = measure(s, modes[m], ticks, lookahead);
    }
    std::printf("\n%ld points (h = %.2f mm, target %ld points), Phi %.1f MB, streaming read %.1f GB/s\n",
                static_cast<long>(s.cloud.size()), 1e3 * s.h, static_cast<long>((s.p.array() > 0).count()),
                phi_bytes / 1e6, bw / 1e9);
    std::printf("  %-36s %10s %9s  %8s %8s %8s %8s %8s %8s %8s  %9s %8s\n", "mode", "step [us]", "vs dense",
                phase_names[0], phase_names[1], phase_names[2], phase_names[3], phase_names[4], phase_names[5],
                phase_names[6], "rows", "BW frac");
    for (int m = 0; m < 3; ++m) {
      const Result& r = res[m];
      const double frac = (r.bytes / r.step) / bw;
      std::printf("  %-36s %10.2f %8.1fx  ", mode_names[m], 1e6 * r.step, res[0].step / r.step);
      for (int k = 0; k < 7; ++k) std::printf("%8.2f ", 1e6 * r.phases[k]);
      std::printf(" %9.0f %8.3f\n", r.rows, frac);
      csv.row(s.cloud.size(), nK, mode_keys[m], 1e6 * r.step, 1e6 * r.phases[0], 1e6 * r.phases[1], 1e6 * r.phases[2],
              1e6 * r.phases[3], 1e6 * r.phases[4], 1e6 * r.phases[5], 1e6 * r.phases[6], r.rows, r.bytes, frac,
              bw / 1e9, r.eps, goals[si]);
    }
    const Result& fast = res[2];
    std::printf("  goal: median tick <= %.0f us: %s (%.2f us); minimum traffic %.0f rows = %.1f kB per tick, "
                "achieved %.2f GB/s = %.1f %% of streaming\n",
                goals[si], 1e6 * fast.step <= goals[si] ? "MET" : "MISSED", 1e6 * fast.step, fast.rows,
                fast.bytes / 1e3, fast.bytes / fast.step / 1e9, 100.0 * (fast.bytes / fast.step) / bw);
    std::printf("  epsilon after %d ticks: dense %.6f, source_support %.6f, incremental %.6f\n", ticks, res[0].eps,
                res[1].eps, res[2].eps);
  }
  tec::bench::progress(2, 2, "plotting");
  tec::bench::gnuplot(dir, "exploration_step",
                      "set title 'one exploration tick (bunny + X, nK = 200, alpha = 10): median'\n"
                      "set style fill solid 0.7 border -1\nset boxwidth 0.6\nset logscale y\n"
                      "set ylabel 'time per tick [us]'\nset key top right\nset xtics rotate by -25\n"
                      "plot 'exploration_step.csv' every ::1 u 0:4:xtic(sprintf('%d %s', $1, strcol(3))) w boxes t 'tick', "
                      "'' every ::1 u 0:17 w points pt 7 ps 1.5 t 'goal', "
                      "'' every ::1 u 0:($4 - $9) w points pt 2 ps 1.5 t 'tick without the diffusion phase'");
  std::printf("\nwrote %s and exploration_step.png/.svg\n", (dir / "exploration_step.csv").string().c_str());
  return 0;
}
