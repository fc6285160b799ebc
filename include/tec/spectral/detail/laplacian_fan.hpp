#pragma once
// Private: the per-point stages of the robust point-cloud Laplacian (steps 2-4 of
// ../shared/notes/robust-laplacian.md): PCA normal, tangent coordinates and the local
// Delaunay fan around the centre point. Everything here is per point and independent, so
// it runs in parallel over points; results go to per-point slots (deterministic).

#include <tec/core/types.hpp>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

namespace tec::detail {

/// Scratch for one fan (one per thread).
template <class Scalar>
struct FanScratch {
  std::vector<Scalar> qx, qy, angle;
  std::vector<std::int32_t> sorted, seq;
  void resize(std::size_t k) {
    qx.resize(k);
    qy.resize(k);
    angle.resize(k);
    sorted.resize(k);
    seq.resize(k + 1);
  }
};

/// Unit normal of point i from its k neighbours `nb` (global indices, ascending distance).
/// accurate: principal direction of the k+1 points about their true centroid, computed
/// relative to p_i (translation-invariant). compat: upstream's centre (sum of the
/// neighbours, p_i excluded, divided by k+1) in absolute coordinates.
template <class Scalar>
Vector3<Scalar> fan_normal(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& P, Index i, const std::int32_t* nb,
                           std::int32_t k, bool compat) {
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  Mat3 S = Mat3::Zero();
  Vector3<Scalar> c = Vector3<Scalar>::Zero();
  if (compat) {
    for (std::int32_t j = 0; j < k; ++j) c += P.col(nb[j]);
    c /= Scalar(k + 1);
    for (std::int32_t j = 0; j < k; ++j) {
      const Vector3<Scalar> d = P.col(nb[j]) - c;
      S.noalias() += d * d.transpose();
    }
  } else {
    const Vector3<Scalar> pi = P.col(i);
    for (std::int32_t j = 0; j < k; ++j) c += P.col(nb[j]) - pi;
    c /= Scalar(k + 1);
    S.noalias() += c * c.transpose();  // p_i itself, at -c from the centroid
    for (std::int32_t j = 0; j < k; ++j) {
      const Vector3<Scalar> d = (P.col(nb[j]) - pi) - c;
      S.noalias() += d * d.transpose();
    }
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es;
  es.computeDirect(S);
  return es.eigenvectors().col(0);  // smallest eigenvalue first
}

/// Local Delaunay fan of point i. Writes up to k triangles (i, out[2t], out[2t+1]) as
/// global indices and returns their count.
template <class Scalar>
std::int32_t local_fan(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& P, Index i, const std::int32_t* nb,
                       std::int32_t k, bool compat, FanScratch<Scalar>& s, std::int32_t* out) {
  using std::abs;
  using std::atan2;
  using std::cos;
  using std::isfinite;
  using std::sin;
  using std::sqrt;
  constexpr Scalar kPerturb = Scalar(1e-7), kCollinear = Scalar(1e-5), kOutside = Scalar(1e-4);
  constexpr Scalar kPi = std::numbers::pi_v<Scalar>;
  const Vector3<Scalar> N = fan_normal(P, i, nb, k, compat);
  if (!N.allFinite()) return 0;
  Vector3<Scalar> t(1, 0, 0);
  if (abs(t.dot(N)) > Scalar(0.9)) t = Vector3<Scalar>(0, 1, 0);
  const Vector3<Scalar> X = t.cross(N).normalized();
  const Vector3<Scalar> Y = N.cross(X).normalized();
  const Vector3<Scalar> pi = P.col(i);
  for (std::int32_t j = 0; j < k; ++j) {
    const Vector3<Scalar> d = P.col(nb[j]) - pi;
    s.qx[j] = d.dot(X);
    s.qy[j] = d.dot(Y);
  }
  const Scalar len_scale = sqrt(s.qx[k - 1] * s.qx[k - 1] + s.qy[k - 1] * s.qy[k - 1]);
  if (!isfinite(len_scale) || !(len_scale > Scalar(0))) return 0;
  for (std::int32_t j = 0; j < k; ++j) {
    const Scalar r = sqrt(s.qx[j] * s.qx[j] + s.qy[j] * s.qy[j]);
    if (r < len_scale * kPerturb) {
      const Scalar target = (Scalar(1) + Scalar(j) / Scalar(k)) * len_scale * Scalar(1e-6);
      if (r > Scalar(0)) {
        s.qx[j] *= target / r;
        s.qy[j] *= target / r;
      } else {
        const Scalar a = Scalar(2) * kPi * Scalar(j) / Scalar(k);
        s.qx[j] = target * cos(a);
        s.qy[j] = target * sin(a);
      }
    }
    s.angle[j] = atan2(s.qy[j], s.qx[j]);
    s.sorted[j] = j;
  }
  for (std::int32_t p = 1; p < k; ++p) {  // insertion sort by (angle, j)
    const auto x = s.sorted[p];
    std::int32_t q = p;
    for (; q > 0 && s.angle[s.sorted[q - 1]] > s.angle[x]; --q) s.sorted[q] = s.sorted[q - 1];
    s.sorted[q] = x;
  }
  // largest angular gap (compat: the wrap-around gap is never considered, as upstream)
  Scalar gap = -1;
  std::int32_t gap_after = 0;  // sorted position that follows the largest gap
  for (std::int32_t p = 0; p + 1 < k; ++p) {
    const Scalar g = s.angle[s.sorted[p + 1]] - s.angle[s.sorted[p]];
    if (g > gap) {
      gap = g;
      gap_after = p + 1;
    }
  }
  if (!compat) {
    const Scalar g = s.angle[s.sorted[0]] + Scalar(2) * kPi - s.angle[s.sorted[k - 1]];
    if (g > gap) {
      gap = g;
      gap_after = 0;
    }
  }
  std::int32_t len;
  if (gap > kPi - kCollinear) {  // boundary point: from just after the gap, no wrap
    for (std::int32_t p = 0; p < k; ++p) s.seq[p] = s.sorted[(gap_after + p) % k];
    len = k;
  } else {  // interior: start at the nearest neighbour, wrap once
    std::int32_t start = 0;
    while (s.sorted[start] != 0) ++start;
    for (std::int32_t p = 0; p <= k; ++p) s.seq[p] = s.sorted[(start + p) % k];
    len = k + 1;
  }
  std::int32_t count = 0;
  const Scalar outside_tol = len_scale * kOutside;
  std::int32_t pos = 0;
  while (pos < len - 1) {
    const auto a = s.seq[pos];
    const Scalar ax = s.qx[a], ay = s.qy[a];
    const Scalar an = sqrt(ax * ax + ay * ay);
    std::int32_t accepted = -1;
    for (std::int32_t epos = pos + 1; epos < len; ++epos) {
      const auto b = s.seq[epos];
      if (b == a) continue;
      const Scalar bx = s.qx[b], by = s.qy[b];
      const Scalar cross = ax * by - ay * bx;
      const Scalar bn = sqrt(bx * bx + by * by);
      const Scalar ncross = cross / (an * bn);
      if (abs(ncross) < kCollinear) continue;
      if (!compat && !(ncross > Scalar(0))) continue;  // accurate: the fan turns counter-clockwise only
      // circumcircle of (0, a, b)
      const Scalar d = Scalar(2) * cross;
      const Scalar a2 = ax * ax + ay * ay, b2 = bx * bx + by * by;
      const Scalar ux = (by * a2 - ay * b2) / d, uy = (ax * b2 - bx * a2) / d;
      const Scalar radius = sqrt(ux * ux + uy * uy);
      const Scalar limit = radius - outside_tol;
      bool empty = true;
      if (limit > Scalar(0)) {
        const Scalar limit2 = limit * limit;
        for (std::int32_t j = 0; j < k; ++j) {
          if (j == a || j == b) continue;
          const Scalar dx = s.qx[j] - ux, dy = s.qy[j] - uy;
          if (dx * dx + dy * dy < limit2) {
            empty = false;
            break;
          }
        }
      }
      if (empty) {
        accepted = epos;
        break;
      }
    }
    if (accepted < 0) {
      ++pos;
      continue;
    }
    out[2 * count] = nb[a];
    out[2 * count + 1] = nb[s.seq[accepted]];
    ++count;
    pos = accepted;
  }
  return count;
}

}  // namespace tec::detail
