// tec-demo: what `scripts/demo` runs. Surface acquisition on bundled data (§V-A1, §VI-A):
//
//   1. the Stanford bunny (data/bunny.ply, 0.155 m high, z up) sampled densely
//      (2 million area-uniform points) and voxel-filtered to the paper's smallest Table I
//      size, 2996 points (the leaf is bisected to hit the count exactly);
//   2. its point spacing h = mean distance to the 3 nearest neighbours (method §1.3);
//   3. a target painted by spherical texture mapping of a procedural X mask:
//      θ = acos(v_x/|v|)/π, φ = (atan2(v_y, v_z)/π + 1)/2 around the centroid, bilinear lookup;
//   4. the procedural kitchenware (plate, bowl, cup) as full clouds and as partial single
//      views with depth noise, each with its red dirt target.
//
// Writes binary PLY files (positions, normals, red-over-grey colours, a "target" field) that
// any viewer opens (MeshLab, CloudCompare, Open3D), and the X mask as a PGM.
//
//   tec-demo --data DIR --out DIR [--points N] [--seed S]

#include "tool_cli.hpp"

#include <tec/cloud/cloud.hpp>

#include <Eigen/Core>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Arguments {
  std::string data;
  std::string out;
  tec::Index points = 2996;
  std::uint64_t seed = tec::bunny_default_seed;
};

/// Fills `a`; returns -1 to go on or the exit code (0 after --help/--version, 2 on a bad option).
int parse(tec::tools::Cli& cli, Arguments& a, int argc, char** argv) {
  cli.footer("Writes bunny_x.ply, x_mask.pgm, plate/bowl/cup.ply and their _view.ply into --out, and summary.json.");
  cli.text("--data", a.data, "tec's data folder (holds bunny.ply); required", {}, "DIR");
  cli.text("--out", a.out, "where to write the PLY files (created once the options are valid); required", {}, "DIR");
  cli.count<tec::Index>("--points", a.points, "bunny cloud size (the paper's smallest Table I size: 2996)", 1,
                        tec::Index(tec::bunny_default_samples), "points");
  cli.count<std::uint64_t>("--seed", a.seed, "seed of the surface sampling", 0, std::numeric_limits<std::uint64_t>::max());
  if (const int code = cli.parse(argc, argv); code >= 0) return code;
  if (a.data.empty()) return cli.bad_input("--data DIR is required");
  if (a.out.empty()) return cli.bad_input("--out DIR is required");
  std::error_code ec;
  if (!fs::is_directory(a.data, ec)) return cli.bad_input("--data '" + a.data + "': the data folder does not exist");
  if (!fs::is_regular_file(fs::path(a.data) / "bunny.ply", ec))
    return cli.bad_input("--data '" + a.data + "' holds no bunny.ply (tec's data/ folder is meant)");
  return -1;
}

std::string box_text(const tec::PointCloudd& c) {
  const Eigen::Vector3d lo = c.positions.rowwise().minCoeff(), hi = c.positions.rowwise().maxCoeff();
  char buf[160];
  std::snprintf(buf, sizeof buf, "[%.3f, %.3f, %.3f] .. [%.3f, %.3f, %.3f] m (%.1f x %.1f x %.1f mm)", lo.x(), lo.y(),
                lo.z(), hi.x(), hi.y(), hi.z(), 1e3 * (hi.x() - lo.x()), 1e3 * (hi.y() - lo.y()),
                1e3 * (hi.z() - lo.z()));
  return buf;
}

void write(const fs::path& file, const tec::PointCloudd& cloud, std::vector<std::string>& written) {
  tec::write_ply(file, cloud);
  written.push_back(file.string());
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int run(const Arguments& args, const fs::path& out, tec::tools::Summary& record) {
  const fs::path data(args.data);
  std::vector<std::string> written;

  // 1. The bunny.
  auto t0 = std::chrono::steady_clock::now();
  const tec::TriangleMeshd mesh = tec::bunny_mesh(data);
  tec::VoxelCountReport<double> report;
  tec::PointCloudd bunny = tec::bunny_cloud(data, args.points, args.seed, &report);
  const double bunny_seconds = seconds_since(t0);

  // 2. Spacing.
  const tec::KdTree<double> tree(bunny.positions);
  const double h = tec::point_spacing(tree, 3);

  // 3. The X target: spherical mapping of an X drawn on the middle half of the texture
  //    (margin 1/4), which lands on the bunny's back and flanks around +z from the centroid.
  const tec::GreyImage x = tec::x_mask(256, 256, 40.0, 0.25);
  const Eigen::VectorXd p = tec::spherical_target(bunny, x);
  const Eigen::VectorXd p_hat = tec::normalize_target(p);  // throws on an empty target
  tec::paint_target(bunny, p);                             // red where p > 0.5, grey elsewhere
  bunny.set_field("target", p_hat);
  write(out / "bunny_x.ply", bunny, written);
  tec::write_pgm((out / "x_mask.pgm").string(), x);
  written.push_back((out / "x_mask.pgm").string());

  std::printf("tec demo: surface acquisition on the bundled Stanford bunny\n");
  std::printf("  mesh          %s (%ld vertices, %ld triangles)\n", (data / "bunny.ply").string().c_str(),
              static_cast<long>(mesh.vertex_count()), static_cast<long>(mesh.face_count()));
  std::printf("  points        %ld (%ld area-uniform samples, seed %llu, voxel leaf %.3f mm, %s, %d search steps, %.2f s)\n",
              static_cast<long>(bunny.size()), static_cast<long>(report.input_points),
              static_cast<unsigned long long>(args.seed), 1e3 * report.leaf_size,
              report.exact ? "exact count" : "closest count", report.iterations, bunny_seconds);
  std::printf("  spacing h     %.3f mm (mean distance to the 3 nearest neighbours)\n", 1e3 * h);
  std::printf("  bounding box  %s\n", box_text(bunny).c_str());
  std::printf("  target        X mask, spherical mapping: %.1f %% of the points (p > 0.5), sum p = %.1f\n",
              100.0 * tec::target_fraction(p, 0.5), p.sum());

  // 4. Kitchenware: full clouds and one partial view each.
  std::printf("kitchenware (3 mm spacing; views from one camera, 1 mm depth noise along the rays)\n");
  tec::BowlParams<double> bowl_params;
  bowl_params.outer_surface = true;
  tec::CupParams<double> cup_params;
  cup_params.outer_surface = true;
  cup_params.handle = true;
  struct Item {
    const char* name;
    tec::PointCloudd cloud;
    Eigen::Vector3d camera;
  };
  std::vector<Item> items;
  items.push_back({"plate", tec::plate_cloud<double>(), Eigen::Vector3d(0.25, -0.20, 0.45)});
  items.push_back({"bowl", tec::bowl_cloud(bowl_params), Eigen::Vector3d(0.25, -0.20, 0.40)});
  items.push_back({"cup", tec::cup_cloud(cup_params), Eigen::Vector3d(0.20, -0.15, 0.35)});
  for (auto& item : items) {
    tec::PartialViewOptions<double> view_options;
    view_options.noise_sigma = 0.001;
    view_options.seed = args.seed;
    const tec::PointCloudd view = tec::partial_view(item.cloud, item.camera, view_options);
    const Eigen::VectorXd full_target = tec::target_from_colors(item.cloud, tec::rules::pure_red());
    const Eigen::VectorXd view_target = tec::target_from_colors(view, tec::rules::pure_red());
    write(out / (std::string(item.name) + ".ply"), item.cloud, written);
    write(out / (std::string(item.name) + "_view.ply"), view, written);
    std::printf("  %-5s  full %5ld points, target %4.1f %%; view %5ld points, target %4.1f %%; %s\n", item.name,
                static_cast<long>(item.cloud.size()), 100.0 * tec::target_fraction(full_target, 0.5),
                static_cast<long>(view.size()), 100.0 * tec::target_fraction(view_target, 0.5),
                box_text(item.cloud).c_str());
  }
  std::printf("wrote\n");
  for (const auto& w : written) {
    std::printf("  %s\n", w.c_str());
    record.output(w);
  }
  record["inputs"] = {{"data", args.data}, {"mesh_vertices", static_cast<long>(mesh.vertex_count())},
                      {"samples", static_cast<long>(report.input_points)}};
  record["timings_s"]["bunny"] = bunny_seconds;
  record.goal("bunny points", double(bunny.size()), "points", std::to_string(args.points), bunny.size() == args.points);
  record.goal("voxel leaf", 1e3 * report.leaf_size, "mm");
  record.goal("point spacing h", 1e3 * h, "mm");
  record.goal("target share (p > 0.5)", 100.0 * tec::target_fraction(p, 0.5), "%");
  std::printf("  %s\n", record.write(out, "completed", tec::tools::exit_success).string().c_str());
  return tec::tools::exit_success;
}

}  // namespace

int main(int argc, char** argv) {
  tec::tools::Cli cli("tec-demo", "tec-demo: surface acquisition on bundled data (what scripts/demo runs):\n"
                                  "tec-demo --data DIR --out DIR [--points N] [--seed S]");
  Arguments args;
  if (const int code = parse(cli, args, argc, argv); code >= 0) return code;
  try {
    tec::tools::OutputDir out(args.out);
    tec::tools::Summary record(cli, argc, argv);
    return run(args, out.path(), record);
  } catch (const tec::tools::BadInput& e) {
    return cli.bad_input(e.what());
  } catch (const std::exception& e) {
    std::cerr << "tec-demo: internal error: " << e.what() << "\n";
    return tec::tools::exit_internal;
  }
}
