// make_scans: the realistic single-view test set of exploration_sweep --scans (data/scans/).
//
//   make_scans OUT_DIR [--seed S]        (default seed 1; the committed set: make_scans data/scans)
//
// Each scan is what one depth-camera frame gives after the paper's pre-processing: a pinhole
// camera (1280 x 720, 65 deg horizontal field of view, like a RealSense D415's depth stream)
// looks at a triangulated surface; every pixel's ray is intersected with the nearest triangle
// (z-buffer rasterisation, exact ray-plane depth). A hit becomes a point unless one of these
// drops it (in this order):
//  - incidence: keep probability 1 for cos(theta) >= 0.5, falling linearly to 0 at
//    cos(theta) = c_min(u, v) = 0.17 + 0.12 n(u, v), n a smooth value noise in [-1, 1] with
//    a 24-pixel lattice: ragged, torn edges where the surface turns away from the camera;
//  - range: keep probability min(1, exp(-(z - 0.40 m) / 0.30 m)) (on top of the 1/z^2 of
//    the pinhole sampling itself);
//  - holes: 7 drop-out blobs per scan, discs of 6-22 pixels (about 3-10 mm) radius centred on
//    random hit pixels, plus 1 % isolated missing pixels;
// then the surviving hit moves along its ray by N(0, (1 mm)^2) white noise plus a 0.4 mm
// low-frequency component (value noise, 16-pixel lattice: real depth noise is correlated, so
// that voxel averaging does not remove all of it). Colour: pure red (255, 0, 0) where the
// surface carries a drawn target stroke, the object's colour (red channel < 255) elsewhere.
// The cloud (world frame, z up, metres, table not included: a perfect PassThrough crop) is
// voxel-filtered to 3 mm (tec::voxel_grid, colours averaged: a voxel that mixes red and
// background is not pure red, as on a real scan) and written as binary little-endian PLY
// (float x y z, uchar red green blue).
//
// Objects (all in metres):
//  - plate.ply: a shallow dish (flat base r <= 70 mm at z = 4 mm, conical rim to r = 105 mm
//    at z = 19 mm), camera 0.45 m above, about 12 deg off vertical; drawn shapes (12 mm wide
//    marker strokes): the letters "TEC", an X, a ring, six small blobs (radii 2.5-9 mm,
//    some narrower than a 7.5 mm pad);
//  - cup.ply: a cup's OUTER wall (cylinder r = 37 mm, length 95 mm, lying on its side, axis
//    along x, resting on the table), camera 0.44 m above; an X (10 mm strokes) on the wall;
//  - bunny.ply: the bundled Stanford bunny mesh (data/bunny.ply, 1839 vertices) scaled by 0.9
//    (a 0.14 m print), camera 0.42 m away, 35 deg above the horizon; an X (9 mm strokes)
//    drawn on the side facing the camera (planar projection along the view);
//  - halfcyl.ply: a half cylinder (r = 50 mm, length 200 mm, axis along y, convex side up),
//    camera 0.50 m above; one red patch (a 55 mm disc with rounded-square corners) on the crown.
// Deterministic: one seeded xoshiro (tec::Random) per object; same seed, same files.

#include "bench_cli.hpp"

#include <tec/cloud/cloud.hpp>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace {

using Vec3 = Eigen::Vector3d;
using Vec2 = Eigen::Vector2d;

constexpr double kPi = 3.14159265358979323846;
// depth noise along the ray: sqrt(kWhite^2 + kCorrelated^2) = 1 mm RMS
constexpr double kWhite = 0.3e-3, kCorrelated = 0.954e-3;
constexpr double kUnitRms = 1.0 / 0.431;  // 1 / RMS of the smoothstep value noise (0.431, sampled)

struct Mesh {
  std::vector<Vec3> v;
  std::vector<std::array<int, 3>> f;
};

// A grid of (i, j) samples of a parametric surface, triangulated.
Mesh grid_mesh(int ni, int nj, const std::function<Vec3(double, double)>& at) {
  Mesh m;
  for (int i = 0; i <= ni; ++i)
    for (int j = 0; j <= nj; ++j) m.v.push_back(at(double(i) / ni, double(j) / nj));
  auto id = [&](int i, int j) { return i * (nj + 1) + j; };
  for (int i = 0; i < ni; ++i)
    for (int j = 0; j < nj; ++j) {
      m.f.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.f.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

// ---- drawn targets: strokes in a 2-D drawing plane (metres) ------------------------------
struct Drawing {
  struct Seg {
    Vec2 a, b;
    double half_width;
  };
  struct Ring {
    Vec2 c;
    double radius, half_width;
  };
  struct Disc {
    Vec2 c;
    double radius;
  };
  std::vector<Seg> segs;
  std::vector<Ring> rings;
  std::vector<Disc> discs;

  void polyline(std::initializer_list<Vec2> pts, double hw, const Vec2& offset, double scale) {
    const std::vector<Vec2> p(pts);
    for (std::size_t k = 1; k < p.size(); ++k) segs.push_back({offset + scale * p[k - 1], offset + scale * p[k], hw});
  }
  [[nodiscard]] bool inside(const Vec2& q) const {
    for (const auto& s : segs) {
      const Vec2 d = s.b - s.a;
      const double t = std::clamp((q - s.a).dot(d) / d.squaredNorm(), 0.0, 1.0);
      if ((q - s.a - t * d).norm() <= s.half_width) return true;
    }
    for (const auto& r : rings)
      if (std::abs((q - r.c).norm() - r.radius) <= r.half_width) return true;
    for (const auto& c : discs)
      if ((q - c.c).norm() <= c.radius) return true;
    return false;
  }
};

// ---- smooth value noise on an image lattice ----------------------------------------------
struct ValueNoise {
  int cell, nx, ny;
  std::vector<double> g;
  ValueNoise(int w, int h, int cell_px, tec::Random& rng) : cell(cell_px), nx(w / cell_px + 2), ny(h / cell_px + 2) {
    g.resize(static_cast<std::size_t>(nx * ny));
    for (auto& x : g) x = rng.uniform<double>(-1.0, 1.0);
  }
  [[nodiscard]] double at(double u, double v) const {
    const double fu = u / cell, fv = v / cell;
    const int i = static_cast<int>(fu), j = static_cast<int>(fv);
    const double a = fu - i, b = fv - j;
    const double sa = a * a * (3 - 2 * a), sb = b * b * (3 - 2 * b);
    auto G = [&](int x, int y) { return g[static_cast<std::size_t>(std::min(y, ny - 1) * nx + std::min(x, nx - 1))]; };
    return (1 - sb) * ((1 - sa) * G(i, j) + sa * G(i + 1, j)) + sb * ((1 - sa) * G(i, j + 1) + sa * G(i + 1, j + 1));
  }
};

struct Camera {
  int width = 1280, height = 720;
  double fx = 0;
  Eigen::Isometry3d world_T_cam;
  Camera(const Vec3& eye, const Vec3& target, const Vec3& up_hint) {
    fx = (width / 2.0) / std::tan(0.5 * 65.0 * kPi / 180.0);
    const Vec3 z = (target - eye).normalized();
    const Vec3 x = z.cross(up_hint).normalized();  // image right
    const Vec3 y = z.cross(x);                     // image down
    world_T_cam.setIdentity();
    world_T_cam.linear().col(0) = x;
    world_T_cam.linear().col(1) = y;
    world_T_cam.linear().col(2) = z;
    world_T_cam.translation() = eye;
  }
  [[nodiscard]] Vec3 ray(double u, double v) const {
    return Vec3((u - (width - 1) / 2.0) / fx, (v - (height - 1) / 2.0) / fx, 1.0);
  }
};

struct Scene {
  std::string name;
  Mesh mesh;
  Camera cam;
  Drawing drawing;
  std::function<Vec2(const Vec3&)> chart;  // world point -> drawing-plane coordinates
  std::array<std::uint8_t, 3> color;
};

tec::PointCloud<double> scan(const Scene& sc, std::uint64_t seed, int* raw_count) {
  const Camera& cam = sc.cam;
  const int W = cam.width, H = cam.height;
  const Eigen::Isometry3d cam_T_world = cam.world_T_cam.inverse();
  // z-buffer: nearest triangle per pixel (ray parameter t along (x_n, y_n, 1) = depth z)
  std::vector<double> zbuf(static_cast<std::size_t>(W * H), std::numeric_limits<double>::infinity());
  std::vector<int> tri(static_cast<std::size_t>(W * H), -1);
  std::vector<Vec3> cv(sc.mesh.v.size());
  for (std::size_t k = 0; k < cv.size(); ++k) cv[k] = cam_T_world * sc.mesh.v[k];
  for (std::size_t f = 0; f < sc.mesh.f.size(); ++f) {
    const auto& F = sc.mesh.f[f];
    const Vec3 &A = cv[static_cast<std::size_t>(F[0])], &B = cv[static_cast<std::size_t>(F[1])],
               &C = cv[static_cast<std::size_t>(F[2])];
    if (A.z() < 0.05 || B.z() < 0.05 || C.z() < 0.05) continue;
    auto proj = [&](const Vec3& p) {
      return Vec2(cam.fx * p.x() / p.z() + (W - 1) / 2.0, cam.fx * p.y() / p.z() + (H - 1) / 2.0);
    };
    const Vec2 a = proj(A), b = proj(B), c = proj(C);
    const int u0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}))));
    const int u1 = std::min(W - 1, static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const int v0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}))));
    const int v1 = std::min(H - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (std::abs(area) < 1e-12) continue;
    const Vec3 n = (B - A).cross(C - A);
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) {
        const Vec2 q(u, v);
        const double w0 = ((b - q).x() * (c - q).y() - (b - q).y() * (c - q).x()) / area;
        const double w1 = ((c - q).x() * (a - q).y() - (c - q).y() * (a - q).x()) / area;
        const double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const Vec3 d = cam.ray(u, v);
        const double den = n.dot(d);
        if (std::abs(den) < 1e-15) continue;
        const double t = n.dot(A) / den;
        const std::size_t px = static_cast<std::size_t>(v * W + u);
        if (t > 0 && t < zbuf[px]) {
          zbuf[px] = t;
          tri[px] = static_cast<int>(f);
        }
      }
  }
  tec::Random rng(seed);
  const ValueNoise ragged(W, H, 24, rng), lowfreq(W, H, 10, rng);
  // drop-out blobs centred on random hit pixels
  std::vector<int> hits;
  for (int p = 0; p < W * H; ++p)
    if (tri[static_cast<std::size_t>(p)] >= 0) hits.push_back(p);
  std::vector<std::array<double, 3>> blobs;
  for (int k = 0; k < 7 && !hits.empty(); ++k) {
    const int p = hits[static_cast<std::size_t>(rng.uniform<double>() * double(hits.size()))];
    blobs.push_back({double(p % W), double(p / W), rng.uniform<double>(6.0, 22.0)});
  }
  std::vector<Vec3> pts;
  std::vector<std::array<std::uint8_t, 3>> cols;
  for (const int p : hits) {
    const int u = p % W, v = p / W;
    const auto& F = sc.mesh.f[static_cast<std::size_t>(tri[static_cast<std::size_t>(p)])];
    const Vec3 n = (cv[static_cast<std::size_t>(F[1])] - cv[static_cast<std::size_t>(F[0])])
                       .cross(cv[static_cast<std::size_t>(F[2])] - cv[static_cast<std::size_t>(F[0])])
                       .normalized();
    const Vec3 d = cam.ray(u, v);
    const double cos_t = std::abs(n.dot(d.normalized()));
    const double z = zbuf[static_cast<std::size_t>(p)];
    const double c_min = 0.17 + 0.12 * ragged.at(u, v);
    double keep = std::clamp((cos_t - c_min) / (0.5 - c_min), 0.0, 1.0);
    keep *= std::min(1.0, std::exp(-(z - 0.40) / 0.30));
    bool in_blob = false;
    for (const auto& b : blobs) in_blob = in_blob || (u - b[0]) * (u - b[0]) + (v - b[1]) * (v - b[1]) <= b[2] * b[2];
    const double r1 = rng.uniform<double>(), r2 = rng.uniform<double>();
    const double noise = kWhite * rng.normal<double>() + kCorrelated * lowfreq.at(u, v) * kUnitRms;
    if (in_blob || r1 >= keep || r2 < 0.01) continue;
    const Vec3 hit = z * d;  // camera frame, noise-free
    const Vec3 noisy = hit + noise * d.normalized();
    const Vec3 world_hit = cam.world_T_cam * hit;
    pts.push_back(cam.world_T_cam * noisy);
    cols.push_back(sc.drawing.inside(sc.chart(world_hit)) ? std::array<std::uint8_t, 3>{255, 0, 0} : sc.color);
  }
  *raw_count = static_cast<int>(pts.size());
  tec::PointCloud<double> raw;
  raw.positions.resize(3, static_cast<Eigen::Index>(pts.size()));
  raw.colors.resize(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t k = 0; k < pts.size(); ++k) {
    raw.positions.col(static_cast<Eigen::Index>(k)) = pts[k];
    for (int c = 0; c < 3; ++c) raw.colors(c, static_cast<Eigen::Index>(k)) = cols[k][static_cast<std::size_t>(c)];
  }
  return tec::voxel_grid(raw, 3e-3);
}

// "TEC" in a 1 x 1.4 box per letter, strokes of half-width hw, letter height `scale` * 1.4.
void letters_tec(Drawing& d, const Vec2& origin, double scale, double hw) {
  d.polyline({{0, 1.4}, {1, 1.4}}, hw, origin, scale);                     // T
  d.polyline({{0.5, 1.4}, {0.5, 0}}, hw, origin, scale);
  const Vec2 e = origin + Vec2(1.45 * scale, 0);                           // E
  d.polyline({{1, 1.4}, {0, 1.4}, {0, 0}, {1, 0}}, hw, e, scale);
  d.polyline({{0, 0.7}, {0.75, 0.7}}, hw, e, scale);
  const Vec2 c = origin + Vec2(2.9 * scale, 0);                            // C
  d.polyline({{1, 1.4}, {0.2, 1.4}, {0, 1.2}, {0, 0.2}, {0.2, 0}, {1, 0}}, hw, c, scale);
}

void x_mark(Drawing& d, const Vec2& centre, double arm, double hw) {
  d.segs.push_back({centre + Vec2(-arm, -arm), centre + Vec2(arm, arm), hw});
  d.segs.push_back({centre + Vec2(-arm, arm), centre + Vec2(arm, -arm), hw});
}

std::vector<Scene> scenes(const std::filesystem::path& data_dir) {
  std::vector<Scene> out;
  {  // plate
    const double rb = 0.07, rr = 0.105, zb = 0.004, zr = 0.019;
    Mesh m = grid_mesh(260, 720, [&](double s, double a) {
      const double r = s * rr, th = 2 * kPi * a;
      const double z = r <= rb ? zb : zb + (zr - zb) * (r - rb) / (rr - rb);
      return Vec3(r * std::cos(th), r * std::sin(th), z);
    });
    Drawing d;
    letters_tec(d, Vec2(-0.066, 0.008), 0.034, 0.0060);
    x_mark(d, Vec2(-0.040, -0.040), 0.022, 0.0060);
    d.rings.push_back({Vec2(0.042, -0.038), 0.022, 0.0055});
    const double blob_r[6] = {2.5e-3, 3.5e-3, 5e-3, 6e-3, 8e-3, 9e-3};
    const Vec2 blob_c[6] = {{0.000, -0.022}, {0.005, -0.072}, {-0.082, -0.010}, {0.080, 0.020},
                            {-0.020, 0.080}, {0.055, 0.068}};
    for (int k = 0; k < 6; ++k) d.discs.push_back({blob_c[k], blob_r[k]});
    out.push_back({"plate", std::move(m), Camera(Vec3(0.09, -0.03, 0.45), Vec3(0, 0, 0.01), Vec3(0, 1, 0)), d,
                   [](const Vec3& p) { return Vec2(p.x(), p.y()); }, {205, 200, 190}});
  }
  {  // cup outer wall, lying on its side (axis x), resting on the table
    const double R = 0.037, L = 0.095;
    Mesh m = grid_mesh(110, 360, [&](double s, double a) {
      const double th = 2 * kPi * a;
      return Vec3(-L / 2 + s * L, R * std::sin(th), R + R * std::cos(th));
    });
    Drawing d;
    x_mark(d, Vec2(0, 0), 0.026, 0.0050);
    // chart: (axial x, arc length from the crown)
    out.push_back({"cup", std::move(m), Camera(Vec3(0.03, -0.05, 0.44), Vec3(0, 0, R), Vec3(1, 0, 0)), d,
                   [R](const Vec3& p) { return Vec2(p.x(), R * std::atan2(p.y(), p.z() - R)); }, {40, 110, 170}});
  }
  {  // bunny
    const auto bm = tec::bunny_mesh<double>(data_dir);
    Mesh m;
    for (Eigen::Index k = 0; k < bm.vertices.cols(); ++k) m.v.push_back(0.9 * bm.vertices.col(k));  // a 0.14 m print
    for (Eigen::Index f = 0; f < bm.faces.cols(); ++f) m.f.push_back({bm.faces(0, f), bm.faces(1, f), bm.faces(2, f)});
    Vec3 lo = 0.9 * bm.vertices.rowwise().minCoeff(), hi = 0.9 * bm.vertices.rowwise().maxCoeff();
    const Vec3 centre = 0.5 * (lo + hi);
    const double el = 35 * kPi / 180, az = -60 * kPi / 180;
    const Vec3 dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    Camera cam(centre + 0.42 * dir, centre, Vec3(0, 0, 1));
    Drawing d;
    x_mark(d, Vec2(0.0, -0.005), 0.027, 0.0045);
    const Eigen::Matrix3d R = cam.world_T_cam.linear();
    out.push_back({"bunny", std::move(m), cam, d,
                   [R, centre](const Vec3& p) {
                     const Vec3 q = R.transpose() * (p - centre);
                     return Vec2(q.x(), -q.y());
                   },
                   {190, 175, 150}});
  }
  {  // half cylinder, convex side up, axis y
    const double R = 0.050, L = 0.200;
    Mesh m = grid_mesh(250, 200, [&](double s, double a) {
      const double th = -kPi / 2 + kPi * a;
      return Vec3(R * std::sin(th), -L / 2 + s * L, R * std::cos(th));
    });
    Drawing d;
    d.segs.push_back({Vec2(-0.014, 0.0), Vec2(0.014, 0.0), 0.0135});  // rounded square ~55 x 27
    d.segs.push_back({Vec2(0.0, -0.013), Vec2(0.0, 0.013), 0.0135});
    d.discs.push_back({Vec2(0.0, 0.0), 0.025});
    out.push_back({"halfcyl", std::move(m), Camera(Vec3(0.04, 0.03, 0.50), Vec3(0, 0, 0.02), Vec3(0, 1, 0)), d,
                   [R](const Vec3& p) { return Vec2(R * std::atan2(p.x(), p.z()), p.y() - 0.02); }, {200, 200, 200}});
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t seed = 1;
  tec::bench::BenchCli cli("make_scans", "Simulated single-view depth scans of the plate, the cup, the bunny and the half "
                                         "cylinder (ray-cast camera, depth noise, density falling with range and "
                                         "incidence, holes, torn edges), voxel-filtered to 3 mm, pure red = target; "
                                         "writes <object>.ply into OUT. The committed set is `make_scans data/scans`.");
  cli.count("--seed", seed, "noise, holes and edges draw (1 = the committed set)", std::uint64_t(1),
            std::uint64_t(1) << 40);
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  const std::filesystem::path dir = cli.dir();
  std::uint64_t k = 0;
  for (const auto& sc : scenes(TEC_DATA_DIR)) {
    int raw = 0;
    const auto cloud = scan(sc, seed * 1000 + (k++), &raw);
    tec::PointCloud<float> out;
    out.positions = cloud.positions.cast<float>();
    out.colors = cloud.colors;
    tec::PlyWriteOptions opt;
    opt.comment = "tec make_scans (benchmarks/make_scans.cpp), seed " + std::to_string(seed) + ": simulated single-view "
                  "depth scan of '" + sc.name + "', voxel 3 mm; pure red = target";
    tec::write_ply(dir / (sc.name + ".ply"), out, opt);
    Eigen::Index red = 0;
    for (Eigen::Index i = 0; i < cloud.colors.cols(); ++i) red += cloud.colors(0, i) == 255;
    std::printf("%-8s raw %7d points -> %5ld after the 3 mm voxel grid, %4ld target (pure red)\n", sc.name.c_str(),
                raw, static_cast<long>(cloud.size()), static_cast<long>(red));
  }
  return 0;
}
