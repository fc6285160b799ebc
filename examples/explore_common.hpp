// Shared by the exploration example (explore_bunny) and the command-line tool (tec-explore):
// run an Explorer for a number of ticks, record the trajectory and ε(t), write coloured
// PLYs, a CSV and gnuplot pictures; the checks of a cloud as read (report_cloud_checks).
// Not a public header (examples only).
#pragma once

#include "tool_support.hpp"

#include <tec/cloud/cloud.hpp>
#include <tec/ergodic/ergodic.hpp>
#include <tec/spectral/spectral.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

namespace tec::examples {

namespace fs = std::filesystem;

/// A blue → cyan → yellow → red ramp for t ∈ [0, 1].
inline Rgb ramp(double t) {
  t = std::clamp(t, 0.0, 1.0);
  const double stops[4][3] = {{40, 60, 200}, {40, 200, 220}, {240, 220, 40}, {220, 30, 30}};
  const double x = t * 3.0;
  const int k = std::min(2, static_cast<int>(x));
  const double f = x - k;
  Rgb c{};
  c.r = static_cast<std::uint8_t>(stops[k][0] + f * (stops[k + 1][0] - stops[k][0]));
  c.g = static_cast<std::uint8_t>(stops[k][1] + f * (stops[k + 1][1] - stops[k][1]));
  c.b = static_cast<std::uint8_t>(stops[k][2] + f * (stops[k + 1][2] - stops[k][2]));
  return c;
}

/// A copy of the cloud's positions coloured by `values` (min..max → ramp), with the values as a field.
inline PointCloud<double> colored(const Eigen::Matrix3Xd& X, const Eigen::VectorXd& values, const std::string& name) {
  PointCloud<double> out;
  out.positions = X;
  out.colors.resize(3, X.cols());
  const double lo = values.minCoeff(), hi = values.maxCoeff();
  for (Index i = 0; i < X.cols(); ++i) {
    const Rgb c = ramp(hi > lo ? (values[i] - lo) / (hi - lo) : 0.0);
    out.colors(0, i) = c.r;
    out.colors(1, i) = c.g;
    out.colors(2, i) = c.b;
  }
  out.set_field(name, values);
  return out;
}

/// What a run recorded.
struct RunRecord {
  std::vector<std::vector<Eigen::Vector3d>> trajectory;  // per agent, projected points x'_a (footprint centres)
  std::vector<std::vector<Eigen::Vector3d>> normals;     // per agent, the unit surface normal there
  std::vector<double> epsilon, untouched;                // per tick (index 0 = before the first)
  double seconds = 0;        // in the ticks, without run()'s on_tick
  long ticks = 0;            // ticks run (below the steps asked for when interrupted)
  bool interrupted = false;  // stopped early by SIGINT/SIGTERM (tools::stop_requested)
};

/// Does nothing after a tick (the default of run()'s `on_tick`).
struct NoTick {
  template <class Ex>
  void operator()(const Ex&, long) const noexcept {}
};

/// Runs `steps` ticks with a progress display on stderr named `stage` (none when empty);
/// calls `on_tick(ex, t)` before the first tick (t = 0) and after each (t = 1..steps), outside
/// the timed part (it gets the explorer itself, so it may steer it between ticks). Stops early, with `interrupted` set, once tools::stop_requested() (a tool's
/// SIGINT/SIGTERM).
template <class Ex, class OnTick = NoTick>
RunRecord run(Ex& ex, long steps, const std::string& stage = "exploring", OnTick&& on_tick = {}) {
  RunRecord r;
  r.trajectory.resize(static_cast<std::size_t>(ex.n_agents()));
  r.normals.resize(static_cast<std::size_t>(ex.n_agents()));
  r.epsilon.reserve(static_cast<std::size_t>(steps) + 1);
  r.untouched.reserve(static_cast<std::size_t>(steps) + 1);
  r.epsilon.push_back(ex.metric());
  r.untouched.push_back(ex.untouched());
  tools::Progress progress(stage, double(steps), "ticks", !stage.empty());
  on_tick(ex, 0L);
  double hook = 0;  // seconds in on_tick: not the exploration's time
  const auto t0 = std::chrono::steady_clock::now();
  for (long t = 1; t <= steps; ++t) {
    if (tools::stop_requested()) {
      r.interrupted = true;
      break;
    }
    ex.step();
    for (Index a = 0; a < ex.n_agents(); ++a) {
      r.trajectory[static_cast<std::size_t>(a)].push_back(ex.output(a).position_world);
      r.normals[static_cast<std::size_t>(a)].push_back(ex.output(a).normal_world);
    }
    r.epsilon.push_back(ex.metric());
    r.untouched.push_back(ex.untouched());
    r.ticks = t;
    const auto h0 = std::chrono::steady_clock::now();
    on_tick(ex, t);  // may steer the explorer (set_goal) between ticks
    hook += std::chrono::duration<double>(std::chrono::steady_clock::now() - h0).count();
    if (t % 10 == 0 || t == steps) {
      char detail[80];
      std::snprintf(detail, sizeof detail, "epsilon %.4f, untouched %.4f", r.epsilon.back(), r.untouched.back());
      progress.update(double(t), detail);
    }
  }
  progress.update(double(r.ticks));
  progress.finish(r.interrupted ? std::string("interrupted (") + tools::stop_signal_name() + ")" : std::string());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - hook;
  return r;
}

/// The checks of a cloud as read, printed as warnings on stderr and returned (for
/// summary.json). Every tool that reads a cloud calls this, right after reading it.
/// Today: the PLY reader's report (points dropped for a non-finite coordinate, vertex
/// properties and elements not used). The library's robust spacing and outlier report,
/// the disconnected-target check and the millimetre-units check belong here too, so each
/// tool prints them the same way.
inline std::vector<std::string> report_cloud_checks(const std::string& file, const PlyReadReport& report,
                                                    const PointCloud<double>& cloud) {
  std::vector<std::string> warnings = ply_read_warnings(report, "'" + file + "'");
  if (report.dropped_non_finite > 0)
    warnings.front() += "; " + std::to_string(cloud.size()) + " points are used";
  if (!report.skipped_elements.empty()) {
    std::string list;
    for (const auto& e : report.skipped_elements) list += (list.empty() ? "" : ", ") + e;
    warnings.push_back("'" + file + "': elements not used: " + list);
  }
  for (const auto& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return warnings;
}

/// The checks of the cloud as explored, before the Laplacian (each prints a warning that says
/// what to do, and is returned for summary.json): isolated points left out of the spacing h,
/// a footprint radius that covers about one point (a cloud in millimetres), and target mass on
/// parts of the kNN graph that no agent can reach from the largest part.
inline std::vector<std::string> report_explored_cloud_checks(const std::string& file, const KdTree<double>& tree,
                                                             double footprint_radius) {
  std::vector<std::string> warnings;
  const SpacingReport<double> spacing = spacing_report(tree);
  if (auto m = spacing.message(); !m.empty()) warnings.push_back("'" + file + "': " + m);
  if (auto m = check_units(spacing.spacing, footprint_radius); !m.empty()) warnings.push_back("'" + file + "': " + m);
  for (const auto& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return warnings;
}

/// Whether the agents' starts reach every part of the cloud that holds target (heat does not
/// cross between disconnected parts): a warning per run, printed and returned ("" if fine).
template <class Target>
std::string report_reachability(const std::string& file, const CloudComponents& parts, const Target& target,
                                std::span<const Index> starts) {
  std::string m = check_target_reachable(parts, target, starts);
  if (!m.empty()) {
    m = "'" + file + "': " + m;
    std::fprintf(stderr, "warning: %s\n", m.c_str());
  }
  return m;
}

/// Writes trajectory.ply, trajectory.csv (tick,agent,x,y,z,nx,ny,nz: where the footprint was
/// applied and the surface normal there), heat.ply, coverage.ply, target.ply, epsilon.csv and,
/// with gnuplot, exploration.png (trajectory over the surface and ε(t)). Returns the files written.
template <class Ex>
std::vector<std::string> write_outputs(const fs::path& out, const Eigen::Matrix3Xd& X, const Ex& ex, const RunRecord& r) {
  fs::create_directories(out);
  std::vector<std::string> files;
  if (r.epsilon.empty()) return files;
  Eigen::VectorXd u(X.cols());
  ex.potential_field(u);
  write_ply(out / "heat.ply", colored(X, u, "potential"));
  files.push_back((out / "heat.ply").string());
  Eigen::VectorXd c = ex.coverage().values();
  if (ex.coverage().total() > 0) c /= ex.coverage().total();
  write_ply(out / "coverage.ply", colored(X, c, "coverage"));
  files.push_back((out / "coverage.ply").string());
  write_ply(out / "target.ply", colored(X, ex.target(), "target"));
  files.push_back((out / "target.ply").string());
  // trajectory: one point per agent per tick, coloured by time, field "tick" and "agent"
  std::size_t total = 0;
  for (const auto& tr : r.trajectory) total += tr.size();
  PointCloud<double> traj;
  traj.positions.resize(3, static_cast<Index>(total));
  traj.colors.resize(3, static_cast<Index>(total));
  Eigen::VectorXd tick(static_cast<Index>(total)), agent(static_cast<Index>(total));
  Index k = 0;
  for (std::size_t a = 0; a < r.trajectory.size(); ++a)
    for (std::size_t t = 0; t < r.trajectory[a].size(); ++t, ++k) {
      traj.positions.col(k) = r.trajectory[a][t];
      const Rgb col = ramp(double(t) / double(std::max<std::size_t>(1, r.trajectory[a].size() - 1)));
      traj.colors.col(k) << col.r, col.g, col.b;
      tick[k] = double(t + 1);
      agent[k] = double(a);
    }
  traj.set_field("tick", tick);
  traj.set_field("agent", agent);
  write_ply(out / "trajectory.ply", traj);
  files.push_back((out / "trajectory.ply").string());
  {
    std::ofstream csv(out / "trajectory.csv");
    csv.precision(9);
    csv << "tick,agent,x,y,z,nx,ny,nz\n";
    for (std::size_t t = 0; !r.trajectory.empty() && t < r.trajectory[0].size(); ++t)
      for (std::size_t a = 0; a < r.trajectory.size(); ++a) {
        const Eigen::Vector3d& x = r.trajectory[a][t];
        const Eigen::Vector3d& n = r.normals[a][t];
        csv << t + 1 << ',' << a << ',' << x.x() << ',' << x.y() << ',' << x.z() << ',' << n.x() << ',' << n.y() << ','
            << n.z() << '\n';
      }
  }
  files.push_back((out / "trajectory.csv").string());
  {
    std::ofstream csv(out / "epsilon.csv");
    csv << "tick,epsilon,untouched_fraction\n";
    for (std::size_t t = 0; t < r.epsilon.size(); ++t) csv << t << ',' << r.epsilon[t] << ',' << r.untouched[t] << '\n';
  }
  files.push_back((out / "epsilon.csv").string());
  {
    std::ofstream d(out / "surface.dat");
    for (Index i = 0; i < X.cols(); ++i)
      d << X(0, i) << ' ' << X(1, i) << ' ' << X(2, i) << ' ' << (ex.target()[i] > 0 ? 1 : 0) << '\n';
    std::ofstream t(out / "trajectory.dat");
    for (const auto& tr : r.trajectory) {
      for (const auto& p : tr) t << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
      t << "\n\n";
    }
  }
  const std::string script =
      "set terminal pngcairo size 1400,650 noenhanced\n"
      "set output 'exploration.png'\n"
      "set multiplot layout 1,2\n"
      "set title 'trajectory over the surface (grey), target (red)'\n"
      "set view equal xyz\nset view 70,30\nunset key\nunset tics\nunset border\n"
      "splot 'surface.dat' u 1:2:3:($4>0?0xdd2222:0xbbbbbb) w p pt 7 ps 0.25 lc rgb variable, "
      "'trajectory.dat' u 1:2:3 w l lw 1.5 lc rgb '#1f4fd0'\n"
      "set title 'ergodic metric'\nset key top right\nset tics\nset border\nset xlabel 'tick'\n"
      "set datafile separator ','\nset yrange [0:1.05]\n"
      "plot 'epsilon.csv' u 1:2 w l lw 2 t 'epsilon (Eq. 48, normalised)', '' u 1:3 w l lw 1 dt 2 t 'untouched fraction'\n"
      "unset multiplot\n";
  const tools::PlotResult plot = tools::run_gnuplot(out, "exploration.gp", script);
  if (plot.ok) files.push_back((out / "exploration.png").string());
  else std::cerr << "  no exploration.png (the PLYs and the CSVs are written): " << plot.error << "\n";
  return files;
}

}  // namespace tec::examples
