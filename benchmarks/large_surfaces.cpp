// Large surfaces (issue 17): from a 18k-1M point cloud to the first exploration tick, per
// stage (wall, process CPU, peak RSS), with the subspace eigenbasis of
// <tec/spectral/subspace_eigenbasis.hpp> beside today's path (compute_eigenbasis) as the
// baseline where that is feasible, and the subspace basis's accuracy against the exact one:
// eigenvalue errors, the heat field after 100 steps, and the exploration's ε / untouched
// over several starts. docs/large-surfaces.md reports a run.
//
//   large_surfaces OUT [--sizes 18001,50000,100000] [--million] [--exact-max 100000]
//                      [--nk 200] [--starts 10] [--ticks 300] [--basis-factor 10]
//                      [--refine 0] [--noise 0.1]
//
// The clouds: the bundled bunny, area-uniform samples voxel-filtered to n points, plus
// Gaussian scan noise of `noise` × the mean spacing on every coordinate. Peak memory per stage:
// VmHWM after resetting it with /proc/self/clear_refs ("5") at the stage's start.
#include "bench_cli.hpp"

#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/sampling.hpp>
#include <tec/ergodic/explorer.hpp>
#include <tec/spectral/eigenbasis.hpp>
#include <tec/spectral/heat.hpp>
#include <tec/spectral/laplacian.hpp>
#include <tec/spectral/subspace_eigenbasis.hpp>

#include <cmath>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

namespace {

using namespace tec::bench;
using tec::Index;

double status_mb(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string k = std::string(key) + ":";
  while (std::getline(in, line))
    if (line.rfind(k, 0) == 0) return std::stod(line.substr(k.size())) / 1024.0;  // kB -> MB
  return -1;
}
void reset_peak() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
}

struct Stage {
  std::string name;
  double wall = 0, cpu = 0, peak_mb = 0, rss_mb = 0;
};

// Times f() as one stage: wall, process CPU, the peak RSS during it, the RSS after it.
template <class F>
Stage stage(const std::string& name, F&& f) {
  reset_peak();
  const double c0 = process_cpu_seconds();
  const auto t0 = Clock::now();
  f();
  Stage s{name, seconds_since(t0), process_cpu_seconds() - c0, status_mb("VmHWM"), status_mb("VmRSS")};
  std::cerr << "  " << name << ": " << format_fixed(s.wall, 2) << " s wall, " << format_fixed(s.cpu, 2)
            << " s CPU, peak " << format_fixed(s.peak_mb, 0) << " MB\n";
  return s;
}

struct Run {  // one basis: time to the first tick, steady step, exploration results
  std::vector<Stage> stages;
  double step_median_ms = 0;
  std::vector<double> eps, untouched;
  std::optional<tec::Eigenbasisd> basis;
};

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / double(v.size());
}
double spread(const std::vector<double>& v) {  // sample standard deviation
  if (v.size() < 2) return 0;
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size() - 1));
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<long> sizes{18001, 50000, 100000};
  long exact_max = 100000, nk_bunny = 200, starts = 10, ticks = 300, refine = 0;
  double basis_factor = 10, noise = 0.1;
  bool million = false;
  BenchCli cli("large_surfaces", "Large surfaces: cloud -> Laplacian -> eigenbasis -> first tick, the subspace "
                                 "eigenbasis against the exact one; writes large_surfaces.csv and "
                                 "large_surfaces_stages.csv into OUT.");
  cli.counts("--sizes", sizes, "bunny cloud sizes", 100, 20000000);
  cli.flag("--million", million, "add a 1 000 000-point cloud to --sizes");
  cli.count("--exact-max", exact_max, "largest size also solved exactly (the reference)", 0L, 20000000L, "points");
  cli.count("--nk", nk_bunny, "eigenpairs at the bunny's area (others scale with their area, Weyl)", 1L, 5000L);
  cli.count("--starts", starts, "exploration starts per size", 1L, 1000L);
  cli.count("--ticks", ticks, "exploration ticks per start", 1L, 1000000L);
  cli.real("--basis-factor", basis_factor, "subspace basis size over nK", "", 1, 1000);
  cli.count("--refine", refine, "refinement sweeps of the subspace eigenbasis", 0L, 100L);
  cli.real("--noise", noise, "scan-like noise on every coordinate", "x the voxel spacing", 0, 10);
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (million) sizes.push_back(1000000);
  const auto dir = cli.dir();
  Csv stages_csv(dir / "large_surfaces_stages.csv",
                 {"points", "basis", "stage", "wall_s", "cpu_s", "peak_rss_mb", "rss_after_mb"});
  Csv summary_csv(dir / "large_surfaces.csv",
                  {"points", "nK", "area_m2", "spacing_m", "basis", "first_tick_wall_s", "first_tick_cpu_s", "peak_rss_mb",
                   "step_median_ms", "eps_mean", "eps_sd", "untouched_mean", "untouched_sd", "eig_max_rel_err",
                   "eig_mean_rel_err", "heat_rel_err_100", "basis_size"});
  std::cout << "nK rule (Weyl, lambda_k ~ 4 pi k / A): nK = pi A / l^2 resolves wavelength l; the bunny at nK = "
            << nk_bunny << " sets l, every cloud below is the same surface, so nK is the same unless its area differs.\n";
  std::cout << "| points | area m2 | h mm | nK | basis | Laplacian s | basis s | first tick wall s | CPU s | peak MB | "
               "step ms | eps mean+-sd | eig err max/mean | heat err |\n";

  double bunny_wavelength = 0;
  for (const long n : sizes) {
    std::cerr << "[" << n << " points]\n";
    tec::PointCloudd cloud;
    const Stage sampling = stage("sampling (not timed in the pipeline)", [&] {
      cloud = tec::bunny_cloud<double>(TEC_DATA_DIR, n, 1, nullptr, std::max<Index>(2'000'000, 4 * Index(n)));
    });
    (void)sampling;
    // scan-like noise: σ = noise × the voxel spacing, on every coordinate
    const double h0 = tec::point_spacing(tec::KdTree<double>(cloud.positions));
    tec::Random rng(7);
    for (Index i = 0; i < cloud.positions.cols(); ++i)
      for (int c = 0; c < 3; ++c) cloud.positions(c, i) += noise * h0 * rng.normal<double>();
    const Eigen::Matrix3Xd& X = cloud.positions;

    // shared: Laplacian and kd-tree (both bases need them)
    tec::LaplacianMatrices<double> lm;
    std::optional<tec::KdTree<double>> tree;
    const Stage lap = stage("laplacian", [&] { lm = tec::point_cloud_laplacian(X); });
    const Stage kd = stage("kd-tree", [&] { tree.emplace(X); });
    const double area = lm.M.sum();
    const double h = tec::point_spacing(*tree);
    if (bunny_wavelength == 0) bunny_wavelength = tec::resolved_wavelength(area, nk_bunny);
    const Index nK = tec::eigenpairs_for_detail(area, bunny_wavelength * (1 + 1e-9));
    std::cerr << "  area " << area << " m2, h " << h * 1e3 << " mm, nK by the rule " << nK << " (wavelength "
              << bunny_wavelength * 1e3 << " mm)\n";
    const double dt = tec::diffusion_time_step(10.0, h);
    // target: three blobs of 3 cm around seeded points
    Eigen::VectorXd p = Eigen::VectorXd::Zero(Index(n));
    for (const Index c : tec::random_start_points(Index(n), 3, 11))
      for (Index i = 0; i < Index(n); ++i)
        if ((X.col(i) - X.col(c)).norm() < 0.03) p[i] = 1;
    const auto start_idx = tec::random_start_points(Index(n), starts, 5);

    auto explore = [&](Run& run, const std::string& label) {
      std::optional<tec::SpectralHeatIntegratord> heat;
      std::optional<tec::Explorerd> ex;
      run.stages.push_back(stage(label + " first tick", [&] {
        heat.emplace(*run.basis, dt);
        std::vector<Eigen::Vector3d> s{X.col(start_idx[0])};
        ex.emplace(*tree, *heat, p, tec::GaussianFootprint<double>(7.5e-3), tec::ExplorerOptions<double>{}, s);
        ex->step();
      }));
      std::vector<double> step_times;
      for (long t = 1; t < ticks; ++t) {
        const auto t0 = Clock::now();
        ex->step();
        step_times.push_back(seconds_since(t0));
      }
      run.step_median_ms = 1e3 * median(step_times);
      run.eps.push_back(ex->metric());
      run.untouched.push_back(ex->untouched());
      for (long s = 1; s < starts; ++s) {
        std::vector<Eigen::Vector3d> st{X.col(start_idx[static_cast<std::size_t>(s)])};
        tec::Explorerd e(*tree, *heat, p, tec::GaussianFootprint<double>(7.5e-3), tec::ExplorerOptions<double>{}, st);
        for (long t = 0; t < ticks; ++t) e.step();
        run.eps.push_back(e.metric());
        run.untouched.push_back(e.untouched());
      }
    };

    Run sub, exact;
    const bool with_exact = n <= exact_max;
    tec::SubspaceEigenbasisReport report;
    sub.stages = {lap, kd};
    sub.stages.push_back(stage("subspace basis", [&] {
      tec::SubspaceEigenbasisOptions o;
      o.basis_factor = basis_factor;
      o.refinement_steps = refine;
      sub.basis.emplace(tec::compute_subspace_eigenbasis(X, lm.L, lm.M, nK, o, &report));
    }));
    std::cerr << "  subspace: " << report.centres << " centres, m = " << report.basis_size << ", nnz(U) = "
              << report.prolongation_nonzeros << ", stages s: centres " << report.seconds_centres << ", weights "
              << report.seconds_weights << ", reduced " << report.seconds_reduced << ", solve " << report.seconds_solve
              << ", prolong " << report.seconds_prolong << ", refine " << report.seconds_refine << ", check "
              << report.seconds_check << "; orthonormality " << sub.basis->info().orthonormality << "\n";
    explore(sub, "subspace");
    if (with_exact) {
      exact.stages = {lap, kd};
      exact.stages.push_back(stage("exact basis", [&] { exact.basis.emplace(tec::compute_eigenbasis(lm, nK)); }));
      explore(exact, "exact");
    }
    // accuracy against the exact basis
    double eig_max = -1, eig_mean = -1, heat_err = -1;
    if (with_exact) {
      eig_max = 0, eig_mean = 0;
      const auto& le = exact.basis->eigenvalues();
      const auto& ls = sub.basis->eigenvalues();
      for (Index k = 1; k < nK; ++k) {
        const double e = std::abs(ls[k] - le[k]) / le[k];
        eig_max = std::max(eig_max, e);
        eig_mean += e / double(nK - 1);
      }
      tec::SpectralHeatIntegratord he(*exact.basis, dt), hs(*sub.basis, dt);
      Eigen::VectorXd ue = p / p.sum(), us = ue;
      for (int t = 0; t < 100; ++t) {
        he.step(ue);
        hs.step(us);
      }
      const Eigen::VectorXd d = ue - us;
      heat_err = std::sqrt(d.dot(lm.M.cwiseProduct(d)) / ue.dot(lm.M.cwiseProduct(ue)));
    }
    for (Run* r : {&sub, &exact}) {
      if (!r->basis) continue;
      const std::string name = r == &sub ? "subspace" : "exact";
      double wall = 0, cpu = 0, peak = 0;
      for (const auto& s : r->stages) {
        wall += s.wall;
        cpu += s.cpu;
        peak = std::max(peak, s.peak_mb);
        stages_csv.row(n, name, s.name, s.wall, s.cpu, s.peak_mb, s.rss_mb);
      }
      const bool is_sub = r == &sub;
      summary_csv.row(n, nK, area, h, name, wall, cpu, peak, r->step_median_ms, mean(r->eps), spread(r->eps),
                      mean(r->untouched), spread(r->untouched), is_sub ? eig_max : 0.0, is_sub ? eig_mean : 0.0,
                      is_sub ? heat_err : 0.0, is_sub ? report.basis_size : nK);
      std::cout << "| " << n << " | " << format_fixed(area, 4) << " | " << format_fixed(h * 1e3, 2) << " | " << nK
                << " | " << name << " | " << format_fixed(lap.wall, 2) << " | " << format_fixed(r->stages[2].wall, 2)
                << " | " << format_fixed(wall, 2) << " | " << format_fixed(cpu, 2) << " | " << format_fixed(peak, 0)
                << " | " << format_fixed(r->step_median_ms, 3) << " | " << format_fixed(mean(r->eps), 3) << "+-"
                << format_fixed(spread(r->eps), 3) << " | "
                << (is_sub && eig_max >= 0 ? format_fixed(100 * eig_max, 2) + "% / " + format_fixed(100 * eig_mean, 2) + "%"
                                           : std::string("-"))
                << " | " << (is_sub && heat_err >= 0 ? format_fixed(100 * heat_err, 2) + "%" : std::string("-"))
                << " |\n"
                << std::flush;
    }
  }
  gnuplot(dir, "large_surfaces",
          "set title 'Cloud to first exploration tick (bunny, nK by the detail rule)'\n"
          "set xlabel 'points'\nset ylabel 'seconds'\nset logscale xy\nset xrange [10000:2000000]\nset key left top\n"
          "set grid\n"
          "plot 'large_surfaces.csv' using 1:(strcol(5) eq 'subspace' ? $6 : 1/0) with points pointsize 1.5 title 'subspace (wall)', "
          "'' using 1:(strcol(5) eq 'subspace' ? $7 : 1/0) with points pointsize 1.5 title 'subspace (CPU)', "
          "'' using 1:(strcol(5) eq 'exact' ? $6 : 1/0) with points pointsize 1.5 title 'exact compute_eigenbasis (wall)', "
          "'' using 1:(strcol(5) eq 'exact' ? $7 : 1/0) with points pointsize 1.5 title 'exact (CPU)'");
  return 0;
}
