// The viewer page of an exploration run (tec/io/view.hpp): fields stored every few ticks while
// the run goes (FieldFrames, passed to run()), then one call that writes view.html next to
// the run's other outputs. Shared by explore_bunny, tec-explore and exploration_sweep. Not a
// public header (examples only).
#pragma once

#include "explore_common.hpp"

#include <tec/ergodic/source.hpp>
#include <tec/io/view.hpp>

#include <Eigen/Core>

#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace tec::examples {

/// Heat u, coverage ĉ = c̃/C and source s (Eq. 1) every `stride` ticks (tick 0 included):
/// run() calls it after every tick. Memory: 3 × 8 bytes × points × (ticks/stride + 1).
struct FieldFrames {
  long stride = 10;
  std::vector<double> heat, coverage, source;
  template <class Ex>
  void operator()(const Ex& ex, long tick) {
    if (stride <= 0 || tick % stride != 0) return;
    const Index n = ex.size();
    u_.resize(n);
    s_.resize(n);
    ex.potential_field(u_);
    const auto& c = ex.coverage();
    (void)dense_source(ex.target(), c.values(), c.total(), s_);
    for (Index i = 0; i < n; ++i) {
      heat.push_back(u_[i]);
      coverage.push_back(c.total() > 0 ? c.values()[i] / c.total() : 0.0);
      source.push_back(s_[i]);
    }
  }

 private:
  Eigen::VectorXd u_, s_;
};

/// Writes DIR/view.html: the cloud coloured by the target, heat u, coverage and source over
/// time, and the first four non-constant eigenvectors; each agent's path and normal line; ε(t)
/// and the untouched fraction; `parameters` in a table. Prints what it wrote.
template <class Ex>
ViewReport write_exploration_view(const std::filesystem::path& dir, const Eigen::Matrix3Xd& X, const Ex& ex,
                                  const RunRecord& rec, const FieldFrames& frames, const std::string& title,
                                  std::vector<std::pair<std::string, std::string>> parameters, double point_spacing) {
  ViewScene s;
  s.title = title;
  s.positions.assign(X.data(), X.data() + X.size());
  s.point_size = 1.3 * point_spacing;
  s.ticks = rec.epsilon.empty() ? 0 : long(rec.epsilon.size()) - 1;
  s.initial_field = "coverage";
  const std::size_t n = std::size_t(X.cols());
  s.fields.push_back({"target", "", std::vector<double>(ex.target().data(), ex.target().data() + n)});
  const long frames_kept = long(frames.heat.size() / std::max<std::size_t>(1, n));
  if (frames_kept > 0) {
    s.fields.push_back({"heat u", "", frames.heat, frames.stride});
    s.fields.push_back({"coverage", "", frames.coverage, frames.stride});
    s.fields.push_back({"source", "", frames.source, frames.stride});
  } else {
    s.initial_field = "target";
  }
  const auto& phi = ex.integrator().basis().phi();
  for (Index k = 1; k <= std::min<Index>(4, phi.cols() - 1); ++k) {
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = phi(Index(i), k);
    s.fields.push_back({"eigenvector " + std::to_string(k), "", std::move(v)});
  }
  static const char* colors[] = {"#d01fb0", "#111111", "#0f8f3f", "#ff8c00"};
  const double normal_length = 0.02;  // metres: the normal line's segment
  for (std::size_t a = 0; a < rec.trajectory.size(); ++a) {
    ViewTrack t{"agent " + std::to_string(a), {}, 1, colors[a % 4]};
    ViewLines l{"normal line, agent " + std::to_string(a), {}, {}, 1, "#202020"};
    for (std::size_t k = 0; k < rec.trajectory[a].size(); ++k) {
      const Eigen::Vector3d& x = rec.trajectory[a][k];
      const Eigen::Vector3d e = x + normal_length * rec.normals[a][k];
      t.positions.insert(t.positions.end(), {x.x(), x.y(), x.z()});
      l.from.insert(l.from.end(), {x.x(), x.y(), x.z()});
      l.to.insert(l.to.end(), {e.x(), e.y(), e.z()});
    }
    s.tracks.push_back(std::move(t));
    s.lines.push_back(std::move(l));
  }
  s.series.push_back({"epsilon (Eq. 48, normalised)", "", rec.epsilon});
  s.series.push_back({"untouched fraction of the target", "", rec.untouched});
  s.parameters = std::move(parameters);
  s.parameters.insert(s.parameters.begin(), {"points", std::to_string(n)});
  s.parameters.push_back({"field frames", "every " + std::to_string(frames.stride) + " ticks"});
  const ViewReport r = write_view(dir / "view.html", s);
  std::printf("  wrote %s (%.2f MB)%s%s\n", (dir / "view.html").string().c_str(), double(r.bytes) / 1e6,
              r.note.empty() ? "" : ": ", r.note.c_str());
  return r;
}

}  // namespace tec::examples
