// The benchmarks' command line: the same conventions as tec's tools (docs/cli.md: CLI11,
// --help with defaults, units and ranges, --version, --config FILE, an error that names the
// option and the value, exit code 2 for bad input), plus the output folder every benchmark
// takes as its first argument.
#pragma once

#include "bench_util.hpp"
#include "tool_cli.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace tec::bench {

class BenchCli : public tec::tools::Cli {
 public:
  BenchCli(const std::string& name, const std::string& what) : Cli(name, what) {
    app().add_option("OUT", out_, "output folder (created when the options are valid)")->required()->type_name("DIR");
    app().footer("Exit codes: 0 success; 2 bad input (an option or the output folder; the message names it); "
                 "1 or 3 a failed run or an internal error (the message says which).");
  }

  /// "a,b,...": whole numbers, each in [lo, hi]; the message names the option and the item.
  CLI::Option* counts(const std::string& name, std::vector<long>& target, const std::string& help, long lo, long hi) {
    std::string shown;
    for (std::size_t k = 0; k < target.size(); ++k) {  // appended, not "," + s: GCC 12's -Wrestrict false positive
      if (k) shown += ',';
      shown += std::to_string(target[k]);
    }
    return custom(
        name,
        [&target, name, lo, hi](const std::string& s) {
          std::vector<long> v;
          for (const auto& item : tec::tools::split(s, ',')) v.push_back(tec::tools::integer_in<long>(item, name, lo, hi));
          target = std::move(v);
        },
        help + " [comma-separated, each in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]]", "LIST", shown);
  }

  /// Parses argv, then (unless `make_out` is false: the tool checks more first and calls
  /// make_folder() itself) creates OUT. Returns -1 to go on, or the exit code to return (0
  /// after --help/--version, 2 for a bad option or an output folder that cannot be created).
  int parse(int argc, char** argv, bool make_out = true) {
    const int rc = Cli::parse(argc, argv);
    if (rc >= 0 || !make_out) return rc;
    return make_folder();
  }
  /// Creates OUT: -1 when it exists now, else 2 with the system's reason.
  int make_folder() const {
    std::error_code ec;
    std::filesystem::create_directories(out_, ec);
    if (ec || !std::filesystem::is_directory(out_))
      return bad_input("cannot create the output folder '" + out_ + "': " + (ec ? ec.message() : "not a folder"));
    return -1;
  }

  [[nodiscard]] std::filesystem::path dir() const { return out_; }

 private:
  std::string out_;
};

}  // namespace tec::bench
