#pragma once
// exploration_sweep --scans / --ply: tec's explorer against the authors' released loop
// (reference_loop.hpp) on single-view scans (data/scans/, made by make_scans.cpp), same data,
// same seeded starts, one evaluator. See docs/exploration.md, "Real scans".
//
// Evaluator (identical for both methods): at every tick the position where the method applied
// its footprint (tec: the projected point x'_a; reference: its raw agent position, where its
// coverage query is centred) covers every cloud point within r_a (3-D distance, the flat
// disk/ball of radius r_a), +1 per tick. untouched(t) = fraction of target points (p > 0)
// never covered; ε(t) = ‖max(p̂ − ĉ, 0)‖₂ / ‖p̂‖₂ with ĉ = c/Σc of this evaluator.
// Flight: a run of more than 20 consecutive ticks whose applied positions are all more than
//   5 mm from their nearest cloud point (one flight per such run).
// Stall: after tick 100, a window of 100 consecutive ticks whose applied positions all lie
//   within 15 mm of the window's centroid while target points are still untouched at the
//   window's last tick; a start counts once (its first such window).

#include "bench_util.hpp"
#include "reference_loop.hpp"

#include <tec/cloud/cloud.hpp>
#include <tec/ergodic/ergodic.hpp>
#include <tec/ergodic/oracle_tour.hpp>
#include <tec/spectral/spectral.hpp>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace tec::bench::scans {

// tec's switches (defaults: the library's defaults, with the authors' limits).
struct TecSwitches {
  bool transport = true;    // --no-transport
  double sharpness = 1.0;   // --sharpness S (Gaussian eps = S / r_a)
  bool disk = true;         // --disk (default) | --gaussian
  bool unit = true;         // --unit-gradient (default) | --raw-gradient
  bool first_order = false; // --first-order: AgentModel::first_order
  double v_max = 3e-3;      // --vmax MM
  double a_max = 6e-3;      // --amax MM
  double h_scale = 1.0;     // --h-scale F
  tec::LaplacianMode laplacian = tec::LaplacianMode::accurate;  // --laplacian accurate|compat
  bool accumulating = false;        // --accumulating: the authors' potential (tec default: screened, Eq. 4)
  double screening_ticks = 10;      // --screening N: kappa = N dt
  double leash = 4e-3;              // --leash MM (0 = off)
  int lookahead = 16;               // --lookahead N: ExplorerOptions::lookahead (0 = off; the tools' default 16)
  double deconvolve = 0;            // --target-deconvolution F: explorer footprint F r_a on tec::deconvolve_target's q (0 = off)
  double deconvolve_spread = -1;    // --deconvolution-spread F: q's spreading disk F r_a (default: the explorer's footprint)
  double deconvolve_mix = 0.1;      // --deconvolution-mix MU: share of p in q
  double tour = 0;                  // --tour RHO_MM: replace the explorer by the oracle tour (run_tour; 0 = off)
  int tour_dwell = 0;               // --tour-dwell N: release a goal after N ticks there (0 = when its budget is spent)
  double tour_mix = 0;              // --tour-mix MU: budgets from (1 - MU) w + MU p^ (every target point gets some)
  int tour_after = 0;               // --tour-after T0: tec's explorer runs ticks 1..T0, the tour the rest (its ticks credited too)
  int tour_touch = 0;               // --tour-touch T1: until T1 (or all target touched) goals are disks with untouched target
  double tour_touch_bias = 0;       // --tour-touch-bias B: phase-1 score x (1 + B x the ticks owed within rho)
  int tour_horizon = 0;             // --tour-horizon H: at tick t only the share (t + H) / T of each budget is due (0 = all from the start)
  int oracle_tour = -1;             // --oracle-tour T0: tec::OracleTour from tick T0 (the library's receding tour; -1 = off)
  int oracle_replan = 50;           // --oracle-replan K: re-solve every K ticks (0 = once)
  double oracle_rho = 3e-3;         // --oracle-rho MM
  int oracle_dwell = 2;             // --oracle-dwell N
  double oracle_mix = 0.1;          // --oracle-mix MU
  bool oracle_path = false;         // --oracle-executor path: the optimised path instead of greedy goals
  double oracle_sigma = 1e-3;       // --oracle-sigma MM
  int oracle_path_iterations = 60;  // --oracle-path-iterations N
};

struct Settings {
  int starts = 10, steps = 500;
  Index nK = 200;
  double alpha = 10;
  bool run_tec = true, run_ref = true;
  TecSwitches tec;
};

// THE place where tec's explorer is configured: options and footprint. `body(explorer)`
// runs with the constructed explorer (the footprint type is a template parameter).
template <class Body>
void with_tec_explorer(const TecSwitches& sw, const tec::KdTree<double>& tree, const tec::SpectralHeatIntegratord& heat,
                       const Eigen::VectorXd& p, double radius, const Eigen::Vector3d& start, Body&& body) {
  tec::ExplorerOptions<double> opt;
  opt.transport_velocity = sw.transport;
  opt.limits.drive = sw.unit ? tec::GradientDrive::unit : tec::GradientDrive::raw;
  opt.model = sw.first_order ? tec::AgentModel::first_order : tec::AgentModel::second_order;
  opt.limits.v_max = sw.v_max;
  opt.limits.a_max = sw.a_max;
  opt.potential = sw.accumulating ? tec::PotentialModel::accumulating : tec::PotentialModel::screened;
  opt.screening_ticks = sw.screening_ticks;
  opt.surface_leash = sw.leash;
  opt.lookahead = sw.lookahead;
  const std::vector<Eigen::Vector3d> starts{start};
  if (sw.disk) {
    tec::Explorer<double, tec::DiskFootprintd> ex(tree, heat, p, tec::DiskFootprintd(radius), opt, starts);
    body(ex);
  } else {
    tec::Explorer<double, tec::GaussianFootprintd> ex(tree, heat, p, tec::GaussianFootprintd(radius, sw.sharpness), opt,
                                                      starts);
    body(ex);
  }
}

inline std::string describe(const TecSwitches& s) {
  char buf[512];
  char dec[200] = "";
  if (s.tour > 0) {
    std::snprintf(buf, sizeof buf, "NOT tec's explorer: the oracle tour (run_tour), rho %.1f mm, v_max %.1f mm, a_max %.1f mm",
                  1e3 * s.tour, 1e3 * s.v_max, 1e3 * s.a_max);
    return buf;
  }
  if (s.oracle_tour >= 0)
    std::snprintf(dec, sizeof dec, ", receding oracle tour from tick %d (re-plan every %d, rho %.1f mm, dwell %d, mix %g%s)", s.oracle_tour,
                  s.oracle_replan, 1e3 * s.oracle_rho, s.oracle_dwell, s.oracle_mix, s.oracle_path ? ", optimised path" : "");
  if (s.deconvolve > 0)
    std::snprintf(dec, sizeof dec, ", deconvolved target (explorer disk %g r_a, spread %g r_a, mix %g)", s.deconvolve,
                  s.deconvolve_spread >= 0 ? s.deconvolve_spread : s.deconvolve, s.deconvolve_mix);
  char potential[64];
  if (s.accumulating) std::snprintf(potential, sizeof potential, "accumulating potential");
  else std::snprintf(potential, sizeof potential, "screened potential (kappa = %g dt)", s.screening_ticks);
  std::snprintf(buf, sizeof buf,
                "%s, %s%s drive, %s footprint (sharpness %g), %s velocity, leash %.1f mm, %s Laplacian, v_max %.1f mm, "
                "a_max %.1f mm, h x %g, look-ahead %d%s",
                potential, s.first_order ? "first-order agent, " : "", s.unit ? "unit" : "raw", s.disk ? "disk" : "Gaussian", s.sharpness,
                s.transport ? "transported" : "raw 3-D", 1e3 * s.leash,
                s.laplacian == tec::LaplacianMode::compat ? "compat" : "accurate", 1e3 * s.v_max, 1e3 * s.a_max, s.h_scale, s.lookahead, dec);
  return buf;
}

struct Scan {
  std::string name;
  tec::PointCloud<double> cloud;
  Eigen::VectorXd p;
  std::vector<double> radii;
  tec::KdTree<double> tree;
  double h = 0;
  tec::Eigenbasisd basis_tec, basis_ref;
  std::vector<Index> starts;
  std::map<double, Eigen::VectorXd> deconvolved;  // r_a -> the explorer's target q (--target-deconvolution)
  std::map<double, Eigen::VectorXd> oracle;       // r_a -> the oracle's centre time shares w (--tour)
  Scan(std::string n, tec::PointCloud<double> c, std::vector<double> r)
      : name(std::move(n)), cloud(std::move(c)), radii(std::move(r)), tree(cloud) {}
};

// The one evaluator.
class Evaluator {
 public:
  Evaluator(const tec::KdTree<double>& tree, const Eigen::VectorXd& p, double radius)
      : tree_(tree), p_hat_(p / p.sum()), r_(radius), c_(Eigen::VectorXd::Zero(p.size())) {
    for (Index i = 0; i < p.size(); ++i) n_target_ += p[i] > 0;
    untouched_ = n_target_;
    nb_.reserve(tree.size());
  }
  // returns the distance from q to its nearest cloud point
  double add(const Eigen::Vector3d& q) {
    tree_.radius(q, r_, tree_.size(), nb_);
    for (const Index i : nb_.indices) {
      if (c_[i] == 0 && p_hat_[i] > 0) --untouched_;
      c_[i] += 1;
    }
    tree_.knn(q, 1, nn_);
    return std::sqrt(nn_.sq_distances[0]);
  }
  [[nodiscard]] double untouched() const { return double(untouched_) / double(n_target_); }
  [[nodiscard]] Index untouched_count() const { return untouched_; }
  [[nodiscard]] double epsilon() const { return tec::ergodic_metric(p_hat_, c_); }

 private:
  const tec::KdTree<double>& tree_;
  Eigen::VectorXd p_hat_;
  double r_;
  Eigen::VectorXd c_;
  Index n_target_ = 0, untouched_ = 0;
  tec::Neighbors<double> nb_, nn_;
};

struct Run {
  std::vector<double> untouched, epsilon, off;  // per tick 1..T (index t-1)
  std::vector<Eigen::Matrix<double, 6, 1>> traj;
  std::vector<Index> untouched_count;
  int flights = 0, flight_ticks = 0, stall_tick = -1;
  double max_off = 0, us_per_tick = 0;
  double us_record = 0, replan_s = 0;  // --oracle-tour: the tour's record per tick (us), its re-plans in all (s)
  int replans = 0;
};

// flights and stalls from a finished run (definitions at the top of this file)
inline void classify(Run& r) {
  const int T = static_cast<int>(r.off.size());
  int run = 0;
  for (int t = 0; t < T; ++t) {
    r.max_off = std::max(r.max_off, r.off[static_cast<std::size_t>(t)]);
    if (r.off[static_cast<std::size_t>(t)] > 5e-3) {
      ++run;
      if (run == 21) ++r.flights;
    } else {
      if (run > 20) r.flight_ticks += run;
      run = 0;
    }
  }
  if (run > 20) r.flight_ticks += run;
  for (int end = 100 + 99; end < T && r.stall_tick < 0; ++end) {  // window [end-99, end], ticks >= 100 (0-based 99..)
    if (r.untouched_count[static_cast<std::size_t>(end)] == 0) continue;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int t = end - 99; t <= end; ++t) c += r.traj[static_cast<std::size_t>(t)].head<3>();
    c /= 100.0;
    bool inside = true;
    for (int t = end - 99; t <= end && inside; ++t) inside = (r.traj[static_cast<std::size_t>(t)].head<3>() - c).norm() <= 15e-3;
    if (inside) r.stall_tick = end - 99 + 1;  // 1-based tick where the window starts
  }
}

inline Run run_tec(const Scan& s, double radius, const Settings& st, int start) {
  Run r;
  tec::SpectralHeatIntegratord heat(s.basis_tec, tec::diffusion_time_step(st.alpha, st.tec.h_scale * s.h));
  Evaluator ev(s.tree, s.p, radius);
  const bool dec = st.tec.deconvolve > 0;
  with_tec_explorer(st.tec, s.tree, heat, dec ? s.deconvolved.at(radius) : s.p, dec ? st.tec.deconvolve * radius : radius,
                    s.cloud.positions.col(s.starts[static_cast<std::size_t>(start)]),
                    [&](auto& ex) {
                      const auto t0 = tec::bench::Clock::now();
                      double t_step = 0, t_record = 0;
                      std::optional<tec::OracleTour<double>> tour;
                      if (st.tec.oracle_tour >= 0)
                        tour.emplace(s.tree, s.p,
                                     tec::OracleTourOptions<double>{.radius = radius, .ticks = st.steps, .start_tick = st.tec.oracle_tour,
                                                                    .replan_every = st.tec.oracle_replan, .rho = st.tec.oracle_rho,
                                                                    .dwell = st.tec.oracle_dwell, .mix = st.tec.oracle_mix,
                                                                    .reach = st.tec.v_max + 0.5 * st.tec.a_max,
                                                                    .executor = st.tec.oracle_path ? tec::OracleExecutor::path
                                                                                                   : tec::OracleExecutor::greedy,
                                                                    .v_max = st.tec.v_max, .a_max = st.tec.a_max,
                                                                    .sigma = st.tec.oracle_sigma,
                                                                    .path_iterations = st.tec.oracle_path_iterations});
                      for (int t = 0; t < st.steps; ++t) {
                        if (tour && tour->replan_due()) {
                          tour->set_agent_state(ex.agent_position(0), ex.agent_velocity(0));
                          const auto rep = tour->replan();  // between ticks, timed apart from the step
                          r.replan_s += rep.seconds;
                          if (std::getenv("TEC_TOUR_LOG"))  // each re-plan's bound on stderr (docs/exploration.md)
                            std::fprintf(stderr, "replan start %d tick %ld: %d it, %.3f s, eps now %.4f, oracle bound at T %.4f, path %.4f -> %.4f (%d steps)\n", start,
                                         static_cast<long>(rep.tick), rep.iterations, rep.seconds, rep.epsilon_now, rep.epsilon,
                                         rep.path_start, rep.path_epsilon, rep.path_steps);
                          ++r.replans;
                          if (tour->has_goal()) ex.set_goal(0, tour->goal());
                          else ex.clear_goal(0);
                        }
                        const auto a = tec::bench::Clock::now();
                        ex.step();
                        t_step += tec::bench::seconds_since(a);
                        const auto& o = ex.output(0);
                        if (tour) {
                          const auto b = tec::bench::Clock::now();
                          tour->record(o.position);
                          if (tour->has_goal()) ex.set_goal(0, tour->goal());
                          else ex.clear_goal(0);
                          t_record += tec::bench::seconds_since(b);
                        }
                        r.off.push_back(ev.add(o.position));
                        r.untouched.push_back(ev.untouched());
                        r.untouched_count.push_back(ev.untouched_count());
                        r.epsilon.push_back(ev.epsilon());
                        Eigen::Matrix<double, 6, 1> row;
                        row << o.position, o.normal;
                        r.traj.push_back(row);
                      }
                      (void)t0;
                      r.us_per_tick = 1e6 * t_step / st.steps;
                      r.us_record = 1e6 * t_record / st.steps;
                    });
  classify(r);
  return r;
}

// --tour RHO: not tec's explorer, an experiment on the second idea of "The plate at 15 mm": a
// tour over the oracle's disk centres. Centre j has a budget of T w_j ticks (w: the oracle's time
// shares, deconvolve_target's weights); a tick at x credits one tick to the centres within RHO of
// x, in proportion to their remaining budgets. The next goal is the centre that maximises the
// budget left within RHO of it over 1 + distance / (v_max + a_max / 2); it is kept until its
// neighbourhood's budget is spent. The agent is the protocol's second-order one (x <- x + v + a/2,
// v <- clip(v + a, v_max), |a| <= a_max) with the dead-beat a = clip(2 (goal - x - v), a_max), and
// it is applied at its nearest cloud point.
inline Run run_tour(const Scan& s, double radius, const Settings& st, int start) {
  Run r;
  const Eigen::VectorXd& w = s.oracle.at(radius);
  const double rho = st.tec.tour, reach = st.tec.v_max + 0.5 * st.tec.a_max;
  Evaluator ev(s.tree, s.p, radius);
  std::vector<Index> keep;
  for (Index j = 0; j < w.size(); ++j)
    if (w[j] > 1e-4 * w.maxCoeff() || (st.tec.tour_mix > 0 && s.p[j] > 0)) keep.push_back(j);
  std::vector<std::vector<Index>> near(keep.size());
  tec::Neighbors<double> nb;
  for (std::size_t k = 0; k < keep.size(); ++k) {
    s.tree.radius(s.cloud.positions.col(keep[k]), rho, s.tree.size(), nb);
    near[k] = nb.indices;
  }
  // for --tour-touch: each kept centre's r_a disk, and which target points the tour has touched
  std::vector<std::vector<Index>> disk(st.tec.tour_touch > 0 ? keep.size() : 0);
  for (std::size_t k = 0; k < disk.size(); ++k) {
    s.tree.radius(s.cloud.positions.col(keep[k]), radius, s.tree.size(), nb);
    for (const Index i : nb.indices)
      if (s.p[i] > 0) disk[k].push_back(i);
  }
  std::vector<char> touched(static_cast<std::size_t>(s.p.size()), 0);
  bool touching = st.tec.tour_touch > 0;
  const Eigen::VectorXd total = double(st.steps) * ((1 - st.tec.tour_mix) * w + st.tec.tour_mix * s.p / s.p.sum());
  Eigen::VectorXd spent = Eigen::VectorXd::Zero(total.size());
  double due = 1;
  Eigen::Vector3d x = s.cloud.positions.col(s.starts[static_cast<std::size_t>(start)]), v = Eigen::Vector3d::Zero();
  long goal = -1;
  int at_goal = 0;
  double t_step = 0;
  auto credit = [&](Index at) {  // one tick at point `at`, shared in proportion to what is owed within rho
    s.tree.radius(s.cloud.positions.col(at), rho, s.tree.size(), nb);
    double pos = 0;
    for (const Index i : nb.indices) pos += std::max(due * total[i] - spent[i], 0.0);
    if (pos > 0)
      for (const Index i : nb.indices) spent[i] += std::max(due * total[i] - spent[i], 0.0) * std::min(1.0, 1.0 / pos);
  };
  auto record = [&](const Eigen::Vector3d& applied, const Eigen::Vector3d& normal) {
    r.off.push_back(ev.add(applied));
    r.untouched.push_back(ev.untouched());
    r.untouched_count.push_back(ev.untouched_count());
    r.epsilon.push_back(ev.epsilon());
    Eigen::Matrix<double, 6, 1> row;
    row << applied, normal;
    r.traj.push_back(row);
  };
  const int t0 = std::min(st.tec.tour_after, st.steps);
  if (t0 > 0) {
    tec::SpectralHeatIntegratord heat(s.basis_tec, tec::diffusion_time_step(st.alpha, st.tec.h_scale * s.h));
    with_tec_explorer(st.tec, s.tree, heat, s.p, radius, x, [&](auto& ex) {
      Eigen::Vector3d prev = x;
      for (int t = 0; t < t0; ++t) {
        const auto a0 = tec::bench::Clock::now();
        ex.step();
        t_step += tec::bench::seconds_since(a0);
        const auto& o = ex.output(0);
        s.tree.knn(o.position, 1, nb);
        credit(nb.indices[0]);
        record(o.position, o.normal);
        v = o.position - prev;
        prev = o.position;
      }
      x = prev;
      if (v.norm() > st.tec.v_max) v *= st.tec.v_max / v.norm();
    });
  }
  for (int t = t0; t < st.steps; ++t) {
    const auto a0 = tec::bench::Clock::now();
    if (st.tec.tour_horizon > 0) due = std::min(1.0, double(t + st.tec.tour_horizon) / double(st.steps));
    auto owed = [&](Index i) { return std::max(due * total[i] - spent[i], 0.0); };
    auto left = [&](std::size_t k) {
      double b = 0;
      for (const Index i : near[k]) b += owed(i);
      return b;
    };
    if (touching && t >= st.tec.tour_touch) touching = false, goal = -1;
    if (touching && (goal < 0 || at_goal >= 1)) {  // phase 1: the nearest disks with untouched target, one tick each
      at_goal = 0;
      double best = 0;
      goal = -1;
      for (std::size_t k = 0; k < keep.size(); ++k) {
        double fresh = 0;
        for (const Index i : disk[k]) fresh += touched[static_cast<std::size_t>(i)] ? 0.0 : 1.0;
        const double d = 1 + (s.cloud.positions.col(keep[k]) - x).norm() / reach;
        const double sc = fresh * (1 + st.tec.tour_touch_bias * (fresh > 0 ? left(k) : 0.0)) / (d * d);
        if (sc > best) best = sc, goal = static_cast<long>(k);
      }
      if (goal < 0) touching = false;  // everything touched
    }
    if (!touching && (goal < 0 || left(static_cast<std::size_t>(goal)) <= 1e-9 || (st.tec.tour_dwell > 0 && at_goal >= st.tec.tour_dwell))) {
      at_goal = 0;
      const long previous = goal;
      double best = -1;
      for (std::size_t k = 0; k < keep.size(); ++k) {
        const double sc = left(k) / (1 + (s.cloud.positions.col(keep[k]) - x).norm() / reach);
        if (sc > best && static_cast<long>(k) != previous) best = sc, goal = static_cast<long>(k);
      }
    }
    const Eigen::Vector3d g = s.cloud.positions.col(keep[static_cast<std::size_t>(goal)]);
    Eigen::Vector3d a = 2 * (g - x - v);
    if (a.norm() > st.tec.a_max) a *= st.tec.a_max / a.norm();
    x += v + 0.5 * a;
    v += a;
    if (v.norm() > st.tec.v_max) v *= st.tec.v_max / v.norm();
    s.tree.knn(x, 1, nb);
    const Index at = nb.indices[0];
    if ((s.cloud.positions.col(at) - g).norm() <= rho) ++at_goal;
    credit(at);
    if (touching) {
      s.tree.radius(s.cloud.positions.col(at), radius, s.tree.size(), nb);
      for (const Index i : nb.indices) touched[static_cast<std::size_t>(i)] = 1;
    }
    t_step += tec::bench::seconds_since(a0);
    record(s.cloud.positions.col(at), Eigen::Vector3d::UnitZ());
  }
  r.us_per_tick = 1e6 * t_step / st.steps;
  classify(r);
  return r;
}

inline Run run_ref(const Scan& s, double radius, const Settings& st, int start) {
  Run r;
  tec::bench::ReferenceParams prm;
  prm.radius = radius;
  prm.v_max = st.tec.v_max;
  prm.a_max = st.tec.a_max;
  prm.dt = tec::diffusion_time_step(st.alpha, s.h);
  tec::bench::ReferenceLoop loop(s.tree, s.basis_ref, s.p, prm, s.cloud.positions.col(s.starts[static_cast<std::size_t>(start)]));
  Evaluator ev(s.tree, s.p, radius);
  double t_step = 0;
  for (int t = 0; t < st.steps; ++t) {
    const auto a = tec::bench::Clock::now();
    const auto tick = loop.step();
    t_step += tec::bench::seconds_since(a);
    r.off.push_back(ev.add(tick.applied));
    r.untouched.push_back(ev.untouched());
    r.untouched_count.push_back(ev.untouched_count());
    r.epsilon.push_back(ev.epsilon());
    Eigen::Matrix<double, 6, 1> row;
    row << tick.applied, tick.normal;
    r.traj.push_back(row);
  }
  r.us_per_tick = 1e6 * t_step / st.steps;
  classify(r);
  return r;
}

inline double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}
inline double stdev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return v.size() > 1 ? std::sqrt(s / double(v.size() - 1)) : 0.0;
}

struct UserPly {
  std::string file;
  double radius;
};

inline int run(const std::filesystem::path& dir, bool with_set, const std::vector<UserPly>& user, const Settings& st) {
  std::vector<std::unique_ptr<Scan>> scans;
  auto load = [&](const std::string& name, const std::filesystem::path& file, std::vector<double> radii) {
    auto cloud = tec::read_ply<double>(file);
    auto sc = std::make_unique<Scan>(name, std::move(cloud), std::move(radii));
    sc->p = tec::target_from_colors(sc->cloud, tec::rules::pure_red());
    if (!(sc->p.sum() > 0))
      throw tec::InvalidArgument("exploration_sweep: '" + file.string() + "' has no target (no pure-red point)");
    scans.push_back(std::move(sc));
  };
  if (with_set) {
    const std::filesystem::path set = std::filesystem::path(TEC_DATA_DIR) / "scans";
    load("bunny", set / "bunny.ply", {7.5e-3});
    load("cup", set / "cup.ply", {7.5e-3});
    load("plate", set / "plate.ply", {7.5e-3, 15e-3});
    load("halfcyl", set / "halfcyl.ply", {7.5e-3});
  }
  for (const auto& u : user) load(std::filesystem::path(u.file).stem().string(), u.file, {u.radius});
  for (std::size_t k = 0; k < scans.size(); ++k) {
    auto& s = *scans[k];
    tec::bench::progress(k, scans.size(), "pre-processing " + s.name + " (Laplacians, eigenbases nK = " + std::to_string(st.nK) + ")");
    if (s.cloud.size() <= st.nK)
      throw tec::InvalidArgument("exploration_sweep: " + s.name + " has " + std::to_string(s.cloud.size()) +
                                 " points, not more than nK = " + std::to_string(st.nK));
    s.h = tec::point_spacing(s.tree);
    if (st.run_tec)
      s.basis_tec = tec::compute_eigenbasis(
          tec::point_cloud_laplacian(s.cloud.positions, {.n_neighbors = 40, .mode = st.tec.laplacian}), st.nK);
    if (st.run_ref)
      s.basis_ref = tec::compute_eigenbasis(
          tec::point_cloud_laplacian(s.cloud.positions, {.n_neighbors = 40, .mode = tec::LaplacianMode::compat}), st.nK);
    s.starts = tec::random_start_points(s.cloud.size(), st.starts, 1);
    if (st.run_tec && st.tec.tour > 0)
      for (const double rad : s.radii)
        s.oracle[rad] = tec::deconvolve_target(s.tree, s.p, tec::TargetDeconvolutionOptions<double>{.radius = rad, .mix = 0}).weights;
    if (st.run_tec && st.tec.deconvolve > 0)
      for (const double rad : s.radii) {
        const auto t_dec = tec::bench::Clock::now();
        const double spread = st.tec.deconvolve_spread >= 0 ? st.tec.deconvolve_spread : st.tec.deconvolve;
        const auto d = tec::deconvolve_target(s.tree, s.p,
                                              tec::TargetDeconvolutionOptions<double>{.radius = rad, .spread_radius = spread * rad,
                                                                                      .mix = st.tec.deconvolve_mix});
        s.deconvolved[rad] = d.target;
        std::fprintf(stderr, "  %-8s r_a %.1f mm: deconvolved target, %ld centres, %d iterations in %.2f s; eps of the oracle %.3f, of disks at p %.3f\n",
                     s.name.c_str(), 1e3 * rad, static_cast<long>(d.centres), d.iterations, tec::bench::seconds_since(t_dec), d.epsilon,
                     d.epsilon_plain);
      }
    std::fprintf(stderr, "  %-8s %5ld points, %4ld target, h = %.2f mm\n", s.name.c_str(), static_cast<long>(s.cloud.size()),
                 static_cast<long>((s.p.array() > 0).count()), 1e3 * s.h);
  }
  struct Job {
    std::size_t scan;
    double radius;
    int method;  // 0 tec, 1 reference
    int start;
  };
  std::vector<Job> jobs;
  for (std::size_t k = 0; k < scans.size(); ++k)
    for (const double r : scans[k]->radii)
      for (int m = 0; m < 2; ++m)
        if ((m == 0 && st.run_tec) || (m == 1 && st.run_ref))
          for (int s = 0; s < st.starts; ++s) jobs.push_back({k, r, m, s});
  std::vector<Run> runs(jobs.size());
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex io;
  const auto t0 = tec::bench::Clock::now();
  tec::tools::Progress progress("scan runs", double(jobs.size()), "runs");
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= jobs.size()) return;
      const Job& j = jobs[i];
      runs[i] = j.method == 0 ? (st.tec.tour > 0 ? run_tour(*scans[j.scan], j.radius, st, j.start) : run_tec(*scans[j.scan], j.radius, st, j.start)) : run_ref(*scans[j.scan], j.radius, st, j.start);
      const std::size_t d = done.fetch_add(1) + 1;
      std::lock_guard<std::mutex> lock(io);
      progress.update(double(d));
    }
  };
  const unsigned n_threads = std::max(1u, std::min(2u, std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < n_threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  progress.finish();
  const double wall = tec::bench::seconds_since(t0);

  const char* method_name[2] = {"tec", "reference"};
  auto mm = [](double r) { return tec::bench::format_fixed(1e3 * r, 1); };
  std::filesystem::create_directories(dir / "trajectories");
  {
    tec::bench::Csv ticks(dir / "scans_ticks.csv", {"scan", "radius_mm", "method", "start", "start_index", "tick", "untouched",
                                                   "epsilon", "distance_to_cloud_mm"});
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      const Job& j = jobs[i];
      const auto& s = *scans[j.scan];
      const auto& r = runs[i];
      const std::string stem = s.name + "_r" + mm(j.radius) + "_" + method_name[j.method] + "_s" + std::to_string(j.start);
      tec::bench::Csv tr(dir / "trajectories" / (stem + ".csv"), {"tick", "x", "y", "z", "nx", "ny", "nz"});
      for (std::size_t t = 0; t < r.traj.size(); ++t) {
        const auto& q = r.traj[t];
        tr.row(t + 1, q[0], q[1], q[2], q[3], q[4], q[5]);
        ticks.row(s.name, mm(j.radius), method_name[j.method], j.start, s.starts[static_cast<std::size_t>(j.start)], t + 1,
                  r.untouched[t], r.epsilon[t], 1e3 * r.off[t]);
      }
    }
  }
  const int checkpoints[4] = {100, 200, 300, 500};
  tec::bench::Csv per_start(dir / "scans_per_start.csv",
                            {"scan", "radius_mm", "method", "start", "start_index", "untouched_100", "untouched_200", "untouched_300",
                             "untouched_500", "epsilon_100", "epsilon_200", "epsilon_300", "epsilon_500", "flights",
                             "flight_ticks", "max_distance_mm", "stall_tick", "us_per_tick"});
  tec::bench::Csv summary(dir / "scans_summary.csv",
                          {"scan", "radius_mm", "method", "starts", "tick", "untouched_mean", "untouched_std", "epsilon_mean",
                           "epsilon_std", "stalls", "starts_with_flight", "flights", "flight_ticks", "max_distance_mm",
                           "us_per_tick"});
  auto at = [&](const std::vector<double>& v, int t) { return v[static_cast<std::size_t>(std::min<int>(t, int(v.size())) - 1)]; };
  struct Agg {
    std::map<int, double> um, us, em, es;
    int stalls = 0, flying = 0, flights = 0, flight_ticks = 0;
    double max_off = 0, us_tick = 0, us_record = 0, replan_s = 0;
    int replans = 0;
    bool present = false;
  };
  std::map<std::string, Agg> agg;
  for (std::size_t k = 0; k < scans.size(); ++k)
    for (const double rad : scans[k]->radii)
      for (int m = 0; m < 2; ++m) {
        std::vector<const Run*> rs;
        std::vector<int> starts;
        for (std::size_t i = 0; i < jobs.size(); ++i)
          if (jobs[i].scan == k && jobs[i].radius == rad && jobs[i].method == m) {
            rs.push_back(&runs[i]);
            starts.push_back(jobs[i].start);
          }
        if (rs.empty()) continue;
        Agg& a = agg[scans[k]->name + "/" + mm(rad) + "/" + std::to_string(m)];
        a.present = true;
        std::vector<double> us_ticks;
        for (std::size_t q = 0; q < rs.size(); ++q) {
          const Run& r = *rs[q];
          per_start.row(scans[k]->name, mm(rad), method_name[m], starts[q], scans[k]->starts[static_cast<std::size_t>(starts[q])],
                        at(r.untouched, 100), at(r.untouched, 200), at(r.untouched, 300), at(r.untouched, 500),
                        at(r.epsilon, 100), at(r.epsilon, 200), at(r.epsilon, 300), at(r.epsilon, 500), r.flights,
                        r.flight_ticks, 1e3 * r.max_off, r.stall_tick, r.us_per_tick);
          a.stalls += r.stall_tick >= 0;
          a.flying += r.flights > 0;
          a.flights += r.flights;
          a.flight_ticks += r.flight_ticks;
          a.max_off = std::max(a.max_off, r.max_off);
          us_ticks.push_back(r.us_per_tick);
          a.us_record += r.us_record / double(rs.size());
          a.replan_s += r.replan_s / double(rs.size());
          a.replans += r.replans;
        }
        a.us_tick = mean(us_ticks);
        for (const int t : checkpoints) {
          std::vector<double> u, e;
          for (const Run* r : rs) {
            u.push_back(at(r->untouched, t));
            e.push_back(at(r->epsilon, t));
          }
          a.um[t] = mean(u);
          a.us[t] = stdev(u);
          a.em[t] = mean(e);
          a.es[t] = stdev(e);
          summary.row(scans[k]->name, mm(rad), method_name[m], rs.size(), t, a.um[t], a.us[t], a.em[t], a.es[t], a.stalls,
                      a.flying, a.flights, a.flight_ticks, 1e3 * a.max_off, a.us_tick);
        }
      }
  // the side-by-side table
  std::printf("scan sweep: %zu runs on %u threads in %.1f s; nK = %ld, alpha = %g, %d steps, %d starts; mean +- std over starts\n",
              jobs.size(), n_threads, wall, static_cast<long>(st.nK), st.alpha, st.steps, st.starts);
  std::printf("tec: %s\n", describe(st.tec).c_str());
  std::printf("%-9s %5s %-6s", "scan", "r_a", "metric");
  for (const int t : checkpoints) std::printf("  %-29s", ("t=" + std::to_string(t) + "  tec | ref | ratio").c_str());
  std::printf("\n");
  for (const auto& sp : scans)
    for (const double rad : sp->radii) {
      const std::string key = sp->name + "/" + mm(rad) + "/";
      const Agg* a = agg.count(key + "0") ? &agg[key + "0"] : nullptr;
      const Agg* b = agg.count(key + "1") ? &agg[key + "1"] : nullptr;
      for (int metric = 0; metric < 2; ++metric) {
        std::printf("%-9s %5s %-6s", sp->name.c_str(), mm(rad).c_str(), metric == 0 ? "untch%" : "eps");
        for (const int t : checkpoints) {
          auto cell = [&](const Agg* g) -> std::string {
            if (!g) return "-";
            char buf[64];
            if (metric == 0) std::snprintf(buf, sizeof buf, "%.1f+-%.1f", 100 * g->um.at(t), 100 * g->us.at(t));
            else std::snprintf(buf, sizeof buf, "%.3f+-%.3f", g->em.at(t), g->es.at(t));
            return buf;
          };
          std::string ratio = "-";
          if (a && b) {
            const double x = metric == 0 ? a->um.at(t) : a->em.at(t), y = metric == 0 ? b->um.at(t) : b->em.at(t);
            char buf[32];
            if (y > 0) std::snprintf(buf, sizeof buf, "%.2f", x / y);
            else std::snprintf(buf, sizeof buf, "%s", x > 0 ? "inf" : "1");
            ratio = buf;
          }
          std::printf("  %s | %s | %s", cell(a).c_str(), cell(b).c_str(), ratio.c_str());
        }
        std::printf("\n");
      }
      auto events = [&](const Agg* g) -> std::string {
        if (!g) return "-";
        char buf[256];
        int len = std::snprintf(buf, sizeof buf, "stalls %d/%d, flights %d (%d starts, %d ticks, max %.0f mm off), %.0f us/tick", g->stalls,
                      st.starts, g->flights, g->flying, g->flight_ticks, 1e3 * g->max_off, g->us_tick);
        if (g->replans > 0 && len > 0 && len < int(sizeof buf))
          std::snprintf(buf + len, sizeof buf - std::size_t(len), " (+ tour record %.1f us/tick, %d re-plans %.2f s per start)",
                        g->us_record, g->replans / st.starts, g->replan_s);
        return buf;
      };
      std::printf("%-9s %5s events  tec: %s;  ref: %s\n", sp->name.c_str(), mm(rad).c_str(), events(a).c_str(), events(b).c_str());
    }
  std::printf("wrote scans_ticks.csv, scans_per_start.csv, scans_summary.csv and trajectories/ in %s\n", dir.string().c_str());
  return 0;
}

}  // namespace tec::bench::scans
