#pragma once
// table1_laplacian OUT --scan-accuracy: which point-cloud Laplacian, accurate or compat, is
// right on single-view, noisy, non-uniform, partial scans (docs/laplacian.md, "Which operator
// on real scans").
//
// Ground truth: four surfaces at the real scans' scale, each cut to the part one depth camera
// sees (the visible domain D, a rectangle in the surface's parameters, with a free, Neumann,
// border): a flat disk (R = 60 mm, camera 30 deg off its normal; analytic Neumann spectrum
// from the zeros of J_m'), a cylinder strip (r = 40 mm, 100 mm long, +-65 deg about the top:
// intrinsically a flat rectangle, analytic), a sphere cap (R = 60 mm, 70 deg) and a torus band
// (R = 60, r = 25 mm, the tube's upper +-70 deg). The reference operator is the cotan mesh
// Laplacian (tec::mesh_laplacian) of a fine parametric mesh of D (0.7 mm; its own error is
// printed: against the analytic spectra, and against a 1.4 mm mesh).
//
// Scan model (the same kinds of defects as benchmarks/make_scans.cpp): area-uniform candidate
// points on D, kept with probability cos^2(theta) (z_min / z)^2 (theta the incidence angle
// at the camera, z the range; normalised to 1 at the best-seen face), so that the frontal raw
// density is RHO points per 3 x 3 mm voxel and falls towards the torn-off border; 5 holes
// (discs of radius 3-8 mm) with no points; every kept point moved along its ray by
// sigma (0.3 N(0,1) + 0.954 g(p)), g a smooth unit-RMS random field (24 plane waves of
// wavelength 5-12 mm: depth noise is correlated, as make_scans models it); a fraction of the
// points (0, 0.05 % or 0.5 %) are flying pixels moved a further +-5-30 mm along the ray. Then
// the pre-processing of the paper: voxel grid 3 mm (tec::voxel_grid) and statistical outlier removal (k = 30, m = 3; m = 2
// strips the border points of a clean cloud).
//
// Both modes build L, M with k = 40 neighbours (what tec-explore and exploration_sweep use);
// 51 eigenpairs each. A third variant, compat_camera_frame, is compat on the same cloud
// expressed in the camera's frame (translated by -camera: the camera at the origin, which is
// where a raw RGB-D frame puts it); accurate is translation-invariant, compat is not.
// Measures (per cloud, per variant):
//   dl_mean   mean over k = 1..50 of |lambda_k / lambda_k^ref - 1| (sorted eigenvalues);
//   dl_bias   mean over k = 1..50 of  lambda_k / lambda_k^ref - 1 (the sign says low or high);
//   dl_1      lambda_1 / lambda_1^ref - 1;
//   heat      heat-kernel error at the fixed time t = 4 / lambda_50^ref (e^{-4} at the
//             50th mode): K(x, s) = sum_k e^{-lambda_k t} phi_k(x) phi_k(s) over the 51 pairs,
//             reference eigenvectors read at each cloud point's nearest fine-mesh vertex;
//             ||K - K_ref||_F / ||K_ref||_F over all cloud points (uniform weights) as x and s.
//             Free of eigenvector signs, order and multiplicity. heat_band: the same with s
//             restricted to points within 6 mm (two voxels) of the border of D, heat_in: s
//             farther inside;
//   mass      sum M / area(D); mass_band: sum of M over the border points / their reference
//             area (the fine mesh's mass given to the nearest cloud point).
// Writes operator_study.csv (one row per surface, density, noise, seed, mode),
// operator_study_summary.csv (means over seeds), operator_study_eigenvalues.csv (lambda_k /
// lambda_k^ref per cloud and mode) and operator_study_reference.csv.

#include "bench_util.hpp"

#include <tec/cloud/cloud.hpp>
#include <tec/spectral/spectral.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace tec::bench::operator_study {

using Vec3 = Eigen::Vector3d;
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr int kPairs = 51;      // lambda_0 .. lambda_50
inline constexpr double kVoxel = 3e-3;
inline constexpr double kBand = 6e-3;  // "border point": within two voxels of the border of D

struct Surface {
  std::string name;
  double u0, u1, v0, v1;  // the visible domain D in the surface's parameters
  bool pole = false;      // u = u0 is one point (disk centre, cap apex)
  bool periodic_v = false;
  double len_u = 0, len_v = 0;  // arc lengths along u and (the longest) along v: mesh resolution
  std::function<Vec3(double, double)> at;
  std::function<double(double, double)> border_distance;  // distance to the border of D within the surface
  Vec3 camera;
  double area = 0;              // analytic area of D
  std::vector<double> analytic;  // Neumann eigenvalues, ascending, from 0; empty: none in closed form
};

// Zeros of J_m'(x) below x_max (m = 0: the zeros of J_1, without x = 0).
inline std::vector<double> bessel_derivative_zeros(int m, double x_max) {
  auto f = [m](double x) {
    return m == 0 ? -std::cyl_bessel_j(1.0, x) : 0.5 * (std::cyl_bessel_j(m - 1.0, x) - std::cyl_bessel_j(m + 1.0, x));
  };
  std::vector<double> z;
  double a = 0.05, fa = f(a);
  for (double b = a + 0.01; b < x_max; b += 0.01) {
    const double fb = f(b);
    if ((fa < 0) != (fb < 0)) {
      double lo = b - 0.01, hi = b, flo = fa;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi), fm = f(mid);
        if ((fm < 0) == (flo < 0)) { lo = mid; flo = fm; } else hi = mid;
      }
      z.push_back(0.5 * (lo + hi));
    }
    fa = fb;
  }
  return z;
}

inline std::vector<Surface> surfaces() {
  std::vector<Surface> out;
  {  // flat disk, Neumann: lambda = (j'_{m,n} / R)^2, twice for m > 0
    const double R = 0.060;
    Surface s{"disk", 0, R, 0, 2 * kPi, true, true, R, 2 * kPi * R,
              [](double r, double a) { return Vec3(r * std::cos(a), r * std::sin(a), 0); },
              [R](double r, double) { return R - r; }, Vec3(0.45 * std::sin(kPi / 6), 0.02, 0.45 * std::cos(kPi / 6)),
              kPi * R * R, {}};
    s.analytic.push_back(0);
    for (int m = 0; m <= 30; ++m)
      for (const double x : bessel_derivative_zeros(m, 40))
        for (int c = 0; c < (m == 0 ? 1 : 2); ++c) s.analytic.push_back(x * x / (R * R));
    std::sort(s.analytic.begin(), s.analytic.end());
    out.push_back(std::move(s));
  }
  {  // cylinder strip, axis x, resting on the table: a flat a x b rectangle, lambda = pi^2 (m^2/a^2 + n^2/b^2)
    const double r = 0.040, a = 0.100, phi = 65 * kPi / 180, b = 2 * phi * r;
    Surface s{"cylinder", -a / 2, a / 2, -phi, phi, false, false, a, b,
              [r](double x, double t) { return Vec3(x, r * std::sin(t), r + r * std::cos(t)); },
              [a, r, phi](double x, double t) { return std::min(a / 2 - std::abs(x), r * (phi - std::abs(t))); },
              Vec3(0.03, -0.05, 0.44), a * b, {}};
    for (int m = 0; m <= 30; ++m)
      for (int n = 0; n <= 30; ++n) s.analytic.push_back(kPi * kPi * (m * m / (a * a) + n * n / (b * b)));
    std::sort(s.analytic.begin(), s.analytic.end());
    out.push_back(std::move(s));
  }
  {  // sphere cap, apex up, theta <= 70 deg
    const double R = 0.060, tm = 70 * kPi / 180;
    out.push_back({"sphere cap", 0, tm, 0, 2 * kPi, true, true, R * tm, 2 * kPi * R * std::sin(tm),
                   [R](double t, double a) {
                     return Vec3(R * std::sin(t) * std::cos(a), R * std::sin(t) * std::sin(a), R * std::cos(t));
                   },
                   [R, tm](double t, double) { return R * (tm - t); }, Vec3(0.04, 0.02, 0.45),
                   2 * kPi * R * R * (1 - std::cos(tm)), {}});
  }
  {  // torus band: the tube's upper +-70 deg (psi = 0 on top, psi > 0 outwards), all the way round
    const double R = 0.060, r = 0.025, pm = 70 * kPi / 180;
    out.push_back({"torus band", -pm, pm, 0, 2 * kPi, false, true, 2 * pm * r, 2 * kPi * (R + r * std::sin(pm)),
                   [R, r](double p, double a) {
                     const double rho = R + r * std::sin(p);
                     return Vec3(rho * std::cos(a), rho * std::sin(a), r * std::cos(p));
                   },
                   [r, pm](double p, double) { return r * (pm - std::abs(p)); }, Vec3(0.02, 0.01, 0.45),
                   2 * kPi * r * R * 2 * pm, {}});
  }
  return out;
}

struct FineMesh {
  tec::TriangleMesh<double> mesh;
  std::vector<double> border;  // per vertex: distance to the border of D
};

// A (u, v) grid of D with about h spacing (a single apex vertex where `pole`).
inline FineMesh fine_mesh(const Surface& s, double h) {
  const int nu = std::max(8, static_cast<int>(std::ceil(s.len_u / h)));
  const int nv = std::max(8, static_cast<int>(std::ceil(s.len_v / h)));
  const int cols = s.periodic_v ? nv : nv + 1;
  const int first = s.pole ? 1 : 0;
  const Index nverts = (s.pole ? 1 : cols) + static_cast<Index>(nu) * cols;
  FineMesh fm;
  fm.mesh.vertices.resize(3, nverts);
  fm.border.resize(static_cast<std::size_t>(nverts));
  auto id = [&](int i, int j) -> int {
    if (s.pole && i == 0) return 0;
    const int jj = s.periodic_v ? j % cols : j;
    return s.pole ? 1 + (i - 1) * cols + jj : i * cols + jj;
  };
  auto uv = [&](int i, int j) { return std::pair{s.u0 + (s.u1 - s.u0) * i / nu, s.v0 + (s.v1 - s.v0) * j / nv}; };
  for (int i = 0; i <= nu; ++i)
    for (int j = 0; j < cols; ++j) {
      if (s.pole && i == 0 && j > 0) break;
      const auto [u, v] = uv(i, j);
      const int k = id(i, j);
      fm.mesh.vertices.col(k) = s.at(u, v);
      fm.border[static_cast<std::size_t>(k)] = s.border_distance(u, v);
    }
  std::vector<std::array<int, 3>> faces;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (s.pole && i < first) {
        faces.push_back({a, b, c});
        continue;
      }
      if ((i + j) % 2 == 0) {
        faces.push_back({a, b, c});
        faces.push_back({a, c, d});
      } else {
        faces.push_back({a, b, d});
        faces.push_back({b, c, d});
      }
    }
  fm.mesh.faces.resize(3, static_cast<Index>(faces.size()));
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (int c = 0; c < 3; ++c) fm.mesh.faces(c, static_cast<Index>(f)) = faces[f][static_cast<std::size_t>(c)];
  return fm;
}

struct Reference {
  FineMesh fine;
  tec::Eigenbasisd basis;
  std::vector<double> lambda;  // analytic where known, else the fine mesh's
  tec::KdTree<double> tree;
  double mesh_area = 0;
  explicit Reference(FineMesh f) : fine(std::move(f)), tree(fine.mesh.vertices) {}
};

struct ScanSettings {
  double density = 30;  // raw points per 3 x 3 mm at the best-seen face
  double sigma = 1e-3;  // depth noise RMS along the ray
  int holes = 5;
  double outlier_fraction = 5e-4;
};

struct ScanCounts {
  Index raw = 0, voxels = 0, kept = 0, stray = 0;  // stray: > 5 mm from the surface after filtering
};

inline tec::PointCloud<double> scan_like(const Reference& ref, const Surface& s, const ScanSettings& st, std::uint64_t seed,
                                         ScanCounts& counts) {
  const auto& V = ref.fine.mesh.vertices;
  const auto& F = ref.fine.mesh.faces;
  const Index nf = F.cols();
  std::vector<double> cum(static_cast<std::size_t>(nf));
  std::vector<Vec3> normal(static_cast<std::size_t>(nf));
  double total = 0, w_max = 0;
  for (Index f = 0; f < nf; ++f) {
    const Vec3 a = V.col(F(0, f)), b = V.col(F(1, f)), c = V.col(F(2, f));
    const Vec3 n = (b - a).cross(c - a);
    total += 0.5 * n.norm();
    cum[static_cast<std::size_t>(f)] = total;
    normal[static_cast<std::size_t>(f)] = n.normalized();
    const Vec3 d = (a + b + c) / 3 - s.camera;
    const double cos_t = std::abs(normal[static_cast<std::size_t>(f)].dot(d.normalized()));
    w_max = std::max(w_max, cos_t * cos_t / d.squaredNorm());
  }
  tec::Random rng(seed);
  struct Wave {
    Vec3 k;
    double phase;
  };
  std::vector<Wave> waves(24);
  for (auto& w : waves) {
    Vec3 dir(rng.normal<double>(), rng.normal<double>(), rng.normal<double>());
    const double wavelength = rng.uniform<double>(5e-3, 12e-3);
    w = {dir.normalized() * (2 * kPi / wavelength), rng.uniform<double>(0, 2 * kPi)};
  }
  auto field = [&](const Vec3& p) {
    double g = 0;
    for (const auto& w : waves) g += std::cos(w.k.dot(p) + w.phase);
    return g * std::sqrt(2.0 / double(waves.size()));
  };
  auto sample = [&](Vec3& p, Index& face) {
    const double r = rng.uniform<double>() * total;
    face = static_cast<Index>(std::lower_bound(cum.begin(), cum.end(), r) - cum.begin());
    face = std::min(face, nf - 1);
    double x = rng.uniform<double>(), y = rng.uniform<double>();
    if (x + y > 1) { x = 1 - x; y = 1 - y; }
    p = V.col(F(0, face)) + x * (V.col(F(1, face)) - V.col(F(0, face))) + y * (V.col(F(2, face)) - V.col(F(0, face)));
  };
  std::vector<std::pair<Vec3, double>> holes;
  for (int k = 0; k < st.holes; ++k) {
    Vec3 p;
    Index f;
    sample(p, f);
    holes.push_back({p, rng.uniform<double>(3e-3, 8e-3)});
  }
  const auto candidates = static_cast<Index>(st.density * total / (kVoxel * kVoxel));
  std::vector<Vec3> pts;
  for (Index c = 0; c < candidates; ++c) {
    Vec3 p;
    Index f;
    sample(p, f);
    const Vec3 d = p - s.camera;
    const Vec3 ray = d.normalized();
    const double cos_t = std::abs(normal[static_cast<std::size_t>(f)].dot(ray));
    const double keep = cos_t * cos_t / d.squaredNorm() / w_max;
    const double r_keep = rng.uniform<double>(), r_out = rng.uniform<double>(), n_white = rng.normal<double>();
    const double r_far = rng.uniform<double>(), r_sign = rng.uniform<double>();
    if (r_keep >= keep) continue;
    bool in_hole = false;
    for (const auto& [c0, rad] : holes) in_hole = in_hole || (p - c0).norm() < rad;
    if (in_hole) continue;
    double depth = st.sigma * (0.3 * n_white + 0.954 * field(p));
    if (r_out < st.outlier_fraction) depth += (r_sign < 0.5 ? -1 : 1) * (5e-3 + 25e-3 * r_far);
    pts.push_back(p + depth * ray);
  }
  counts.raw = static_cast<Index>(pts.size());
  tec::PointCloud<double> raw;
  raw.positions.resize(3, static_cast<Index>(pts.size()));
  for (std::size_t k = 0; k < pts.size(); ++k) raw.positions.col(static_cast<Index>(k)) = pts[k];
  const auto voxels = tec::voxel_grid(raw, kVoxel);
  counts.voxels = voxels.size();
  auto cloud = tec::statistical_outlier_removal(voxels, 30, 3.0);
  counts.kept = cloud.size();
  tec::Neighbors<double> nb;
  counts.stray = 0;
  for (Index i = 0; i < cloud.size(); ++i) {
    ref.tree.knn(cloud.positions.col(i), 1, nb);
    counts.stray += nb.sq_distances[0] > 25e-6;
  }
  return cloud;
}

inline Reference make_reference(const Surface& s, double h) {
  Reference ref(fine_mesh(s, h));
  const auto lm = tec::mesh_laplacian(ref.fine.mesh);
  ref.mesh_area = lm.M.sum();
  ref.basis = tec::compute_eigenbasis(lm, kPairs);
  ref.lambda.resize(kPairs);
  for (int k = 0; k < kPairs; ++k)
    ref.lambda[static_cast<std::size_t>(k)] = s.analytic.empty() ? ref.basis.eigenvalues()[k] : s.analytic[static_cast<std::size_t>(k)];
  return ref;
}

struct ModeResult {
  double dl_mean = 0, dl_bias = 0, dl_1 = 0, heat = 0, heat_band = 0, heat_in = 0, mass = 0, mass_band = 0;
  Index zero_modes = 0, band_points = 0;
  std::vector<double> ratio;  // lambda_k / lambda_k^ref, k = 1..50
};

// `shift`: the cloud was translated by -shift (the reference lookups undo it).
inline ModeResult evaluate(const Reference& ref, const Surface& s, const tec::PointCloud<double>& cloud, tec::LaplacianMode mode,
                           const Vec3& shift) {
  const auto lm = tec::point_cloud_laplacian(cloud.positions, {.n_neighbors = 40, .mode = mode});
  const auto basis = tec::compute_eigenbasis(lm, kPairs);
  ModeResult r;
  const auto& lam = basis.eigenvalues();
  for (int k = 1; k < kPairs; ++k) {
    const double e = lam[k] / ref.lambda[static_cast<std::size_t>(k)] - 1;
    r.dl_mean += std::abs(e) / (kPairs - 1);
    r.dl_bias += e / (kPairs - 1);
    if (k == 1) r.dl_1 = e;
    r.ratio.push_back(1 + e);
  }
  for (int k = 0; k < kPairs; ++k) r.zero_modes += lam[k] < 1e-3 * ref.lambda[1];
  const Index n = cloud.size();
  // nearest fine vertex of each cloud point; the fine mesh's area given to its nearest cloud point
  std::vector<Index> nearest(static_cast<std::size_t>(n));
  std::vector<bool> band(static_cast<std::size_t>(n));
  tec::Neighbors<double> nb;
  for (Index i = 0; i < n; ++i) {
    ref.tree.knn(cloud.positions.col(i) + shift, 1, nb);
    nearest[static_cast<std::size_t>(i)] = nb.indices[0];
    band[static_cast<std::size_t>(i)] = ref.fine.border[static_cast<std::size_t>(nb.indices[0])] < kBand;
    r.band_points += band[static_cast<std::size_t>(i)];
  }
  const tec::KdTree<double> ctree(cloud.positions);
  Eigen::VectorXd ref_mass = Eigen::VectorXd::Zero(n);
  const auto& fine_mass = ref.basis.mass();
  for (Index v = 0; v < fine_mass.size(); ++v) {
    ctree.knn(ref.fine.mesh.vertices.col(v) - shift, 1, nb);
    ref_mass[nb.indices[0]] += fine_mass[v];
  }
  double m_band = 0, m_band_ref = 0;
  for (Index i = 0; i < n; ++i)
    if (band[static_cast<std::size_t>(i)]) {
      m_band += lm.M[i];
      m_band_ref += ref_mass[i];
    }
  r.mass = lm.M.sum() / s.area;
  r.mass_band = m_band / m_band_ref;
  // heat kernels at t = 4 / lambda_50^ref
  const double t = 4.0 / ref.lambda[kPairs - 1];
  Eigen::MatrixXd A(n, kPairs), B(n, kPairs);
  for (Index i = 0; i < n; ++i)
    for (int k = 0; k < kPairs; ++k) {
      A(i, k) = basis.phi()(i, k) * std::exp(-0.5 * lam[k] * t);
      B(i, k) = ref.basis.phi()(nearest[static_cast<std::size_t>(i)], k) * std::exp(-0.5 * ref.basis.eigenvalues()[k] * t);
    }
  const Eigen::MatrixXd Kc = A * A.transpose(), Kr = B * B.transpose();
  double e_all = 0, r_all = 0, e_band = 0, r_band = 0, e_in = 0, r_in = 0;
  for (Index j = 0; j < n; ++j) {
    const double e = (Kc.col(j) - Kr.col(j)).squaredNorm(), q = Kr.col(j).squaredNorm();
    e_all += e;
    r_all += q;
    if (band[static_cast<std::size_t>(j)]) { e_band += e; r_band += q; } else { e_in += e; r_in += q; }
  }
  r.heat = std::sqrt(e_all / r_all);
  r.heat_band = r_band > 0 ? std::sqrt(e_band / r_band) : 0;
  r.heat_in = r_in > 0 ? std::sqrt(e_in / r_in) : 0;
  return r;
}

struct Options {
  int seeds = 3;
  bool quick = false;  // one seed, two scenarios
  double fine_h = 0.7e-3;
};

// The scan scenarios: frontal raw density (points per 3 x 3 mm), depth noise, flying pixels.
inline std::vector<ScanSettings> scenarios(bool quick) {
  if (quick) return {{30, 0, 5, 0}, {30, 1e-3, 5, 5e-4}};
  return {{30, 0, 5, 0},        {30, 0.5e-3, 5, 5e-4}, {30, 1e-3, 5, 5e-4}, {30, 1.5e-3, 5, 5e-4},
          {6, 0, 5, 0},         {6, 1e-3, 5, 5e-4},    {30, 1e-3, 5, 5e-3}};
}

inline const char* mode_name(tec::LaplacianMode m) { return m == tec::LaplacianMode::compat ? "compat" : "accurate"; }

inline int run(const std::filesystem::path& dir, const Options& opt) {
  const auto t0 = Clock::now();
  const int seeds = opt.quick ? 1 : opt.seeds;
  Csv ref_csv(dir / "operator_study_reference.csv",
              {"surface", "h_mm", "vertices", "area_m2", "mesh_area_m2", "lambda1", "lambda50", "dl_mean_vs_analytic",
               "dl_mean_vs_coarse"});
  Csv csv(dir / "operator_study.csv",
          {"surface", "density", "sigma_mm", "flying_pixels", "seed", "mode", "raw", "voxels", "points", "stray", "band_points", "zero_modes",
           "dl_mean", "dl_bias", "dl_1", "heat", "heat_band", "heat_in", "mass", "mass_band"});
  std::vector<std::string> eig_cols{"surface", "density", "sigma_mm", "flying_pixels", "seed", "mode"};
  for (int k = 1; k < kPairs; ++k) eig_cols.push_back("ratio_" + std::to_string(k));
  std::ofstream eig(dir / "operator_study_eigenvalues.csv");
  for (std::size_t c = 0; c < eig_cols.size(); ++c) eig << (c ? "," : "") << eig_cols[c];
  eig << "\n";
  Csv sum_csv(dir / "operator_study_summary.csv",
              {"surface", "density", "sigma_mm", "flying_pixels", "seeds", "points", "mode", "dl_mean", "dl_bias", "dl_1", "heat", "heat_band",
               "heat_in", "mass", "mass_band", "closer_dl", "closer_heat"});
  std::printf("Which Laplacian on single-view scans: accurate (a) vs compat (c), k = 40, lambda_1..50 and the heat kernel at\n"
              "t = 4/lambda_50 against the reference (see benchmarks/operator_study.hpp); means over %d seed(s)\n", seeds);
  int wins_dl = 0, wins_heat = 0, wins_band = 0, cases = 0;
  for (const auto& s : surfaces()) {
    progress(0, 1, "reference mesh of the " + s.name);
    const Reference ref = make_reference(s, opt.fine_h);
    // the reference's own error: against the analytic spectrum, and against a mesh twice as coarse
    const Reference coarse = make_reference(s, 2 * opt.fine_h);
    double vs_analytic = 0, vs_coarse = 0;
    for (int k = 1; k < kPairs; ++k) {
      const double fine_k = ref.basis.eigenvalues()[k];
      if (!s.analytic.empty()) vs_analytic += std::abs(fine_k / s.analytic[static_cast<std::size_t>(k)] - 1) / (kPairs - 1);
      vs_coarse += std::abs(coarse.basis.eigenvalues()[k] / fine_k - 1) / (kPairs - 1);
    }
    std::cerr << "\r\033[K";
    std::printf("\n%s: reference mesh %ld vertices (h = %.1f mm), area %.5f m^2 (analytic %.5f), lambda_1 %.1f, lambda_50 %.0f; "
                "mean |dl| of the mesh vs analytic %s, 1.4 mm mesh vs 0.7 mm %.2e\n",
                s.name.c_str(), static_cast<long>(ref.fine.mesh.vertex_count()), 1e3 * opt.fine_h, ref.mesh_area, s.area,
                ref.lambda[1], ref.lambda[kPairs - 1],
                s.analytic.empty() ? "(none)" : (format_fixed(100 * vs_analytic, 3) + " %").c_str(), vs_coarse);
    ref_csv.row(s.name, 1e3 * opt.fine_h, ref.fine.mesh.vertex_count(), s.area, ref.mesh_area, ref.lambda[1],
                ref.lambda[kPairs - 1], vs_analytic, vs_coarse);
    std::printf("%-7s %5s %5s %5s | %7s %7s %7s %6s %6s %5s | %7s %7s %7s %6s %6s %5s | %8s %6s | %s\n", "density", "sigma", "fly%", "n",
                "a:|dl|", "a:bias", "a:dl_1", "a:heat", "a:hbnd", "a:Mbd", "c:|dl|", "c:bias", "c:dl_1", "c:heat", "c:hbnd",
                "c:Mbd", "cam:|dl|", "cam:heat", "closer (|dl|, heat, heat at the border)");
    for (const ScanSettings& sc : scenarios(opt.quick)) {
        const double rho = sc.density, sigma = sc.sigma;
        std::map<int, std::vector<ModeResult>> per_mode;
        double points = 0;
        for (int seed = 1; seed <= seeds; ++seed) {
          progress(0, 1, s.name + ": density " + format_fixed(rho, 0) + ", sigma " + format_fixed(1e3 * sigma, 1) + " mm, seed " +
                             std::to_string(seed));
          ScanCounts counts;
          const auto cloud = scan_like(ref, s, sc, 1000003ull * seed + 17, counts);
          points += double(cloud.size()) / seeds;
          // the same cloud in the camera's frame (camera at the origin, as a raw RGB-D frame comes):
          // accurate is translation-invariant, compat is not (upstream's normal-centre defect)
          tec::PointCloud<double> in_camera_frame = cloud;
          in_camera_frame.positions.colwise() -= s.camera;
          for (const int variant : {0, 1, 2}) {
            const auto mode = variant == 0 ? tec::LaplacianMode::accurate : tec::LaplacianMode::compat;
            auto r = evaluate(ref, s, variant == 2 ? in_camera_frame : cloud, mode, variant == 2 ? s.camera : Vec3::Zero());
            per_mode[variant].push_back(r);
            const std::string name = variant == 2 ? "compat_camera_frame" : mode_name(mode);
            eig << s.name << "," << rho << "," << 1e3 * sigma << "," << sc.outlier_fraction << "," << seed << "," << name;
            for (const double q : r.ratio) eig << "," << q;
            eig << "\n";
            csv.row(s.name, rho, 1e3 * sigma, sc.outlier_fraction, seed, name, counts.raw, counts.voxels, counts.kept, counts.stray,
                    r.band_points, r.zero_modes, r.dl_mean, r.dl_bias, r.dl_1, r.heat, r.heat_band, r.heat_in, r.mass,
                    r.mass_band);
          }
        }
        std::cerr << "\r\033[K";
        auto avg = [](const std::vector<ModeResult>& v) {
          ModeResult m;
          for (const auto& r : v) {
            m.dl_mean += r.dl_mean / double(v.size());
            m.dl_bias += r.dl_bias / double(v.size());
            m.dl_1 += r.dl_1 / double(v.size());
            m.heat += r.heat / double(v.size());
            m.heat_band += r.heat_band / double(v.size());
            m.heat_in += r.heat_in / double(v.size());
            m.mass += r.mass / double(v.size());
            m.mass_band += r.mass_band / double(v.size());
            m.zero_modes += r.zero_modes;
          }
          return m;
        };
        const ModeResult a = avg(per_mode[0]), c = avg(per_mode[1]), cc = avg(per_mode[2]);
        const bool dl_a = a.dl_mean <= c.dl_mean, heat_a = a.heat <= c.heat, band_a = a.heat_band <= c.heat_band;
        wins_dl += dl_a;
        wins_heat += heat_a;
        wins_band += band_a;
        ++cases;
        for (const auto* m : {&a, &c, &cc})
          sum_csv.row(s.name, rho, 1e3 * sigma, sc.outlier_fraction, seeds, points,
                      m == &a ? "accurate" : m == &c ? "compat" : "compat_camera_frame", m->dl_mean, m->dl_bias, m->dl_1,
                      m->heat, m->heat_band, m->heat_in, m->mass, m->mass_band, (m == &a) == dl_a ? 1 : 0,
                      (m == &a) == heat_a ? 1 : 0);
        auto pct = [](double x) {
          char buf[32];
          std::snprintf(buf, sizeof buf, "%+.1f", 100 * x);
          return std::string(buf);
        };
        std::printf("%7.0f %5.1f %5.2f %5.0f | %6s%% %6s%% %6s%% %6.3f %6.3f %5.2f | %6s%% %6s%% %6s%% %6.3f %6.3f %5.2f | %7s%% %6.3f | %s %s %s%s\n",
                    rho, 1e3 * sigma, 100 * sc.outlier_fraction, points, pct(a.dl_mean).c_str(), pct(a.dl_bias).c_str(), pct(a.dl_1).c_str(), a.heat,
                    a.heat_band, a.mass_band, pct(c.dl_mean).c_str(), pct(c.dl_bias).c_str(), pct(c.dl_1).c_str(), c.heat,
                    c.heat_band, c.mass_band, pct(cc.dl_mean).c_str(), cc.heat, dl_a ? "a" : "c", heat_a ? "a" : "c", band_a ? "a" : "c",
                    a.zero_modes + c.zero_modes > 2 * seeds ? "  (extra zero modes: a cloud in pieces)" : "");
        std::fflush(stdout);
    }
  }
  std::printf("\naccurate closer in %d of %d settings by the eigenvalues, %d by the heat kernel, %d by the heat kernel at the "
              "border; %.0f s\n", wins_dl, cases, wins_heat, wins_band, seconds_since(t0));
  // the committed scans (data/scans): the gap the issue saw
  std::printf("\nthe scan set data/scans (k = 40): lambda_1..5, accurate / compat (world frame) / compat with the cloud's "
              "centroid moved to (0, 0, 0.45 m), where a camera-frame RGB-D cloud sits\n");
  for (const char* name : {"bunny", "cup", "plate", "halfcyl"}) {
    const auto cloud = tec::read_ply<double>(std::filesystem::path(TEC_DATA_DIR) / "scans" / (std::string(name) + ".ply"));
    std::printf("  %-8s %5ld points:", name, static_cast<long>(cloud.size()));
    std::vector<double> la, lc, lf;
    Eigen::Matrix3Xd far = cloud.positions;
    far.colwise() += Vec3(0, 0, 0.45) - far.rowwise().mean();
    for (const int variant : {0, 1, 2}) {
      const auto mode = variant == 0 ? tec::LaplacianMode::accurate : tec::LaplacianMode::compat;
      const auto b = tec::compute_eigenbasis(
          tec::point_cloud_laplacian(variant == 2 ? far : Eigen::Matrix3Xd(cloud.positions), {.n_neighbors = 40, .mode = mode}), 6);
      for (int k = 1; k < 6; ++k) (variant == 0 ? la : variant == 1 ? lc : lf).push_back(b.eigenvalues()[k]);
    }
    for (int k = 0; k < 5; ++k) std::printf("  %.1f/%.1f/%.1f", la[k], lc[k], lf[k]);
    std::printf("   accurate / compat far: %+.1f%% .. %+.1f%%", 100 * (la[0] / lf[0] - 1), 100 * (la[4] / lf[4] - 1));
    std::printf("\n");
  }
  std::printf("wrote operator_study.csv, operator_study_summary.csv, operator_study_reference.csv in %s\n", dir.string().c_str());
  return 0;
}

}  // namespace tec::bench::operator_study
