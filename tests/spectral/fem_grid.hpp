#pragma once
// Test-only Laplacians with exactly known spectra, shared by tests/spectral/*.
//
// grid_laplacian(nx, ny, a, b): the bilinear-lumped (tensor-product) Neumann Laplacian on a
// structured nx × ny grid of the rectangle [0,a]×[0,b]: L = Kx⊗My + Mx⊗Ky, M = Mx⊗My, with
// the 1-D stiffness K = tridiag(-1, 2, -1)/h (ends 1/h) and trapezoidal mass (h/2 at the ends).
// Its generalized eigenpairs are exactly λ_mn = μ_m(x) + μ_n(y), μ_m = (4/h²) sin²(mπ/(2N))
// (N = n−1 intervals), eigenvectors cos(mπx/a) cos(nπy/b); λ_mn → π²(m²/a² + n²/b²).
// L is symmetric, has zero row sums and non-positive off-diagonals (an M-matrix pencil).

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace tec::test {

template <class Scalar = double>
struct GridLaplacian {
  Eigen::SparseMatrix<Scalar> L;
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> M;
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> exact;  // all eigenvalues, ascending
  int nx = 0, ny = 0;
};

template <class Scalar = double>
GridLaplacian<Scalar> grid_laplacian(int nx, int ny, double a = 1.0, double b = 1.0) {
  const double hx = a / (nx - 1), hy = b / (ny - 1);
  auto mass1 = [](int n, double h, int i) { return (i == 0 || i == n - 1) ? h / 2 : h; };
  std::vector<Eigen::Triplet<Scalar>> t;
  GridLaplacian<Scalar> g;
  g.nx = nx;
  g.ny = ny;
  const int n = nx * ny;
  g.M.resize(n);
  auto id = [nx](int i, int j) { return j * nx + i; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double mx = mass1(nx, hx, i), my = mass1(ny, hy, j);
      g.M[id(i, j)] = static_cast<Scalar>(mx * my);
      double diag = 0;
      if (i > 0) { t.emplace_back(id(i, j), id(i - 1, j), Scalar(-my / hx)); diag += my / hx; }
      if (i + 1 < nx) { t.emplace_back(id(i, j), id(i + 1, j), Scalar(-my / hx)); diag += my / hx; }
      if (j > 0) { t.emplace_back(id(i, j), id(i, j - 1), Scalar(-mx / hy)); diag += mx / hy; }
      if (j + 1 < ny) { t.emplace_back(id(i, j), id(i, j + 1), Scalar(-mx / hy)); diag += mx / hy; }
      t.emplace_back(id(i, j), id(i, j), Scalar(diag));
    }
  g.L.resize(n, n);
  g.L.setFromTriplets(t.begin(), t.end());
  std::vector<double> ev;
  for (int q = 0; q < ny; ++q)
    for (int p = 0; p < nx; ++p) {
      const double sx = std::sin(p * std::numbers::pi / (2.0 * (nx - 1)));
      const double sy = std::sin(q * std::numbers::pi / (2.0 * (ny - 1)));
      ev.push_back(4 / (hx * hx) * sx * sx + 4 / (hy * hy) * sy * sy);
    }
  std::sort(ev.begin(), ev.end());
  g.exact.resize(n);
  for (int k = 0; k < n; ++k) g.exact[k] = static_cast<Scalar>(ev[static_cast<std::size_t>(k)]);
  return g;
}

/// Two disjoint copies of a grid Laplacian (block diagonal): two zero eigenvalues.
template <class Scalar = double>
GridLaplacian<Scalar> two_components(const GridLaplacian<Scalar>& g) {
  const Eigen::Index n = g.L.rows();
  std::vector<Eigen::Triplet<Scalar>> t;
  for (Eigen::Index c = 0; c < n; ++c)
    for (typename Eigen::SparseMatrix<Scalar>::InnerIterator it(g.L, c); it; ++it) {
      t.emplace_back(it.row(), it.col(), it.value());
      t.emplace_back(it.row() + n, it.col() + n, it.value());
    }
  GridLaplacian<Scalar> out;
  out.L.resize(2 * n, 2 * n);
  out.L.setFromTriplets(t.begin(), t.end());
  out.M.resize(2 * n);
  out.M << g.M, g.M;
  std::vector<Scalar> ev(g.exact.data(), g.exact.data() + n);
  ev.insert(ev.end(), g.exact.data(), g.exact.data() + n);
  std::sort(ev.begin(), ev.end());
  out.exact = Eigen::Map<Eigen::Matrix<Scalar, Eigen::Dynamic, 1>>(ev.data(), 2 * n);
  return out;
}

}  // namespace tec::test
