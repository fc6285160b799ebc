// tec-explore: the paper's surface exploration (§III-A, §IV-A) on any PLY point cloud, as a
// kinematic simulation. Writes the agents' trajectory, the final potential and coverage as
// coloured PLYs, ε(t) as CSV and a picture (gnuplot). Run `tec-explore --help`.

#include "explore_common.hpp"

#include <tec/cloud/cloud.hpp>
#include <tec/ergodic/ergodic.hpp>
#include <tec/spectral/spectral.hpp>

#include <chrono>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

namespace {

const char* help_text =
    "tec-explore: tactile ergodic surface exploration (Bilaloglu, Loew & Calinon) on a point cloud.\n"
    "\n"
    "usage: tec-explore --in CLOUD.ply --out DIR [options]\n"
    "\n"
    "Input and target (the exploration target p, Eq. 1; normalised to sum 1):\n"
    "  --in FILE          PLY point cloud (ascii or binary; colours used by --target rules)\n"
    "  --scale S          multiply coordinates by S to get metres (default 1; 0.001 for mm)\n"
    "  --target RULE      where p > 0 (default red):\n"
    "                       red            pure red points (red = 255, green = blue = 0; the authors' rule)\n"
    "                       reddish:R:O    red >= R and green, blue <= O (e.g. reddish:200:80)\n"
    "                       hue:H0:H1      hue in [H0, H1] degrees, saturation >= 0.5, value >= 0.2\n"
    "                       field:NAME     a per-point PLY property (values >= 0) as p\n"
    "                       mask:FILE.pgm  a grey image painted by spherical texture mapping\n"
    "                       planar:FILE.pgm  the same by planar projection along z\n"
    "                       all            the whole surface (uniform coverage)\n"
    "Spectral diffusion (Eqs. 19-21):\n"
    "  --nk K             number of Laplacian eigenpairs nK (default 100; the paper: 25..300)\n"
    "  --alpha A          diffusion coefficient, time step dt = A h^2, h the point spacing\n"
    "                     (default 10; small = local, large = global exploration)\n"
    "  --neighbors K      neighbours of the robust point-cloud Laplacian (default 40, the authors')\n"
    "Agents (Eq. 6, Table II):\n"
    "  --agents N         number of agents sharing one coverage field (Eq. 3; default 1)\n"
    "  --radius R         agent footprint radius r_a in metres (default 0.0075; the paper: 7.5 mm\n"
    "                     cup/bunny, 15 mm plate); footprint phi(r) = exp(-eps^2 r^2), eps = 1/r_a (Eq. 30)\n"
    "  --disk             flat disk footprint of radius r_a instead of the Gaussian\n"
    "  --vmax V           speed limit per tick in metres (default 0.003, one voxel)\n"
    "  --amax A           acceleration limit per tick^2 in metres (default 0.003)\n"
    "  --first-order      first-order agents (velocity = clipped gradient) instead of Eq. 6\n"
    "  --nn N             neighbours nN of the tangent-space and gradient fits (default 20)\n"
    "  --nj N             at most nJ points under a footprint (default 500)\n"
    "Run:\n"
    "  --steps N          ticks to simulate (default 500)\n"
    "  --seed S           seed of the agents' random start points (default 1)\n"
    "  --out DIR          output folder (created): trajectory.ply, heat.ply, coverage.ply,\n"
    "                     target.ply, epsilon.csv (epsilon of Eq. 48 and the untouched fraction),\n"
    "                     exploration.png\n"
    "  --help             this text\n";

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

double number(const std::string& text, const std::string& option) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) fail(option + " expects a number, got '" + text + "'");
  return v;
}

Eigen::VectorXd make_target(const tec::PointCloud<double>& cloud, const std::string& rule) {
  const auto parts = split(rule, ':');
  const std::string& kind = parts[0];
  auto need_colors = [&] {
    if (!cloud.has_colors()) fail("--target " + rule + " needs colours, and the cloud has none");
  };
  if (kind == "red" && parts.size() == 1) {
    need_colors();
    return tec::target_from_colors(cloud, tec::rules::pure_red());
  }
  if (kind == "reddish" && parts.size() == 3) {
    need_colors();
    const double r = number(parts[1], "--target reddish:R"), o = number(parts[2], "--target reddish:O");
    if (r < 0 || r > 255 || o < 0 || o > 255) fail("--target reddish: R and O must be in 0..255");
    return tec::target_from_colors(cloud, tec::rules::reddish(std::uint8_t(r), std::uint8_t(o)));
  }
  if (kind == "hue" && parts.size() == 3) {
    need_colors();
    return tec::target_from_colors(cloud, tec::rules::hue_range(float(number(parts[1], "--target hue:H0")),
                                                                float(number(parts[2], "--target hue:H1"))));
  }
  if (kind == "field" && parts.size() == 2) {
    const auto* f = cloud.field(parts[1]);
    if (!f) fail("--target field:" + parts[1] + ": the cloud has no property '" + parts[1] + "'");
    return f->values;
  }
  if ((kind == "mask" || kind == "planar") && parts.size() == 2) {
    const tec::GreyImage mask = tec::read_pgm(parts[1]);
    return kind == "mask" ? tec::spherical_target(cloud, mask) : tec::planar_target(cloud, mask);
  }
  if (kind == "all" && parts.size() == 1) return Eigen::VectorXd::Ones(cloud.size());
  fail("unknown --target rule '" + rule + "'");
}

}  // namespace

int main(int argc, char** argv) try {
  std::string in, out, rule = "red";
  double scale = 1, alpha = 10, radius = 0.0075, vmax = 0.003, amax = 0.003;
  long nk = 100, neighbors = 40, agents = 1, nn = 20, nj = 500, steps = 500;
  unsigned long long seed = 1;
  bool disk = false, first_order = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail(a + " needs a value");
      return argv[++i];
    };
    auto integer = [&](long lo) {
      const double v = number(value(), a);
      if (v != double(long(v)) || v < double(lo)) fail(a + " expects an integer >= " + std::to_string(lo));
      return long(v);
    };
    auto positive = [&] {
      const double v = number(value(), a);
      if (!(v > 0)) fail(a + " must be positive");
      return v;
    };
    if (a == "--help" || a == "-h") {
      std::cout << help_text;
      return 0;
    } else if (a == "--in") in = value();
    else if (a == "--out") out = value();
    else if (a == "--target") rule = value();
    else if (a == "--scale") scale = positive();
    else if (a == "--nk") nk = integer(1);
    else if (a == "--alpha") alpha = positive();
    else if (a == "--neighbors") neighbors = integer(3);
    else if (a == "--agents") agents = integer(1);
    else if (a == "--radius") radius = positive();
    else if (a == "--disk") disk = true;
    else if (a == "--vmax") vmax = positive();
    else if (a == "--amax") amax = positive();
    else if (a == "--first-order") first_order = true;
    else if (a == "--nn") nn = integer(3);
    else if (a == "--nj") nj = integer(3);
    else if (a == "--steps") steps = integer(1);
    else if (a == "--seed") seed = static_cast<unsigned long long>(integer(0));
    else fail("unknown option '" + a + "'");
  }
  if (in.empty()) fail("--in CLOUD.ply is required");
  if (out.empty()) fail("--out DIR is required");

  using clock = std::chrono::steady_clock;
  auto t0 = clock::now();
  auto since = [&] { return std::chrono::duration<double>(clock::now() - t0).count(); };
  tec::PlyReadOptions read_options;
  read_options.read_extra_fields = true;  // for --target field:NAME
  tec::PointCloud<double> cloud = tec::read_ply<double>(in, nullptr, read_options);
  if (cloud.size() < 50) fail("'" + in + "' has " + std::to_string(cloud.size()) + " points; at least 50 are needed");
  cloud.positions *= scale;
  const Eigen::VectorXd p = make_target(cloud, rule);
  if (!(p.array() >= 0).all()) fail("the target from '" + rule + "' has negative values");
  if (!(p.sum() > 0)) fail("the target rule '" + rule + "' selects no point of '" + in + "'");
  if (nk >= cloud.size()) fail("--nk " + std::to_string(nk) + " must be below the number of points " + std::to_string(cloud.size()));
  tec::KdTree<double> tree(cloud);
  const double h = tec::point_spacing(tree);
  std::printf("%s: %ld points, spacing h = %.3f mm, target on %.1f %% of the points\n", in.c_str(),
              static_cast<long>(cloud.size()), 1e3 * h, 100.0 * double((p.array() > 0).count()) / double(cloud.size()));
  if (radius < h) std::fprintf(stderr, "warning: --radius %.4g m is below the point spacing %.4g m\n", radius, h);
  std::fprintf(stderr, "pre-processing: Laplacian (%ld neighbours) and %ld eigenpairs...\n", neighbors, nk);
  const auto lm = tec::point_cloud_laplacian(cloud.positions, {.n_neighbors = neighbors});
  const tec::Eigenbasisd basis = tec::compute_eigenbasis(lm, nk);
  std::printf("pre-processing: %.2f s (lambda_1 = %.4g, lambda_%ld = %.4g 1/m^2)\n", since(), basis.eigenvalues()[1],
              nk - 1, basis.eigenvalues()[nk - 1]);

  tec::SpectralHeatIntegratord heat(basis, tec::diffusion_time_step(alpha, h));
  std::vector<Eigen::Vector3d> starts;
  for (const tec::Index i : tec::random_start_points(cloud.size(), agents, seed)) starts.push_back(cloud.positions.col(i));
  tec::ExplorerOptions<double> opt;
  opt.n_fit = nn;
  opt.max_coverage = nj;
  opt.model = first_order ? tec::AgentModel::first_order : tec::AgentModel::second_order;
  opt.limits.v_max = vmax;
  opt.limits.a_max = amax;
  const Eigen::Matrix3Xd* normals = cloud.has_normals() ? &cloud.normals : nullptr;
  std::printf("exploring: %ld agent(s), %ld ticks, nK = %ld, alpha = %g (dt = %.3g m^2), r_a = %g m, %s footprint\n",
              agents, steps, nk, alpha, heat.time_step(), radius, disk ? "disk" : "Gaussian");
  auto go = [&](auto footprint) {
    tec::Explorer<double, decltype(footprint)> ex(tree, heat, p, footprint, opt, starts, normals);
    const auto rec = tec::examples::run(ex, int(steps), 10);
    std::printf("done: %.1f us per tick; epsilon %.4f -> %.4f; untouched fraction %.4f -> %.4f\n",
                1e6 * rec.seconds / double(steps), rec.epsilon.front(), rec.epsilon.back(), rec.untouched.front(),
                rec.untouched.back());
    for (const auto& f : tec::examples::write_outputs(out, cloud.positions, ex, rec)) std::printf("  wrote %s\n", f.c_str());
  };
  if (disk) go(tec::DiskFootprintd(radius));
  else go(tec::GaussianFootprintd(radius));
  return 0;
} catch (const tec::Error& e) {
  std::cerr << "tec-explore: " << e.what() << "\n";
  return 1;
} catch (const std::exception& e) {
  std::cerr << "tec-explore: " << e.what() << "\n";
  return 1;
}
