// libFuzzer harness for the tools' option parsing (built by scripts/fuzz cli with clang++ and
// -fsanitize=fuzzer,address,undefined; not part of the CMake build).
//
// What every tool parses with (examples/tool_cli.hpp over CLI11, the strict numbers of
// examples/tool_support.hpp), driven with an option table of every kind the tools declare:
// bounded reals (open and closed lower bound), counts of each integer type, words from a set,
// free text, custom lists (reals_in, integer lists), flags and flags that clear, and
// --config FILE. The first input byte picks the form: even, the rest is the command line
// (arguments split at '\n'); odd, the rest is the text of a config file given by --config,
// after which the remaining bytes after a NUL are more arguments.
//
// Cli::parse must return -1 (go on), 0 (--help, --version) or 2 (bad input); any exception
// that escapes it, a crash or a sanitizer report is a bug. After -1 every value must lie in
// its declared range, a word in its set, and options_json() must serialise.
#include "tool_cli.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <unistd.h>
#include <vector>

namespace {

[[noreturn]] void bug(const char* what) {
  std::fprintf(stderr, "cli_fuzz: %s\n", what);
  std::abort();
}

std::vector<std::string> split_lines(std::string_view s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size() && out.size() < 64) {
    const std::size_t k = s.find('\n', start);
    out.emplace_back(s.substr(start, k == std::string_view::npos ? std::string_view::npos : k - start));
    if (k == std::string_view::npos) break;
    start = k + 1;
  }
  return out;
}

// The config file: one per process, rewritten for every input.
const std::string& config_path() {
  static const std::string path = [] {
    char name[] = "/tmp/tec-cli-fuzz-XXXXXX";
    const int fd = mkstemp(name);
    if (fd < 0) bug("cannot make the config file");
    close(fd);
    return std::string(name);
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool with_config = (data[0] & 1) != 0;
  std::string_view rest(reinterpret_cast<const char*>(data) + 1, size - 1);

  std::vector<std::string> args{"tool"};
  if (with_config) {
    const std::size_t nul = rest.find('\0');
    const std::string_view file = rest.substr(0, nul);
    if (std::FILE* f = std::fopen(config_path().c_str(), "wb")) {
      std::fwrite(file.data(), 1, file.size(), f);
      std::fclose(f);
    } else {
      bug("cannot write the config file");
    }
    args.push_back("--config");
    args.push_back(config_path());
    if (nul != std::string_view::npos)
      for (auto& a : split_lines(rest.substr(nul + 1))) args.push_back(std::move(a));
  } else {
    for (auto& a : split_lines(rest)) args.push_back(std::move(a));
  }

  double force = 5, radius = 0.0075, alpha = 10;
  long steps = 500;
  int repeats = 9;
  unsigned long long seed = 1;
  std::string laplacian = "accurate", in;
  std::vector<double> at{0.45, 0.0};
  std::vector<long> sizes{2996, 6070};
  bool disk = false, transport = true;

  tec::tools::Cli cli("tool", "fuzzed option table");
  cli.group("numbers");
  cli.real("--force", force, "force", "N", 0, 29, true);
  cli.real("--radius", radius, "radius", "m", 0, 10, true);
  cli.real("--alpha", alpha, "alpha", "", 0, 1e6, true);
  cli.count<long>("--steps", steps, "ticks", 1, 10000000, "ticks");
  cli.count<int>("--repeats", repeats, "repeats", 7, 1000);
  cli.count<unsigned long long>("--seed", seed, "seed", 0, std::numeric_limits<unsigned long long>::max());
  cli.group("words and lists");
  cli.text("--laplacian", laplacian, "mode", {"accurate", "compat"}, "MODE");
  cli.text("--in", in, "file", {}, "FILE");
  cli.custom("--object-at", [&](const std::string& t) { at = tec::tools::reals_in(t, "--object-at", {"X", "Y"}, 2, -2, 2); },
             "position", "X,Y");
  cli.custom("--sizes", [&](const std::string& t) {
    std::vector<long> v;
    for (const auto& item : tec::tools::split(t, ',')) v.push_back(tec::tools::integer_in<long>(item, "--sizes", 100, 2000000));
    sizes = std::move(v); }, "sizes", "LIST");
  cli.flag("--disk", disk, "disk");
  cli.flag("--no-transport", transport, "no transport", false);

  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int code = cli.parse(static_cast<int>(args.size()), argv.data());
  if (code != -1 && code != 0 && code != tec::tools::exit_bad_input) bug("parse returned an undocumented code");
  if (code != -1) return 0;

  if (!(force > 0 && force <= 29)) bug("--force outside (0, 29]");
  if (!(radius > 0 && radius <= 10) || !(alpha > 0 && alpha <= 1e6)) bug("a real outside its range");
  if (steps < 1 || steps > 10000000 || repeats < 7 || repeats > 1000) bug("a count outside its range");
  if (laplacian != "accurate" && laplacian != "compat") bug("--laplacian outside its set");
  if (at.size() != 2 || !std::isfinite(at[0]) || !std::isfinite(at[1]) || std::abs(at[0]) > 2 || std::abs(at[1]) > 2)
    bug("--object-at outside its range");
  for (const long s : sizes)
    if (s < 100 || s > 2000000) bug("--sizes item outside its range");
  // as Summary::write serialises it (invalid UTF-8 in a value, e.g. a path, is replaced, not thrown)
  (void)cli.options_json().dump(2, ' ', false, tec::tools::Json::error_handler_t::replace);
  return 0;
}
