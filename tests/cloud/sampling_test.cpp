// Surface sampling, voxel filtering to a count, the bundled bunny.
#include <tec/cloud/filters.hpp>
#include <tec/cloud/sampling.hpp>

#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <utility>
#include <string>

namespace {

// The unit square at z = 0 as four counter-clockwise (seen from +z) triangles of unequal
// area around an interior vertex.
tec::TriangleMeshd fan_square() {
  tec::TriangleMeshd mesh;
  mesh.vertices.resize(3, 5);
  mesh.vertices << 0, 1, 1, 0, 0.2,  //
      0, 0, 1, 1, 0.3,               //
      0, 0, 0, 0, 0;
  mesh.faces.resize(3, 4);
  mesh.faces << 0, 1, 2, 3,  //
      1, 2, 3, 0,            //
      4, 4, 4, 4;
  return mesh;
}

// The surface of the cube [0, 1]^3 (12 triangles, outward counter-clockwise).
tec::TriangleMeshd cube() {
  tec::TriangleMeshd mesh;
  mesh.vertices.resize(3, 8);
  for (int i = 0; i < 8; ++i) mesh.vertices.col(i) = Eigen::Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  mesh.faces.resize(3, 12);
  for (int q = 0; q < 6; ++q) {
    mesh.faces.col(2 * q) << quads[q][0], quads[q][1], quads[q][2];
    mesh.faces.col(2 * q + 1) << quads[q][0], quads[q][2], quads[q][3];
  }
  return mesh;
}

double triangle_area(const tec::TriangleMeshd& mesh, tec::Index f) {
  const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f));
  return 0.5 * (mesh.vertices.col(mesh.faces(1, f)) - a).cross(mesh.vertices.col(mesh.faces(2, f)) - a).norm();
}

// Barycentric point-in-triangle test in the plane z = 0.
bool in_triangle_2d(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                    const Eigen::Vector2d& c) {
  auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
  const double d1 = cross(b - a, p - a), d2 = cross(c - b, p - b), d3 = cross(a - c, p - c);
  return d1 >= -1e-12 && d2 >= -1e-12 && d3 >= -1e-12;
}

}  // namespace

TEST_CASE("Random is deterministic, uniform on 0..1, normal with unit variance") {
  tec::Random a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next();
    REQUIRE(x == b.next());
    (void)c.next();
  }
  CHECK(tec::Random(42).next() != tec::Random(43).next());
  tec::Random r(7);
  double sum = 0, sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform<double>();
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    const float uf = r.uniform<float>();
    REQUIRE(uf >= 0.0f);
    REQUIRE(uf < 1.0f);
    sum += u;
  }
  CHECK(sum / n == Approx(0.5).margin(0.005));
  sum = 0;
  for (int i = 0; i < n; ++i) {
    const double z = r.normal<double>();
    sum += z;
    sum2 += z * z;
  }
  CHECK(sum / n == Approx(0.0).margin(0.01));
  CHECK(sum2 / n == Approx(1.0).margin(0.015));
}

TEST_CASE("sample_surface is deterministic given the seed") {
  const tec::TriangleMeshd mesh = cube();
  const tec::PointCloudd a = tec::sample_surface(mesh, 1000, 5);
  const tec::PointCloudd b = tec::sample_surface(mesh, 1000, 5);
  const tec::PointCloudd c = tec::sample_surface(mesh, 1000, 6);
  CHECK(a.positions == b.positions);
  CHECK(a.normals == b.normals);
  CHECK(tec::test::max_abs_diff(a.positions, c.positions) > 0.1);
  // float follows the same recipe
  const tec::TriangleMeshf meshf{mesh.vertices.cast<float>(), mesh.faces};
  CHECK(tec::sample_surface(meshf, 100, 5).positions == tec::sample_surface(meshf, 100, 5).positions);
  CHECK(tec::sample_surface(mesh, 0, 5).size() == 0);
}

TEST_CASE("sample_surface is area-uniform: per-triangle counts and a grid of cells") {
  const tec::TriangleMeshd mesh = fan_square();
  const tec::Index n = 400000;
  const tec::PointCloudd cloud = tec::sample_surface(mesh, n, 11);
  REQUIRE(cloud.size() == n);
  REQUIRE(cloud.has_normals());
  std::array<int, 4> per_triangle{};
  std::array<int, 100> per_cell{};
  for (tec::Index i = 0; i < n; ++i) {
    const Eigen::Vector2d p = cloud.point(i).head<2>();
    REQUIRE(cloud.positions(2, i) == 0.0);
    REQUIRE(tec::test::max_abs_diff(cloud.normals.col(i), Eigen::Vector3d(0, 0, 1)) < 1e-12);
    int owner = -1;
    for (int f = 0; f < 4; ++f)
      if (in_triangle_2d(p, mesh.vertices.col(mesh.faces(0, f)).head<2>(), mesh.vertices.col(mesh.faces(1, f)).head<2>(),
                         mesh.vertices.col(mesh.faces(2, f)).head<2>()))
        owner = f;
    REQUIRE(owner >= 0);
    ++per_triangle[static_cast<std::size_t>(owner)];
    const int cx = std::min(9, static_cast<int>(p.x() * 10)), cy = std::min(9, static_cast<int>(p.y() * 10));
    ++per_cell[static_cast<std::size_t>(cy * 10 + cx)];
  }
  // Each count within 5 standard deviations of the binomial expectation.
  for (int f = 0; f < 4; ++f) {
    const double prob = triangle_area(mesh, f);  // the total area is 1
    const double sigma = std::sqrt(n * prob * (1 - prob));
    CHECK(std::abs(per_triangle[static_cast<std::size_t>(f)] - n * prob) < 5 * sigma);
  }
  const double sigma = std::sqrt(n * 0.01 * 0.99);
  for (int k = 0; k < 100; ++k) CHECK(std::abs(per_cell[static_cast<std::size_t>(k)] - n * 0.01) < 5 * sigma);
}

TEST_CASE("sample_surface rejects bad input") {
  tec::TriangleMeshd mesh = fan_square();
  CHECK_THROWS_AS(tec::sample_surface(mesh, -1, 1), tec::InvalidArgument);
  mesh.faces(2, 0) = 9;
  CHECK_THROWS_AS(tec::sample_surface(mesh, 10, 1), tec::InvalidArgument);
  tec::TriangleMeshd flat = fan_square();
  flat.vertices.row(1).setZero();  // every triangle collapses onto the x axis
  CHECK_THROWS_AS(tec::sample_surface(flat, 10, 1), tec::InvalidArgument);
}

TEST_CASE("voxel_grid_to_count hits requested counts and agrees with voxel_grid") {
  // A cube in a generic orientation (axis-aligned faces would put whole faces on grid
  // planes at once, see the next test).
  tec::TriangleMeshd mesh = cube();
  const Eigen::Matrix3d rotation =
      (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX())).toRotationMatrix();
  mesh.vertices = rotation * mesh.vertices;
  const tec::PointCloudd dense = tec::sample_surface(mesh, 300000, 3);
  for (tec::Index target : {1, 37, 400, 2500, 7001}) {
    const auto result = tec::voxel_grid_to_count(dense, target);
    INFO("target " << target << " leaf " << result.report.leaf_size << " count " << result.report.count);
    CHECK(result.report.exact);
    CHECK(result.report.count == target);
    CHECK(result.cloud.size() == target);
    CHECK(tec::voxel_grid(dense, result.report.leaf_size).size() == target);
    CHECK(result.report.input_points == 300000);
    CHECK(result.cloud.has_normals());
  }
  // A plane piece of area A with unit normal n meets about A |n|_1 / leaf^2 voxels; the
  // rotated cube's faces have the normals ±R e_k and area 1 (edges add a little).
  double weighted_area = 0;
  for (int k = 0; k < 3; ++k) weighted_area += 2 * rotation.col(k).lpNorm<1>();
  CHECK(tec::voxel_grid_to_count(dense, 2500).report.leaf_size ==
        Approx(std::sqrt(weighted_area / 2500)).epsilon(0.1));
  CHECK_THROWS_AS(tec::voxel_grid_to_count(dense, 0), tec::InvalidArgument);
  CHECK_THROWS_AS(tec::voxel_grid_to_count(dense, 300001), tec::InvalidArgument);
  // Non-finite points are ignored, as voxel_grid does.
  tec::PointCloudd with_nan = dense;
  with_nan.positions(1, 17) = NAN;
  const auto r = tec::voxel_grid_to_count(with_nan, 400);
  CHECK(r.report.input_points == 299999);
  CHECK(r.cloud.size() == 400);
}

TEST_CASE("voxel_grid_to_count reports honestly when no leaf gives the count") {
  // Axis-aligned cube: every face lies on a grid plane, so counts jump by many at once.
  const tec::PointCloudd dense = tec::sample_surface(cube(), 50000, 3);
  for (tec::Index target : {400, 2500}) {
    tec::VoxelCountOptions options;
    options.max_iterations = 60;
    const auto result = tec::voxel_grid_to_count(dense, target, options);
    INFO("target " << target << " leaf " << result.report.leaf_size << " count " << result.report.count);
    CHECK(result.report.count == result.cloud.size());
    CHECK(result.report.exact == (result.report.count == target));
    CHECK(result.report.iterations <= 60);
    CHECK(std::abs(result.report.count - target) < target / 10);
    CHECK(tec::voxel_grid(dense, result.report.leaf_size).size() == result.report.count);
  }
}

TEST_CASE("bunny_mesh: the bundled bunny, z up, 0.155 m high, minimum at the origin") {
  const tec::TriangleMeshd mesh = tec::bunny_mesh(TEC_DATA_DIR);
  REQUIRE(mesh.vertex_count() == 1839);
  REQUIRE(mesh.face_count() == 3674);
  const Eigen::Vector3d lo = mesh.vertices.rowwise().minCoeff();
  const Eigen::Vector3d hi = mesh.vertices.rowwise().maxCoeff();
  CHECK(tec::test::max_abs_diff(lo, Eigen::Vector3d::Zero()) < 1e-7);
  CHECK(hi.z() == Approx(0.155).epsilon(1e-6));
  CHECK(hi.x() == Approx(0.1590).margin(1e-3));
  CHECK(hi.y() == Approx(0.1210).margin(1e-3));
  // Outward counter-clockwise faces: positive signed volume.
  double volume = 0;
  for (tec::Index f = 0; f < mesh.face_count(); ++f)
    volume += mesh.vertices.col(mesh.faces(0, f))
                  .dot(mesh.vertices.col(mesh.faces(1, f)).cross(mesh.vertices.col(mesh.faces(2, f)))) / 6;
  CHECK(volume > 0);
  // The base is at the bottom: many vertices near z = 0, few near the top (ears).
  int low = 0, high = 0;
  for (tec::Index v = 0; v < mesh.vertex_count(); ++v) {
    low += mesh.vertices(2, v) < 0.05 * 0.155;
    high += mesh.vertices(2, v) > 0.95 * 0.155;
  }
  CHECK(low > 5 * high);
  CHECK_THROWS_WITH(tec::bunny_mesh("/nonexistent/tec-data"), Catch::Contains("/nonexistent/tec-data/bunny.ply"));
}

TEST_CASE("bunny_cloud reaches the paper's Table I sizes exactly") {
  const tec::PointCloudd dense = tec::sample_surface(tec::bunny_mesh(TEC_DATA_DIR), tec::bunny_default_samples,
                                                     tec::bunny_default_seed);
  tec::PointCloudd smallest;
  for (tec::Index target : {2996, 18001}) {
    auto result = tec::voxel_grid_to_count(dense, target);
    INFO("target " << target << " leaf " << result.report.leaf_size << " count " << result.report.count);
    CHECK(result.report.exact);
    CHECK(result.cloud.size() == target);
    // The data notes' leaves for 2M samples (seed-dependent): 5.122 mm and 2.096 mm.
    CHECK(result.report.leaf_size == Approx(target == 2996 ? 5.122e-3 : 2.096e-3).epsilon(0.03));
    if (target == 2996) smallest = std::move(result.cloud);
  }
  tec::VoxelCountReport<double> report;
  const tec::PointCloudd bunny = tec::bunny_cloud(TEC_DATA_DIR, 2996, tec::bunny_default_seed, &report);
  CHECK(bunny.size() == 2996);
  CHECK(report.exact);
  CHECK(bunny.positions == smallest.positions);
  CHECK(bunny.has_normals());
  CHECK_THROWS_AS(tec::bunny_cloud(TEC_DATA_DIR, 0), tec::InvalidArgument);
}

TEST_CASE("voxel_grid_to_count in float") {
  tec::TriangleMeshd mesh = cube();
  mesh.vertices = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix() * mesh.vertices;
  const tec::TriangleMeshf meshf{mesh.vertices.cast<float>(), mesh.faces};
  const tec::PointCloudf dense = tec::sample_surface(meshf, 100000, 4);
  const auto result = tec::voxel_grid_to_count(dense, 1500);
  CHECK(result.report.exact);
  CHECK(result.cloud.size() == 1500);
  CHECK(tec::voxel_grid(dense, result.report.leaf_size).size() == 1500);
}
