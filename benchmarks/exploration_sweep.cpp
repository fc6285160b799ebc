// exploration_sweep: the paper's exploration study (§VI-A, Figs. 6, 7, 9, 10, 11) as a
// kinematic simulation: ε (Eq. 48, method.md §4) after the run for every object × nK × α
// × start, and ε(t) for nK = 200, α = 10.
//
//   objects: the bundled bunny (2996 points) with the spherically mapped X, the procedural
//            cup (inside) and plate with their red dirt targets (<tec/cloud/shapes.hpp>);
//   10 seeded start points per object; nK ∈ {25, 50, 100, 200}; α ∈ {1, 5, 10, 50, 100};
//   Table II: v_max = 3 mm/tick, a_max = 3 mm/tick², nN = 20, nJ = 500; Gaussian footprint
//   with r_a = 7.5 mm (cup, bunny) and 15 mm (plate); 500 ticks (plate: also 1000).
//   The eigenbasis is computed once per object for nK = 200; smaller nK use its leading
//   columns (the nK smallest pairs are the same pairs).
//
// Both cores run explorations (std::thread); progress on stderr. Writes sweep_final.csv,
// sweep_summary.csv, sweep_epsilon_t.csv, sweep_epsilon_t_summary.csv and plots
// sweep_nk.png (ε vs nK per α, Figs. 6/9 style), sweep_alpha.png (ε vs α per nK, Figs. 7/10),
// sweep_epsilon_t.png (Fig. 11), each also as SVG; and views/<object>_<ticks>ticks_start<k>/view.html
// for every start of the ε(t) runs (nK = 200, α = 10): the run in 3-D in a browser.
//
//   exploration_sweep OUT_DIR [--starts N] [--steps N] [--quick] [--headline]
//     variants: [--no-transport] [--unit-gradient] [--vmax MM] [--amax MM] [--sharpness S] [--disk]
//               [--h-scale F] [--agents N]
//
// Scan mode (docs/exploration.md, "Real scans"): tec's explorer against the authors' released
// loop (benchmarks/reference_loop.hpp) on the single-view scan set data/scans/ (made by
// make_scans) and/or the user's PLY files (pure red = target), same starts, one evaluator:
//
//   exploration_sweep OUT_DIR --scans [--ply FILE [--radius MM]]... [--starts N] [--steps N]
//                     [--nk N] [--alpha A] [--tec-only | --ref-only]
//     tec variants: [--laplacian accurate|compat] [--no-transport] [--raw-gradient] [--gaussian]
//                   [--sharpness S] [--vmax MM] [--amax MM] [--h-scale F] [--accumulating]
//                   [--screening N] [--leash MM] [--first-order] [--lookahead N]
//                   [--target-deconvolution F [--deconvolution-spread F] [--deconvolution-mix MU]]
//                   [--oracle-tour T0 [--oracle-replan K] [--oracle-rho MM] [--oracle-dwell N] [--oracle-mix MU]
//                    [--oracle-executor greedy|path [--oracle-sigma MM] [--oracle-path-iterations N]]]
//                   (tec::OracleTour, the receding oracle tour from tick T0; docs/exploration.md)
//     experiment (replaces tec's explorer): [--tour RHO_MM [--tour-dwell N] [--tour-mix MU]
//                   [--tour-touch T1] [--tour-touch-bias B] [--tour-horizon H] [--tour-after T0]]
//     (docs/exploration.md, "The plate at 15 mm": the deconvolved target and the oracle tour;
//     TEC_TOUR_LOG=1 prints each --oracle-tour re-plan, its bound and time, on stderr)
//     tec's defaults here are the library's (Eq. 4's screened potential, kappa = 10 dt, the unit
//     drive, the 4 mm surface leash) with the disk footprint and the 16-direction look-ahead
//     drive, as tec-explore's (ExplorerOptions, docs/exploration.md); --lookahead 0 turns it off.
//   defaults: 10 seeded starts, 500 steps, nK = 200, alpha = 10, r_a = 7.5 mm (plate also
//   15 mm; --radius for a --ply, default 7.5), v_max 3 mm, a_max 6 mm per tick (the authors'
//   limits, used by both methods), tec's accurate Laplacian, the reference's compat one
//   (robust_laplacian's), both with 40 neighbours.
//   untouched = fraction of target points never within r_a of an applied position;
//   eps = ||max(p^ - c^, 0)||/||p^|| with the evaluator's c (+1 per tick within r_a);
//   flight = more than 20 consecutive ticks with the applied position > 5 mm from the
//   cloud; stall = after tick 100, 100 consecutive ticks within 15 mm of their centroid while
//   target points are untouched. Writes scans_ticks.csv (per start and tick),
//   scans_per_start.csv, scans_summary.csv (mean +- std at t = 100/200/300/500, stall and
//   flight counts) and trajectories/<scan>_r<mm>_<method>_s<k>.csv (tick, x, y, z, nx, ny,
//   nz), and prints the side-by-side table with the ratio tec / reference.

#include "../examples/view_common.hpp"
#include "bench_cli.hpp"
#include "scan_sweep.hpp"

#include <tec/cloud/cloud.hpp>
#include <tec/ergodic/ergodic.hpp>
#include <tec/spectral/spectral.hpp>

#include <atomic>
#include <fstream>
#include <map>
#include <optional>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace {

using tec::Index;

struct Object {
  std::string name;
  tec::PointCloud<double> cloud;
  Eigen::VectorXd p;
  double radius;
  std::vector<int> steps;
  tec::KdTree<double> tree;
  double h = 0;
  tec::Eigenbasisd basis;
  std::vector<Index> starts;
  Object(std::string n, tec::PointCloud<double> c, Eigen::VectorXd target, double r, std::vector<int> st)
      : name(std::move(n)), cloud(std::move(c)), p(std::move(target)), radius(r), steps(std::move(st)), tree(cloud) {}
};

struct Job {
  int object, steps;
  Index nK;
  double alpha;
  int start;
};

struct Outcome {
  bool ran = false;  // false: not run (the sweep was interrupted first)
  double epsilon = 0, untouched = 0, us_per_tick = 0;
  std::vector<double> eps_t;
};

// Variants of the study (command-line switches; defaults = the library's defaults).
struct Config {
  bool transport = true;   // --no-transport: the raw 3-D velocity (before the trapping fix)
  double sharpness = 1.0;  // --sharpness S: Gaussian footprint eps = S / r_a
  bool disk = false;       // --disk: flat disk footprint
  double h_scale = 1.0;    // --h-scale F: h <- F h in dt = alpha h^2
  int agents = 1;          // --agents N
  bool unit = false;       // --unit-gradient: a = a_max grad/|grad| (the authors' code) instead of Eq. 6
  double v_max = 3e-3;     // --vmax MM (per tick)
  double a_max = 3e-3;     // --amax MM (per tick^2)
};
Config config;
std::filesystem::path views_dir;  // OUT_DIR/views: one view.html per start of the recorded runs

template <class F>
Outcome run_with(const Object& o, const tec::Eigenbasisd& basis, const Job& j, bool record, F footprint) {
  tec::SpectralHeatIntegratord heat(basis, tec::diffusion_time_step(j.alpha, config.h_scale * o.h));
  std::vector<Eigen::Vector3d> starts;
  for (int a = 0; a < config.agents; ++a)
    starts.push_back(o.cloud.positions.col(o.starts[static_cast<std::size_t>(j.start + a) % o.starts.size()]));
  tec::ExplorerOptions<double> opt;
  opt.transport_velocity = config.transport;
  opt.limits.drive = config.unit ? tec::GradientDrive::unit : tec::GradientDrive::raw;
  opt.limits.v_max = config.v_max;
  opt.limits.a_max = config.a_max;
  const Eigen::Matrix3Xd* normals = o.cloud.has_normals() ? &o.cloud.normals : nullptr;
  tec::Explorer<double, F> ex(o.tree, heat, o.p, footprint, opt, starts, normals);
  Outcome out;
  if (record) {  // ε(t), and the run's view.html (its fields every 10 ticks, not timed)
    tec::examples::FieldFrames frames;
    const auto rec = tec::examples::run(ex, j.steps, "", frames);
    out.eps_t = rec.epsilon;
    out.us_per_tick = 1e6 * rec.seconds / j.steps;
    out.epsilon = ex.metric();
    out.untouched = ex.untouched();
    const std::string name = o.name + "_" + std::to_string(j.steps) + "ticks_start" + std::to_string(j.start);
    (void)tec::examples::write_exploration_view(
        views_dir / name, o.cloud.positions, ex, rec, frames, "exploration_sweep: " + o.name + ", start " + std::to_string(j.start),
        {{"object", o.name}, {"nK", std::to_string(j.nK)}, {"alpha", std::to_string(j.alpha)},
         {"r_a", std::to_string(1e3 * o.radius) + " mm"}, {"ticks", std::to_string(j.steps)}, {"agents", std::to_string(config.agents)}},
        o.h);
    return out;
  }
  const auto t0 = tec::bench::Clock::now();
  for (int t = 0; t < j.steps; ++t) {
    ex.step();
  }
  out.us_per_tick = 1e6 * tec::bench::seconds_since(t0) / j.steps;
  out.ran = true;
  out.epsilon = ex.metric();
  out.untouched = ex.untouched();
  return out;
}

Outcome run(const Object& o, const tec::Eigenbasisd& basis, const Job& j, bool record) {
  if (config.disk) return run_with(o, basis, j, record, tec::DiskFootprintd(o.radius));
  return run_with(o, basis, j, record, tec::GaussianFootprintd(o.radius, config.sharpness));
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}
double stdev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return v.size() > 1 ? std::sqrt(s / double(v.size() - 1)) : 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  namespace sc = tec::bench::scans;
  using tec::tools::BadInput;
  using tec::tools::real_in;
  tec::bench::BenchCli cli(
      "exploration_sweep",
      "The paper's exploration study (Figs. 6, 7, 9, 10, 11: every object x nK x alpha x start), or, with --scans "
      "and/or --ply, tec's explorer against the authors' released loop on single-view scans (docs/exploration.md, "
      "\"Real scans\"). See the file comment for the outputs.");
  int n_starts = 10, n_steps = 500;
  cli.count("--starts", n_starts, "seeded start points per object (scan mode: per scan and radius)", 1, 100000);
  cli.count("--steps", n_steps, "ticks per exploration (the study's plate also runs twice as many)", 1, 10000000, "ticks");
  std::optional<double> v_max, a_max;
  cli.custom("--vmax", [&](const std::string& t) { v_max = 1e-3 * real_in(t, "--vmax", 0, 1000, true); },
             "speed limit per tick [mm; (0, 1000]; default 3]", "MM");
  cli.custom("--amax", [&](const std::string& t) { a_max = 1e-3 * real_in(t, "--amax", 0, 1000, true); },
             "acceleration limit per tick^2 [mm; (0, 1000]; default 3 in the study (Table II), 6 in scan mode (the "
             "authors' code)]", "MM");
  double sharpness = 1, h_scale = 1;
  cli.real("--sharpness", sharpness, "S of the Gaussian footprint, eps = S / r_a (selects the Gaussian)", "", 0, 100, true);
  cli.real("--h-scale", h_scale, "h <- F h in dt = alpha h^2", "", 0, 100, true);
  bool no_transport = false, unit = false, disk = false;
  cli.flag("--no-transport", no_transport, "keep the raw 3-D velocity after the re-projection (before the trapping fix)");
  cli.flag("--unit-gradient", unit, "a = a_max grad u/|grad u| (the authors' code; scan mode's default)");
  cli.flag("--disk", disk, "flat disk footprint (scan mode's default)");

  cli.group("The study (without --scans or --ply)");
  bool quick = false, headline = false;
  int agents = 1;
  cli.flag("--quick", quick, "nK 50, 200 and alpha 1, 10, 100 only");
  cli.flag("--headline", headline, "only Fig. 11's pair, nK = 200 and alpha = 10");
  cli.count("--agents", agents, "agents sharing one coverage field", 1, 1000);

  cli.group("Scan mode (--scans, --ply; docs/exploration.md, \"Real scans\")");
  sc::Settings st;
  bool with_set = false, tec_only = false, ref_only = false, gaussian = false, raw = false;
  std::vector<sc::UserPly> user;
  std::string laplacian = "accurate";
  double leash_mm = 1e3 * st.tec.leash;
  long nk = st.nK;
  cli.flag("--scans", with_set, "run the bundled scan set (data/scans/)");
  cli.custom("--ply", [&](const std::string& f) {
    if (!std::filesystem::is_regular_file(f)) throw BadInput("--ply '" + f + "': no such file");
    user.push_back({f, 7.5e-3}); }, "also run this PLY (pure red = target); may be repeated", "FILE")
      ->trigger_on_parse();
  cli.custom("--radius", [&](const std::string& t) {
    if (user.empty()) throw BadInput("--radius must follow a --ply FILE");
    user.back().radius = 1e-3 * real_in(t, "--radius", 0, 1000, true); },
             "r_a of the --ply before it [mm; (0, 1000]; default 7.5]", "MM")->trigger_on_parse();
  cli.count("--nk", nk, "eigenpairs nK", 1L, 100000L);
  cli.real("--alpha", st.alpha, "dt = alpha h^2", "", 0, 1e6, true);
  cli.flag("--tec-only", tec_only, "run tec's explorer only");
  cli.flag("--ref-only", ref_only, "run the reference loop only");
  cli.text("--laplacian", laplacian, "tec's Laplacian (the reference always runs compat)", {"accurate", "compat"}, "MODE");
  cli.flag("--gaussian", gaussian, "the paper's Gaussian footprint (Eq. 30) instead of the disk");
  cli.flag("--raw-gradient", raw, "Eq. 6 as printed, a = clip(grad u, a_max)");
  cli.flag("--first-order", st.tec.first_order, "first-order agents");
  cli.flag("--accumulating", st.tec.accumulating, "the authors' accumulating potential instead of Eq. 4's screened one");
  cli.real("--screening", st.tec.screening_ticks, "kappa = N dt of the screened potential", "ticks", 0, 1e6, true);
  cli.real("--leash", leash_mm, "surface leash (0 = off)", "mm", 0, 1000);
  cli.count("--lookahead", st.tec.lookahead, "directions of the look-ahead drive (0 = off)", 0, 64);
  cli.real("--target-deconvolution", st.tec.deconvolve,
           "explore tec::deconvolve_target's q with a disk of F r_a (the evaluator keeps r_a; 0 = off)", "F", 0, 10);
  cli.real("--deconvolution-spread", st.tec.deconvolve_spread, "q's spreading disk, F r_a (default: the explorer's disk)",
           "F", 0, 10)
      ->default_str("the explorer's");
  cli.real("--deconvolution-mix", st.tec.deconvolve_mix, "share of p mixed into q", "MU", 0, 1);
  double tour_mm = 0, oracle_rho_mm = 3;
  cli.count("--oracle-tour", st.tec.oracle_tour, "tec::OracleTour: from tick T0 follow the receding oracle's centres (-1 = off)", -1, 100000);
  cli.count("--oracle-replan", st.tec.oracle_replan, "with --oracle-tour: re-solve every K ticks (0 = once)", 0, 100000);
  cli.count("--oracle-dwell", st.tec.oracle_dwell, "with --oracle-tour: release a goal after N ticks within rho (0 = when paid)", 0, 100000);
  cli.real("--oracle-mix", st.tec.oracle_mix, "with --oracle-tour: share of the budget on the residual demand", "MU", 0, 1);
  cli.real("--oracle-rho", oracle_rho_mm, "with --oracle-tour: a centre's neighbourhood", "mm", 0, 1000, true);
  std::string oracle_executor = "greedy";
  double oracle_sigma_mm = 1;
  cli.text("--oracle-executor", oracle_executor, "with --oracle-tour: greedy goals, or a path optimised on eps at each re-plan",
           {"greedy", "path"}, "MODE");
  cli.real("--oracle-sigma", oracle_sigma_mm, "with --oracle-executor path: width of the logistic disk of the gradient", "mm", 0, 1000, true);
  cli.count("--oracle-path-iterations", st.tec.oracle_path_iterations, "with --oracle-executor path: gradient iterations per re-plan", 0, 100000);
  cli.count("--tour-dwell", st.tec.tour_dwell, "with --tour: release a goal after N ticks within RHO of it (0 = when its budget is spent)", 0, 100000);
  cli.count("--tour-horizon", st.tec.tour_horizon, "with --tour: at tick t only the share (t + H) / T of a budget is due (0 = all)", 0, 100000);
  cli.count("--tour-after", st.tec.tour_after, "with --tour: tec's explorer runs the first T0 ticks, the tour the rest", 0, 100000);
  cli.count("--tour-touch", st.tec.tour_touch, "with --tour: until tick T1 (or all target touched) go to the nearest disks with untouched target first", 0, 100000);
  cli.real("--tour-touch-bias", st.tec.tour_touch_bias, "with --tour-touch: weight phase-1 goals by 1 + B x the ticks they are owed", "B", 0, 1e6);
  cli.real("--tour-mix", st.tec.tour_mix, "with --tour: budgets (1 - MU) w + MU p", "MU", 0, 1);
  cli.real("--tour", tour_mm, "experiment: replace tec's explorer by a tour over the oracle's disk centres, crediting dwell within RHO (0 = off)", "mm", 0, 1000);
  if (const int rc = cli.parse(argc, argv, false); rc >= 0) return rc;
  const auto dir = cli.dir();
  views_dir = dir / "views";

  const bool scan_mode = with_set || !user.empty();
  const std::vector<const char*> scan_only = {"--nk", "--alpha", "--tec-only", "--ref-only", "--laplacian", "--gaussian",
                                   "--raw-gradient", "--first-order", "--accumulating", "--screening", "--leash",
                                   "--lookahead", "--target-deconvolution", "--deconvolution-spread",
                                   "--deconvolution-mix", "--tour", "--tour-dwell", "--tour-mix", "--tour-horizon", "--tour-after", "--tour-touch", "--tour-touch-bias",
                                   "--oracle-tour", "--oracle-replan", "--oracle-dwell", "--oracle-mix", "--oracle-rho",
                                   "--oracle-executor", "--oracle-sigma", "--oracle-path-iterations"};
  const std::vector<const char*> study_only = {"--quick", "--headline", "--agents"};
  for (const char* o : scan_mode ? study_only : scan_only)
    if (cli.given(o))
      return cli.bad_input(std::string(o) + (scan_mode ? " applies to the study only (without --scans or --ply)"
                                                       : " applies to scan mode only (--scans or --ply)"));
  if (scan_mode) {
    if (tec_only && ref_only) return cli.bad_input("--tec-only and --ref-only exclude each other");
    if (disk && (gaussian || cli.given("--sharpness")))
      return cli.bad_input("--disk and --gaussian/--sharpness exclude each other");
    if (unit && raw) return cli.bad_input("--unit-gradient and --raw-gradient exclude each other");
  }
  if (const int rc = cli.make_folder(); rc >= 0) return rc;  // only once every option is valid
  if (scan_mode) {
    st.starts = n_starts;
    st.steps = n_steps;
    st.nK = nk;
    st.run_tec = !ref_only;
    st.tec.tour = 1e-3 * tour_mm;
    st.tec.oracle_rho = 1e-3 * oracle_rho_mm;
    st.tec.oracle_path = oracle_executor == "path";
    st.tec.oracle_sigma = 1e-3 * oracle_sigma_mm;
    st.run_ref = !tec_only;
    st.tec.laplacian = laplacian == "compat" ? tec::LaplacianMode::compat : tec::LaplacianMode::accurate;
    st.tec.transport = !no_transport;
    st.tec.unit = !raw;
    st.tec.disk = !(gaussian || cli.given("--sharpness"));
    st.tec.sharpness = sharpness;
    st.tec.h_scale = h_scale;
    st.tec.leash = 1e-3 * leash_mm;
    if (v_max) st.tec.v_max = *v_max;
    if (a_max) st.tec.a_max = *a_max;
    try {
      return sc::run(dir, with_set, user, st);
    } catch (const tec::Error& e) {  // a scan that cannot be read or explored: named by the library's message
      std::fprintf(stderr, "exploration_sweep: %s\n", e.what());
      return tec::tools::exit_bad_input;
    }
  }
  const int base_steps = n_steps;
  config.transport = !no_transport;
  config.sharpness = sharpness;
  config.disk = disk;
  config.h_scale = h_scale;
  config.agents = agents;
  config.unit = unit;
  if (v_max) config.v_max = *v_max;
  if (a_max) config.a_max = *a_max;
  std::vector<Index> nks = quick ? std::vector<Index>{50, 200} : std::vector<Index>{25, 50, 100, 200};
  std::vector<double> alphas = quick ? std::vector<double>{1, 10, 100} : std::vector<double>{1, 5, 10, 50, 100};
  if (headline) {  // only Fig. 11's pair
    nks = {200};
    alphas = {10};
  }
  std::fprintf(stderr,
               "variant: %s velocity, %s drive, v_max %.2f mm, a_max %.2f mm, %s footprint (sharpness %g), h x %g, "
               "%d agent(s)\n",
               config.transport ? "transported" : "raw 3-D", config.unit ? "unit-gradient" : "raw-gradient",
               1e3 * config.v_max, 1e3 * config.a_max, config.disk ? "disk" : "Gaussian", config.sharpness,
               config.h_scale, config.agents);

  std::vector<Object> objects;
  objects.reserve(3);
  {
    tec::bench::progress(0, 3, "objects: bunny + X, cup, plate; Laplacians and eigenbases (nK = 200)");
    auto bunny = tec::bunny_cloud<double>(TEC_DATA_DIR, 2996);
    Eigen::VectorXd pb = tec::spherical_target(bunny, tec::x_mask(256, 256, 40.0, 0.25));
    objects.emplace_back("bunny", std::move(bunny), std::move(pb), 7.5e-3, std::vector<int>{base_steps});
    auto cup = tec::cup_cloud<double>();
    Eigen::VectorXd pc = tec::target_from_colors(cup, tec::rules::pure_red());
    objects.emplace_back("cup", std::move(cup), std::move(pc), 7.5e-3, std::vector<int>{base_steps});
    auto plate = tec::plate_cloud<double>();
    Eigen::VectorXd pp = tec::target_from_colors(plate, tec::rules::pure_red());
    objects.emplace_back("plate", std::move(plate), std::move(pp), 15e-3, std::vector<int>{base_steps, 2 * base_steps});
  }
  const Index nK_max = nks.back();
  for (std::size_t k = 0; k < objects.size(); ++k) {
    auto& o = objects[k];
    tec::bench::progress(k, objects.size(), "pre-processing " + o.name);
    o.h = tec::point_spacing(o.tree);
    o.basis = tec::compute_eigenbasis(tec::point_cloud_laplacian(o.cloud.positions, {.n_neighbors = 40}), nK_max);
    o.starts = tec::random_start_points(o.cloud.size(), n_starts, 1);
    std::fprintf(stderr, "  %-6s %5ld points, h = %.2f mm, target %4.1f %%, r_a = %.1f mm\n", o.name.c_str(),
                 static_cast<long>(o.cloud.size()), 1e3 * o.h,
                 100.0 * double((o.p.array() > 0).count()) / double(o.cloud.size()), 1e3 * o.radius);
  }
  // truncated bases per (object, nK)
  std::vector<std::vector<tec::Eigenbasisd>> bases(objects.size());
  for (std::size_t k = 0; k < objects.size(); ++k)
    for (const Index nK : nks) {
      const auto& b = objects[k].basis;
      bases[k].emplace_back(tec::Eigenbasisd::Matrix(b.phi().leftCols(nK)), Eigen::VectorXd(b.eigenvalues().head(nK)),
                            b.mass());
    }

  std::vector<Job> jobs;
  for (int o = 0; o < int(objects.size()); ++o)
    for (const int steps : objects[static_cast<std::size_t>(o)].steps)
      for (const Index nK : nks)
        for (const double alpha : alphas)
          for (int s = 0; s < n_starts; ++s) jobs.push_back({o, steps, nK, alpha, s});
  std::vector<Outcome> outcomes(jobs.size());
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex io;
  const auto t0 = tec::bench::Clock::now();
  // SIGINT/SIGTERM: the workers finish their current exploration and take no more; what ran
  // is written, the rest is left out of every table and mean (docs/cli.md).
  tec::tools::install_stop_handler();
  tec::tools::Progress progress("explorations", double(jobs.size()), "runs");
  auto worker = [&] {
    for (;;) {
      if (tec::tools::stop_requested()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= jobs.size()) return;
      const Job& j = jobs[i];
      std::size_t nk_index = 0;
      while (nks[nk_index] != j.nK) ++nk_index;
      const bool record = j.nK == nK_max && j.alpha == 10.0;
      outcomes[i] = run(objects[static_cast<std::size_t>(j.object)], bases[static_cast<std::size_t>(j.object)][nk_index], j, record);
      const std::size_t d = done.fetch_add(1) + 1;
      std::lock_guard<std::mutex> lock(io);
      progress.update(double(d));
    }
  };

  const unsigned n_threads = std::max(1u, std::min(2u, std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < n_threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  const bool interrupted = tec::tools::stop_requested();
  progress.finish(interrupted ? std::string("interrupted (") + tec::tools::stop_signal_name() + ")" : "");
  const double wall = tec::bench::seconds_since(t0);

  tec::bench::Csv fin(dir / "sweep_final.csv", {"object", "steps", "nK", "alpha", "start", "epsilon", "untouched", "us_per_tick"});
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const Job& j = jobs[i];
    if (!outcomes[i].ran) continue;
    fin.row(objects[static_cast<std::size_t>(j.object)].name, j.steps, j.nK, j.alpha, j.start, outcomes[i].epsilon,
            outcomes[i].untouched, outcomes[i].us_per_tick);
  }
  // summaries: mean ± std over starts
  tec::bench::Csv sum(dir / "sweep_summary.csv",
                      {"object", "steps", "nK", "alpha", "eps_mean", "eps_std", "eps_min", "eps_max", "untouched_mean"});
  std::printf("exploration sweep: %zu runs on %u threads in %.1f s; epsilon after the run, mean +- std over %d starts\n",
              jobs.size(), n_threads, wall, n_starts);
  std::map<std::string, double> table_mean, table_std;
  auto key = [](int o, Index nK, double alpha) { return std::to_string(o) + "/" + std::to_string(nK) + "/" + std::to_string(alpha); };
  std::printf("%-6s %5s %5s", "object", "steps", "nK");
  for (const double a : alphas) std::printf("   alpha=%-9g", a);
  std::printf("\n");
  for (int o = 0; o < int(objects.size()); ++o)
    for (const int steps : objects[static_cast<std::size_t>(o)].steps)
      for (const Index nK : nks) {
        std::printf("%-6s %5d %5ld", objects[static_cast<std::size_t>(o)].name.c_str(), steps, static_cast<long>(nK));
        for (const double alpha : alphas) {
          std::vector<double> e, u;
          for (std::size_t i = 0; i < jobs.size(); ++i)
            if (outcomes[i].ran && jobs[i].object == o && jobs[i].steps == steps && jobs[i].nK == nK && jobs[i].alpha == alpha) {
              e.push_back(outcomes[i].epsilon);
              u.push_back(outcomes[i].untouched);
            }
          if (e.empty()) {
            std::printf("   %-15s ", "(not run)");
            continue;
          }
          std::printf("   %.3f+-%.3f ", mean(e), stdev(e));
          if (steps == objects[static_cast<std::size_t>(o)].steps.front()) {
            table_mean[key(o, nK, alpha)] = mean(e);
            table_std[key(o, nK, alpha)] = stdev(e);
          }
          sum.row(objects[static_cast<std::size_t>(o)].name, steps, nK, alpha, mean(e), stdev(e),
                  *std::min_element(e.begin(), e.end()), *std::max_element(e.begin(), e.end()), mean(u));
        }
        std::printf("\n");
      }
  // ε(t) for nK = nK_max, α = 10
  {
    tec::bench::Csv et(dir / "sweep_epsilon_t.csv", {"object", "steps", "start", "tick", "epsilon"});
    tec::bench::Csv es(dir / "sweep_epsilon_t_summary.csv", {"object", "steps", "tick", "eps_mean", "eps_std"});
    for (int o = 0; o < int(objects.size()); ++o)
      for (const int steps : objects[static_cast<std::size_t>(o)].steps) {
        std::vector<const Outcome*> runs;
        for (std::size_t i = 0; i < jobs.size(); ++i)
          if (outcomes[i].ran && jobs[i].object == o && jobs[i].steps == steps && jobs[i].nK == nK_max && jobs[i].alpha == 10.0) {
            runs.push_back(&outcomes[i]);
            for (std::size_t t = 0; t < outcomes[i].eps_t.size(); ++t)
              et.row(objects[static_cast<std::size_t>(o)].name, steps, jobs[i].start, t, outcomes[i].eps_t[t]);
          }
        if (runs.empty()) continue;
        for (std::size_t t = 0; t < runs[0]->eps_t.size(); ++t) {
          std::vector<double> v;
          for (const auto* r : runs) v.push_back(r->eps_t[t]);
          es.row(objects[static_cast<std::size_t>(o)].name, steps, t, mean(v), stdev(v));
        }
      }
  }
  // plots: one data file per object and plot (rows nK or alpha, columns mean/std pairs)
  std::string nk_plot = "set multiplot layout 1,3 title 'epsilon after the run vs nK (mean +- std over starts)'\n"
                        "set datafile separator whitespace\nset logscale x 2\nset xlabel 'nK'\nset ylabel 'epsilon'\n"
                        "set yrange [0:1]\nset key bottom left\n";
  std::string alpha_plot = "set multiplot layout 1,3 title 'epsilon after the run vs alpha (mean +- std over starts)'\n"
                           "set datafile separator whitespace\nset logscale x\nset xlabel 'alpha'\nset ylabel 'epsilon'\n"
                           "set yrange [0:1]\nset key bottom left\n";
  for (int o = 0; o < int(objects.size()); ++o) {
    const auto& ob = objects[static_cast<std::size_t>(o)];
    const std::string fn = "sweep_nk_" + ob.name + ".dat", fa = "sweep_alpha_" + ob.name + ".dat";
    {
      std::ofstream f(dir / fn);
      for (const Index nK : nks) {
        f << nK;
        for (const double a : alphas) f << ' ' << table_mean[key(o, nK, a)] << ' ' << table_std[key(o, nK, a)];
        f << '\n';
      }
      std::ofstream g(dir / fa);
      for (const double a : alphas) {
        g << a;
        for (const Index nK : nks) g << ' ' << table_mean[key(o, nK, a)] << ' ' << table_std[key(o, nK, a)];
        g << '\n';
      }
    }
    const std::string title = "set title '" + ob.name + ", " + std::to_string(ob.steps.front()) + " ticks'\nplot ";
    nk_plot += title;
    for (std::size_t a = 0; a < alphas.size(); ++a)
      nk_plot += std::string(a ? ", " : "") + "'" + fn + "' u 1:" + std::to_string(2 + 2 * a) + ":" +
                 std::to_string(3 + 2 * a) + " w yerrorlines t 'alpha = " + std::to_string(int(alphas[a])) + "'";
    nk_plot += "\n";
    alpha_plot += title;
    for (std::size_t k = 0; k < nks.size(); ++k)
      alpha_plot += std::string(k ? ", " : "") + "'" + fa + "' u 1:" + std::to_string(2 + 2 * k) + ":" +
                    std::to_string(3 + 2 * k) + " w yerrorlines t 'nK = " + std::to_string(nks[k]) + "'";
    alpha_plot += "\n";
  }
  // bench_util's terminals are 900x600: widen the one in use (the output file stays set)
  const std::string wide = "if (GPVAL_TERM eq 'pngcairo') { set terminal pngcairo size 1500,480 noenhanced } "
                           "else { set terminal svg size 1500,480 noenhanced }\n";
  nk_plot += "unset multiplot\n";
  alpha_plot += "unset multiplot\n";
  tec::bench::gnuplot(dir, "sweep_nk", wide + nk_plot);
  tec::bench::gnuplot(dir, "sweep_alpha", wide + alpha_plot);
  std::string et_plot = "set title 'epsilon(t), nK = " + std::to_string(nK_max) +
                        ", alpha = 10: mean +- std over starts (Fig. 11)'\nset xlabel 'tick'\nset ylabel 'epsilon'\n"
                        "set yrange [0:1.05]\nset key top right\nset style fill transparent solid 0.2 noborder\nplot ";
  bool first = true;
  for (const auto& o : objects)
    for (const int steps : o.steps) {
      const std::string sel = "(strcol(1) eq '" + o.name + "' && $2 == " + std::to_string(steps) + ")";
      et_plot += std::string(first ? "" : ", ") + "'sweep_epsilon_t_summary.csv' u (" + sel + " ? $3 : 1/0):($4-$5):($4+$5) w filledcurves notitle, '' u (" +
                 sel + " ? $3 : 1/0):4 w l lw 2 t '" + o.name + " (" + std::to_string(steps) + ")'";
      first = false;
    }
  tec::bench::gnuplot(dir, "sweep_epsilon_t", et_plot);
  std::printf("wrote the CSVs and sweep_nk, sweep_alpha, sweep_epsilon_t (.png/.svg) in %s\n", dir.string().c_str());
  if (interrupted) {
    std::fprintf(stderr, "exploration_sweep: interrupted by %s after %zu of %zu explorations: the tables hold those\n",
                 tec::tools::stop_signal_name(), std::size_t(done), jobs.size());
    return tec::tools::interrupted_exit_code();
  }
  return 0;
}
