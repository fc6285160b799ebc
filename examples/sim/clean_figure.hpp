// A Fig. 12-style sheet of a tec-clean run (the paper's §V-C figure): rows for the initial,
// an intermediate and the final state; columns for the scene as a fixed camera sees it (the
// dirt on the object, the arm), the dirt as the robot measured it on its model, the heat
// (the explorer's potential u) and the coverage on the model with the tool's path so far.
// The picture is the simulator's own ray-cast camera (tec/sim/camera.hpp), shaded by the hit
// normal; the panels are gnuplot's. Not a public header (examples only).
//
// Why not MuJoCo's renderer: Debian's libmujoco 2.2.2 has mjr_* but links no OpenGL; it
// needs a current GL context made by the program (GLFW with a display, or EGL/OSMesa
// headless), i.e. another dependency and a GL stack in CI. The ray-cast camera needs neither.
#pragma once

#include <tec/sim/camera.hpp>
#include <tec/sim/world.hpp>

#include <tool_support.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace tec::examples {

/// One row of the sheet.
struct FigureState {
  std::string label;
  double time = 0, dirt_left = 1;               ///< s; ground-truth fraction of the dirt left
  double cycle_start = 0;                       ///< s: the last picture (the coverage shown starts there)
  std::vector<std::uint8_t> rgb;                ///< the photo, width × height × 3, row-major
  Eigen::Matrix3Xd points;                      ///< model points (world)
  Eigen::VectorXd target, heat, coverage;       ///< per model point
};

/// The scene camera and the sheet writer.
class CleanFigure {
 public:
  static constexpr Index width = 320, height = 240;

  /// A fixed camera in front of the robot, beyond and above the object, looking at `look_at`;
  /// the dirt model colours the dirt (as the wrist camera sees it).
  CleanFigure(sim::CleaningWorld& world, const Eigen::Vector3d& look_at) : camera_(world.scene().model(), world.scene().data(), options()) {
    const Eigen::Vector3d eye = look_at + Eigen::Vector3d(0.30, -0.32, 0.38);
    const Eigen::Vector3d z = (look_at - eye).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();  // image right
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear().col(0) = x;
    pose.linear().col(1) = z.cross(x);  // image down
    pose.linear().col(2) = z;
    pose.translation() = eye;
    camera_.set_pose(pose);
    camera_.set_color_hook(world.dirt().color_hook());
  }

  /// The photo now: each hit's colour shaded by the angle between its normal and the ray.
  std::vector<std::uint8_t> photo() {
    std::vector<std::uint8_t> img(static_cast<std::size_t>(width * height * 3), 255);
    Eigen::Isometry3d pose;
    if (!camera_.capture(cloud_, pose)) return img;
    const auto& pix = camera_.point_pixels();
    for (Index i = 0; i < cloud_.size(); ++i) {
      const Index p = pix[static_cast<std::size_t>(i)];
      const Eigen::Vector3d ray = camera_.pixel_ray(p % width, p / width).normalized();
      const double shade = 0.35 + 0.65 * std::abs(ray.dot(cloud_.normals.col(i).cast<double>()));
      for (int k = 0; k < 3; ++k)
        img[static_cast<std::size_t>(3 * p + k)] = static_cast<std::uint8_t>(std::clamp(shade * double(cloud_.colors(k, i)), 0.0, 255.0));
    }
    return img;
  }

  /// Writes `<stem>.png` (and the CSVs it plots) in `dir`; `exploration_csv` holds the tool's
  /// path (time, ..., tool_x, tool_y in columns 1, 5, 6). Returns false with gnuplot's message.
  static bool write(const std::filesystem::path& dir, const std::string& stem, const std::string& title,
                    const std::vector<FigureState>& rows, std::string* error = nullptr) {
    std::string script = "set terminal pngcairo size 1120," + std::to_string(250 * rows.size() + 30) +
                         " noenhanced font ',8'\nset output '" + stem + ".png'\nset datafile separator ','\n"
                         "set multiplot layout " + std::to_string(rows.size()) + ",4 title '" + title + "'\n"
                         "set size ratio -1\nunset key\nset format x ''\nset format y ''\nset tics scale 0\n";
    // A common extent for the model panels.
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    for (const auto& r : rows)
      for (Index i = 0; i < r.points.cols(); ++i)
        x0 = std::min(x0, r.points(0, i)), x1 = std::max(x1, r.points(0, i)), y0 = std::min(y0, r.points(1, i)), y1 = std::max(y1, r.points(1, i));
    const double pad = 0.01;
    char range[160];
    std::snprintf(range, sizeof range, "set xrange [%.4f:%.4f]\nset yrange [%.4f:%.4f]\n", x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const FigureState& r = rows[k];
      const std::string photo = stem + "_photo_" + std::to_string(k) + ".csv", model = stem + "_model_" + std::to_string(k) + ".csv";
      {
        std::ofstream f(dir / photo);
        for (Index v = 0; v < height; ++v)
          for (Index u = 0; u < width; ++u) {
            const std::size_t p = static_cast<std::size_t>(3 * (v * width + u));
            f << u << ',' << v << ',' << int(r.rgb[p]) << ',' << int(r.rgb[p + 1]) << ',' << int(r.rgb[p + 2]) << '\n';
          }
      }
      double heat_max = 1e-12, cov_max = 1e-12;
      {
        std::ofstream f(dir / model);
        for (Index i = 0; i < r.points.cols(); ++i) {
          f << r.points(0, i) << ',' << r.points(1, i) << ',' << r.points(2, i) << ',' << r.target(i) << ',' << r.heat(i) << ','
            << r.coverage(i) << '\n';
          heat_max = std::max(heat_max, r.heat(i));
          cov_max = std::max(cov_max, r.coverage(i));
        }
      }
      char head[200];
      std::snprintf(head, sizeof head, "%s: t = %.1f s, %.1f %% dirt left (truth)", r.label.c_str(), r.time, 100 * r.dirt_left);
      script += "unset colorbox\nset xrange [0:" + std::to_string(width - 1) + "]\nset yrange [" + std::to_string(height - 1) +
                ":0]\nset title '" + head + "'\nplot '" + photo + "' u 1:2:3:4:5 w rgbimage\n";
      script += range;
      script += "set title 'dirt measured on the model'\nset palette defined (0 '#d0d0d0', 1 '#d01010')\nset cbrange [0:1]\n"
                "plot '" + model + "' u 1:2:4 w p pt 5 ps 0.25 lc palette\n";
      script += "set title 'heat u (explorer potential)'\nset palette defined (0 '#fff7ec', 0.5 '#fc8d59', 1 '#7f0000')\nset cbrange [0:" + std::to_string(heat_max) +
                "]\nplot '" + model + "' u 1:2:5 w p pt 5 ps 0.25 lc palette\n";
      char cov[600];
      std::snprintf(cov, sizeof cov,
                    "set title 'coverage since the last picture, tool path'\nset palette defined (0 '#f4f4f4', 1 '#2060c0')\nset cbrange [0:%g]\n"
                    "plot '%s' u 1:2:6 w p pt 5 ps 0.25 lc palette, 'exploration.csv' u ($1<=%.3f?$5:1/0):6 w l lw 0.5 lc rgb '#b0b0b0',"
                    " '' u ($1>=%.3f && $1<=%.3f?$5:1/0):6 w l lw 0.6 lc rgb '#202020'\n",
                    cov_max, model.c_str(), r.cycle_start, r.cycle_start, r.time);
      script += cov;
    }
    script += "unset multiplot\n";
    const tools::PlotResult res = tools::run_gnuplot(dir, stem + ".gp", script, false);
    if (!res.ok && error) *error = res.error;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      std::error_code ec;
      std::filesystem::remove(dir / (stem + "_photo_" + std::to_string(k) + ".csv"), ec);
    }
    return res.ok;
  }

 private:
  static sim::CameraOptions<double> options() {
    sim::CameraOptions<double> o;  // ideal: no noise, sees every geom (the arm too)
    o.intrinsics = sim::PinholeIntrinsics<double>::from_fovy(width, height, 50.0);
    o.with_normals = true;
    o.min_range = 0.05;
    return o;
  }
  sim::RayCastCamera<double> camera_;
  PointCloud<double> cloud_;
};

}  // namespace tec::examples
