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
  struct Keyed {
    Scalar key;
    std::int32_t j;
  };
  std::vector<Scalar> qx, qy;
  std::vector<Keyed> sorted;
  std::vector<std::int32_t> seq;
  void resize(std::size_t k) {
    qx.resize(k);
    qy.resize(k);
    sorted.resize(k);
    seq.resize(k + 1);
  }
};

/// A monotone stand-in for atan2(y, x) on (−π, π], in (−2, 2] (no trigonometry):
/// the position along the unit "diamond" |x| + |y| = 1, with the same branch cut.
template <class Scalar>
inline Scalar pseudo_angle(Scalar x, Scalar y) {
  using std::abs;
  const Scalar s = abs(x) + abs(y);
  if (!(s > Scalar(0))) return Scalar(0);
  const Scalar t = x / s;  // in [−1, 1]
  return y >= Scalar(0) ? Scalar(1) - t : t - Scalar(1);
}

/// Unit normal of point i from its k neighbours `nb` (global indices, ascending distance).
/// accurate: principal direction of the k+1 points about their true centroid, computed
/// relative to p_i (translation-invariant). compat: upstream's centre (sum of the
/// neighbours, p_i excluded, divided by k+1) in absolute coordinates.
template <class Scalar>
Vector3<Scalar> fan_normal(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& P, Index i, const std::int32_t* nb,
                           std::int32_t k, bool compat) {
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  Scalar sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;
  Scalar cx = 0, cy = 0, cz = 0;
  const Scalar* p = P.data();
  if (compat) {
    for (std::int32_t j = 0; j < k; ++j) {
      const Scalar* q = p + 3 * static_cast<Index>(nb[j]);
      cx += q[0];
      cy += q[1];
      cz += q[2];
    }
    cx /= Scalar(k + 1);
    cy /= Scalar(k + 1);
    cz /= Scalar(k + 1);
    for (std::int32_t j = 0; j < k; ++j) {
      const Scalar* q = p + 3 * static_cast<Index>(nb[j]);
      const Scalar dx = q[0] - cx, dy = q[1] - cy, dz = q[2] - cz;
      sxx += dx * dx; sxy += dx * dy; sxz += dx * dz; syy += dy * dy; syz += dy * dz; szz += dz * dz;
    }
  } else {
    const Scalar* o = p + 3 * i;
    for (std::int32_t j = 0; j < k; ++j) {  // relative to p_i: no cancellation, translation-invariant
      const Scalar* q = p + 3 * static_cast<Index>(nb[j]);
      const Scalar dx = q[0] - o[0], dy = q[1] - o[1], dz = q[2] - o[2];
      cx += dx; cy += dy; cz += dz;
      sxx += dx * dx; sxy += dx * dy; sxz += dx * dz; syy += dy * dy; syz += dy * dz; szz += dz * dz;
    }
    const Scalar m = Scalar(k + 1);  // the k+1 points p_i, p_j about their centroid
    cx /= m; cy /= m; cz /= m;
    sxx -= m * cx * cx; sxy -= m * cx * cy; sxz -= m * cx * cz;
    syy -= m * cy * cy; syz -= m * cy * cz; szz -= m * cz * cz;
  }
  Mat3 S;
  S << sxx, sxy, sxz, sxy, syy, syz, sxz, syz, szz;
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
    s.sorted[j] = {pseudo_angle(s.qx[j], s.qy[j]), j};
  }
  for (std::int32_t p = 1; p < k; ++p) {  // insertion sort by (angle, j)
    const auto x = s.sorted[p];
    std::int32_t q = p;
    for (; q > 0 && s.sorted[q - 1].key > x.key; --q) s.sorted[q] = s.sorted[q - 1];
    s.sorted[q] = x;
  }
  // Largest angular gap (compat: the wrap-around gap is never considered, as upstream). Only
  // a gap of more than π/2 (cross <= 0 or dot <= 0) can be a boundary gap: atan2 only there.
  Scalar gap = -1;
  std::int32_t gap_after = 0;  // sorted position that follows the largest gap
  for (std::int32_t p = compat ? 1 : 0; p < k; ++p) {
    const auto a = s.sorted[p == 0 ? k - 1 : p - 1].j, b = s.sorted[p].j;
    const Scalar cr = s.qx[a] * s.qy[b] - s.qy[a] * s.qx[b];
    const Scalar dt = s.qx[a] * s.qx[b] + s.qy[a] * s.qy[b];
    if (cr > Scalar(0) && dt > Scalar(0)) continue;
    Scalar g = atan2(cr, dt);
    if (g < Scalar(0) || (g == Scalar(0) && dt < Scalar(0))) g += Scalar(2) * kPi;
    if (g > gap) {
      gap = g;
      gap_after = p;
    }
  }
  std::int32_t len;
  if (gap > kPi - kCollinear) {  // boundary point: from just after the gap, no wrap
    for (std::int32_t p = 0; p < k; ++p) s.seq[p] = s.sorted[(gap_after + p) % k].j;
    len = k;
  } else {  // interior: start at the nearest neighbour, wrap once
    std::int32_t start = 0;
    while (s.sorted[start].j != 0) ++start;
    for (std::int32_t p = 0; p <= k; ++p) s.seq[p] = s.sorted[(start + p) % k].j;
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
        for (std::int32_t j = 0; j < k; ++j) {  // a and b lie on the circle, outside the limit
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
