// The viewer page of a tec-clean run (tec/io/view.hpp): the object's surface coloured by the
// dirt left over time (from the dirt model's removal times), the tool's path and pose, the
// target line, the contact force and the dirt left per sample, the goal table. Not a public
// header (examples only).
#pragma once

#include <tec/cloud/kdtree.hpp>
#include <tec/io/view.hpp>
#include <tec/sim/world.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace tec::examples {

/// Samples the run every `sample_seconds` of simulated time (called from the world's
/// observer, once per physics step; the samples are the page's ticks).
struct CleanViewRecorder {
  double sample_seconds = 0.02;
  std::vector<double> tool, tool_R, line_from, line_to, true_force, measured_force, dirt_left;
  long samples = 0;

  /// `line_point`, `line_direction`: the target line (world); `exploring`: draw it.
  void observe(double time, const Eigen::Isometry3d& world_T_tool, bool exploring, const Eigen::Vector3d& line_point,
               const Eigen::Vector3d& line_direction, double true_normal_force, double measured, double dirt_fraction) {
    if (time < double(samples) * sample_seconds) return;
    ++samples;
    const Eigen::Vector3d x = world_T_tool.translation();
    const Eigen::Matrix3d& R = world_T_tool.linear();
    tool.insert(tool.end(), {x.x(), x.y(), x.z()});
    tool_R.insert(tool_R.end(), R.data(), R.data() + 9);  // column-major: the tool's x, y, z axes
    Eigen::Vector3d a = x, b = x;  // outside the explore stage: no line (a point at the tool)
    if (exploring && line_point.allFinite() && line_direction.allFinite() && line_direction.norm() > 0) {
      const Eigen::Vector3d d = line_direction.normalized();
      const Eigen::Vector3d c = line_point + d * d.dot(x - line_point);  // nearest the tool
      a = c - 0.04 * d;
      b = c + 0.04 * d;
    }
    line_from.insert(line_from.end(), {a.x(), a.y(), a.z()});
    line_to.insert(line_to.end(), {b.x(), b.y(), b.z()});
    true_force.push_back(true_normal_force);
    measured_force.push_back(std::isfinite(measured) ? measured : std::nan(""));
    dirt_left.push_back(100.0 * dirt_fraction);
  }
};

/// Writes DIR/view.html for a finished run of `world`.
inline ViewReport write_clean_view(const std::filesystem::path& dir, const sim::CleaningWorld& world,
                                   const Eigen::Isometry3d& world_T_object, const CleanViewRecorder& rec,
                                   const std::string& title, std::vector<std::pair<std::string, std::string>> parameters,
                                   std::vector<ViewGoal> goals) {
  ViewScene s;
  s.title = title;
  const PointCloud<double> surface = world.object_frame_cloud();
  const Index n = surface.size();
  s.positions.reserve(std::size_t(3 * n));
  for (Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = world_T_object * Eigen::Vector3d(surface.positions.col(i));
    s.positions.insert(s.positions.end(), {p.x(), p.y(), p.z()});
  }
  s.point_size = 1.3 * world.options().dirt_spacing;
  s.ticks = rec.samples > 0 ? rec.samples - 1 : 0;
  s.seconds_per_tick = rec.sample_seconds;
  s.camera_pitch_deg = 55;
  // each dirt particle on its nearest surface point: when it went (+inf: still there, -1: none)
  const auto& dirt = world.dirt();
  std::vector<double> removed_at(std::size_t(n), -1.0);
  const KdTree<double> tree(surface);
  Neighbors<double> nb;
  for (Index k = 0; k < dirt.size(); ++k) {
    tree.knn(dirt.object_positions().col(k), 1, nb);
    double& t = removed_at[std::size_t(nb.indices[0])];
    t = std::max(t, dirt.removal_time(k));
  }
  const long stride = std::max(1L, long(std::lround(1.0 / rec.sample_seconds)));  // a frame per simulated second
  ViewField field{"dirt", "1 = dirty", {}, stride};
  for (long tick = 0; tick <= s.ticks; tick += stride) {
    const double time = double(tick) * rec.sample_seconds;
    for (Index i = 0; i < n; ++i) field.values.push_back(removed_at[std::size_t(i)] > time ? 1.0 : 0.0);
  }
  s.initial_field = "dirt";
  s.fields.push_back(std::move(field));
  s.tracks.push_back({"tool", rec.tool, 0, "#d01fb0"});
  s.lines.push_back({"target line", rec.line_from, rec.line_to, 0, "#202020"});
  s.poses.push_back({"tool", rec.tool, rec.tool_R, 0, 0.05});
  s.series.push_back({"true contact force", "N", rec.true_force});
  s.series.push_back({"measured force (F/T)", "N", rec.measured_force});
  s.series.push_back({"dirt left", "%", rec.dirt_left});
  s.parameters = std::move(parameters);
  s.parameters.push_back({"samples", "every " + std::to_string(int(std::lround(1e3 * rec.sample_seconds))) + " ms"});
  s.goals = std::move(goals);
  const ViewReport r = write_view(dir / "view.html", s);
  std::printf("  wrote %s (%.2f MB)%s%s\n", (dir / "view.html").string().c_str(), double(r.bytes) / 1e6,
              r.note.empty() ? "" : ": ", r.note.c_str());
  return r;
}

}  // namespace tec::examples
