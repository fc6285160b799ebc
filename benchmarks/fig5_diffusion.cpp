// Fig. 5 of the paper: time of one diffusion step vs n_points for nK = 25, 50, 100, 200:
// the spectral step (Eq. 19) in its two-pass form and in the coefficient-state form, against
// the implicit (exact) step with the sparse Cholesky factor. Bunny clouds at the Table I
// sizes, robust Laplacian (accurate mode, 30 neighbours), δt = 10 h² (Eq. 21).
//
// Two-pass rows: the spectral step on 1 and 2 threads (SpectralHeatOptions::threads; the
// second thread is a persistent worker) with Φ read as double or as a float copy
// (PhiStorage::float32). For each row: the minimum bytes the step must read (two-pass: Φ
// twice, 2·nP·nK·sizeof(storage); the coefficient state: the Φ rows it touches; implicit:
// the factor's values and indices twice) and the fraction of a streaming-read bandwidth
// measured in the same run with the same thread count (bench_util's StreamProbe: 8-lane
// reads of a buffer as large as one pass's data, one read on 1 thread and one on 2 threads
// after every timed batch, so the probe sees the same load as the step).
// Baselines beside each row: numpy with OpenBLAS (u ← Φ(e ⊙ (Φᵀ M u)), nK = 100: 60 µs at
// 2996 … 558 µs at 18001) and scipy's SuperLU solve (136 µs … 1417 µs), the and
// the reference numbers quoted in docs/benchmarks.md, measured on this machine kind earlier.
// If numpy can be imported here the program says so (it is not installed on the machine
// these figures come from); the references are printed as references either way.
//
// Coefficient-state workloads (one exploration tick each):
//   coeff_incremental: step(); set_source at 40 changed points; evaluate u at 20 points
//   coeff_dense_source: add_source on nP/4 points (an untracked source); step(); evaluate 20
//
// usage: fig5_diffusion OUT_DIR [--sizes 2996,...] [--eigen 25,50,100,200] [--quick] [--plot-only]
// --plot-only redraws the plot from OUT_DIR/fig5_diffusion.csv without measuring.
#include <tec/cloud/kdtree.hpp>
#include <tec/cloud/sampling.hpp>
#include <tec/spectral/eigenbasis.hpp>
#include <tec/spectral/heat.hpp>
#include <tec/spectral/laplacian.hpp>

#include "bench_cli.hpp"

#include <algorithm>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

double numpy_reference(long n, long k) {
  if (k != 100) return -1;
  return n == 2996 ? 60 : n == 18001 ? 558 : -1;
}
double superlu_reference(long n) { return n == 2996 ? 136 : n == 18001 ? 1417 : -1; }

// Median wall and thread-CPU time of one call of f, in µs: batches of `batch` calls, as many
// as fit in ~budget s. After each batch one 1-thread and one 2-thread streaming read of the
// probe are timed too, so the bandwidth the step is compared with is measured under the
// same load.
struct PerCall {
  double wall_us, cpu_us, stream1_Bps, stream2_Bps, p10_us;
};
template <class F>
PerCall per_call_us(F&& f, int batch, tec::bench::StreamProbe& probe, double budget = 0.4) {
  for (int i = 0; i < batch; ++i) f();
  const auto t0 = tec::bench::Clock::now();
  for (int i = 0; i < batch; ++i) f();
  const double once = std::max(tec::bench::seconds_since(t0), 1e-7);
  const int samples = std::clamp(static_cast<int>(budget / once), 15, 2001);
  std::vector<double> wall, cpu, s1, s2;
  for (int s = 0; s < samples; ++s) {
    const auto w0 = tec::bench::Clock::now();
    const double c0 = tec::bench::thread_cpu_seconds();
    for (int i = 0; i < batch; ++i) f();
    cpu.push_back(tec::bench::thread_cpu_seconds() - c0);
    wall.push_back(tec::bench::seconds_since(w0));
    s1.push_back(static_cast<double>(probe.bytes()) / probe.read1());
    s2.push_back(static_cast<double>(probe.bytes()) / probe.read2());
  }
  return {tec::bench::median(wall) / batch * 1e6, tec::bench::median(cpu) / batch * 1e6, tec::bench::median(s1),
          tec::bench::median(s2), tec::bench::quantile(wall, 0.1) / batch * 1e6};
}

bool numpy_importable() { return std::system("python3 -c 'import numpy' > /dev/null 2>&1") == 0; }

}  // namespace

int main(int argc, char** argv) {
  namespace bench = tec::bench;
  using Vec = Eigen::VectorXd;
  std::vector<long> sizes{2996, 6070, 9097, 11910, 14993, 18001};
  std::vector<long> eigen{25, 50, 100, 200};
  bool plot_only = false, quick = false;
  bench::BenchCli cli("fig5_diffusion", "Fig. 5: per-step diffusion time vs n_points; writes fig5_diffusion.csv and "
                                        "its plots into OUT.");
  cli.counts("--sizes", sizes, "bunny cloud sizes", 100, 2000000);
  cli.counts("--eigen", eigen, "numbers of eigenpairs nK", 1, 5000);
  cli.flag("--quick", quick, "sizes 2996,6070 only");
  cli.flag("--plot-only", plot_only, "redraw the plots from OUT/fig5_diffusion.csv");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (quick) sizes = {2996, 6070};
  const auto dir = cli.dir();
  const long kmax = *std::max_element(eigen.begin(), eigen.end());

  if (!plot_only) {
  const bool numpy = numpy_importable();
  std::cerr << (numpy ? "numpy is importable here, but this program does not time it: the numpy figures below are "
                        "the issue's references\n"
                      : "numpy is not importable here: the numpy figures below are the issue's references (numpy + "
                        "OpenBLAS on this machine kind, 2 threads)\n");
  bench::Csv csv(dir / "fig5_diffusion.csv",
                 {"n_points", "n_eigen", "method", "threads", "phi_bytes_per_entry", "median_us", "cpu_us", "min_bytes",
                  "achieved_GBps", "stream_GBps", "bw_fraction", "bound_us", "ratio_to_bound", "reference_us",
                  "ratio_to_reference", "stream1_GBps", "stream2_GBps", "p10_us", "worker_share"});
  struct Row {
    long n, k;
    std::string method;
    int threads;
    double us, cpu, fraction, ref, s1, s2, p10, share;
  };
  std::vector<Row> rows;
  const std::size_t total = sizes.size() * (1 + 12 * eigen.size());
  std::size_t done = 0;
  auto record = [&](long n, long k, const std::string& method, int threads, int entry_bytes, PerCall t, double bytes,
                    double ref, double share = 0) {
    const double us = t.wall_us, stream = threads == 2 ? t.stream2_Bps : t.stream1_Bps;
    const double achieved = bytes / (us * 1e-6);
    const double bound_us = bytes / stream * 1e6;
    csv.row(n, k, method, threads, entry_bytes, us, t.cpu_us, static_cast<long long>(bytes), achieved / 1e9,
            stream / 1e9, achieved / stream, bound_us, us / bound_us, ref, ref > 0 ? us / ref : -1,
            t.stream1_Bps / 1e9, t.stream2_Bps / 1e9, t.p10_us, share);
    rows.push_back(
        {n, k, method, threads, us, t.cpu_us, achieved / stream, ref, t.stream1_Bps, t.stream2_Bps, t.p10_us, share});
  };

  for (const long n : sizes) {
    bench::progress(done, total, "bunny " + std::to_string(n) + ": cloud, Laplacian, eigenbasis");
    const auto cloud = tec::bunny_cloud<double>(TEC_DATA_DIR, n);
    const auto lm = tec::point_cloud_laplacian(cloud);
    const double h = tec::point_spacing(tec::KdTree<double>(cloud));
    const double dt = tec::diffusion_time_step(10.0, h);
    const auto full = tec::compute_eigenbasis(lm, kmax);
    Vec u0 = Vec::Zero(n);
    for (long i = 0; i < n; i += 7) u0[i] = 1.0 / n;

    {  // implicit
      tec::ImplicitHeatIntegratord implicit(lm, dt);
      Vec u = u0;
      const double bytes = 2.0 * static_cast<double>(implicit.factor_nonzeros()) * (8 + 4);
      bench::StreamProbe probe(static_cast<std::size_t>(bytes / 2));
      const PerCall us = per_call_us([&] { implicit.step(u); }, 4, probe);
      record(n, 0, "implicit", 1, 12, us, bytes, superlu_reference(n));
      bench::progress(++done, total, "bunny " + std::to_string(n) + ": implicit");
    }
    for (const long k : eigen) {
      const tec::Eigenbasisd basis(full.phi().leftCols(k), full.eigenvalues().head(k), full.mass(), full.info());
      const double entries = static_cast<double>(n) * static_cast<double>(k);
      bench::StreamProbe probe8(static_cast<std::size_t>(entries * 8)), probe4(static_cast<std::size_t>(entries * 4));
      struct Variant {
        const char* method;
        int threads;
        tec::PhiStorage storage;
        tec::HeatKernel kernel;
        [[nodiscard]] tec::SpectralHeatOptions options() const {
          tec::SpectralHeatOptions o;
          o.threads = threads;
          o.phi_storage = storage;
          o.kernel = kernel;
          return o;
        }
        [[nodiscard]] int entry_bytes() const { return storage == tec::PhiStorage::float32 ? 4 : 8; }
      };
      constexpr auto best = tec::HeatKernel::automatic, portable = tec::HeatKernel::portable;
      for (const Variant v : {Variant{"two_pass", 1, tec::PhiStorage::scalar, best},
                              Variant{"two_pass", 2, tec::PhiStorage::scalar, best},
                              Variant{"two_pass_f32", 1, tec::PhiStorage::float32, best},
                              Variant{"two_pass_f32", 2, tec::PhiStorage::float32, best},
                              Variant{"two_pass_portable", 2, tec::PhiStorage::scalar, portable},
                              Variant{"two_pass_f32_portable", 2, tec::PhiStorage::float32, portable}}) {
        // Without AVX2 the automatic rows are the portable kernels already.
        if (v.kernel == portable && !tec::detail::heat_cpu_has_avx2()) continue;
        tec::SpectralHeatIntegratord heat(basis, dt, v.options());
        const int entry = v.entry_bytes();
        Vec u = u0;
        double worker_blocks = 0, steps = 0;  // share of the blocks the worker computed
        const PerCall us = per_call_us([&] {
          heat.step(u);
          worker_blocks += static_cast<double>(heat.last_worker_blocks());
          steps += 1;
        }, 10, entry == 4 ? probe4 : probe8);
        record(n, k, v.method, heat.threads(), entry, us, heat.step_bytes(), numpy_reference(n, k),
               worker_blocks / (steps * 2.0 * static_cast<double>(heat.blocks())));
        bench::progress(++done, total, "bunny " + std::to_string(n) + ": nK " + std::to_string(k) + " " + v.method +
                                           " " + std::to_string(v.threads) + "t");
      }
      // The loop u ← H u + s with the whole field every step, one read of Φ per step
      // (SpectralHeatField: pass 2 of a step and pass 1 of the next in one sweep; the
      // fields are bit-identical to the two-pass step followed by u += s). s: a dense
      // source on every point, changed between steps as a real loop's would be.
      for (const Variant v : {Variant{"field_one_read", 1, tec::PhiStorage::scalar, best},
                              Variant{"field_one_read", 2, tec::PhiStorage::scalar, best},
                              Variant{"field_one_read_f32", 1, tec::PhiStorage::float32, best},
                              Variant{"field_one_read_f32", 2, tec::PhiStorage::float32, best}}) {
        tec::SpectralHeatIntegratord integrator(basis, dt, v.options());
        tec::SpectralHeatFieldd field(integrator);
        field.assign(u0);
        const int entry = v.entry_bytes();
        Vec source = Vec::Constant(n, 1e-6);
        long tick = 0;
        double worker_blocks = 0, steps = 0;
        const PerCall us = per_call_us([&] {
          source[tick % n] += 1e-6;
          field.step(source);
          worker_blocks += static_cast<double>(integrator.last_worker_blocks());
          steps += 1;
          ++tick;
        }, 10, entry == 4 ? probe4 : probe8);
        bench::do_not_optimize(field.field()[0]);
        record(n, k, v.method, integrator.threads(), entry, us, field.step_bytes(), numpy_reference(n, k),
               worker_blocks / (steps * static_cast<double>(integrator.blocks())));
        bench::progress(++done, total, "bunny " + std::to_string(n) + ": nK " + std::to_string(k) + " " + v.method +
                                           " " + std::to_string(v.threads) + "t");
      }
      tec::SpectralHeatIntegratord heat(basis, dt);
      std::vector<tec::Index> eval(20);
      for (int j = 0; j < 20; ++j) eval[static_cast<std::size_t>(j)] = (j * 7919L) % n;
      Vec out(20);
      {
        tec::SpectralHeatStated state(heat);
        state.assign(u0);
        long tick = 0;
        const PerCall us = per_call_us([&] {
          state.step();
          for (long j = 0; j < 40; ++j) state.set_source((tick * 131 + j * 17) % n, 1e-4 * double((tick + j) % 5));
          state.evaluate(eval, out);
          ++tick;
        }, 50, probe8);
        bench::do_not_optimize(out);
        record(n, k, "coeff_incremental", 1, 8, us, 60.0 * k * 8, numpy_reference(n, k));
        bench::progress(++done, total, "bunny " + std::to_string(n) + ": nK " + std::to_string(k) + " coeff incremental");
      }
      {
        tec::SpectralHeatStated state(heat);
        state.assign(u0);
        long tick = 0;
        const long support = n / 4;
        const PerCall us = per_call_us([&] {
          for (long j = 0; j < support; ++j) state.add_source(j * 4, 1e-5 * double((tick + j) % 3));
          state.step();
          state.evaluate(eval, out);
          ++tick;
        }, 5, probe8);
        bench::do_not_optimize(out);
        record(n, k, "coeff_dense_source", 1, 8, us, (static_cast<double>(support) + 20) * k * 8, numpy_reference(n, k));
        bench::progress(++done, total, "bunny " + std::to_string(n) + ": nK " + std::to_string(k) + " coeff dense");
      }
    }
  }
  bench::progress(total, total, "done");

  std::cout << "\nFig. 5 -- one diffusion step, bunny, robust Laplacian, dt = 10 h^2\n"
            << "baselines: numpy + OpenBLAS two-pass (nK = 100; goal: half of it) and SuperLU solve (implicit): "
               "REFERENCE numbers from the issue, not measured in this run"
            << (numpy ? " (numpy is importable here but not timed)" : " (numpy is not importable here)") << ";\n"
            << "bw = achieved / streaming read measured in this run with the same thread count on a buffer the size "
               "of one pass's data;\n"
            << "stream1/stream2 = that probe's 1- and 2-thread bandwidths, GB/s; p10 = best-decile wall time "
               "(least disturbed by other processes); wrk = share of the blocks the worker thread computed "
               "(0.5 = an even split); goal = median <= ref/2\n\n"
            << std::left << std::setw(9) << "n_points" << std::setw(5) << "nK" << std::setw(20) << "method"
            << std::setw(4) << "thr" << std::right << std::setw(11) << "median us" << std::setw(10) << "p10 us" << std::setw(10) << "cpu us"
            << std::setw(7) << "bw" << std::setw(9) << "stream1" << std::setw(9) << "stream2" << std::setw(8)
            << "ref us" << std::setw(8) << "x ref" << std::setw(6) << "wrk" << std::setw(7) << "goal" << "\n";
  for (const auto& r : rows) {
    const bool two_pass = r.method.rfind("two_pass", 0) == 0 || r.method.rfind("field_one_read", 0) == 0;
    const std::string goal = (r.ref > 0 && two_pass) ? (r.us <= 0.5 * r.ref ? "met" : "no") : "-";
    std::cout << std::left << std::setw(9) << r.n << std::setw(5) << r.k << std::setw(20) << r.method << std::setw(4)
              << r.threads << std::right << std::setw(11) << bench::format_fixed(r.us, 2) << std::setw(10)
              << bench::format_fixed(r.p10, 2) << std::setw(10)
              << bench::format_fixed(r.cpu, 2) << std::setw(7) << bench::format_fixed(r.fraction, 2) << std::setw(9)
              << bench::format_fixed(r.s1 / 1e9, 1) << std::setw(9) << bench::format_fixed(r.s2 / 1e9, 1)
              << std::setw(8) << bench::format_fixed(r.ref, 0) << std::setw(8)
              << (r.ref > 0 ? bench::format_fixed(r.us / r.ref, 3) : "-") << std::setw(6)
              << (r.threads > 1 ? bench::format_fixed(r.share, 2) : "-") << std::setw(7) << goal << "\n";
  }
  }

  std::ostringstream gp;
  // Series filtered with awk (connected lines). Plotted: wall time (column 6; thread CPU
  // time of the calling thread would hide the second thread's work); the CSV has both.
  auto series = [](const std::string& cond) {
    return "'< awk -F, ''NR>1 && " + cond + "'' fig5_diffusion.csv'";
  };
  gp << "set title 'Fig. 5: one diffusion step (bunny, dt = 10 h^2), median wall time'\n"
        "set xlabel 'n_points'\nset ylabel 'median wall time per step [us]'\nset logscale y\nset grid\n"
        "set xtics 6000\nset key outside right top font ',7' spacing 0.8\nplot ";
  const char* colors[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a"};
  for (std::size_t e = 0; e < eigen.size(); ++e) {
    const long k = eigen[e];
    const char* c = colors[e % 4];
    const std::string kk = "$2==" + std::to_string(k);
    gp << series(kk + " && $3==\"two_pass\" && $4==1") << " using 1:6 with linespoints lc rgb '" << c
       << "' lw 2 pt 7 title 'nK=" << k << " two-pass 1 thread', "
       << series(kk + " && $3==\"two_pass\" && $4==2") << " using 1:6 with linespoints lc rgb '" << c
       << "' lw 2 dt 3 pt 9 title 'nK=" << k << " two-pass 2 threads', "
       << series(kk + " && $3==\"two_pass_f32\" && $4==2") << " using 1:6 with linespoints lc rgb '" << c
       << "' lw 1 dt 4 pt 4 title 'nK=" << k << " two-pass 2 threads, float Phi', "
       << series(kk + " && $3==\"field_one_read_f32\" && $4==2") << " using 1:6 with linespoints lc rgb '" << c
       << "' lw 1 dt 5 pt 12 title 'nK=" << k << " one-read field 2 threads, float Phi', "
       << series(kk + " && $3==\"coeff_incremental\"") << " using 1:6 with linespoints lc rgb '" << c
       << "' dt 2 pt 6 title 'nK=" << k << " coefficient state', ";
  }
  gp << series("$3==\"implicit\"") << " using 1:6 with linespoints lc rgb 'black' lw 2 pt 5 "
        "title 'implicit Euler (Cholesky)', "
     << series("$3==\"two_pass\" && $4==1 && $14>0") << " using 1:14 with points lc rgb 'black' pt 2 ps 1.5 "
        "title 'numpy+OpenBLAS nK=100 (reference)', "
     << series("$3==\"two_pass\" && $4==1 && $14>0") << " using 1:($14/2) with points lc rgb 'red' pt 1 ps 1.5 "
        "title 'goal: half of numpy'\n";
  bench::gnuplot(dir, "fig5_diffusion", gp.str());
  std::cout << "\nwrote " << (dir / "fig5_diffusion.csv").string() << " and fig5_diffusion.{png,svg}\n";
  return 0;
}
