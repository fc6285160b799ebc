// Fig. 4 of the paper: pre-processing time of the spectral basis vs n_points, for
// nK = 25, 50, 100, 200, against the implicit (exact) integrator's pre-processing (the sparse
// Cholesky factorisation of M + δt L). Bunny clouds at the Table I sizes, robust Laplacian
// (accurate mode, 30 neighbours). Methods: Spectra single-shift solve and spectrum slicing
// (in parallel on all cores, and on one thread to separate the algorithmic from the parallel
// gain). Baseline beside each row: scipy 1.10 eigsh(L, k, M, sigma) with OpenBLAS on this
// machine kind (quoted in docs/benchmarks.md), and the single-shift solve of the same run.
//
// usage: fig4_eigenbasis OUT_DIR [--sizes 2996,6070,...] [--eigen 25,50,100,200]
//                                [--repeats N] [--quick] [--plot-only]
// --plot-only redraws the plot from OUT_DIR/fig4_eigenbasis.csv without measuring.
#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/sampling.hpp>
#include <tec/spectral/eigenbasis.hpp>
#include <tec/spectral/heat.hpp>
#include <tec/spectral/laplacian.hpp>

#include "bench_cli.hpp"

#include <cstdio>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

// scipy eigsh + OpenBLAS here (ms): bunny 2996 at k = 25/50/100/200, k = 100 at larger sizes.
double scipy_reference(long n, long k) {
  static const std::map<std::pair<long, long>, double> ref{
      {{2996, 25}, 66},    {{2996, 50}, 107},   {{2996, 100}, 229},  {{2996, 200}, 534},
      {{6070, 100}, 487},  {{9097, 100}, 866},  {{11910, 100}, 1128}, {{14993, 100}, 1526},
      {{18001, 100}, 2451}};
  const auto it = ref.find({n, k});
  return it == ref.end() ? -1 : it->second;
}

// scipy SuperLU factorisation of M + dt L (ms), the note gives the range endpoints only.
double superlu_reference(long n) { return n == 2996 ? 15 : n == 18001 ? 178 : -1; }

}  // namespace

int main(int argc, char** argv) {
  namespace bench = tec::bench;
  std::vector<long> sizes{2996, 6070, 9097, 11910, 14993, 18001};
  std::vector<long> eigen{25, 50, 100, 200};
  int max_repeats = 11;
  bool plot_only = false, quick = false;
  bench::BenchCli cli("fig4_eigenbasis", "Fig. 4: eigenbasis (and implicit factorisation) time vs n_points; writes "
                                         "fig4_eigenbasis.csv and its plots into OUT.");
  cli.counts("--sizes", sizes, "bunny cloud sizes", 100, 2000000);
  cli.counts("--eigen", eigen, "numbers of eigenpairs nK", 1, 5000);
  cli.count("--repeats", max_repeats, "timed repeats per row (the first, cold run is reported apart)", 1, 1000);
  cli.flag("--quick", quick, "sizes 2996,6070 and 3 repeats");
  cli.flag("--plot-only", plot_only, "redraw the plots from OUT/fig4_eigenbasis.csv");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (quick) {
    sizes = {2996, 6070};
    max_repeats = 3;
  }
  const auto dir = cli.dir();

  if (!plot_only) {
  bench::Csv csv(dir / "fig4_eigenbasis.csv",
                 {"n_points", "n_eigen", "method", "first_ms", "median_ms", "cpu_ms", "runs", "scipy_ms", "ratio_to_scipy",
                  "ratio_to_single", "max_residual", "orthonormality", "slices", "fallback"});
  struct Row {
    long n, k;
    std::string method;
    double first, median, cpu, scipy, single;
  };
  std::vector<Row> rows;
  const std::size_t total = sizes.size() * (1 + 3 * eigen.size());
  std::size_t done = 0;
  for (const long n : sizes) {
    bench::progress(done, total, "bunny " + std::to_string(n) + ": cloud and Laplacian");
    const auto cloud = tec::bunny_cloud<double>(TEC_DATA_DIR, n);
    const auto lm = tec::point_cloud_laplacian(cloud);
    const double h = tec::point_spacing(tec::KdTree<double>(cloud));
    const double dt = tec::diffusion_time_step(10.0, h);

    // Implicit pre-processing: the factorisation of M + dt L.
    {
      double first = 0;
      std::vector<double> t, cpu;
      for (int r = 0; r < std::max(3, max_repeats) + 1; ++r) {
        const auto t0 = bench::Clock::now();
        const double c0 = bench::process_cpu_seconds();
        tec::ImplicitHeatIntegratord implicit(lm, dt);
        bench::do_not_optimize(implicit);
        const double ms = bench::seconds_since(t0) * 1e3;
        if (r == 0) {
          first = ms;
        } else {
          t.push_back(ms);
          cpu.push_back((bench::process_cpu_seconds() - c0) * 1e3);
        }
      }
      const double med = bench::median(t), cmed = bench::median(cpu);
      const double ref = superlu_reference(n);
      csv.row(n, 0, "implicit_factor", first, med, cmed, t.size(), ref, ref > 0 ? med / ref : -1, -1, 0, 0, 0, "");
      rows.push_back({n, 0, "implicit_factor", first, med, cmed, ref, -1});
      bench::progress(++done, total, "bunny " + std::to_string(n) + ": implicit factorisation");
    }

    for (const long k : eigen) {
      double single_ms = -1;
      for (const std::string method : {"single_shift", "sliced", "sliced_1thread"}) {
        tec::EigenbasisOptions o;
        o.method = method == "single_shift" ? tec::EigenMethod::single_shift : tec::EigenMethod::sliced;
        o.threads = method == "sliced_1thread" ? 1 : 0;
        bench::progress(done, total, "bunny " + std::to_string(n) + ": nK " + std::to_string(k) + " " + method);
        tec::EigenbasisInfo info;
        auto t0 = bench::Clock::now();
        {
          const auto b = tec::compute_eigenbasis(lm, k, o);
          info = b.info();
        }
        const double first = bench::seconds_since(t0) * 1e3;
        // As many repeats as fit in about 3 s (at least 3, at most max_repeats).
        const int repeats = std::clamp(static_cast<int>(3000 / std::max(first, 1.0)), 3, std::max(3, max_repeats));
        std::vector<double> t, cpu;
        for (int r = 0; r < repeats; ++r) {
          t0 = bench::Clock::now();
          const double c0 = bench::process_cpu_seconds();
          const auto b = tec::compute_eigenbasis(lm, k, o);
          bench::do_not_optimize(b);
          t.push_back(bench::seconds_since(t0) * 1e3);
          cpu.push_back((bench::process_cpu_seconds() - c0) * 1e3);
        }
        const double med = bench::median(t), cmed = bench::median(cpu);
        if (method == "single_shift") single_ms = med;
        const double ref = scipy_reference(n, k);
        csv.row(n, k, method, first, med, cmed, t.size(), ref, ref > 0 ? med / ref : -1, med / single_ms,
                info.max_residual, info.orthonormality, info.slices,
                info.fallback_reason.empty() ? "" : "\"" + info.fallback_reason + "\"");
        rows.push_back({n, k, method, first, med, cmed, ref, single_ms});
        bench::progress(++done, total, "bunny " + std::to_string(n) + ": nK " + std::to_string(k) + " " + method);
      }
    }
  }
  bench::progress(total, total, "done");

  std::cout << "\nFig. 4 -- eigenbasis pre-processing, bunny, robust Laplacian (30 neighbours)\n"
            << "median ms: wall time; cpu ms: process CPU time (all threads), immune to waiting for a core\n"
            << "baselines: scipy eigsh + OpenBLAS (note), SuperLU factorisation (note), single shift (this run)\n\n"
            << std::left << std::setw(9) << "n_points" << std::setw(5) << "nK" << std::setw(17) << "method"
            << std::right << std::setw(10) << "first ms" << std::setw(11) << "median ms" << std::setw(9) << "cpu ms" << std::setw(10) << "scipy ms"
            << std::setw(10) << "x scipy" << std::setw(11) << "x single" << "\n";
  for (const auto& r : rows)
    std::cout << std::left << std::setw(9) << r.n << std::setw(5) << r.k << std::setw(17) << r.method << std::right
              << std::setw(10) << bench::format_fixed(r.first) << std::setw(11) << bench::format_fixed(r.median) << std::setw(9) << bench::format_fixed(r.cpu) << std::setw(10) << bench::format_fixed(r.scipy, 0)
              << std::setw(10) << (r.scipy > 0 ? bench::format_fixed(r.median / r.scipy, 2) : "-") << std::setw(11)
              << (r.single > 0 ? bench::format_fixed(r.median / r.single, 2) : "-") << "\n";
  }

  std::ostringstream gp;
  // Series are filtered with awk so that gnuplot draws connected lines. Plotted: CPU time
  // (column 6), which on a shared machine is what the code costs; the CSV has wall medians.
  auto series = [](const std::string& cond) {
    return "'< awk -F, ''NR>1 && " + cond + "'' fig4_eigenbasis.csv'";
  };
  gp << "set title 'Fig. 4: eigenbasis vs implicit pre-processing (bunny, robust Laplacian), CPU time'\n"
        "set xlabel 'n_points'\nset ylabel 'median CPU time [ms]'\nset logscale y\nset grid\n"
        "set xtics 3000\nset key outside right top\nplot ";
  const char* colors[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a"};
  for (std::size_t e = 0; e < eigen.size(); ++e) {
    const long k = eigen[e];
    const char* c = colors[e % 4];
    const std::string kk = "$2==" + std::to_string(k);
    gp << series(kk + " && $3==\"single_shift\"") << " using 1:6 with linespoints lc rgb '" << c
       << "' dt 2 pt 6 title 'nK=" << k << " single shift', "
       << series(kk + " && $3==\"sliced_1thread\"") << " using 1:6 with linespoints lc rgb '" << c
       << "' lw 2 pt 7 title 'nK=" << k << " sliced', ";
  }
  gp << series("$3==\"implicit_factor\"") << " using 1:6 with linespoints lc rgb 'black' lw 2 pt 5 "
        "title 'implicit: factorisation', "
     << series("$8>0") << " using 1:8 with points lc rgb 'black' pt 2 ps 1.5 title 'scipy eigsh (note)'\n";
  bench::gnuplot(dir, "fig4_eigenbasis", gp.str());
  std::cout << "\nwrote " << (dir / "fig4_eigenbasis.csv").string() << " and fig4_eigenbasis.{png,svg}\n";
  return 0;
}
