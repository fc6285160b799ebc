// tec-explore: the paper's surface exploration (§III-A, §IV-A) on any PLY point cloud, as a
// kinematic simulation. Writes the agents' trajectory (PLY and CSV), the final potential and
// coverage as coloured PLYs, ε(t) as CSV and a picture (gnuplot); with --starts/--seeds, many
// runs on one Laplacian and eigenbasis and a summary over them. Run `tec-explore --help`.

#include "explore_common.hpp"
#include "tool_cli.hpp"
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

using tec::tools::BadInput;
using tec::tools::integer_in;
using tec::tools::real_in;
using tec::tools::show;
using tec::tools::split;

const char* output_help =
    "Lengths are in metres (after --scale) unless said otherwise. Every number is checked: a value that is not a\n"
    "number, not finite, out of range or (for counts) not a whole number is an error naming the option.\n"
    "\n"
    "--target rules (where p > 0; p is normalised to sum 1, Eq. 1):\n"
    "  red            pure red points (red = 255, green = blue = 0; the authors' rule)\n"
    "  reddish:R:O    red >= R and green, blue <= O (e.g. reddish:200:80)\n"
    "  hue:H0:H1      hue in [H0, H1] degrees, saturation >= 0.5, value >= 0.2\n"
    "  field:NAME     a per-point PLY property (values >= 0) as p\n"
    "  mask:FILE.pgm  a grey image painted by spherical texture mapping\n"
    "  planar:FILE.pgm  the same by planar projection along z\n"
    "  all            the whole surface (uniform coverage)\n"
    "The target must hold at least one footprint's worth of points, pi r_a^2 / h^2 (the points under a disk of\n"
    "radius r_a at one point per h^2). With --voxel the rule is evaluated on the raw points and averaged per voxel.\n"
    "\n"
    "Output (DIR is created once the options are valid):\n"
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
    "                     untouched_std at those ticks (std: sample standard deviation, n - 1),\n"
    "                     epsilon_protocol_mean,epsilon_protocol_std: epsilon scored as the scan study\n"
    "                     does (a flat disk of r_a at each applied position, +1 per tick, against p)\n"
    "  summary.json       the run's record: inputs, options, versions, timings, the figures above\n"
    "                     (docs/cli.md); status completed or interrupted\n"
    "Progress goes to stderr: a bar on a terminal, a line per tenth of the run otherwise.\n";

[[noreturn]] void fail(const std::string& problem) { throw BadInput(problem); }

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
    tec::GreyImage mask;
    try {
      mask = tec::read_pgm(parts[1]);
    } catch (const tec::Error& e) {
      fail("--target " + rule + ": cannot read the mask: " + e.what());
    }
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
  // r_a against h (below h, below 2 h) is the library's tec::check_units, called with the other
  // checks of the cloud (report_explored_cloud_checks).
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
  std::vector<double> epsilon_protocol;    // per tick 0..N: the protocol's disk score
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
  bool disk = true, first_order = false, unit = true, raw = false, transport = true, accumulating = false;
  double screening = 10, leash = 0.004;
  long lookahead = 16;  // the tools' default since 24 Dec 2026 (docs/exploration.md); the library's is 0
  long oracle_tour = -1, oracle_replan = 50;  // --oracle-tour T0 (tec::OracleTour; -1 = off), --oracle-replan K
  bool no_oracle_tour = false;  // --no-oracle-tour; neither given: auto (below)
  constexpr long auto_tour_max_ticks = 20000;  // auto: a re-plan's path grows with the ticks left
  bool disk_flag = false, gaussian_flag = false, quiet = false;
  constexpr double huge = 1e6;
  constexpr auto seed_max = std::numeric_limits<unsigned long long>::max();

  tec::tools::Cli cli("tec-explore",
                      "tec-explore: tactile ergodic surface exploration (Bilaloglu, Loew & Calinon) on a point cloud,\n"
                      "as a kinematic simulation: tec-explore --in CLOUD.ply --out DIR [options]");
  cli.footer(output_help);
  cli.group("Input and target (the exploration target p, Eq. 1)");
  cli.text("--in", in, "PLY point cloud (ascii or binary; colours used by --target rules); required", {}, "FILE");
  cli.text("--out", out, "output folder (created once the options are valid); required", {}, "DIR");
  cli.real("--scale", scale, "factor from the PLY's units to metres (0.001 for mm)", "", 0, huge, true);
  cli.real("--voxel", voxel, "voxel-grid filter of this edge before anything else (one point per occupied voxel at its "
                             "centroid; the paper: 0.003; 0 = off)", "m", 0, 10);
  cli.text("--target", rule, "where p > 0: red, reddish:R:O, hue:H0:H1, field:NAME, mask:FILE.pgm, planar:FILE.pgm, all "
                             "(below)", {}, "RULE");
  cli.group("Spectral diffusion (Eqs. 19-21)");
  cli.count<long>("--nk", nk, "number of Laplacian eigenpairs nK (the paper: 25..300)", 2, 100000);
  cli.real("--alpha", alpha, "diffusion coefficient: time step dt = alpha h^2, h the point spacing (small = local, "
                             "large = global exploration)", "", 0, huge, true);
  cli.text("--laplacian", laplacian, "accurate, or compat (robust_laplacian's construction, which the authors use)",
           {"accurate", "compat"}, "MODE");
  cli.count<long>("--neighbors", neighbors, "neighbours of the robust point-cloud Laplacian (the authors': 40)", 3, 1000);
  cli.group("Agents (Eq. 6, Table II)");
  cli.count<long>("--agents", agents, "number of agents sharing one coverage field (Eq. 3)", 1, 10000);
  cli.real("--radius", radius, "agent footprint radius r_a (the paper: 7.5 mm cup/bunny, 15 mm plate)", "m", 0, 10, true);
  cli.flag("--disk", disk_flag, "flat disk footprint of radius r_a, a flat pad (the default: the authors' code's kernel; "
                                "with it no start of the scan set stalls, docs/exploration.md)");
  cli.flag("--gaussian", gaussian_flag, "the paper's Gaussian footprint phi(r) = exp(-(S r / r_a)^2) (Eq. 30)");
  cli.real("--sharpness", sharpness, "S of the Gaussian footprint (1: eps = 1/r_a; selects --gaussian)", "", 0, 100, true);
  cli.real("--vmax", vmax, "speed limit per tick (one voxel; benchmarks/exploration_sweep takes mm)", "m", 0, 10, true);
  cli.real("--amax", amax, "acceleration limit per tick^2", "m", 0, 10, true);
  cli.flag("--unit-gradient", unit, "drive a = a_max grad u/|grad u| (the authors' code; the default)");
  cli.flag("--raw-gradient", raw, "Eq. 6 as printed: a = clip(grad u, a_max)");
  cli.count<long>("--lookahead", lookahead, "look-ahead drive: also try N tangent directions (at a_max and a_max/2), "
                                           "no push and braking, never against grad u, and take the one whose next "
                                           "footprint holds the most residual demand (0 = off: the gradient drive alone; "
                                           "docs/exploration.md, \"The look-ahead drive\")", 0, 64);
  cli.group("Potential (docs/exploration.md, \"Real scans\")");
  cli.flag("--accumulating", accumulating, "the authors' loop: u <- Phi e^(-lambda dt) Phi^T M u + s each tick (Eq. 19) "
                                           "instead of Eq. 4's screened potential u = Phi (1 + kappa lambda)^-1 Phi^T M s");
  cli.real("--screening", screening, "kappa = N dt for the screened potential", "ticks", 0, 1e6, true);
  cli.real("--leash", leash, "pull the agent back to D from the cloud past a torn edge and mirror its velocity (0 = off, "
                             "the paper's loop)", "m", 0, 1);
  cli.flag("--no-transport", transport, "keep the raw 3-D velocity after the re-projection onto the surface (the behaviour "
                                        "before the trapping fix, docs/exploration.md; for comparison)", false);
  cli.flag("--first-order", first_order, "first-order agents (velocity = clipped gradient) instead of Eq. 6");
  cli.count<long>("--nn", nn, "neighbours nN of the tangent-space and gradient fits", 3, long(tec::max_gradient_neighbours));
  cli.count<long>("--nj", nj, "at most nJ points under a footprint (>= --nn)", 3, 10000000);
  cli.group("Starts and runs");
  cli.count<unsigned long long>("--seed", seed, "seed of the agents' random start points", 0, seed_max);
  cli.custom("--start-index", [&](const std::string& t) {
    start_index = integer_in<long long>(t, "--start-index", 0, std::numeric_limits<long long>::max()); },
             "agent 0 starts at point I of the cloud as explored (after --voxel)", "I");
  cli.custom("--start", [&](const std::string& t) { start_point = point_in(t, "--start"); },
             "agent 0 starts at the cloud point nearest to (x, y, z), in the PLY's units (times --scale); the point is "
             "reported (other agents start at seeded random points; every agent's start index is printed)", "X,Y,Z");
  cli.count<long>("--starts", n_starts, "N runs with the seeds S, S+1, ..., S+N-1 (S = --seed; 0 = one run)", 0, 100000);
  cli.custom("--seeds", [&](const std::string& t) {
    seeds.clear();
    for (const auto& x : split(t, ',')) seeds.push_back(integer_in<unsigned long long>(x, "--seeds (each seed)", 0, seed_max));
    for (std::size_t k = 0; k < seeds.size(); ++k)
      for (std::size_t j = 0; j < k; ++j)
        if (seeds[j] == seeds[k]) fail("--seeds lists the seed " + std::to_string(seeds[k]) + " twice"); },
             "one run per listed seed (a run with seed s is the run `--seed s` makes alone). All runs share one "
             "Laplacian and eigenbasis; each writes into DIR/seed_<s>/, and DIR/runs.csv and DIR/summary.csv gather them",
             "A,B,...");
  cli.count<long>("--steps", steps, "ticks to simulate", 1, 10000000, "ticks");
  cli.count<long>("--oracle-tour", oracle_tour,
                  "receding oracle tour (tec::OracleTour, docs/exploration.md): from tick T0 on follow the centres of the "
                  "oracle's disk time-sharing, re-solved for the remaining ticks given the coverage so far (-1 = off; "
                  "a departure from the paper's drive; one agent). Not given: auto, on from 0.4 x the ticks with the path "
                  "executor when the target is narrower than the disk (a disk of r_a centred on a target point holds a median "
                  "below 50 % target), one agent, at most 20000 ticks", -1, 10000000, "ticks")->default_str("auto");
  cli.flag("--no-oracle-tour", no_oracle_tour, "no oracle tour, also where auto would use it (the paper's drive alone)");
  cli.count<long>("--oracle-replan", oracle_replan, "with --oracle-tour: re-solve every K ticks (0 = once, at T0)", 0, 10000000, "ticks");
  std::string oracle_executor = "greedy";
  cli.text("--oracle-executor", oracle_executor,
           "with --oracle-tour: greedy goals one at a time, or a path optimised on the protocol's epsilon at each re-plan "
           "(docs/exploration.md, \"The optimised path\")", {"greedy", "path"}, "MODE");
  cli.flag("--quiet", quiet, "no progress display");
  if (const int code = cli.parse(argc, argv); code >= 0) return code;

  if (in.empty()) fail("--in CLOUD.ply is required");
  if (out.empty()) fail("--out DIR is required");
  if (disk_flag && cli.given("--sharpness")) fail("--sharpness shapes the Gaussian footprint; it does not apply with --disk");
  if (disk_flag && gaussian_flag) fail("--disk and --gaussian exclude each other");
  disk = !(gaussian_flag || cli.given("--sharpness"));
  if (raw && cli.given("--unit-gradient")) fail("--raw-gradient and --unit-gradient exclude each other");
  unit = !raw;
  if (nj < nn) fail("--nj " + std::to_string(nj) + " must be at least --nn " + std::to_string(nn));
  if (start_index && start_point) fail("--start-index and --start both set agent 0's start: give one");
  if (no_oracle_tour && cli.given("--oracle-tour")) fail("--oracle-tour and --no-oracle-tour exclude each other");
  const bool auto_tour = !no_oracle_tour && !cli.given("--oracle-tour");
  if (oracle_tour >= 0 && agents != 1) fail("--oracle-tour steers one agent: --agents must be 1, not " + std::to_string(agents));
  if (oracle_tour >= steps)
    fail("--oracle-tour " + std::to_string(oracle_tour) + " must be below --steps " + std::to_string(steps) + " (the tour starts at tick T0)");
  if (cli.given("--oracle-replan") && oracle_tour < 0) fail("--oracle-replan applies with --oracle-tour only");
  if (cli.given("--oracle-executor") && oracle_tour < 0) fail("--oracle-executor applies with --oracle-tour only");
  if (n_starts > 0 && !seeds.empty()) fail("--starts and --seeds both choose the runs: give one");
  const bool study = n_starts > 0 || !seeds.empty();
  if (study && (start_index || start_point))
    fail("--start/--start-index fix agent 0's start, --starts/--seeds vary it: give one or the other");
  if (n_starts > 0) {
    if (seed > seed_max - static_cast<unsigned long long>(n_starts))
      fail("--seed " + std::to_string(seed) + " + --starts " + std::to_string(n_starts) + " overflows the seed");
    for (long k = 0; k < n_starts; ++k) seeds.push_back(seed + static_cast<unsigned long long>(k));
  }
  if (seeds.empty()) seeds.push_back(seed);
  {
    std::error_code ec;
    if (!std::filesystem::exists(in, ec)) fail("--in '" + in + "': no such file");
    if (std::filesystem::is_directory(in, ec)) fail("--in '" + in + "' is a folder, not a PLY file");
  }
  tec::tools::install_stop_handler();
  tec::tools::Summary record(cli, argc, argv);

  using clock = std::chrono::steady_clock;
  auto t0 = clock::now();
  auto since = [&] { return std::chrono::duration<double>(clock::now() - t0).count(); };

  // ---- the cloud: read, scale, target on the raw points, voxel filter ----------------------
  tec::PlyReadOptions read_options;
  read_options.read_extra_fields = true;  // for --target field:NAME
  tec::PointCloud<double> cloud;
  tec::PlyReadReport read_report;
  try {
    cloud = tec::read_ply<double>(in, &read_report, read_options);
  } catch (const tec::Error& e) {
    fail("cannot read '" + in + "': " + e.what());
  }
  const double read_seconds = since();
  const std::vector<std::string> read_warnings = tec::examples::report_cloud_checks(in, read_report, cloud);
  const long points_read = static_cast<long>(cloud.size());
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
  std::vector<std::string> cloud_warnings = read_warnings;
  for (auto& w : tec::examples::report_explored_cloud_checks(in, tree, radius)) cloud_warnings.push_back(std::move(w));
  const tec::CloudComponents parts = tec::knn_components(tree);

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

  // ---- every option and the cloud are valid: the output folder, then the heavy work --------
  tec::tools::OutputDir out_folder(out);
  const std::filesystem::path out_dir = out_folder.path();
  record["inputs"] = {{"cloud", in},
                      {"points_in_file", static_cast<long>(read_report.vertices_in_file)},
                      {"dropped_non_finite", static_cast<long>(read_report.dropped_non_finite)},
                      {"points_read", points_read},
                      {"points_explored", static_cast<long>(cloud.size())},
                      {"spacing_h_m", h},
                      {"target_rule", rule},
                      {"target_points", n_target},
                      {"warnings", cloud_warnings}};
  record["timings_s"]["read"] = read_seconds;

  // ---- one Laplacian and eigenbasis for every run ------------------------------------------
  std::fprintf(stderr, "pre-processing: %s Laplacian (%ld neighbours) and %ld eigenpairs...\n", laplacian.c_str(), neighbors, nk);
  const double pre0 = since();
  const auto lm = tec::point_cloud_laplacian(
      cloud.positions,
      {.n_neighbors = neighbors, .mode = laplacian == "compat" ? tec::LaplacianMode::compat : tec::LaplacianMode::accurate});
  const tec::Eigenbasisd basis = tec::compute_eigenbasis(lm, nk);
  const tec::Index n_pairs = basis.eigenvalues().size();
  if (n_pairs < 2) throw std::runtime_error("the eigensolver returned " + std::to_string(n_pairs) + " eigenpairs of " + std::to_string(nk));
  const double lambda_max = basis.eigenvalues()[n_pairs - 1];
  record["timings_s"]["preprocessing"] = since() - pre0;
  std::printf("pre-processing: %.2f s (%s Laplacian, lambda_1 = %.4g, lambda_%ld = %.4g 1/m^2)\n", since() - pre0,
              laplacian.c_str(), basis.eigenvalues()[1], static_cast<long>(n_pairs - 1), lambda_max);
  record["inputs"]["lambda_1"] = basis.eigenvalues()[1];
  record["inputs"]["lambda_max"] = lambda_max;
  if (const tec::Index zero = tec::near_zero_eigenvalues(basis); zero > 1) {
    const std::string w = "'" + in + "': the Laplacian has " + std::to_string(zero) +
                          " near-zero eigenvalues: the cloud falls into that many disconnected parts, and heat "
                          "does not cross between them";
    std::fprintf(stderr, "warning: %s\n", w.c_str());
    record["inputs"]["warnings"].push_back(w);
  }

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
  opt.lookahead = lookahead;
  check_basis(settings, lambda_max);
  const Eigen::Matrix3Xd* normals = cloud.has_normals() ? &cloud.normals : nullptr;
  std::printf("exploring: %ld agent(s), %ld ticks, nK = %ld, alpha = %g (dt = %.3g m^2), r_a = %g m, %s footprint, "
              "%s drive%s, %s velocity, %s potential, leash %g m, %zu run(s)\n",
              agents, steps, nk, alpha, heat.time_step(), radius,
              disk ? "disk" : ("Gaussian (sharpness " + show(sharpness) + ")").c_str(), unit ? "unit-gradient" : "raw-gradient",
              lookahead > 0 ? (" with a " + std::to_string(lookahead) + "-direction look-ahead").c_str() : "",
              transport ? "transported" : "raw 3-D",
              accumulating ? "accumulating" : ("screened (kappa = " + show(screening) + " dt)").c_str(), leash, seeds.size());

  // --oracle-tour auto: the tour where the parameter guide's rule asks for it (docs/exploration.md,
  // "The optimised path": w < r_a), judged on the target's disks as the tour itself sees them.
  if (auto_tour && agents == 1 && steps <= auto_tour_max_ticks && steps >= 10) {
    const tec::OracleTour<double> probe(tree, p, tec::OracleTourOptions<double>{.radius = radius, .ticks = steps + 1, .start_tick = steps});
    if (probe.median_target_share() < 0.5) {
      oracle_tour = static_cast<long>(0.4 * double(steps));
      oracle_executor = "path";
      char note[320];
      std::snprintf(note, sizeof note,
                    "oracle tour on (auto): a disk of r_a centred on a target point holds a median %.0f %% target, so the "
                    "tour follows an optimised path from tick %ld (--no-oracle-tour: the paper's drive alone)",
                    100 * probe.median_target_share(), oracle_tour);
      std::printf("%s\n", note);
      record["inputs"]["oracle_tour"] = std::string(note);
    }
  }

  std::vector<long> report_ticks;
  for (const long t : {100L, 200L, 300L, 500L})
    if (t < steps) report_ticks.push_back(t);
  report_ticks.push_back(steps);
  std::vector<RunSummary> runs;
  bool interrupted = false;
  tec::tools::Json runs_json = tec::tools::Json::array();
  for (const unsigned long long s : seeds) {
    if (tec::tools::stop_requested()) {
      interrupted = true;
      break;
    }
    std::vector<tec::Index> start_indices = tec::random_start_points(cloud.size(), agents, s);
    if (fixed) start_indices[0] = *fixed;
    std::vector<Eigen::Vector3d> starts;
    std::printf("run seed %llu: start index", s);
    for (const tec::Index i : start_indices) {
      starts.push_back(cloud.positions.col(i));
      std::printf(" %ld", static_cast<long>(i));
    }
    std::printf(" (agent 0 at %g, %g, %g m)\n", starts[0].x(), starts[0].y(), starts[0].z());
    if (auto w = tec::examples::report_reachability(in, parts, p, start_indices); !w.empty())
      record["inputs"]["warnings"].push_back(w);
    std::fflush(stdout);
    const std::filesystem::path dir = study ? out_dir / ("seed_" + std::to_string(s)) : out_dir;
    RunSummary summary{s, start_indices[0], {}, {}};
    auto go = [&](auto footprint) {
      tec::Explorer<double, decltype(footprint)> ex(tree, heat, p, footprint, opt, starts, normals);
      const std::string stage = quiet ? "" : study ? "seed " + std::to_string(s) : "exploring";
      tec::examples::FieldFrames frames;  // heat, coverage and source every 10 ticks for view.html
      // The protocol's score (docs/exploration.md, "Real scans"): a flat disk of r_a at each applied
      // position, +1 per tick, against p, whatever the explorer's footprint; the oracle tour records it
      // itself, so one OracleTour serves as the scorer too (started never when the tour is off).
      tec::OracleTour<double> scorer(tree, p, tec::OracleTourOptions<double>{
          .radius = radius, .ticks = std::max<long>(steps, 1) + 1, .start_tick = oracle_tour >= 0 ? oracle_tour : steps,
          .replan_every = oracle_replan, .reach = vmax + 0.5 * amax,
          .executor = oracle_executor == "path" ? tec::OracleExecutor::path : tec::OracleExecutor::greedy, .v_max = vmax, .a_max = amax});
      if (oracle_tour < 0 && s == seeds.front() && scorer.median_target_share() < 0.5) {
        char note[320];
        std::snprintf(note, sizeof note,
                      "a disk of r_a centred on a target point holds a median %.0f %% target: the target is narrower than the "
                      "disk, where --oracle-tour %ld (0.4 x the ticks) --oracle-executor path gave a lower epsilon (docs/exploration.md, parameter guide)",
                      100 * scorer.median_target_share(), static_cast<long>(0.4 * double(steps)));
        std::fprintf(stderr, "note: %s\n", note);
        record["inputs"]["warnings"].push_back(std::string(note));
      }
      std::vector<double> eps_protocol{1.0};
      double replan_s = 0, record_s = 0;
      long replans = 0;
      auto on_tick = [&](auto& e, long t) {
        frames(std::as_const(e), t);
        if (t > 0) {
          const auto b = std::chrono::steady_clock::now();
          scorer.record(e.output(0).position);
          record_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - b).count();
          eps_protocol.push_back(scorer.epsilon());
        }
        if (oracle_tour < 0) return;
        scorer.set_agent_state(e.agent_position(0), e.agent_velocity(0));  // the path executor starts its path there
        if (scorer.replan_due() && t < steps) {  // between ticks, timed apart from the step
          replan_s += scorer.replan().seconds;
          ++replans;
        }
        if (scorer.has_goal()) e.set_goal(0, scorer.goal());
        else e.clear_goal(0);
      };
      const auto rec = tec::examples::run(ex, steps, stage, on_tick);
      const double us_per_tick = rec.ticks > 0 ? 1e6 * rec.seconds / double(rec.ticks) : 0.0;
      std::printf("  %s: %ld ticks, %.1f us per tick; epsilon %.4f -> %.4f; untouched fraction %.4f -> %.4f\n",
                  rec.interrupted ? "interrupted" : "done", rec.ticks, us_per_tick, rec.epsilon.front(),
                  rec.epsilon.back(), rec.untouched.front(), rec.untouched.back());
      std::printf("  epsilon as the protocol scores it (flat disk of r_a at each applied position, +1 per tick): %.4f\n",
                  eps_protocol.back());
      if (oracle_tour >= 0)
        std::printf("  oracle tour from tick %ld (%s executor): %ld re-plan(s), %.2f s in all (outside the ticks); its record %.1f us per tick\n",
                    oracle_tour, oracle_executor.c_str(), replans, replan_s, rec.ticks > 0 ? 1e6 * record_s / double(rec.ticks) : 0.0);
      summary.epsilon_protocol = eps_protocol;
      tec::tools::Json at = tec::tools::Json::array();
      for (const long t : report_ticks) {
        if (t > rec.ticks) break;
        summary.epsilon.push_back(rec.epsilon[std::size_t(t)]);
        summary.untouched.push_back(rec.untouched[std::size_t(t)]);
        at.push_back({{"tick", t}, {"epsilon", rec.epsilon[std::size_t(t)]}, {"untouched_fraction", rec.untouched[std::size_t(t)]}});
      }
      runs_json.push_back({{"seed", s},
                           {"start_index", static_cast<long>(start_indices[0])},
                           {"ticks", rec.ticks},
                           {"interrupted", rec.interrupted},
                           {"explore_seconds", rec.seconds},
                           {"us_per_tick", us_per_tick},
                           {"epsilon_final", rec.epsilon.back()},
                           {"epsilon_protocol_final", eps_protocol.back()},
                           {"untouched_final", rec.untouched.back()},
                           {"at_ticks", at}});
      for (const auto& f : tec::examples::write_outputs(dir, cloud.positions, ex, rec)) {
        std::printf("  wrote %s\n", f.c_str());
        record.output(f);
      }
      (void)tec::examples::write_exploration_view(
              dir, cloud.positions, ex, rec, frames, "tec-explore: " + in + ", seed " + std::to_string(s),
              {{"target", rule}, {"nK", std::to_string(nk)}, {"alpha", show(alpha)}, {"r_a", show(radius) + " m"},
               {"agents", std::to_string(agents)}, {"ticks", std::to_string(steps)},
               {"start index", std::to_string(start_indices[0])}, {"footprint", disk ? "disk" : "Gaussian"},
               {"potential", accumulating ? "accumulating" : "screened"}},
              h);
      record.output((dir / "view.html").string());
      interrupted = interrupted || rec.interrupted;
    };
    if (disk) go(tec::DiskFootprintd(radius));
    else go(tec::GaussianFootprintd(radius, sharpness));
    // An interrupted run holds fewer report ticks than the others: kept in runs.json, not averaged.
    if (summary.epsilon.size() == report_ticks.size()) runs.push_back(std::move(summary));
    if (interrupted) break;
  }
  record["runs"] = runs_json;
  record["report_ticks"] = report_ticks;
  auto finish = [&](int code) {
    const std::string status = interrupted ? "interrupted" : "completed";
    const auto file = record.write(out_dir, status, code);
    std::printf("  wrote %s (%s)\n", file.string().c_str(), status.c_str());
    std::fflush(stdout);
    if (interrupted)
      std::fprintf(stderr, "tec-explore: interrupted by %s: the outputs so far are written\n", tec::tools::stop_signal_name());
    return code;
  };
  const int done_code = interrupted ? tec::tools::interrupted_exit_code() : tec::tools::exit_success;
  if (!study) {
    if (!runs_json.empty()) {
      record.goal("epsilon at the last tick (Eq. 48, normalised)", runs_json[0]["epsilon_final"].get<double>(), "");
      record.goal("untouched fraction of the target at the last tick", runs_json[0]["untouched_final"].get<double>(), "");
      record.goal("exploration step (mean)", runs_json[0]["us_per_tick"].get<double>(), "us");
    }
    return finish(done_code);
  }

  // ---- the study's summary ---------------------------------------------------------------
  {
    std::ofstream csv(out_dir / "runs.csv");
    csv << "seed,start_index,tick,epsilon,untouched_fraction\n";
    for (const auto& r : runs)
      for (std::size_t k = 0; k < report_ticks.size(); ++k)
        csv << r.seed << ',' << r.start << ',' << report_ticks[k] << ',' << r.epsilon[k] << ',' << r.untouched[k] << '\n';
    if (!csv) throw std::runtime_error("cannot write " + (out_dir / "runs.csv").string());
  }
  std::ofstream csv(out_dir / "summary.csv");
  csv << "tick,runs,epsilon_mean,epsilon_std,untouched_mean,untouched_std,epsilon_protocol_mean,epsilon_protocol_std\n";
  std::printf("summary over %zu runs (mean +- sample std):\n", runs.size());
  for (std::size_t k = 0; k < report_ticks.size() && !runs.empty(); ++k) {
    std::vector<double> e, u, ep;
    for (const auto& r : runs) {
      e.push_back(r.epsilon[k]);
      u.push_back(r.untouched[k]);
      ep.push_back(r.epsilon_protocol[std::size_t(std::min<long>(report_ticks[k], long(r.epsilon_protocol.size()) - 1))]);
    }
    csv << report_ticks[k] << ',' << runs.size() << ',' << mean(e) << ',' << sample_std(e) << ',' << mean(u) << ','
        << sample_std(u) << ',' << mean(ep) << ',' << sample_std(ep) << '\n';
    std::printf("  tick %5ld: epsilon %.4f +- %.4f (protocol's disk score %.4f +- %.4f), untouched fraction %.4f +- %.4f\n",
                report_ticks[k], mean(e), sample_std(e), mean(ep), sample_std(ep), mean(u), sample_std(u));
    record.goal("epsilon (protocol's disk score) mean at tick " + std::to_string(report_ticks[k]), mean(ep), "");
    const std::string at = " at tick " + std::to_string(report_ticks[k]);
    record.goal("epsilon mean" + at, mean(e), "");
    record.goal("epsilon sample std" + at, sample_std(e), "");
    record.goal("untouched fraction mean" + at, mean(u), "");
    record.goal("untouched fraction sample std" + at, sample_std(u), "");
  }
  csv.close();
  if (!csv) throw std::runtime_error("cannot write " + (out_dir / "summary.csv").string());
  std::printf("  wrote %s and %s\n", (out_dir / "runs.csv").string().c_str(), (out_dir / "summary.csv").string().c_str());
  record.output((out_dir / "runs.csv").string());
  record.output((out_dir / "summary.csv").string());
  return finish(done_code);
} catch (const BadInput& e) {
  std::cerr << "tec-explore: " << e.what() << "\n(run tec-explore --help for the options)\n";
  return tec::tools::exit_bad_input;
} catch (const tec::InvalidArgument& e) {
  std::cerr << "tec-explore: " << e.what() << "\n";
  return tec::tools::exit_bad_input;
} catch (const std::exception& e) {
  std::cerr << "tec-explore: internal error: " << e.what() << "\n";
  return tec::tools::exit_internal;
}
