// tec-explore: the paper's surface exploration (§III-A, §IV-A) on any PLY point cloud, as a
// kinematic simulation. Writes the agents' trajectory (PLY and CSV), the final potential and
// coverage as coloured PLYs, ε(t) as CSV and a picture (gnuplot); with --starts/--seeds, many
// runs on one Laplacian and eigenbasis and a summary over them. Run `tec-explore --help`.

#include "explore_common.hpp"
#include "view_common.hpp"

#include <tec/cloud/cloud.hpp>
#include <tec/ergodic/ergodic.hpp>
#include <tec/spectral/spectral.hpp>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

namespace {

const char* help_text =
    "tec-explore: tactile ergodic surface exploration (Bilaloglu, Loew & Calinon) on a point cloud.\n"
    "\n"
    "usage: tec-explore --in CLOUD.ply --out DIR [options]\n"
    "\n"
    "Lengths are in metres (after --scale) unless said otherwise. Every number is checked: a value\n"
    "that is not a number, not finite, out of range or (for counts) not a whole number is an error.\n"
    "\n"
    "Input and target (the exploration target p, Eq. 1; normalised to sum 1):\n"
    "  --in FILE          PLY point cloud (ascii or binary; colours used by --target rules)\n"
    "  --scale S          multiply coordinates by S to get metres (default 1; 0.001 for mm)\n"
    "  --voxel LEAF       voxel-grid filter of edge LEAF metres before anything else (one point per\n"
    "                     occupied voxel at its centroid; the paper: 0.003). The target rule is\n"
    "                     evaluated on the raw points and averaged per voxel, so a thin drawn line\n"
    "                     survives the averaging of its colours. Without --voxel a warning is printed\n"
    "                     when the spacing h is below 1.5 mm (the method is tuned for about 3 mm).\n"
    "  --target RULE      where p > 0 (default red):\n"
    "                       red            pure red points (red = 255, green = blue = 0; the authors' rule)\n"
    "                       reddish:R:O    red >= R and green, blue <= O (e.g. reddish:200:80)\n"
    "                       hue:H0:H1      hue in [H0, H1] degrees, saturation >= 0.5, value >= 0.2\n"
    "                       field:NAME     a per-point PLY property (values >= 0) as p\n"
    "                       mask:FILE.pgm  a grey image painted by spherical texture mapping\n"
    "                       planar:FILE.pgm  the same by planar projection along z\n"
    "                       all            the whole surface (uniform coverage)\n"
    "                     The target must hold at least one footprint's worth of points,\n"
    "                     pi r_a^2 / h^2 (the points under a disk of radius r_a at one point per h^2).\n"
    "Spectral diffusion (Eqs. 19-21):\n"
    "  --nk K             number of Laplacian eigenpairs nK (default 100; the paper: 25..300)\n"
    "  --alpha A          diffusion coefficient, time step dt = A h^2, h the point spacing\n"
    "                     (default 10; small = local, large = global exploration)\n"
    "  --laplacian MODE   accurate (default) or compat (robust_laplacian's construction, which the\n"
    "                     authors use)\n"
    "  --neighbors K      neighbours of the robust point-cloud Laplacian (default 40, the authors')\n"
    "Agents (Eq. 6, Table II):\n"
    "  --agents N         number of agents sharing one coverage field (Eq. 3; default 1)\n"
    "  --radius R         agent footprint radius r_a in metres (default 0.0075; the paper: 7.5 mm\n"
    "                     cup/bunny, 15 mm plate)\n"
    "  --disk             flat disk footprint of radius r_a, a flat pad (the default: the authors'\n"
    "                     code's kernel; with it no start of the scan set stalls, docs/exploration.md)\n"
    "  --gaussian         the paper's Gaussian footprint phi(r) = exp(-(S r / r_a)^2) (Eq. 30)\n"
    "  --sharpness S      S of the Gaussian footprint (default 1: eps = 1/r_a; selects --gaussian)\n"
    "  --vmax V           speed limit per tick in metres (default 0.003, one voxel)\n"
    "  --amax A           acceleration limit per tick^2 in metres (default 0.003)\n"
    "                     (benchmarks/exploration_sweep takes --vmax and --amax in millimetres)\n"
    "  --unit-gradient    drive a = a_max grad u/|grad u| (the authors' code; the default)\n"
    "  --raw-gradient     Eq. 6 as printed: a = clip(grad u, a_max)\n"
    "Potential (docs/exploration.md, \"Real scans\"):\n"
    "  --accumulating     the authors' loop: u <- Phi e^(-lambda dt) Phi^T M u + s each tick (Eq. 19)\n"
    "                     instead of Eq. 4's screened potential u = Phi (1 + kappa lambda)^-1 Phi^T M s\n"
    "  --screening N      kappa = N dt for the screened potential (default 10)\n"
    "  --leash D          pull the agent back to D metres from the cloud past a torn edge and mirror\n"
    "                     its velocity (default 0.004; 0 = off, the paper's loop)\n"
    "  --no-transport     keep the raw 3-D velocity after the re-projection onto the surface (the\n"
    "                     behaviour before the trapping fix, docs/exploration.md; for comparison)\n"
    "  --first-order      first-order agents (velocity = clipped gradient) instead of Eq. 6\n"
    "  --nn N             neighbours nN of the tangent-space and gradient fits (default 20, 3..64)\n"
    "  --nj N             at most nJ points under a footprint (default 500)\n"
    "Starts and runs:\n"
    "  --seed S           seed of the agents' random start points (default 1)\n"
    "  --start-index I    agent 0 starts at point I of the cloud as explored (after --voxel)\n"
    "  --start x,y,z      agent 0 starts at the cloud point nearest to (x, y, z), given in the PLY's\n"
    "                     units (multiplied by --scale like the cloud); the point is reported\n"
    "                     (other agents start at the seeded random points; the start index of every\n"
    "                     agent is always printed)\n"
    "  --starts N         N runs with the seeds S, S+1, ..., S+N-1 (S = --seed)\n"
    "  --seeds a,b,...    one run per listed seed; a run with seed s is the run `--seed s` makes alone.\n"
    "                     All runs share one Laplacian and eigenbasis; each writes into DIR/seed_<s>/,\n"
    "                     and DIR/runs.csv and DIR/summary.csv gather them (see Output)\n"
    "  --steps N          ticks to simulate (default 500)\n"
    "Output (DIR is created):\n"
    "  trajectory.csv     one row per agent per tick: tick,agent,x,y,z,nx,ny,nz: the position x'_a\n"
    "                     where the footprint was applied at that tick (on the surface, Eq. 27, in\n"
    "                     metres) and the unit surface normal there (Eq. 28); ticks 1..N\n"
    "  trajectory.ply     the same positions, coloured by time, fields tick and agent\n"
    "  epsilon.csv        tick,epsilon,untouched_fraction for ticks 0..N: epsilon of Eq. 48\n"
    "                     (normalised, 1 before any coverage) and the share of the target p on\n"
    "                     points no footprint has reached yet (for a 0/1 target: the fraction of\n"
    "                     target points never touched)\n"
    "  heat.ply, coverage.ply, target.ply, exploration.png   final potential, coverage, target\n"
    "  view.html          the run in 3-D in any browser (offline, one file): the cloud coloured by\n"
    "                     target, heat, coverage, source or eigenvectors, replayed over time (fields\n"
    "                     every 10 ticks), the paths and normal lines, epsilon(t), the parameters\n"
    "  runs.csv           (--starts/--seeds) seed,start_index,tick,epsilon,untouched_fraction at the\n"
    "                     ticks 100, 200, 300, 500 (those <= N) and N\n"
    "  summary.csv        (--starts/--seeds) tick,runs,epsilon_mean,epsilon_std,untouched_mean,\n"
    "                     untouched_std at those ticks (std: sample standard deviation, n - 1)\n"
    "  --help             this text\n"
    "\n"
    "Exit codes: 0 done, 2 bad input (the message names the option or the file), 1 other errors.\n";

[[noreturn]] void fail(const std::string& problem) {
  std::cerr << "tec-explore: " << problem << "\n(run tec-explore --help for the options)\n";
  std::exit(2);
}

std::vector<std::string> split(const std::string& s, char sep) {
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

// ---- strict numbers: the whole text, finite, in range; the message names the option ------

std::string show(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

/// A finite number in [lo, hi] ((lo, hi] when `open_lo`). std::from_chars: no leading
/// blanks, no "inf"/"nan" accepted as numbers, the whole text must be used.
double real_in(const std::string& text, const std::string& what, double lo, double hi, bool open_lo = false) {
  const std::string range = (open_lo ? "(" : "[") + show(lo) + ", " + show(hi) + "]";
  double v = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end || !std::isfinite(v))
    fail(what + " expects a finite number in " + range + ", got '" + text + "'");
  if (v < lo || v > hi || (open_lo && v == lo)) fail(what + " = " + text + " is outside " + range);
  return v;
}

/// A whole number in [lo, hi] (no exponent, no fraction, no overflow).
template <class Int>
Int integer_in(const std::string& text, const std::string& what, Int lo, Int hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  Int v = 0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end)
    fail(what + " expects a whole number in " + range + ", got '" + text + "'");
  if (v < lo || v > hi) fail(what + " = " + text + " is outside " + range);
  return v;
}

Eigen::Vector3d point_in(const std::string& text, const std::string& what) {
  const auto parts = split(text, ',');
  if (parts.size() != 3) fail(what + " expects x,y,z (three numbers separated by commas), got '" + text + "'");
  Eigen::Vector3d x;
  for (int k = 0; k < 3; ++k)
    x[k] = real_in(parts[std::size_t(k)], what + " (" + "xyz"[k] + ")", -1e12, 1e12);
  return x;
}

// ---- the target -------------------------------------------------------------------------

Eigen::VectorXd make_target(const tec::PointCloud<double>& cloud, const std::string& rule, const std::string& in) {
  const auto parts = split(rule, ':');
  const std::string& kind = parts[0];
  auto need_colors = [&] {
    if (!cloud.has_colors()) fail("--target " + rule + " needs colours, and '" + in + "' has none");
  };
  if (kind == "red" && parts.size() == 1) {
    need_colors();
    return tec::target_from_colors(cloud, tec::rules::pure_red());
  }
  if (kind == "reddish" && parts.size() == 3) {
    need_colors();
    const auto r = integer_in<int>(parts[1], "--target reddish:R", 0, 255);
    const auto o = integer_in<int>(parts[2], "--target reddish:O", 0, 255);
    return tec::target_from_colors(cloud, tec::rules::reddish(std::uint8_t(r), std::uint8_t(o)));
  }
  if (kind == "hue" && parts.size() == 3) {
    need_colors();
    return tec::target_from_colors(cloud, tec::rules::hue_range(float(real_in(parts[1], "--target hue:H0", 0, 360)),
                                                                float(real_in(parts[2], "--target hue:H1", 0, 360))));
  }
  if (kind == "field" && parts.size() == 2) {
    const auto* f = cloud.field(parts[1]);
    if (!f) fail("--target field:" + parts[1] + ": '" + in + "' has no property '" + parts[1] + "'");
    return f->values;
  }
  if ((kind == "mask" || kind == "planar") && parts.size() == 2) {
    const tec::GreyImage mask = tec::read_pgm(parts[1]);
    return kind == "mask" ? tec::spherical_target(cloud, mask) : tec::planar_target(cloud, mask);
  }
  if (kind == "all" && parts.size() == 1) return Eigen::VectorXd::Ones(cloud.size());
  fail("unknown --target rule '" + rule + "'");
}

// ---- the settings against the cloud ---------------------------------------------------------

/// What `check_settings` judges: the cloud as explored and the chosen parameters.
struct Settings {
  std::string in, rule;
  double h = 0;            ///< point spacing (mean distance to the 3 nearest other points)
  double radius = 0;       ///< r_a
  double alpha = 0;        ///< dt = alpha h^2
  long nk = 0;             ///< eigenpairs
  long points = 0;         ///< points of the cloud as explored
  long target_points = 0;  ///< points with p > 0
  bool accumulating = false;  ///< the authors' potential instead of Eq. 4's
  double screening = 10;      ///< kappa = screening dt
  [[nodiscard]] double footprint_points() const {
    // points under one footprint: a disk of radius r_a at one point per h² (a square grid
    // of spacing h has h = its spacing; voxel-filtered scans are close to that)
    return std::numbers::pi * radius * radius / (h * h);
  }
};

/// Checks the settings against the cloud: errors (exit 2) where the run cannot mean
/// anything, warnings where it is outside what the method was tuned for. The place for the
/// parameter guide's checks (r_a, alpha, nK against h and the target's size).
void check_settings(const Settings& s) {
  const double under_footprint = s.footprint_points();
  if (double(s.target_points) < under_footprint)
    fail("the target of '" + s.in + "' (--target " + s.rule + ") has " + std::to_string(s.target_points) +
         " points, fewer than one footprint holds: pi r_a^2 / h^2 = " + show(under_footprint) + " at r_a = " +
         show(1e3 * s.radius) + " mm, h = " + show(1e3 * s.h) +
         " mm. Use a smaller --radius, a finer cloud, or a larger target");
  if (s.radius < s.h)
    std::fprintf(stderr, "warning: --radius %.4g m is below the point spacing h = %.4g m: a footprint covers at most a few points\n",
                 s.radius, s.h);
  else if (s.radius < 2 * s.h)
    std::fprintf(stderr, "warning: --radius %.4g m is below 2 h = %.4g m: the guide wants r_a >= 2 h (>= 12 points under a footprint)\n",
                 s.radius, 2 * s.h);
  // The parameter guide (docs/exploration.md, "Choosing r_a, alpha and nK").
  const double diffusion_length = std::sqrt(s.alpha) * s.h;  // sqrt(dt), one tick's spread
  if (s.accumulating && diffusion_length > s.radius)
    std::fprintf(stderr,
                 "warning: --accumulating with sqrt(dt) = sqrt(alpha) h = %.3g mm above r_a = %.3g mm: the diffused heat of a "
                 "ring of uncovered target peaks at its covered centre and the agent circles there; use alpha <= "
                 "(r_a/h)^2 = %.3g or the screened potential\n",
                 1e3 * diffusion_length, 1e3 * s.radius, (s.radius / s.h) * (s.radius / s.h));
  const double reach = std::sqrt(s.screening * s.alpha) * s.h;  // the screening length sqrt(kappa)
  if (!s.accumulating && reach < 2 * s.radius)
    std::fprintf(stderr,
                 "warning: the screened potential reaches sqrt(N alpha) h = %.3g mm, less than 2 r_a = %.3g mm: an agent "
                 "farther than a few reaches from the target feels almost no pull; raise --screening or --alpha\n",
                 1e3 * reach, 2e3 * s.radius);
}

/// The eigenbasis half of the guide: the shortest wavelength nK pairs resolve, 2 pi /
/// sqrt(lambda_nK), against the footprint (details narrower than it cannot be followed).
void check_basis(const Settings& s, double lambda_max) {
  const double wavelength = 2 * std::numbers::pi / std::sqrt(lambda_max);
  if (wavelength > 4 * s.radius)
    std::fprintf(stderr,
                 "warning: nK = %ld resolves wavelengths down to %.3g mm only, more than 4 r_a = %.3g mm: the target's "
                 "detail is blurred; the guide wants nK of about 2.5 area / (pi r_a^2)\n",
                 s.nk, 1e3 * wavelength, 4e3 * s.radius);
}

// ---- many runs -----------------------------------------------------------------------------

double mean(const std::vector<double>& v) {
  double s = 0;
  for (const double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}
double sample_std(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = mean(v);
  double s = 0;
  for (const double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size() - 1));
}

/// One run's numbers at the report ticks.
struct RunSummary {
  unsigned long long seed = 0;
  tec::Index start = 0;
  std::vector<double> epsilon, untouched;  // per report tick
};

}  // namespace

int main(int argc, char** argv) try {
  std::string in, out, rule = "red", laplacian = "accurate";
  double scale = 1, alpha = 10, radius = 0.0075, sharpness = 1, vmax = 0.003, amax = 0.003, voxel = 0;
  long nk = 100, neighbors = 40, agents = 1, nn = 20, nj = 500, steps = 500;
  unsigned long long seed = 1;
  long n_starts = 0;  // --starts N
  std::vector<unsigned long long> seeds;  // --seeds
  std::optional<long long> start_index;
  std::optional<Eigen::Vector3d> start_point;
  bool disk = true, first_order = false, unit = true, transport = true, sharpness_set = false, accumulating = false;
  double screening = 10, leash = 0.004;
  bool disk_flag = false, gaussian_flag = false;
  constexpr double huge = 1e6;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail(a + " needs a value");
      return argv[++i];
    };
    auto positive = [&](double hi) { return real_in(value(), a, 0.0, hi, true); };
    auto count = [&](long lo, long hi) { return integer_in<long>(value(), a, lo, hi); };
    if (a == "--help" || a == "-h") {
      std::cout << help_text;
      return 0;
    } else if (a == "--in") in = value();
    else if (a == "--out") out = value();
    else if (a == "--target") rule = value();
    else if (a == "--scale") scale = positive(huge);
    else if (a == "--voxel") voxel = positive(10.0);
    else if (a == "--nk") nk = count(2, 100000);
    else if (a == "--alpha") alpha = positive(huge);
    else if (a == "--laplacian") {
      laplacian = value();
      if (laplacian != "accurate" && laplacian != "compat")
        fail("--laplacian expects accurate or compat, got '" + laplacian + "'");
    } else if (a == "--neighbors") neighbors = count(3, 1000);
    else if (a == "--agents") agents = count(1, 10000);
    else if (a == "--radius") radius = positive(10.0);
    else if (a == "--sharpness") {
      sharpness = positive(100.0);
      sharpness_set = true;
    } else if (a == "--disk") disk_flag = true;
    else if (a == "--gaussian") gaussian_flag = true;
    else if (a == "--raw-gradient") unit = false;
    else if (a == "--accumulating") accumulating = true;
    else if (a == "--screening") screening = positive(1e6);
    else if (a == "--leash") leash = real_in(value(), a, 0.0, 1.0, false);
    else if (a == "--vmax") vmax = positive(10.0);
    else if (a == "--amax") amax = positive(10.0);
    else if (a == "--unit-gradient") unit = true;
    else if (a == "--no-transport") transport = false;
    else if (a == "--first-order") first_order = true;
    else if (a == "--nn") nn = count(3, long(tec::max_gradient_neighbours));
    else if (a == "--nj") nj = count(3, 10000000);
    else if (a == "--steps") steps = count(1, 10000000);
    else if (a == "--seed") seed = integer_in<unsigned long long>(value(), a, 0, std::numeric_limits<unsigned long long>::max());
    else if (a == "--starts") n_starts = count(1, 100000);
    else if (a == "--seeds") {
      seeds.clear();
      for (const auto& s : split(value(), ','))
        seeds.push_back(integer_in<unsigned long long>(s, "--seeds (each seed)", 0, std::numeric_limits<unsigned long long>::max()));
      for (std::size_t k = 0; k < seeds.size(); ++k)
        for (std::size_t j = 0; j < k; ++j)
          if (seeds[j] == seeds[k]) fail("--seeds lists the seed " + std::to_string(seeds[k]) + " twice");
    } else if (a == "--start-index") start_index = integer_in<long long>(value(), a, 0, std::numeric_limits<long long>::max());
    else if (a == "--start") start_point = point_in(value(), a);
    else fail("unknown option '" + a + "'");
  }
  if (in.empty()) fail("--in CLOUD.ply is required");
  if (out.empty()) fail("--out DIR is required");
  if (disk_flag && sharpness_set) fail("--sharpness shapes the Gaussian footprint; it does not apply with --disk");
  if (disk_flag && gaussian_flag) fail("--disk and --gaussian exclude each other");
  disk = !(gaussian_flag || sharpness_set);
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--raw-gradient")
      for (int j = 1; j < argc; ++j)
        if (std::string(argv[j]) == "--unit-gradient") fail("--raw-gradient and --unit-gradient exclude each other");
  if (nj < nn) fail("--nj " + std::to_string(nj) + " must be at least --nn " + std::to_string(nn));
  if (start_index && start_point) fail("--start-index and --start both set agent 0's start: give one");
  if (n_starts > 0 && !seeds.empty()) fail("--starts and --seeds both choose the runs: give one");
  const bool study = n_starts > 0 || !seeds.empty();
  if (study && (start_index || start_point))
    fail("--start/--start-index fix agent 0's start, --starts/--seeds vary it: give one or the other");
  if (n_starts > 0) {
    if (seed > std::numeric_limits<unsigned long long>::max() - static_cast<unsigned long long>(n_starts))
      fail("--seed " + std::to_string(seed) + " + --starts " + std::to_string(n_starts) + " overflows the seed");
    for (long k = 0; k < n_starts; ++k) seeds.push_back(seed + static_cast<unsigned long long>(k));
  }
  if (seeds.empty()) seeds.push_back(seed);

  using clock = std::chrono::steady_clock;
  auto t0 = clock::now();
  auto since = [&] { return std::chrono::duration<double>(clock::now() - t0).count(); };

  // ---- the cloud: read, scale, target on the raw points, voxel filter ----------------------
  tec::PlyReadOptions read_options;
  read_options.read_extra_fields = true;  // for --target field:NAME
  tec::PointCloud<double> cloud;
  try {
    cloud = tec::read_ply<double>(in, nullptr, read_options);
  } catch (const tec::Error& e) {
    fail("cannot read '" + in + "': " + e.what());
  }
  cloud.positions *= scale;
  Eigen::VectorXd p = make_target(cloud, rule, in);
  for (tec::Index i = 0; i < p.size(); ++i)
    if (!(p[i] >= 0) || !std::isfinite(p[i]))
      fail("the target from --target " + rule + " is negative or not finite at point " + std::to_string(i) + " of '" + in + "'");
  if (!((p.array() > 0).count() > 0))
    fail("'" + in + "' has no target: --target " + rule + " selects none of its " + std::to_string(cloud.size()) + " points");
  if (voxel == 0)
    for (tec::Index i = 0; i < cloud.size(); ++i)
      if (!cloud.positions.col(i).allFinite())
        fail("point " + std::to_string(i) + " of '" + in + "' is not finite (--voxel drops such points)");
  if (voxel > 0) {
    const long before = static_cast<long>(cloud.size());
    const std::string field = "tec_explore_target";  // averaged per voxel with the positions
    cloud.set_field(field, p);
    try {
      cloud = tec::voxel_grid(cloud, voxel);
    } catch (const tec::InvalidArgument& e) {
      fail("--voxel " + show(voxel) + " on '" + in + "': " + e.what());
    }
    p = cloud.field(field)->values;
    std::printf("voxel grid %.4g mm: %ld -> %ld points\n", 1e3 * voxel, before, static_cast<long>(cloud.size()));
  }
  if (cloud.size() < 50) fail("'" + in + "' has " + std::to_string(cloud.size()) + " points; at least 50 are needed");
  if (nk >= cloud.size())
    fail("--nk " + std::to_string(nk) + " must be below the number of points of '" + in + "', " + std::to_string(cloud.size()));
  if (neighbors >= cloud.size())
    fail("--neighbors " + std::to_string(neighbors) + " must be below the number of points of '" + in + "', " +
         std::to_string(cloud.size()));
  const tec::KdTree<double> tree(cloud);
  const double h = tec::point_spacing(tree);
  const long n_target = static_cast<long>((p.array() > 0).count());
  std::printf("%s: %ld points, spacing h = %.3f mm; target (%s): %ld points (%.1f %%)\n", in.c_str(),
              static_cast<long>(cloud.size()), 1e3 * h, rule.c_str(), n_target,
              100.0 * double(n_target) / double(cloud.size()));
  if (voxel == 0 && h < 1.5e-3)
    std::fprintf(stderr,
                 "warning: the point spacing h = %.3f mm is much finer than the ~3 mm the method is tuned for "
                 "(v_max = one voxel per tick, dt = alpha h^2): consider --voxel 0.003\n",
                 1e3 * h);
  Settings settings;
  settings.in = in;
  settings.rule = rule;
  settings.h = h;
  settings.radius = radius;
  settings.alpha = alpha;
  settings.nk = nk;
  settings.points = static_cast<long>(cloud.size());
  settings.target_points = n_target;
  settings.accumulating = accumulating;
  settings.screening = screening;
  check_settings(settings);

  // ---- a fixed start -------------------------------------------------------------------------
  std::optional<tec::Index> fixed;
  if (start_index) {
    if (*start_index >= cloud.size())
      fail("--start-index " + std::to_string(*start_index) + " is out of range: '" + in + "' has " +
           std::to_string(cloud.size()) + " points" + (voxel > 0 ? " after --voxel" : "") + " (indices 0.." +
           std::to_string(cloud.size() - 1) + ")");
    fixed = static_cast<tec::Index>(*start_index);
  }
  if (start_point) {
    const Eigen::Vector3d q = scale * *start_point;
    if (!q.allFinite()) fail("--start times --scale is not finite");
    tec::Neighbors<double> nb;
    tree.knn(q, 1, nb);
    fixed = nb.indices[0];
    std::printf("--start (%g, %g, %g) m: nearest cloud point %ld at (%g, %g, %g) m, %.3f mm away\n", q.x(), q.y(), q.z(),
                static_cast<long>(*fixed), cloud.positions(0, *fixed), cloud.positions(1, *fixed),
                cloud.positions(2, *fixed), 1e3 * std::sqrt(nb.sq_distances[0]));
  }

  // ---- one Laplacian and eigenbasis for every run ------------------------------------------
  std::fprintf(stderr, "pre-processing: %s Laplacian (%ld neighbours) and %ld eigenpairs...\n", laplacian.c_str(), neighbors, nk);
  const auto lm = tec::point_cloud_laplacian(
      cloud.positions,
      {.n_neighbors = neighbors, .mode = laplacian == "compat" ? tec::LaplacianMode::compat : tec::LaplacianMode::accurate});
  const tec::Eigenbasisd basis = tec::compute_eigenbasis(lm, nk);
  std::printf("pre-processing: %.2f s (%s Laplacian, lambda_1 = %.4g, lambda_%ld = %.4g 1/m^2)\n", since(),
              laplacian.c_str(), basis.eigenvalues()[1], nk - 1, basis.eigenvalues()[nk - 1]);

  const tec::SpectralHeatIntegratord heat(basis, tec::diffusion_time_step(alpha, h));
  tec::ExplorerOptions<double> opt;
  opt.n_fit = nn;
  opt.max_coverage = nj;
  opt.model = first_order ? tec::AgentModel::first_order : tec::AgentModel::second_order;
  opt.transport_velocity = transport;
  opt.limits.v_max = vmax;
  opt.limits.a_max = amax;
  opt.limits.drive = unit ? tec::GradientDrive::unit : tec::GradientDrive::raw;
  opt.potential = accumulating ? tec::PotentialModel::accumulating : tec::PotentialModel::screened;
  opt.screening_ticks = screening;
  opt.surface_leash = leash;
  check_basis(settings, basis.eigenvalues()[nk - 1]);
  const Eigen::Matrix3Xd* normals = cloud.has_normals() ? &cloud.normals : nullptr;
  std::printf("exploring: %ld agent(s), %ld ticks, nK = %ld, alpha = %g (dt = %.3g m^2), r_a = %g m, %s footprint, "
              "%s drive, %s velocity, %s potential, leash %g m, %zu run(s)\n",
              agents, steps, nk, alpha, heat.time_step(), radius,
              disk ? "disk" : ("Gaussian (sharpness " + show(sharpness) + ")").c_str(), unit ? "unit-gradient" : "raw-gradient",
              transport ? "transported" : "raw 3-D",
              accumulating ? "accumulating" : ("screened (kappa = " + show(screening) + " dt)").c_str(), leash, seeds.size());

  std::vector<long> report_ticks;
  for (const long t : {100L, 200L, 300L, 500L})
    if (t < steps) report_ticks.push_back(t);
  report_ticks.push_back(steps);
  std::vector<RunSummary> runs;
  const std::filesystem::path out_dir(out);
  for (const unsigned long long s : seeds) {
    std::vector<tec::Index> start_indices = tec::random_start_points(cloud.size(), agents, s);
    if (fixed) start_indices[0] = *fixed;
    std::vector<Eigen::Vector3d> starts;
    std::printf("run seed %llu: start index", s);
    for (const tec::Index i : start_indices) {
      starts.push_back(cloud.positions.col(i));
      std::printf(" %ld", static_cast<long>(i));
    }
    std::printf(" (agent 0 at %g, %g, %g m)\n", starts[0].x(), starts[0].y(), starts[0].z());
    const std::filesystem::path dir = study ? out_dir / ("seed_" + std::to_string(s)) : out_dir;
    RunSummary summary{s, start_indices[0], {}, {}};
    auto go = [&](auto footprint) {
      tec::Explorer<double, decltype(footprint)> ex(tree, heat, p, footprint, opt, starts, normals);
      tec::examples::FieldFrames frames;  // heat, coverage and source every 10 ticks for view.html
      const auto rec = tec::examples::run(ex, int(steps), study ? 0 : 10, frames);
      std::printf("  done: %.1f us per tick; epsilon %.4f -> %.4f; untouched fraction %.4f -> %.4f\n",
                  1e6 * rec.seconds / double(steps), rec.epsilon.front(), rec.epsilon.back(), rec.untouched.front(),
                  rec.untouched.back());
      for (const long t : report_ticks) {
        summary.epsilon.push_back(rec.epsilon[std::size_t(t)]);
        summary.untouched.push_back(rec.untouched[std::size_t(t)]);
      }
      for (const auto& f : tec::examples::write_outputs(dir, cloud.positions, ex, rec)) std::printf("  wrote %s\n", f.c_str());
      (void)tec::examples::write_exploration_view(
          dir, cloud.positions, ex, rec, frames, "tec-explore: " + in + ", seed " + std::to_string(s),
          {{"target", rule}, {"nK", std::to_string(nk)}, {"alpha", show(alpha)}, {"r_a", show(radius) + " m"},
           {"agents", std::to_string(agents)}, {"ticks", std::to_string(steps)}, {"start index", std::to_string(start_indices[0])},
           {"footprint", disk ? "disk" : "Gaussian"}, {"potential", accumulating ? "accumulating" : "screened"}},
          h);
    };
    if (disk) go(tec::DiskFootprintd(radius));
    else go(tec::GaussianFootprintd(radius, sharpness));
    runs.push_back(std::move(summary));
  }
  if (!study) return 0;

  // ---- the study's summary ---------------------------------------------------------------
  {
    std::ofstream csv(out_dir / "runs.csv");
    csv << "seed,start_index,tick,epsilon,untouched_fraction\n";
    for (const auto& r : runs)
      for (std::size_t k = 0; k < report_ticks.size(); ++k)
        csv << r.seed << ',' << r.start << ',' << report_ticks[k] << ',' << r.epsilon[k] << ',' << r.untouched[k] << '\n';
    if (!csv) fail("cannot write " + (out_dir / "runs.csv").string());
  }
  std::ofstream csv(out_dir / "summary.csv");
  csv << "tick,runs,epsilon_mean,epsilon_std,untouched_mean,untouched_std\n";
  std::printf("summary over %zu runs (mean +- sample std):\n", runs.size());
  for (std::size_t k = 0; k < report_ticks.size(); ++k) {
    std::vector<double> e, u;
    for (const auto& r : runs) {
      e.push_back(r.epsilon[k]);
      u.push_back(r.untouched[k]);
    }
    csv << report_ticks[k] << ',' << runs.size() << ',' << mean(e) << ',' << sample_std(e) << ',' << mean(u) << ','
        << sample_std(u) << '\n';
    std::printf("  tick %5ld: epsilon %.4f +- %.4f, untouched fraction %.4f +- %.4f\n", report_ticks[k], mean(e),
                sample_std(e), mean(u), sample_std(u));
  }
  if (!csv) fail("cannot write " + (out_dir / "summary.csv").string());
  std::printf("  wrote %s and %s\n", (out_dir / "runs.csv").string().c_str(), (out_dir / "summary.csv").string().c_str());
  return 0;
} catch (const tec::Error& e) {
  std::cerr << "tec-explore: " << e.what() << "\n";
  return 1;
} catch (const std::exception& e) {
  std::cerr << "tec-explore: " << e.what() << "\n";
  return 1;
}
