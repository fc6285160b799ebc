// The command-line conventions of tec's tools (docs/cli.md): options parsed by CLI11 with
// --help (defaults, units, ranges), --version and --config FILE; every number checked whole
// (tool_support.hpp), the error naming the option and the value; and summary.json, the
// machine-readable record of a run (inputs, options, versions, timings, the goal table).
// Needs Debian's libcli11-dev and nlohmann-json3-dev (the tools only, never the library).
#pragma once

#include "tool_support.hpp"

#include <tec/core/version.hpp>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <ctime>
#include <functional>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

namespace tec::tools {

using Json = nlohmann::json;

/// A tool's options: a CLI11 app with tec's conventions. Numbers are registered with their
/// range and unit (shown in --help) and parsed strictly when given (command line or --config).
class Cli {
 public:
  Cli(std::string tool, const std::string& description) : tool_(std::move(tool)), app_(description, tool_) {
    app_.set_version_flag("--version", tool_ + " " + tec::version_string + " (tec " + tec::version_string + ", CLI11 " +
                                           CLI11_VERSION + ")");
    app_.set_config("--config", "",
                    "read options from FILE (TOML or INI: one 'name = value' a line, the long name without '--'; "
                    "flags as 'name = true'); the command line wins over the file")
        ->type_name("FILE");
    app_.get_formatter()->column_width(32);
  }
  Cli(const Cli&) = delete;
  Cli& operator=(const Cli&) = delete;

  CLI::App& app() noexcept { return app_; }
  [[nodiscard]] const std::string& tool() const noexcept { return tool_; }

  /// The group the next options go into (a heading of --help).
  void group(std::string name) { group_ = std::move(name); }
  /// Text after the options in --help; the exit codes are appended.
  void footer(const std::string& text) { app_.footer(text + (text.empty() ? "" : "\n") + exit_codes_help); }

  /// A finite number in [lo, hi] ((lo, hi] with open_lo); `unit` is shown in --help.
  CLI::Option* real(const std::string& name, double& target, const std::string& help, const std::string& unit, double lo,
                    double hi, bool open_lo = false) {
    const std::string range = (open_lo ? "(" : "[") + show(lo) + ", " + show(hi) + "]";
    auto* o = app_.add_option_function<std::string>(
        name, [&target, name, lo, hi, open_lo](const std::string& s) { target = real_in(s, name, lo, hi, open_lo); },
        help + " [" + (unit.empty() ? "" : unit + "; ") + range + "]");
    return finish(o->type_name("X")->default_str(show(target)));
  }
  /// A whole number in [lo, hi].
  template <class Int>
  CLI::Option* count(const std::string& name, Int& target, const std::string& help, Int lo, Int hi,
                     const std::string& unit = "") {
    auto* o = app_.add_option_function<std::string>(
        name, [&target, name, lo, hi](const std::string& s) { target = integer_in<Int>(s, name, lo, hi); },
        help + " [" + (unit.empty() ? "" : unit + "; ") + "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]]");
    return finish(o->type_name("N")->default_str(std::to_string(target)));
  }
  /// Text; with `allowed`, one of those words (the message lists them).
  CLI::Option* text(const std::string& name, std::string& target, const std::string& help,
                    std::vector<std::string> allowed = {}, const std::string& type = "TEXT") {
    std::string list;
    for (std::size_t k = 0; k < allowed.size(); ++k) list += (k ? (k + 1 == allowed.size() ? " or " : ", ") : "") + allowed[k];
    auto* o = app_.add_option_function<std::string>(
        name,
        [&target, name, allowed, list](const std::string& s) {
          if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), s) == allowed.end())
            throw BadInput(name + " expects " + list + ", got '" + s + "'");
          target = s;
        },
        help + (allowed.empty() ? "" : " [" + list + "]"));
    return finish(o->type_name(type)->default_str(target));
  }
  /// Text handed to `parse` (which throws BadInput with its own message).
  CLI::Option* custom(const std::string& name, std::function<void(const std::string&)> parse, const std::string& help,
                      const std::string& type, const std::string& default_text = "") {
    auto* o = app_.add_option_function<std::string>(name, std::move(parse), help);
    return finish(o->type_name(type)->default_str(default_text));
  }
  /// A switch: sets `target` to `value` when given.
  CLI::Option* flag(const std::string& name, bool& target, const std::string& help, bool value = true) {
    auto* o = app_.add_flag_function(
        name, [&target, value](std::int64_t n) { if (n > 0) target = value; }, help);
    flags_.push_back(o);
    return finish(o);
  }

  /// Parses argv. Returns -1 to go on, or the exit code to return: 0 after --help/--version,
  /// exit_bad_input (message on stderr naming the option and the value) on any bad option.
  int parse(int argc, char** argv) {
    try {
      app_.parse(argc, argv);
      return -1;
    } catch (const CLI::CallForHelp& e) {
      return app_.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
      return app_.exit(e);
    } catch (const CLI::CallForVersion& e) {
      return app_.exit(e);
    } catch (const CLI::ParseError& e) {
      return bad_input(e.what());
    } catch (const BadInput& e) {
      return bad_input(e.what());
    } catch (const std::logic_error&) {
      // CLI11 2.1 converts a flag's value (--disk=x, "disk = x" in --config) with std::stoll,
      // which throws std::invalid_argument/out_of_range past its own error types (found by
      // tests/fuzz/cli_fuzz.cpp): name the flag and the value.
      for (const CLI::Option* o : flags_)
        for (const std::string& v : o->results()) {
          try {
            (void)CLI::detail::to_flag_value(v);
          } catch (const std::logic_error&) {
            return bad_input("--" + o->get_single_name() + " expects no value, or true, false, on, off, yes, no or a "
                             "whole number, got '" + v + "'");
          }
        }
      return bad_input("a flag's value is not true, false, on, off, yes, no or a whole number");
    }
  }
  /// Prints "<tool>: <problem>" and the --help hint; returns exit_bad_input.
  int bad_input(const std::string& problem) const {
    std::cerr << tool_ << ": " << problem << "\n(run " << tool_ << " --help for the options)\n";
    return exit_bad_input;
  }
  /// Was the option given (command line or --config)?
  [[nodiscard]] bool given(const std::string& name) const { return app_.get_option(name)->count() > 0; }

  /// Every option: {"name": {"value": text, "given": bool}} (the default's text when not given).
  [[nodiscard]] Json options_json() const {
    Json j = Json::object();
    for (const CLI::Option* o : app_.get_options()) {
      const std::string name = o->get_single_name();
      if (name == "help" || name == "version" || name == "config" || name.empty()) continue;
      Json entry;
      entry["given"] = o->count() > 0;
      if (std::find(flags_.begin(), flags_.end(), o) != flags_.end())
        entry["value"] = o->count() > 0;
      else if (o->count() > 0)
        entry["value"] = o->results().back();
      else
        entry["value"] = o->get_default_str();
      j[name] = entry;
    }
    return j;
  }

 private:
  CLI::Option* finish(CLI::Option* o) {
    if (!group_.empty()) o->group(group_);
    return o;
  }
  std::string tool_;
  CLI::App app_;
  std::string group_;
  std::vector<const CLI::Option*> flags_;
};

inline std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

/// summary.json: what a run was given and what it measured (docs/cli.md, "summary.json").
/// The tool fills "inputs", "timings_s", "goals" (one object per row of its goal table:
/// name, measured, target, unit) and "outputs"; `write` adds the status and the end time.
class Summary {
 public:
  Summary(const Cli& cli, int argc, char** argv) : t0_(std::chrono::steady_clock::now()) {
    j_["schema"] = "tec-summary/1";
    j_["tool"] = cli.tool();
    j_["status"] = "running";
    std::vector<std::string> args(argv, argv + argc);
    j_["command_line"] = args;
    j_["started_utc"] = utc_now();
    j_["versions"] = {{"tec", tec::version_string},
                      {"eigen", std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
                                    std::to_string(EIGEN_MINOR_VERSION)},
                      {"cli11", CLI11_VERSION},
                      {"nlohmann_json", std::to_string(NLOHMANN_JSON_VERSION_MAJOR) + "." +
                                            std::to_string(NLOHMANN_JSON_VERSION_MINOR) + "." +
                                            std::to_string(NLOHMANN_JSON_VERSION_PATCH)},
                      {"compiler", compiler()}};
    j_["options"] = cli.options_json();
    j_["inputs"] = Json::object();
    j_["timings_s"] = Json::object();
    j_["goals"] = Json::array();
    j_["outputs"] = Json::array();
  }
  Json& operator[](const char* key) { return j_[key]; }
  /// One row of the goal table; `target` is text ("<= 0.5 N") or empty for a diagnostic.
  void goal(const std::string& name, double measured, const std::string& unit, const std::string& target = "",
            Json pass = nullptr) {
    Json g = {{"name", name}, {"measured", std::isfinite(measured) ? Json(measured) : Json(nullptr)}, {"unit", unit}};
    g["target"] = target.empty() ? Json(nullptr) : Json(target);
    g["met"] = std::move(pass);
    j_["goals"].push_back(std::move(g));
  }
  void output(const std::string& file) { j_["outputs"].push_back(file); }

  /// Writes DIR/summary.json (through a temporary file, so a reader never sees half of it).
  /// `status`: "completed", "failed" or "interrupted". Returns the file's path.
  std::filesystem::path write(const std::filesystem::path& dir, const std::string& status, int exit_code) {
    j_["status"] = status;
    j_["exit_code"] = exit_code;
    if (status == "interrupted") j_["signal"] = stop_signal_name();
    j_["finished_utc"] = utc_now();
    j_["timings_s"]["wall"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const auto file = dir / "summary.json", tmp = dir / "summary.json.tmp";
    {
      std::ofstream f(tmp);
      f << j_.dump(2, ' ', false, Json::error_handler_t::replace) << '\n';
      if (!f) throw std::runtime_error("cannot write " + tmp.string());
    }
    std::filesystem::rename(tmp, file);
    return file;
  }

 private:
  static std::string compiler() {
#if defined(__clang__)
    return "clang " __clang_version__;
#elif defined(__GNUC__)
    return "gcc " __VERSION__;
#else
    return "unknown";
#endif
  }
  Json j_;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace tec::tools
