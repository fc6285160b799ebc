// mesh_laplacian: the standard cotan Laplacian on a clean Delaunay mesh, robustness on
// non-manifold input (three faces on an edge, a bowtie vertex), bad input.
#include <tec/spectral/laplacian.hpp>
#include <support/approx.hpp>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <limits>
#include <numbers>

using namespace tec;

namespace {

TriangleMeshd grid_mesh(int m, double jitter_seed = 0) {  // m × m squares of the unit square, split on one diagonal
  TriangleMeshd mesh;
  mesh.vertices.resize(3, (m + 1) * (m + 1));
  for (int j = 0; j <= m; ++j)
    for (int i = 0; i <= m; ++i) {
      double dx = 0, dy = 0;
      if (jitter_seed != 0 && i > 0 && i < m && j > 0 && j < m) {
        dx = 0.15 / m * std::sin(12.9898 * i + 78.233 * j + jitter_seed);
        dy = 0.15 / m * std::cos(39.3468 * i + 11.135 * j + jitter_seed);
      }
      mesh.vertices.col(j * (m + 1) + i) << static_cast<double>(i) / m + dx, static_cast<double>(j) / m + dy, 0;
    }
  mesh.faces.resize(3, 2 * m * m);
  int f = 0;
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < m; ++i) {
      const int a = j * (m + 1) + i, b = a + 1, c = a + m + 1, d = c + 1;
      mesh.faces.col(f++) << a, b, d;
      mesh.faces.col(f++) << a, d, c;
    }
  return mesh;
}

/// The textbook cotan Laplacian (PSD sign) and barycentric mass, assembled densely.
void reference_cotan(const TriangleMeshd& mesh, Eigen::MatrixXd& L, Eigen::VectorXd& M) {
  const Index n = mesh.vertex_count();
  L = Eigen::MatrixXd::Zero(n, n);
  M = Eigen::VectorXd::Zero(n);
  for (Index f = 0; f < mesh.face_count(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int i = mesh.faces(c, f), j = mesh.faces((c + 1) % 3, f), k = mesh.faces((c + 2) % 3, f);
      const Eigen::Vector3d u = mesh.vertices.col(i) - mesh.vertices.col(k), v = mesh.vertices.col(j) - mesh.vertices.col(k);
      const double w = 0.5 * u.dot(v) / u.cross(v).norm();  // ½ cot of the angle at k, opposite edge ij
      L(i, j) -= w;
      L(j, i) -= w;
      L(i, i) += w;
      L(j, j) += w;
      M[k] += u.cross(v).norm() / 6;
    }
}

double min_eig(const Eigen::SparseMatrix<double>& L) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es{Eigen::MatrixXd(L), Eigen::EigenvaluesOnly};
  return es.eigenvalues()[0];
}

}  // namespace

/// A jittered equilateral lattice (all angles 60° ± a few degrees: intrinsically Delaunay).
TriangleMeshd lattice_mesh(int m) {
  TriangleMeshd mesh;
  mesh.vertices.resize(3, (m + 1) * (m + 1));
  const double h = 1.0 / m;
  for (int j = 0; j <= m; ++j)
    for (int i = 0; i <= m; ++i)
      mesh.vertices.col(j * (m + 1) + i) << h * (i + 0.5 * j) + 0.04 * h * std::sin(3.1 * i + 7.7 * j),
          h * std::sqrt(0.75) * j + 0.04 * h * std::cos(5.3 * i + 1.9 * j), 0.02 * std::sin(2.0 * i * h + j * h);
  mesh.faces.resize(3, 2 * m * m);
  int f = 0;
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < m; ++i) {
      const int a = j * (m + 1) + i, b = a + 1, c = a + m + 1, d = c + 1;
      mesh.faces.col(f++) << a, b, c;
      mesh.faces.col(f++) << b, d, c;
    }
  return mesh;
}

TEST_CASE("mesh_laplacian equals the standard cotan formula on a clean Delaunay mesh", "[laplacian][mesh]") {
  for (const bool lattice : {false, true}) {  // the regular grid (right triangles), a jittered curved lattice
    const auto mesh = lattice ? lattice_mesh(8) : grid_mesh(8);
    const auto lm = mesh_laplacian(mesh, 0.0);  // no mollification: exactly the input lengths
    Eigen::MatrixXd Lref;
    Eigen::VectorXd Mref;
    reference_cotan(mesh, Lref, Mref);
    CHECK(lm.degenerate_points == 0);
    CHECK(test::max_abs_diff(Eigen::MatrixXd(lm.L), Lref) < 1e-9);
    CHECK(test::max_abs_diff(lm.M, Mref) < 1e-12);
    CHECK(lm.M.sum() == Approx(Mref.sum()).epsilon(1e-12));
  }
}

TEST_CASE("mesh_laplacian flips a non-Delaunay edge and stays PSD with zero row sums", "[laplacian][mesh]") {
  TriangleMeshd mesh;  // a thin rhombus split on its long diagonal: two obtuse angles opposite it
  mesh.vertices.resize(3, 4);
  mesh.vertices << 0, 1, 2, 1,  //
      0, -0.2, 0, 0.2,          //
      0, 0, 0, 0;
  mesh.faces.resize(3, 2);
  mesh.faces << 0, 0, 1, 2, 2, 3;  // (0,1,2) and (0,2,3): shared edge 0-2, angles at 1 and 3 obtuse
  const auto lm = mesh_laplacian(mesh, 0.0);
  CHECK(lm.L.coeff(0, 2) == Approx(0).margin(1e-12));  // the long diagonal is flipped away
  CHECK(lm.L.coeff(1, 3) < 0);                          // the short one carries the weight
  CHECK(min_eig(lm.L) > -1e-12);
  CHECK((lm.L * Eigen::VectorXd::Ones(4)).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(lm.M.sum() == Approx(0.4).epsilon(1e-12));
}

TEST_CASE("mesh_laplacian on non-manifold input: valid PSD L", "[laplacian][mesh]") {
  SECTION("three faces on one edge (a 'book' of three pages)") {
    TriangleMeshd mesh;
    mesh.vertices.resize(3, 5);
    mesh.vertices << 0, 0, 1, -1, 0,  //
        0, 0, 0, 0, 1,                //
        0, 1, 0.5, 0.5, 0.5;
    mesh.faces.resize(3, 3);
    mesh.faces << 0, 0, 0,  //
        1, 1, 1,            //
        2, 3, 4;
    const auto lm = mesh_laplacian(mesh);
    CHECK(lm.degenerate_points == 0);
    CHECK(min_eig(lm.L) > -1e-12);
    CHECK((lm.L * Eigen::VectorXd::Ones(5)).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((Eigen::MatrixXd(lm.L) - Eigen::MatrixXd(lm.L).transpose()).norm() == 0.0);
    double area = 0;
    for (int f = 0; f < 3; ++f)
      area += 0.5 * (mesh.vertices.col(mesh.faces(1, f)) - mesh.vertices.col(mesh.faces(0, f)))
                        .cross(mesh.vertices.col(mesh.faces(2, f)) - mesh.vertices.col(mesh.faces(0, f)))
                        .norm();
    CHECK(lm.M.sum() == Approx(area).epsilon(1e-4));
    // the spine vertices couple to every page
    for (int v = 2; v <= 4; ++v) CHECK(lm.L.coeff(0, v) < 0);
  }
  SECTION("a bowtie vertex, inconsistent orientation, an unreferenced vertex") {
    TriangleMeshd mesh;
    mesh.vertices.resize(3, 6);
    mesh.vertices << 0, 1, 1, -1, -1, 9,  //
        0, -0.5, 0.5, -0.5, 0.5, 9,       //
        0, 0, 0, 0, 0, 9;
    mesh.faces.resize(3, 2);
    mesh.faces << 0, 0,  //
        1, 4,            //
        2, 3;            // second face clockwise
    const auto lm = mesh_laplacian(mesh);
    CHECK(lm.degenerate_points == 1);
    CHECK(lm.L.coeff(5, 5) == 1.0);
    CHECK(min_eig(lm.L) > -1e-12);
    Eigen::VectorXd r = lm.L * Eigen::VectorXd::Ones(6);
    CHECK(r.head(5).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(lm.M.head(5).sum() == Approx(1.0).epsilon(1e-4));
    CHECK(lm.L.coeff(1, 3) == 0.0);  // the two wings touch only at the bowtie vertex
  }
  SECTION("degenerate (zero-area) and repeated-index faces") {
    TriangleMeshd mesh;
    mesh.vertices.resize(3, 4);
    mesh.vertices << 0, 1, 2, 0,  //
        0, 0, 0, 1,               //
        0, 0, 0, 0;
    mesh.faces.resize(3, 3);
    mesh.faces << 0, 0, 0,  //
        1, 1, 0,            //
        2, 3, 1;            // (0,1,2) collinear; (0,1,3) fine; (0,0,1) skipped
    const auto lm = mesh_laplacian(mesh);
    CHECK(lm.L.coeffs().allFinite());
    CHECK(lm.M.allFinite());
    CHECK(min_eig(lm.L) > -1e-9 * lm.L.diagonal().maxCoeff());
    CHECK((lm.L * Eigen::VectorXd::Ones(4)).cwiseAbs().maxCoeff() < 1e-9 * lm.L.diagonal().maxCoeff());
  }
}

TEST_CASE("mesh_laplacian: bad input", "[laplacian][mesh][errors]") {
  auto mesh = grid_mesh(2);
  mesh.vertices(0, 4) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(mesh_laplacian(mesh), InvalidArgument);
  CHECK_THROWS_WITH(mesh_laplacian(mesh), Catch::Contains("vertex 4"));
  mesh = grid_mesh(2);
  mesh.faces(1, 3) = 99;
  CHECK_THROWS_AS(mesh_laplacian(mesh), InvalidArgument);
  CHECK_THROWS_AS(mesh_laplacian(grid_mesh(2), -1.0), InvalidArgument);
}
