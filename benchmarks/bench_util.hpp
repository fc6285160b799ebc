#pragma once
// Helpers shared by the benchmark binaries: timing, medians, CSV, gnuplot, progress,
// and a streaming-read bandwidth probe for "fraction of the memory bound" figures.

#include "tool_support.hpp"

#include <tec/spectral/detail/heat_kernel_avx2.hpp>
#include <tec/spectral/detail/worker_team.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iomanip>
#include <sstream>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace tec::bench {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Median of a sample (copy, so the caller keeps the order).
inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

/// The q-quantile (0 ≤ q ≤ 1, nearest rank) of a sample; quantile(v, 0.1) is the best decile,
/// the figure a loaded machine disturbs least.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

/// Runs f() `repeats` times (after `warmup` untimed runs) and returns each time in seconds.
template <class F>
std::vector<double> time_runs(F&& f, int repeats, int warmup = 1) {
  for (int i = 0; i < warmup; ++i) f();
  std::vector<double> t;
  t.reserve(static_cast<std::size_t>(repeats));
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = Clock::now();
    f();
    t.push_back(seconds_since(t0));
  }
  return t;
}

/// CPU time of the whole process (all threads) and of the calling thread, in seconds. On a
/// shared, oversubscribed machine wall time includes waiting for a core; CPU time does not.
inline double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
inline double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Keeps the optimiser from discarding a computed value.
template <class T>
inline void do_not_optimize(const T& value) {
  asm volatile("" : : "r,m"(value) : "memory");
}

/// One streaming read of `a` (the kernel of streaming_read_bandwidth); returns the sum.
inline double streaming_read_once(const std::vector<double>& a) {
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  std::size_t i = 0;
  for (; i + 4 <= a.size(); i += 4) { s0 += a[i]; s1 += a[i + 1]; s2 += a[i + 2]; s3 += a[i + 3]; }
  for (; i < a.size(); ++i) s0 += a[i];
  const double sum = s0 + s1 + s2 + s3;
  do_not_optimize(sum);
  return sum;
}

/// Streaming-read bandwidth (bytes/s): median of summing a `bytes`-sized array of doubles.
/// Size it like the data the kernel under test reads, so caches play the same role.
inline double streaming_read_bandwidth(std::size_t bytes, int repeats = 31) {
  std::vector<double> a(std::max<std::size_t>(bytes / sizeof(double), 1), 1.0);
  double sink = 0;
  const auto times = time_runs([&] {
    sink += streaming_read_once(a);
    do_not_optimize(sink);
  }, repeats, 3);
  return static_cast<double>(a.size() * sizeof(double)) / median(times);
}

#ifdef TEC_HEAT_AVX2_KERNELS
/// streaming_read_lanes with 32-byte loads: 8 accumulators of 4 doubles (x86-64, AVX2).
__attribute__((target("avx2"))) inline double streaming_read_lanes_avx2(const double* a, std::size_t n) {
  __m256d s[8];
  for (auto& v : s) v = _mm256_setzero_pd();
  std::size_t i = 0;
  for (; i + 32 <= n; i += 32)
    for (int j = 0; j < 8; ++j) s[j] = _mm256_add_pd(s[j], _mm256_loadu_pd(a + i + 4 * j));
  for (int j = 1; j < 8; ++j) s[0] = _mm256_add_pd(s[0], s[j]);
  double sum = tec::detail::heat_hsum_avx2(s[0]);
  for (; i < n; ++i) sum += a[i];
  return sum;
}
#endif

/// Sum of a[0..n) with 8 independent lanes (4 vectors of 2 doubles with g++/clang, plain
/// otherwise): a streaming read limited by the memory system rather than by the latency of
/// one or four addition chains (streaming_read_once above reaches ~45 GB/s here, this one ~70).
/// Where the CPU runs AVX2 (the kernels the spectral step picks by default), 32-byte loads
/// instead: the bound must be the fastest plain read this machine does, not the SSE2 one.
inline double streaming_read_lanes(const double* a, std::size_t n) {
#ifdef TEC_HEAT_AVX2_KERNELS
  if (tec::detail::heat_cpu_has_avx2()) {
    const double sum = streaming_read_lanes_avx2(a, n);
    do_not_optimize(sum);
    return sum;
  }
#endif
#if defined(__GNUC__)
  typedef double D2 __attribute__((vector_size(16)));
  D2 s0{}, s1{}, s2{}, s3{};
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    D2 x0, x1, x2, x3;
    std::memcpy(&x0, a + i, 16);
    std::memcpy(&x1, a + i + 2, 16);
    std::memcpy(&x2, a + i + 4, 16);
    std::memcpy(&x3, a + i + 6, 16);
    s0 += x0;
    s1 += x1;
    s2 += x2;
    s3 += x3;
  }
  const D2 t = (s0 + s1) + (s2 + s3);
  double sum = t[0] + t[1];
#else
  double sum = 0;
  std::size_t i = 0;
#endif
  for (; i < n; ++i) sum += a[i];
  do_not_optimize(sum);
  return sum;
}

/// A streaming-read probe on one and on two threads, for "fraction of the bandwidth" figures
/// of kernels that run on one or two threads. The buffer (`bytes`, sized like the data the
/// kernel reads, so caches play the same role) is cut into 8 blocks; the two-thread read uses
/// the same persistent worker team and block hand-out as the spectral heat step
/// (tec/spectral/detail/worker_team.hpp), so both see the same thread start and stop costs.
class StreamProbe {
 public:
  explicit StreamProbe(std::size_t bytes)
      : data_(std::max<std::size_t>(bytes / sizeof(double), 8), 1.0), team_(2, std::chrono::microseconds(200)) {}
  [[nodiscard]] std::size_t bytes() const { return data_.size() * sizeof(double); }
  /// Seconds for one read of the whole buffer on the calling thread.
  double read1() {
    const auto t0 = Clock::now();
    streaming_read_lanes(data_.data(), data_.size());
    return seconds_since(t0);
  }
  /// Seconds for one read of the whole buffer on two threads (8 blocks handed out).
  double read2() {
    tec::detail::TwoPhaseJob job;
    job.context = this;
    job.blocks = 8;
    job.phase1 = [](void* self, std::int64_t b) noexcept {
      auto& p = *static_cast<StreamProbe*>(self);
      const std::size_t n = p.data_.size(), per = (n + 7) / 8;
      const std::size_t lo = std::min(n, static_cast<std::size_t>(b) * per), hi = std::min(n, lo + per);
      p.partial_[static_cast<std::size_t>(b)] = streaming_read_lanes(p.data_.data() + lo, hi - lo);
    };
    const auto t0 = Clock::now();
    team_.run(job);
    return seconds_since(t0);
  }

 private:
  std::vector<double> data_;
  double partial_[8] = {};
  tec::detail::WorkerTeam team_;
};

/// The output folder from argv[1] (created), or a usage error.
inline std::filesystem::path output_dir(int argc, char** argv, const char* what) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cerr << "usage: " << argv[0] << " OUTPUT_DIR [options]\n" << what << "\n";
    std::exit(argc < 2 ? 2 : 0);
  }
  std::filesystem::path dir(argv[1]);
  std::filesystem::create_directories(dir);
  return dir;
}

/// A CSV file with a header row; rows are written as they come (a crash keeps the data).
class Csv {
 public:
  Csv(const std::filesystem::path& file, const std::vector<std::string>& columns) : out_(file) {
    if (!out_) throw std::runtime_error("cannot write " + file.string());
    for (std::size_t i = 0; i < columns.size(); ++i) out_ << (i ? "," : "") << columns[i];
    out_ << '\n';
  }
  template <class... T>
  void row(const T&... values) {
    std::size_t i = 0;
    ((out_ << (i++ ? "," : "") << values), ...);
    out_ << '\n';
    out_.flush();
  }

 private:
  std::ofstream out_;
};

/// Runs a gnuplot script twice, once per terminal: `<stem>.png` and `<stem>.svg` in `dir`.
/// `body` is the plotting part of the script (no terminal/output lines; data files named
/// relative to `dir`). gnuplot runs without a shell, in `dir` (tools::run_gnuplot): relative
/// folders and quotes in paths work. Returns false, with gnuplot's own message, if it is
/// missing or fails: the CSV is still there.
inline bool gnuplot(const std::filesystem::path& dir, const std::string& stem, const std::string& body) {
  bool ok = true;
  for (const std::string kind : {"png", "svg"}) {
    const std::string script = std::string(kind == "png" ? "set terminal pngcairo size 900,600 noenhanced\n"
                                                         : "set terminal svg size 900,600 noenhanced\n") +
                               "set output '" + stem + "." + kind + "'\n" + "set datafile separator ','\n" + body + "\n";
    const tools::PlotResult r = tools::run_gnuplot(dir, stem + "." + kind + ".gp", script, false);
    if (!r.ok) {
      std::cerr << "warning: no " << (dir / (stem + "." + kind)).string() << ": " << r.error << "\n";
      ok = false;
    }
  }
  return ok;
}

/// "2996,6070,9097" -> {2996, 6070, 9097} (for --sizes / --eigen style options).
inline std::vector<long> parse_long_list(const std::string& text) {
  std::vector<long> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stol(item));
  return out;
}

/// Fixed-point text for a table cell; a negative value (no reference known) prints "-".
inline std::string format_fixed(double v, int precision = 1) {
  if (v < 0) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(precision) << v;
  return os.str();
}

/// A progress line on stderr: "[3/12] what", redrawn in place on a terminal, one plain line
/// per call otherwise (a log gets no carriage returns).
inline void progress(std::size_t done, std::size_t total, const std::string& what) {
  static const bool tty = isatty(fileno(stderr)) != 0;
  if (tty) {
    std::cerr << "\r[" << done << "/" << total << "] " << what << "\033[K" << std::flush;
    if (done == total) std::cerr << '\n';
  } else {
    std::cerr << "[" << done << "/" << total << "] " << what << '\n' << std::flush;
  }
}

}  // namespace tec::bench
