// Build-time benchmark (docs/build-time.md): compiles fixed user translation units
// (benchmarks/build_time/explore_user.cpp: PLY -> voxel filter -> Laplacian -> eigenbasis ->
// explorer, for double and float; control_user.cpp: the Panda chain and the impedance law)
// with the compiler tec was configured with, at -O2, twice each in the same run: header-only
// (the baseline) and with tec::compiled (-DTEC_COMPILED=1, linked against the library).
// Each build compiles and links one executable; the figure is the child's CPU time (user +
// system, getrusage of the compiler driver and everything it ran) and its peak memory.
//
// With --reference-include DIR (the include/ tree of an earlier tec, e.g. from
// `git archive <commit> include`), each TU is also compiled header-only against that tree in
// the same run, and every row gets its ratio to that reference ("x reference").
//
// usage: build_time OUT [--repeat N] [--syntax-only] [--reference-include DIR]
//        -> build_time.csv
#include "bench_cli.hpp"
#include "build_time_config.hpp"  // generated: compiler, include flags, the library's path

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Usage {
  double cpu_seconds = 0;
  double peak_mb = 0;
};

std::vector<std::string> split(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> out;
  for (std::string word; in >> word;) out.push_back(word);
  return out;
}

// Runs the command, waits, and returns the child's CPU time and peak resident memory.
Usage run(const std::vector<std::string>& command) {
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("build_time: fork failed");
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : command) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    std::perror(argv[0]);
    _exit(127);
  }
  int status = 0;
  rusage ru{};
  if (wait4(pid, &status, 0, &ru) != pid) throw std::runtime_error("build_time: wait4 failed");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string line;
    for (const auto& a : command) line += a + " ";
    throw std::runtime_error("build_time: the compiler failed: " + line);
  }
  Usage u;
  u.cpu_seconds = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  u.peak_mb = double(ru.ru_maxrss) / 1024.0;  // KiB on Linux (largest child)
  return u;
}

}  // namespace

int main(int argc, char** argv) try {
  int repeat = 1;
  bool syntax_only = false;
  std::string reference;
  tec::bench::BenchCli cli("build_time", "Compiles the fixed user TUs (benchmarks/build_time/) header-only and with "
                                         "tec::compiled at -O2 and reports the compiler's CPU seconds and peak memory; "
                                         "writes build_time.csv into OUT.");
  cli.count("--repeat", repeat, "builds per case (the median is reported)", 1, 100);
  cli.flag("--syntax-only", syntax_only, "-fsyntax-only instead of compiling and linking (no code generation)");
  cli.custom(
      "--reference-include",
      [&reference](const std::string& d) {
        if (!std::filesystem::exists(std::filesystem::path(d) / "tec" / "tec.hpp"))
          throw tec::tools::BadInput("--reference-include '" + d + "' has no tec/tec.hpp");
        reference = d;
      },
      "also compile each TU header-only against DIR (an earlier tec's include/)", "DIR");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  const auto dir = cli.dir();
  const std::string sources = TEC_BUILD_TIME_SOURCES;
  enum class Variant { reference, header_only, compiled };
  struct Case {
    std::string tu;
    Variant variant;
  };
  std::vector<Case> cases;
  for (const char* tu : {"explore_user", "control_user"}) {
    if (!reference.empty()) cases.push_back({tu, Variant::reference});
    cases.push_back({tu, Variant::header_only});
    cases.push_back({tu, Variant::compiled});
  }
  const auto name = [](Variant v) {
    return v == Variant::reference ? "reference" : v == Variant::compiled ? "compiled" : "header_only";
  };
  tec::bench::Csv csv(dir / "build_time.csv",
                      {"tu", "variant", "mode", "cpu_s", "peak_mb", "ratio_to_header_only", "ratio_to_reference"});
  std::cout << "Build time of user TUs (" << TEC_BUILD_TIME_CXX << ", -O2 -std=c++20, "
            << (syntax_only ? "syntax only" : "compile + link") << ", median of " << repeat << ")\n";
  std::cout << std::left << std::setw(16) << "TU" << std::setw(14) << "variant" << std::right << std::setw(10) << "CPU s"
            << std::setw(10) << "peak MB" << std::setw(15) << "x header-only" << std::setw(13) << "x reference"
            << "\n";
  if (!reference.empty()) std::cout << "reference: header-only against " << reference << "\n";
  double header_only = 0, ref = 0;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const auto& k = cases[c];
    const bool compiled = k.variant == Variant::compiled;
    tec::bench::progress(c, cases.size(), k.tu + " " + name(k.variant));
    std::vector<std::string> cmd = {TEC_BUILD_TIME_CXX, "-std=c++20", "-O2", "-DNDEBUG"};
    cmd.push_back("-I" + (k.variant == Variant::reference ? reference : std::string(TEC_BUILD_TIME_TEC_INCLUDE)));
    for (const auto& f : split(TEC_BUILD_TIME_INCLUDES)) cmd.push_back(f);
    if (compiled) cmd.push_back("-DTEC_COMPILED=1");
    cmd.push_back(sources + "/" + k.tu + ".cpp");
    const std::string exe = (dir / (k.tu + "_" + name(k.variant))).string();
    if (syntax_only) {
      cmd.push_back("-fsyntax-only");
    } else {
      cmd.insert(cmd.end(), {"-o", exe});
      if (compiled) cmd.push_back(TEC_BUILD_TIME_LIBRARY);
      cmd.push_back("-pthread");
    }
    std::vector<double> cpu, mem;
    for (int r = 0; r < repeat; ++r) {
      const Usage u = run(cmd);
      cpu.push_back(u.cpu_seconds);
      mem.push_back(u.peak_mb);
    }
    const double t = tec::bench::median(cpu), m = tec::bench::median(mem);
    if (k.variant == Variant::reference) ref = t;
    if (k.variant == Variant::header_only) header_only = t;
    // Each TU's rows come reference, header-only, compiled: the ratios use this TU's own.
    const double ratio = k.variant == Variant::reference ? 0.0 : t / header_only;
    const double ratio_ref = reference.empty() ? 0.0 : t / ref;
    csv.row(k.tu, name(k.variant), syntax_only ? "syntax_only" : "compile_link", t, m, ratio, ratio_ref);
    std::cout << std::left << std::setw(16) << k.tu << std::setw(14) << name(k.variant) << std::right << std::fixed
              << std::setprecision(1) << std::setw(10) << t << std::setw(10) << m << std::setprecision(3);
    if (k.variant == Variant::reference) std::cout << std::setw(15) << "-";
    else std::cout << std::setw(15) << ratio;
    if (reference.empty()) std::cout << std::setw(13) << "-" << "\n";
    else std::cout << std::setw(13) << ratio_ref << "\n";
  }
  tec::bench::progress(cases.size(), cases.size(), "done");
  return 0;
} catch (const std::exception& e) {
  std::cerr << e.what() << "\n";
  return 1;
}
