// Table I of the paper: time to build the robust Laplacian (L, M) of the bunny,
// voxel-filtered to 2996 / 6070 / 9097 / 11910 / 14993 / 18001 points.
//
// For each size and mode (compat = upstream's behaviour, what the paper timed; accurate =
// tec's default) it measures
//   first_ms         the first build in the process for that size (fresh buffers: page faults),
//   median_ms        median of >= 7 builds reusing a LaplacianWorkspace (warm buffers; the
//                    comparable figure to upstream's "allocator kept warm" column),
//   fresh_median_ms  median of builds through the plain API (new buffers every call),
//   st_median_ms     median_ms on one thread (options.threads = 1),
//   st_cpu_ms        median CPU time of those one-thread builds (CLOCK_THREAD_CPUTIME_ID):
//                    excludes the time the OS gave to other processes, so it estimates the
//                    unloaded single-core time when the shared machine is busy,
// beside the paper's Table I value and upstream's C++ measured on this machine kind (warm
// allocator, quoted in docs/benchmarks.md). speedup = upstream_warm / median.
//
// usage: table1_laplacian OUTPUT_DIR [repeats=9]
//
// Accuracy mode (docs/laplacian.md, "Which operator on real scans"): accurate vs compat on
// simulated single-view scans of surfaces with a known spectrum (benchmarks/operator_study.hpp):
//        table1_laplacian OUTPUT_DIR --scan-accuracy [--seeds N] [--quick]
#include "bench_cli.hpp"
#include "operator_study.hpp"

#include <tec/cloud/sampling.hpp>
#include <tec/spectral/laplacian.hpp>

#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <thread>
#include <vector>

int main(int argc, char** argv) {
  namespace bench = tec::bench;
  int repeats = 9;
  bool scan_accuracy = false;
  tec::bench::operator_study::Options opt;
  bench::BenchCli cli("table1_laplacian", "Table I: robust Laplacian build time on the voxel-filtered bunny (accurate and "
                                          "compat modes against the paper and upstream); or, with --scan-accuracy, the "
                                          "accuracy of both modes on simulated scans against fine meshes.");
  cli.app().add_option_function<std::string>(
      "REPEATS", [&](const std::string& s) { repeats = tec::tools::integer_in<int>(s, "REPEATS", 7, 1000); },
      "timed repeats per row (at least 7; default 9; same as --repeats)")->type_name("N");
  cli.count("--repeats", repeats, "timed repeats per row", 7, 1000);
  cli.group("Scan accuracy (--scan-accuracy)");
  cli.flag("--scan-accuracy", scan_accuracy, "run the operator study instead of Table I");
  cli.count("--seeds", opt.seeds, "noise draws per surface", 1, 1000);
  cli.flag("--quick", opt.quick, "fewer surfaces and sizes");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  const auto dir = cli.dir();
  if (scan_accuracy) return tec::bench::operator_study::run(dir, opt);
  struct Row {
    tec::Index n;
    double paper_ms, upstream_ms;
  };
  const std::vector<Row> rows = {{2996, 59, 53},    {6070, 103, 117},  {9097, 178, 179},
                                 {11910, 228, 239}, {14993, 293, 314}, {18001, 342, 380}};
  bench::Csv csv(dir / "table1_laplacian.csv",
                 {"mode", "n_points", "first_ms", "median_ms", "fresh_median_ms", "st_median_ms", "st_cpu_ms", "paper_ms",
                  "upstream_warm_ms", "speedup_vs_upstream", "us_per_point", "threads", "flips", "degenerate",
                  "load_average"});
  // The machine is shared: the 1-minute load average at each row says how noisy it was.
  auto load_average = [] {
    std::ifstream in("/proc/loadavg");
    double l = -1;
    in >> l;
    return l;
  };
  std::map<std::string, std::vector<std::string>> plot_rows;
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  std::printf("Table I: robust Laplacian of the bunny (k = 30 neighbours, %u threads, %d repeats)\n", threads, repeats);
  std::printf("%-8s %7s %9s %9s %9s %9s %9s | %8s %9s %8s %8s\n", "mode", "n", "first", "median", "fresh",
              "1-thread", "1-th cpu", "paper", "upstream", "speedup", "cpu-spd");
  std::size_t step = 0;
  const std::size_t total = rows.size() * 2;
  for (const auto& row : rows) {
    bench::progress(step, total, "sampling the bunny to " + std::to_string(row.n) + " points");
    const auto cloud = tec::bunny_cloud<double>(TEC_DATA_DIR, row.n, 1);
    for (const auto mode : {tec::LaplacianMode::compat, tec::LaplacianMode::accurate}) {
      const char* name = mode == tec::LaplacianMode::compat ? "compat" : "accurate";
      bench::progress(step, total, std::string(name) + " n=" + std::to_string(cloud.size()));
      tec::PointCloudLaplacianOptions opt{.mode = mode};
      tec::LaplacianWorkspace<double> ws;
      auto t0 = bench::Clock::now();
      auto first = tec::point_cloud_laplacian(cloud.positions, opt, ws);
      const double first_ms = 1e3 * bench::seconds_since(t0);
      bench::do_not_optimize(first.L.nonZeros());
      const auto warm = bench::time_runs([&] { bench::do_not_optimize(tec::point_cloud_laplacian(cloud.positions, opt, ws).L.nonZeros()); }, repeats, 1);
      const auto fresh = bench::time_runs([&] { bench::do_not_optimize(tec::point_cloud_laplacian(cloud.positions, opt).L.nonZeros()); }, repeats, 0);
      tec::PointCloudLaplacianOptions single = opt;
      single.threads = 1;
      const auto st = bench::time_runs([&] { bench::do_not_optimize(tec::point_cloud_laplacian(cloud.positions, single, ws).L.nonZeros()); }, repeats, 1);
      std::vector<double> st_cpu;
      for (int r = 0; r < repeats; ++r) {
        timespec a{}, b{};
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &a);
        bench::do_not_optimize(tec::point_cloud_laplacian(cloud.positions, single, ws).L.nonZeros());
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &b);
        st_cpu.push_back(static_cast<double>(b.tv_sec - a.tv_sec) + 1e-9 * static_cast<double>(b.tv_nsec - a.tv_nsec));
      }
      const double st_cpu_med = 1e3 * bench::median(st_cpu);
      const double med = 1e3 * bench::median(warm), fresh_med = 1e3 * bench::median(fresh), st_med = 1e3 * bench::median(st);
      const double speedup = row.upstream_ms / med;
      csv.row(name, cloud.size(), first_ms, med, fresh_med, st_med, st_cpu_med, row.paper_ms, row.upstream_ms, speedup,
              1e3 * med / static_cast<double>(cloud.size()), threads, ws.stats.flips, first.degenerate_points,
              load_average());
      plot_rows[name].push_back(std::to_string(cloud.size()) + "," + std::to_string(first_ms) + "," +
                                std::to_string(med) + "," + std::to_string(st_med) + "," + std::to_string(st_cpu_med) + "," +
                                std::to_string(row.paper_ms) + "," + std::to_string(row.upstream_ms));
      ++step;
      std::cerr << "\r\033[K";
      std::printf("%-8s %7lld %9.1f %9.1f %9.1f %9.1f %9.1f | %8.0f %9.0f %7.2fx %7.2fx\n", name,
                  static_cast<long long>(cloud.size()), first_ms, med, fresh_med, st_med, st_cpu_med, row.paper_ms,
                  row.upstream_ms, speedup, row.upstream_ms / st_cpu_med);
      std::fflush(stdout);
    }
  }
  bench::progress(total, total, "done");
  for (const auto& [mode, lines] : plot_rows) {  // per-mode series for the plot
    std::ofstream out(dir / ("table1_laplacian_" + mode + ".dat"));
    for (const auto& l : lines) out << l << "\n";
  }
  bench::gnuplot(dir, "table1_laplacian",
                 "set title 'Table I: robust Laplacian build time, bunny (k = 30)'\n"
                 "set xlabel 'points'\nset ylabel 'time [ms]'\nset key left top\nset grid\n"
                 "set yrange [0:*]\n"
                 "plot 'table1_laplacian_accurate.dat' using 1:3 with linespoints lw 2 title 'tec accurate (median, warm buffers)', \\\n"
                 "     'table1_laplacian_compat.dat' using 1:3 with linespoints lw 2 title 'tec compat (median, warm buffers)', \\\n"
                 "     'table1_laplacian_compat.dat' using 1:4 with linespoints dt 2 title 'tec compat, 1 thread', \\\n"
                 "     'table1_laplacian_compat.dat' using 1:2 with points pt 6 title 'tec compat, first run', \\\n"
                 "     'table1_laplacian_compat.dat' using 1:5 with linespoints dt 3 title 'tec compat, 1 thread, CPU time', \\\n"
                 "     'table1_laplacian_accurate.dat' using 1:5 with linespoints dt 3 title 'tec accurate, 1 thread, CPU time', \\\n"
                 "     'table1_laplacian_compat.dat' using 1:7 with linespoints lw 2 title 'upstream C++ measured here (warm)', \\\n"
                 "     'table1_laplacian_compat.dat' using 1:6 with linespoints lw 2 title 'paper Table I'\n");
  std::printf("wrote %s\n", (dir / "table1_laplacian.csv").string().c_str());
  return 0;
}
