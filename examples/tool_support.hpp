// What every command-line tool of tec shares (tec-explore, tec-clean, tec-demo and the
// benchmark binaries), with no dependency beyond the standard library and POSIX: the exit
// codes, strict number parsing whose errors name the option and the value, the stop request
// of SIGINT/SIGTERM, a progress display (a bar on a terminal, plain lines in a log), the
// output folder made only once the options are valid, and gnuplot run without a shell.
// Not a public header (examples and benchmarks only). The option parsing itself (CLI11) and
// summary.json (nlohmann-json) are in tool_cli.hpp. docs/cli.md documents all of it.
#pragma once

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace tec::tools {

// ---- exit codes (docs/cli.md, "Exit codes") -------------------------------------------------

inline constexpr int exit_success = 0;     ///< the run completed (tec-clean: clean or time limit reached)
inline constexpr int exit_failed_run = 1;  ///< the run ended in a safe stop (tec-clean: failed, e.g. no contact)
inline constexpr int exit_bad_input = 2;   ///< an option or an input file is unusable; nothing heavy was run
inline constexpr int exit_internal = 3;    ///< an unexpected error (a bug, out of memory, a failed write)
/// Interrupted by SIGINT (130) or SIGTERM (143): 128 + the signal, the shell's convention.
inline constexpr int exit_interrupted_base = 128;

/// The one-paragraph exit-code text every tool's --help ends with.
inline const char* exit_codes_help =
    "Exit codes: 0 success; 1 failed run (safe stop); 2 bad input (an option or a file; the message names it, "
    "nothing is written); 3 internal error; 130 interrupted by SIGINT (Ctrl-C), 143 by SIGTERM (the outputs so far "
    "and summary.json, marked \"interrupted\", are written). A second Ctrl-C kills at once.";

/// An option value or an input file that cannot be used: exit_bad_input, the message names
/// the option (or file) and the value.
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// ---- strict numbers -------------------------------------------------------------------------

inline std::string show(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

/// A finite number in [lo, hi] ((lo, hi] when `open_lo`) from the whole of `text`
/// (std::from_chars: no blanks, no "inf"/"nan"). Throws BadInput naming `what` and the text.
inline double real_in(const std::string& text, const std::string& what, double lo, double hi, bool open_lo = false) {
  const std::string range = (open_lo ? "(" : "[") + show(lo) + ", " + show(hi) + "]";
  double v = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end || !std::isfinite(v))
    throw BadInput(what + " expects a finite number in " + range + ", got '" + text + "'");
  if (v < lo || v > hi || (open_lo && v == lo)) throw BadInput(what + " = " + text + " is outside " + range);
  return v;
}

/// A whole number in [lo, hi] from the whole of `text` (no exponent, no fraction, no
/// overflow: "3e9" and "99999999999999999999" are errors, never a wrapped value).
template <class Int>
Int integer_in(const std::string& text, const std::string& what, Int lo, Int hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  Int v = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end)
    throw BadInput(what + " expects a whole number in " + range + ", got '" + text + "'");
  if (v < lo || v > hi) throw BadInput(what + " = " + text + " is outside " + range);
  return v;
}

inline std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t k = s.find(sep, start);
    out.push_back(s.substr(start, k == std::string::npos ? std::string::npos : k - start));
    if (k == std::string::npos) break;
    start = k + 1;
  }
  return out;
}

/// "a,b[,c]": between `min_count` and `names.size()` finite numbers, each in [lo, hi]; the
/// message names the option and the component (e.g. "--force-pid (KI)").
inline std::vector<double> reals_in(const std::string& text, const std::string& what, const std::vector<std::string>& names,
                                    std::size_t min_count, double lo, double hi) {
  const auto parts = split(text, ',');
  std::string form;
  for (std::size_t k = 0; k < names.size(); ++k) form += (k ? (k < min_count ? "," : "[,") : "") + names[k];
  for (std::size_t k = min_count; k < names.size(); ++k) form += "]";
  if (parts.size() < min_count || parts.size() > names.size())
    throw BadInput(what + " expects " + form + ", got '" + text + "'");
  std::vector<double> v;
  for (std::size_t k = 0; k < parts.size(); ++k) v.push_back(real_in(parts[k], what + " (" + names[k] + ")", lo, hi));
  return v;
}

// ---- the stop request (SIGINT, SIGTERM) ------------------------------------------------------

namespace detail {
inline volatile std::sig_atomic_t stop_signal = 0;  // written only by the handler
extern "C" inline void on_stop_signal(int sig) { stop_signal = sig; }
}  // namespace detail

/// Installs the SIGINT/SIGTERM handler: it only records the signal (async-signal-safe); the
/// tool checks `stop_requested()` in its loops, stops safely and writes its outputs. The
/// handler is one-shot (SA_RESETHAND): a second Ctrl-C kills the process at once.
inline void install_stop_handler() {
  struct sigaction sa {};
  sa.sa_handler = detail::on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND | SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}
[[nodiscard]] inline bool stop_requested() noexcept { return detail::stop_signal != 0; }
[[nodiscard]] inline int stop_signal() noexcept { return detail::stop_signal; }
[[nodiscard]] inline const char* stop_signal_name() noexcept {
  return detail::stop_signal == SIGINT ? "SIGINT" : detail::stop_signal == SIGTERM ? "SIGTERM" : "none";
}
/// 130 after SIGINT, 143 after SIGTERM.
[[nodiscard]] inline int interrupted_exit_code() noexcept { return exit_interrupted_base + int(detail::stop_signal); }

// ---- progress ---------------------------------------------------------------------------------

/// Progress of one long stage on stderr. On a terminal: one bar redrawn in place (at most 10
/// times a second) with the stage's name, the count, the elapsed time and an estimate of the
/// time left. Otherwise (a log, a pipe): a plain line at every tenth of the work, so a log
/// gets at most 11 lines per stage and no carriage returns.
class Progress {
 public:
  using Clock = std::chrono::steady_clock;
  Progress(std::string stage, double total, std::string unit, bool enabled = true)
      : stage_(std::move(stage)), unit_(std::move(unit)), total_(std::max(total, 1.0)), enabled_(enabled),
        tty_(isatty(fileno(stderr)) != 0), t0_(Clock::now()), last_draw_(t0_ - std::chrono::seconds(1)) {}
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ~Progress() { finish(); }

  [[nodiscard]] bool on_terminal() const noexcept { return tty_; }

  /// `done` units of `total` are done; `detail` is appended (e.g. "epsilon 0.42").
  void update(double done, const std::string& detail = {}) {
    if (!enabled_ || finished_) return;
    done_ = std::clamp(done, 0.0, total_);
    const auto now = Clock::now();
    if (tty_) {
      if (now - last_draw_ < std::chrono::milliseconds(100) && done_ < total_) return;
      last_draw_ = now;
      std::fprintf(stderr, "\r%s\033[K", line(true, detail).c_str());
      drawn_ = true;
    } else {
      const int tenth = static_cast<int>(10.0 * done_ / total_);
      if (tenth <= last_tenth_) return;
      last_tenth_ = tenth;
      std::fprintf(stderr, "%s\n", line(false, detail).c_str());
    }
    std::fflush(stderr);
  }
  /// Ends the stage (a newline after a bar); `note` (e.g. "interrupted") is printed with it.
  void finish(const std::string& note = {}) {
    if (!enabled_ || finished_) return;
    finished_ = true;
    if (tty_ && drawn_) std::fprintf(stderr, "\n");
    if (!note.empty()) std::fprintf(stderr, "%s: %s at %s\n", stage_.c_str(), note.c_str(), count_text().c_str());
    std::fflush(stderr);
  }

 private:
  [[nodiscard]] std::string count_text() const {
    char b[96];
    std::snprintf(b, sizeof b, "%.0f/%.0f %s", done_, total_, unit_.c_str());
    return b;
  }
  [[nodiscard]] std::string line(bool bar, const std::string& detail) const {
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0_).count();
    const double f = done_ / total_;
    std::string out = stage_ + " ";
    if (bar) {
      constexpr int width = 24;
      const int full = static_cast<int>(f * width);
      out += "[" + std::string(std::size_t(full), '#') + std::string(std::size_t(width - full), '-') + "] ";
    }
    char b[160];
    if (done_ > 0 && done_ < total_)
      std::snprintf(b, sizeof b, "%3.0f %% %s, %.*f s, about %.*f s left", 100 * f, count_text().c_str(), elapsed < 10 ? 1 : 0,
                    elapsed, elapsed < 10 ? 1 : 0, elapsed * (total_ - done_) / done_);
    else
      std::snprintf(b, sizeof b, "%3.0f %% %s, %.1f s", 100 * f, count_text().c_str(), elapsed);
    out += b;
    if (!detail.empty()) out += "; " + detail;
    return out;
  }

  std::string stage_, unit_;
  double total_, done_ = 0;
  bool enabled_, tty_, drawn_ = false, finished_ = false;
  int last_tenth_ = 0;
  Clock::time_point t0_, last_draw_;
};

// ---- the output folder --------------------------------------------------------------------

/// Makes the output folder (and its parents) and checks that a file can be written in it,
/// called once the options are valid and before any heavy work. Throws BadInput naming the
/// folder and the reason. `abandon()` removes the folders it made while they are still empty
/// (a run rejected later leaves nothing behind).
class OutputDir {
 public:
  explicit OutputDir(std::filesystem::path dir, const std::string& option = "--out") : dir_(std::move(dir)) {
    namespace fs = std::filesystem;
    std::error_code ec;
    for (fs::path p = fs::absolute(dir_, ec); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
      made_.push_back(p);
      if (p == p.parent_path()) break;
    }
    if (fs::exists(dir_, ec) && !fs::is_directory(dir_, ec))
      throw BadInput(option + " '" + dir_.string() + "' is not a folder");
    fs::create_directories(dir_, ec);
    if (ec) {
      made_.clear();
      throw BadInput(option + ": cannot create the output folder '" + dir_.string() + "': " + ec.message());
    }
    const fs::path probe = dir_ / ".tec-write-probe";
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) {
      const std::string why = std::strerror(errno);
      abandon();
      throw BadInput(option + ": cannot write in the output folder '" + dir_.string() + "': " + why);
    }
    ::close(fd);
    fs::remove(probe, ec);
  }
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return dir_; }
  /// Removes the folders this object created, innermost first, while they are empty.
  void abandon() noexcept {
    std::error_code ec;
    for (const auto& p : made_)
      if (std::filesystem::is_empty(p, ec)) std::filesystem::remove(p, ec);
    made_.clear();
  }

 private:
  std::filesystem::path dir_;
  std::vector<std::filesystem::path> made_;  // innermost first
};

// ---- gnuplot without a shell ----------------------------------------------------------------

/// What a gnuplot run gave: ok, or the reason (gnuplot's own message, or why it did not run).
struct PlotResult {
  bool ok = false;
  std::string error;
};

/// Runs `gnuplot SCRIPT` with `dir` as the working folder (fork/exec, no shell: paths with
/// quotes or spaces and relative folders work; the script names its files relative to `dir`).
/// The script is written to dir/script_name and left there (re-run it with `gnuplot` in that
/// folder) unless `keep_script` is false and gnuplot succeeded. Returns gnuplot's output
/// when it fails.
inline PlotResult run_gnuplot(const std::filesystem::path& dir, const std::string& script_name, const std::string& script,
                              bool keep_script = true) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path folder = fs::absolute(dir, ec);
  const fs::path file = folder / script_name;
  {
    std::ofstream gp(file);
    gp << script;
    if (!gp) return {false, "cannot write the gnuplot script " + file.string()};
  }
  int pipe_fd[2];
  if (::pipe(pipe_fd) != 0) return {false, std::string("pipe: ") + std::strerror(errno)};
  // Everything the child needs, prepared before fork (no allocation after it).
  const std::string folder_text = folder.string(), file_text = file.string();
  const char* argv[] = {"gnuplot", file_text.c_str(), nullptr};
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(pipe_fd[0]);
    ::close(pipe_fd[1]);
    return {false, std::string("fork: ") + std::strerror(errno)};
  }
  if (pid == 0) {
    ::dup2(pipe_fd[1], STDOUT_FILENO);
    ::dup2(pipe_fd[1], STDERR_FILENO);
    ::close(pipe_fd[0]);
    ::close(pipe_fd[1]);
    const int null_fd = ::open("/dev/null", O_RDONLY);
    if (null_fd >= 0) ::dup2(null_fd, STDIN_FILENO);
    if (::chdir(folder_text.c_str()) != 0) ::_exit(126);
    ::execvp("gnuplot", const_cast<char* const*>(argv));
    ::_exit(127);
  }
  ::close(pipe_fd[1]);
  std::string output;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(pipe_fd[0], buf, sizeof buf);
    if (n > 0) output.append(buf, std::size_t(n));
    else if (n < 0 && errno == EINTR) continue;
    else break;
  }
  ::close(pipe_fd[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (!keep_script && ok) fs::remove(file, ec);  // kept on failure: the message names it
  while (!output.empty() && (output.back() == '\n' || output.back() == ' ')) output.pop_back();
  if (ok) return {true, {}};
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127 && output.empty())
    return {false, "gnuplot is not on PATH (Debian: gnuplot-nox)"};
  if (WIFEXITED(status) && WEXITSTATUS(status) == 126 && output.empty())
    return {false, "cannot enter the folder " + folder_text};
  std::string why = WIFEXITED(status) ? "gnuplot exited with code " + std::to_string(WEXITSTATUS(status))
                                      : "gnuplot was killed by signal " + std::to_string(WTERMSIG(status));
  if (!output.empty()) why += ": " + output;
  return {false, why + " (script " + file_text + ")"};
}

}  // namespace tec::tools
