#pragma once
// Private: the per-point stages of the robust point-cloud Laplacian (steps 2-3 of the
// point-cloud pipeline in laplacian.hpp): PCA normal, tangent coordinates and the local
// Delaunay fan around the centre point. Everything here is per point and independent, so
// it runs in parallel over points; results go to per-point slots (deterministic).

#include <tec/core/types.hpp>
#include <tec/spectral/detail/tufted_laplacian.hpp>  // uidx

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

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
  // compat only: upstream's normal comes from a JacobiSVD of the 3 x k neighbourhood (its
  // sign decides the fan's orientation), and its angular sort is std::sort on atan2
  // (3 fixed rows: the same algorithm as upstream's MatrixXd — QR of the transpose with column
  // pivoting, then 2x2 Jacobi sweeps on the 3 x 3 factor — with fixed-size 3 x 3 work)
  Eigen::Matrix<Scalar, 3, Eigen::Dynamic> local;
  Eigen::JacobiSVD<Eigen::Matrix<Scalar, 3, Eigen::Dynamic>> svd;
  std::vector<Scalar> angle;
  void resize(std::size_t k) {
    qx.resize(k);
    qy.resize(k);
    sorted.resize(k);
    seq.resize(k + 1);
    angle.resize(k);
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

/// Unit normal of point i from its k neighbours `nb` (global indices, ascending distance):
/// principal direction of the k+1 points about their true centroid, computed relative to p_i
/// (translation-invariant). (compat mode has upstream's own normal: local_fan_compat.)
template <class Scalar>
Vector3<Scalar> fan_normal(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& P, Index i, const std::int32_t* nb,
                           std::int32_t k) {
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  Scalar sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;
  Scalar cx = 0, cy = 0, cz = 0;
  const Scalar* p = P.data();
  {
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

/// compat: upstream's fan, computed with upstream's operations in upstream's order (so the
/// discrete choices agree up to round-off). The normal is the last left-singular vector of the
/// 3 x k neighbourhood about Σ_j p_j / (k+1) (JacobiSVD: its sign mirrors the projection and so
/// decides which way the fan walks); the neighbours are projected after removing their normal
/// component; the angular sort is std::sort on atan2 (its order of exact ties included); the
/// interior walk starts at the nearest *projected* neighbour; the wrap-around gap is computed
/// with the wrong sign (never a boundary gap); the circumcentre is the intersection of the two
/// edge bisectors; a triangle is accepted when the nearest other neighbour's distance plus the
/// tolerance exceeds the circumradius.
template <class Scalar>
std::int32_t local_fan_compat(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& P, Index i, const std::int32_t* nb,
                              std::int32_t k, FanScratch<Scalar>& s, std::int32_t* out) {
  using std::abs;
  using std::atan2;
  using std::isfinite;
  using std::sqrt;
  using V3 = Vector3<Scalar>;
  constexpr Scalar kPerturb = Scalar(1e-7), kCollinear = Scalar(1e-5), kOutside = Scalar(1e-4);
  constexpr Scalar kPi = std::numbers::pi_v<Scalar>;
  const auto uk = static_cast<std::size_t>(k);
  Scalar centre[3] = {0, 0, 0};  // (component-wise: Eigen's packets on a Vector3f trip GCC's -Warray-bounds)
  for (std::int32_t j = 0; j < k; ++j)
    for (int c = 0; c < 3; ++c) centre[c] += P(c, nb[j]);
  for (int c = 0; c < 3; ++c) centre[c] /= static_cast<Scalar>(k + 1);
  s.local.resize(3, k);
  for (std::int32_t j = 0; j < k; ++j)
    for (int c = 0; c < 3; ++c) s.local(c, j) = P(c, nb[j]) - centre[c];
  s.svd.compute(s.local, Eigen::ComputeThinU);
  V3 N = s.svd.matrixU().col(2);
  N *= Scalar(1) / N.norm();
  V3 t(1, 0, 0);
  if (abs(t.dot(N)) > Scalar(0.9)) t = V3(0, 1, 0);
  V3 X = t.cross(N);
  X *= Scalar(1) / X.norm();
  V3 Y = N.cross(X);
  Y *= Scalar(1) / Y.norm();
  for (std::int32_t j = 0; j < k; ++j) {
    V3 d = P.col(nb[j]) - P.col(i);
    d -= N * N.dot(d);
    s.qx[static_cast<std::size_t>(j)] = X.dot(d);
    s.qy[static_cast<std::size_t>(j)] = Y.dot(d);
  }
  auto norm2 = [&](std::int32_t j) {
    const auto u = static_cast<std::size_t>(j);
    return s.qx[u] * s.qx[u] + s.qy[u] * s.qy[u];
  };
  const Scalar len_scale = sqrt(norm2(k - 1));
  if (!isfinite(len_scale) || !(len_scale > Scalar(0))) return 0;
  std::int32_t closest = 0;
  Scalar closest_dist = std::numeric_limits<Scalar>::infinity();
  for (std::int32_t j = 0; j < k; ++j) {
    const auto u = static_cast<std::size_t>(j);
    Scalar dist = sqrt(norm2(j));
    if (dist < len_scale * kPerturb) {  // pushed out to (1 + j/k) 1e-6 lenScale
      Scalar dx = s.qx[u] / dist, dy = s.qy[u] / dist;
      if (!isfinite(dx) || !isfinite(dy)) {
        const Scalar a = Scalar(2) * kPi * static_cast<Scalar>(j) / static_cast<Scalar>(k);
        dx = std::cos(a);
        dy = std::sin(a);
      }
      const Scalar len = (Scalar(1) + static_cast<Scalar>(j) / static_cast<Scalar>(k)) * len_scale * kPerturb * Scalar(10);
      s.qx[u] = len * dx;
      s.qy[u] = len * dy;
      dist = sqrt(norm2(j));
    }
    if (dist < closest_dist) {
      closest_dist = dist;
      closest = j;
    }
    s.angle[u] = pseudo_angle(s.qx[u], s.qy[u]);  // atan2's order, no trigonometry
  }
  auto& order = s.seq;  // k entries used
  for (std::int32_t j = 0; j < k; ++j) order[static_cast<std::size_t>(j)] = j;
  std::sort(order.begin(), order.begin() + k,
            [&](std::int32_t a, std::int32_t b) { return s.angle[static_cast<std::size_t>(a)] < s.angle[static_cast<std::size_t>(b)]; });
  Scalar largest_gap = -1;
  std::size_t gap_end = 0;
  for (std::size_t p = 0; p < uk; ++p) {
    const std::size_t q = (p + 1) % uk;
    if (p + 1 == uk) continue;  // upstream's wrap-around gap has the wrong sign: never the largest
    const auto a = uidx(order[p]), b = uidx(order[q]);
    const Scalar cr = s.qx[a] * s.qy[b] - s.qy[a] * s.qx[b], dt = s.qx[a] * s.qx[b] + s.qy[a] * s.qy[b];
    if (cr > Scalar(0) && dt > Scalar(0)) continue;  // below π/2: never a boundary gap
    Scalar gap = atan2(cr, dt);  // the angle from a to b, in [0, 2π)
    if (gap < Scalar(0) || (gap == Scalar(0) && dt < Scalar(0))) gap += Scalar(2) * kPi;
    if (gap > largest_gap) {
      largest_gap = gap;
      gap_end = q;
    }
  }
  const bool boundary = largest_gap > kPi - kCollinear;
  const std::size_t first =
      boundary ? gap_end : static_cast<std::size_t>(std::find(order.begin(), order.begin() + k, closest) - order.begin());
  std::rotate(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(first), order.begin() + k);
  const std::size_t search_end = uk + (boundary ? 0 : 1);
  const Scalar tol = len_scale * kOutside;
  std::int32_t count = 0;
  std::size_t start = 0;
  while (start < uk) {
    const auto is = static_cast<std::size_t>(order[start]);
    const Scalar sx = s.qx[is], sy = s.qy[is];
    const Scalar sn = sqrt(sx * sx + sy * sy), sdx = sx / sn, sdy = sy / sn;
    bool found = false;
    for (std::size_t e = start + 1; e < search_end; ++e) {
      const auto ie = static_cast<std::size_t>(order[e % uk]);
      const Scalar ex = s.qx[ie], ey = s.qy[ie];
      const Scalar en = sqrt(ex * ex + ey * ey), edx = ex / en, edy = ey / en;
      if (abs(sdx * edy - sdy * edx) < kCollinear) continue;
      // bisector of (0, start) along rot90(start dir) meets the bisector of (0, end)
      const Scalar r1x = -sdy, r1y = sdx;    // ray 1 direction
      const Scalar r2x = edy, r2y = -edx;    // ray 2 direction: -rot90(end dir)
      const Scalar v1x = Scalar(0.5) * sx - Scalar(0.5) * ex, v1y = Scalar(0.5) * sy - Scalar(0.5) * ey;
      const Scalar v3x = -r1y, v3y = r1x;
      const Scalar t1 = (r2x * v1y - r2y * v1x) / (r2x * v3x + r2y * v3y);
      const Scalar cx = Scalar(0.5) * sx + t1 * r1x, cy = Scalar(0.5) * sy + t1 * r1y;
      const Scalar radius = sqrt(cx * cx + cy * cy);
      Scalar conservative = radius - tol;
      conservative *= conservative;
      Scalar nearest = std::numeric_limits<Scalar>::infinity();
      for (std::size_t j = 0; j < uk; ++j) {
        if (j == is || j == ie) continue;
        const Scalar dx = cx - s.qx[j], dy = cy - s.qy[j];
        if (const Scalar d2 = dx * dx + dy * dy; d2 < nearest) nearest = d2;  // fmin, without the call
        if (nearest < conservative) break;
      }
      if (sqrt(nearest) + tol > radius) {
        out[2 * count] = nb[is];
        out[2 * count + 1] = nb[ie];
        ++count;
        start = e;
        found = true;
        break;
      }
    }
    if (!found) ++start;
  }
  return count;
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
  if (compat) return local_fan_compat(P, i, nb, k, s, out);
  const Vector3<Scalar> N = fan_normal(P, i, nb, k);
  if (!N.allFinite()) return 0;
  Vector3<Scalar> t(1, 0, 0);
  if (abs(t.dot(N)) > Scalar(0.9)) t = Vector3<Scalar>(0, 1, 0);
  const Vector3<Scalar> X = t.cross(N).normalized();
  const Vector3<Scalar> Y = N.cross(X).normalized();
  const Vector3<Scalar> pi = P.col(i);
  for (std::int32_t j = 0; j < k; ++j) {
    const Vector3<Scalar> d = P.col(nb[j]) - pi;
    s.qx[uidx(j)] = d.dot(X);
    s.qy[uidx(j)] = d.dot(Y);
  }
  const Scalar len_scale = sqrt(s.qx[uidx(k - 1)] * s.qx[uidx(k - 1)] + s.qy[uidx(k - 1)] * s.qy[uidx(k - 1)]);
  if (!isfinite(len_scale) || !(len_scale > Scalar(0))) return 0;
  for (std::int32_t j = 0; j < k; ++j) {
    const Scalar r = sqrt(s.qx[uidx(j)] * s.qx[uidx(j)] + s.qy[uidx(j)] * s.qy[uidx(j)]);
    if (r < len_scale * kPerturb) {
      const Scalar target = (Scalar(1) + Scalar(j) / Scalar(k)) * len_scale * Scalar(1e-6);
      if (r > Scalar(0)) {
        s.qx[uidx(j)] *= target / r;
        s.qy[uidx(j)] *= target / r;
      } else {
        const Scalar a = Scalar(2) * kPi * Scalar(j) / Scalar(k);
        s.qx[uidx(j)] = target * cos(a);
        s.qy[uidx(j)] = target * sin(a);
      }
    }
    s.sorted[uidx(j)] = {pseudo_angle(s.qx[uidx(j)], s.qy[uidx(j)]), j};
  }
  for (std::int32_t p = 1; p < k; ++p) {  // insertion sort by (angle, j)
    const auto x = s.sorted[uidx(p)];
    std::int32_t q = p;
    for (; q > 0 && s.sorted[uidx(q - 1)].key > x.key; --q) s.sorted[uidx(q)] = s.sorted[uidx(q - 1)];
    s.sorted[uidx(q)] = x;
  }
  // Largest angular gap, the wrap-around gap included. Only a gap of more than π/2 (cross <= 0
  // or dot <= 0) can be a boundary gap: atan2 only there.
  Scalar gap = -1;
  std::int32_t gap_after = 0;  // sorted position that follows the largest gap
  for (std::int32_t p = 0; p < k; ++p) {
    const auto a = s.sorted[p == 0 ? uidx(k - 1) : uidx(p - 1)].j, b = s.sorted[uidx(p)].j;
    const Scalar cr = s.qx[uidx(a)] * s.qy[uidx(b)] - s.qy[uidx(a)] * s.qx[uidx(b)];
    const Scalar dt = s.qx[uidx(a)] * s.qx[uidx(b)] + s.qy[uidx(a)] * s.qy[uidx(b)];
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
    for (std::int32_t p = 0; p < k; ++p) s.seq[uidx(p)] = s.sorted[uidx((gap_after + p) % k)].j;
    len = k;
  } else {  // interior: start at the nearest neighbour, wrap once
    std::int32_t start = 0;
    while (s.sorted[uidx(start)].j != 0) ++start;
    for (std::int32_t p = 0; p <= k; ++p) s.seq[uidx(p)] = s.sorted[uidx((start + p) % k)].j;
    len = k + 1;
  }
  std::int32_t count = 0;
  const Scalar outside_tol = len_scale * kOutside;
  std::int32_t pos = 0;
  while (pos < len - 1) {
    const auto a = s.seq[uidx(pos)];
    const Scalar ax = s.qx[uidx(a)], ay = s.qy[uidx(a)];
    const Scalar an = sqrt(ax * ax + ay * ay);
    std::int32_t accepted = -1;
    for (std::int32_t epos = pos + 1; epos < len; ++epos) {
      const auto b = s.seq[uidx(epos)];
      if (b == a) continue;
      const Scalar bx = s.qx[uidx(b)], by = s.qy[uidx(b)];
      const Scalar cross = ax * by - ay * bx;
      const Scalar bn = sqrt(bx * bx + by * by);
      const Scalar ncross = cross / (an * bn);
      if (abs(ncross) < kCollinear) continue;
      if (!(ncross > Scalar(0))) continue;  // the fan turns counter-clockwise only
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
          const Scalar dx = s.qx[uidx(j)] - ux, dy = s.qy[uidx(j)] - uy;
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
    out[2 * count + 1] = nb[s.seq[uidx(accepted)]];
    ++count;
    pos = accepted;
  }
  return count;
}

/// Scratch of `fill_small_holes`.
struct HoleScratch {
  struct Half {
    std::uint64_t key;  // (v << 32) | w: boundary edge v-w seen from v
    std::int32_t face;  // its one kept soup triangle
    std::uint8_t used;
  };
  struct Edge {
    double length2;
    std::uint64_t key;  // (min << 32) | max
  };
  struct Node {
    std::int32_t v, parent, depth;
  };
  std::vector<Half> half;        // sorted by key
  std::vector<Edge> edges;       // processing order: shortest first
  std::vector<Node> nodes;       // breadth-first search tree
  std::vector<std::int32_t> loop;
  std::vector<std::int32_t> holes;   // found loops: length, then the vertices
  std::vector<std::int32_t> parent;  // union-find over points (component sizes)
  std::vector<std::int32_t> size;
  std::size_t dropped = 0;  // of the last call: fin triangles removed
};

inline std::int32_t find_root(std::vector<std::int32_t>& parent, std::int32_t v) {
  while (parent[uidx(v)] != v) {
    parent[uidx(v)] = parent[uidx(parent[uidx(v)])];
    v = parent[uidx(v)];
  }
  return v;
}

/// Accurate mode, soup repair: finds the short cycles (at most `max_len` edges) of boundary
/// edges (edges used by exactly one kept triangle; `keep`, `edge_of`, `edge_use` from the
/// selection) in the soup `faces`, and appends a triangulation of each to `out` (3 indices
/// per triangle). First, kept triangles whose three edges are all boundary edges (in a
/// component of more than 3 points) are dropped (keep[f] = 0): such a "fin" lies over other
/// triangles (it spans a vertex that the surface already triangulates around). Such cycles are sampling voids, not surface holes: points whose common
/// triangles no fan finds because they are not among each other's k nearest neighbours (a
/// large empty circle in a random sample), or two fans' overlapping triangles around one.
/// Left open, each is a tiny Neumann hole that the tufted cover closes with a fold, which
/// lowers the spectrum (random sphere, 3000 points: one 3-edge void costs 0.7% on the 16th
/// eigenvalue). Cycles are searched breadth-first from each unused boundary edge, shortest
/// edges first (a geometric order), so pinch vertices (more than two boundary edges) are
/// handled; an edge belongs to at most one cycle. Not filled: cycles in a component of
/// fewer than 4 × length points (isolated patches) and cycles along which a kept triangle
/// has all three vertices on the cycle (a patch hanging at a vertex, not a hole). A cycle
/// is triangulated by clipping, each time, the ear with the shortest new edge; the
/// intrinsic Delaunay flips then fix the diagonals. O(b log b + n) for b boundary edges.
template <class Scalar>
std::size_t fill_small_holes(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& P, const std::vector<std::int32_t>& faces,
                             std::vector<std::uint8_t>& keep, const std::vector<std::int32_t>& edge_of,
                             const std::vector<std::uint8_t>& edge_use, const std::vector<std::int32_t>& bucket,
                             const std::vector<std::uint64_t>& records, std::int32_t max_len, HoleScratch& s,
                             std::vector<std::int32_t>& out) {
  // is a-b an edge of a kept triangle? (bucket/records: the soup's unique edges, unique_edges)
  auto in_use = [&](std::int32_t a, std::int32_t b) {
    const auto lo = std::min(a, b), hi = std::max(a, b);
    const auto* first = records.data() + bucket[static_cast<std::size_t>(lo)];
    const auto* last = records.data() + bucket[static_cast<std::size_t>(lo) + 1];
    const auto* it = std::lower_bound(first, last, static_cast<std::uint64_t>(hi) << 32);
    return it != last && static_cast<std::int32_t>(*it >> 32) == hi &&
           edge_use[static_cast<std::size_t>(edge_of[*it & 0xffffffffu])] > 0;
  };
  const std::size_t nf = keep.size();
  s.half.clear();
  s.edges.clear();
  for (std::size_t f = 0; f < nf; ++f) {
    if (!keep[f]) continue;
    for (int c = 0; c < 3; ++c)
      if (edge_use[static_cast<std::size_t>(edge_of[3 * f + uidx(c)])] == 1) {
        const auto a = static_cast<std::uint64_t>(faces[3 * f + uidx(c)]), b = static_cast<std::uint64_t>(faces[3 * f + uidx((c + 1) % 3)]);
        s.half.push_back({a << 32 | b, static_cast<std::int32_t>(f), 0});
        s.half.push_back({b << 32 | a, static_cast<std::int32_t>(f), 0});
        s.edges.push_back({static_cast<double>((P.col(static_cast<Index>(a)) - P.col(static_cast<Index>(b))).squaredNorm()),
                           std::min(a, b) << 32 | std::max(a, b)});
      }
  }
  s.dropped = 0;
  if (s.half.empty()) return 0;
  // component sizes (points), to leave isolated small patches alone
  const auto n = static_cast<std::int32_t>(P.cols());
  s.parent.resize(static_cast<std::size_t>(n));
  s.size.assign(static_cast<std::size_t>(n), 1);
  for (std::int32_t v = 0; v < n; ++v) s.parent[uidx(v)] = v;
  for (std::size_t f = 0; f < nf; ++f) {
    if (!keep[f]) continue;
    for (int c = 1; c < 3; ++c) {
      auto x = find_root(s.parent, faces[3 * f]), y = find_root(s.parent, faces[3 * f + uidx(c)]);
      if (x == y) continue;
      if (s.size[uidx(x)] < s.size[uidx(y)]) std::swap(x, y);
      s.parent[uidx(y)] = x;
      s.size[uidx(x)] += s.size[uidx(y)];
    }
  }
  // a kept triangle whose three edges are all boundary edges, in a larger component, lies
  // over other triangles (a fin spanning a vertex): dropped, its edges no longer count
  std::size_t& dropped = s.dropped;
  for (const auto& h : s.half) {
    const auto f = static_cast<std::size_t>(h.face);
    if (!keep[f] || s.size[uidx(find_root(s.parent, faces[3 * f]))] <= 3) continue;
    bool fin = true;
    for (int c = 0; c < 3; ++c) fin = fin && edge_use[static_cast<std::size_t>(edge_of[3 * f + uidx(c)])] == 1;
    if (fin) {
      keep[f] = 0;
      ++dropped;
    }
  }
  if (dropped) {
    std::size_t o = 0;
    for (std::size_t q = 0; q < s.half.size(); ++q)
      if (keep[static_cast<std::size_t>(s.half[q].face)]) {
        s.half[o++] = s.half[q];
      }
    s.half.resize(o);
    s.edges.clear();
    for (std::size_t q = 0; q < s.half.size(); q += 2) {
      const auto a = s.half[q].key >> 32, b = s.half[q].key & 0xffffffffu;
      s.edges.push_back({static_cast<double>((P.col(static_cast<Index>(a)) - P.col(static_cast<Index>(b))).squaredNorm()),
                         std::min(a, b) << 32 | std::max(a, b)});
    }
  }
  std::sort(s.half.begin(), s.half.end(), [](const auto& x, const auto& y) { return x.key < y.key; });
  std::sort(s.edges.begin(), s.edges.end(), [](const auto& x, const auto& y) {
    return x.length2 != y.length2 ? x.length2 < y.length2 : x.key < y.key;
  });
  auto find = [&](std::uint64_t key) -> HoleScratch::Half* {
    const auto it = std::lower_bound(s.half.begin(), s.half.end(), key, [](const auto& h, std::uint64_t k) { return h.key < k; });
    return it != s.half.end() && it->key == key ? &*it : nullptr;
  };
  auto first_of = [&](std::int32_t v) {
    return static_cast<std::size_t>(
        std::lower_bound(s.half.begin(), s.half.end(), static_cast<std::uint64_t>(v) << 32,
                         [](const auto& h, std::uint64_t k) { return h.key < k; }) - s.half.begin());
  };
  auto mark = [&](std::int32_t a, std::int32_t b) {
    find(static_cast<std::uint64_t>(a) << 32 | static_cast<std::uint32_t>(b))->used = 1;
    find(static_cast<std::uint64_t>(b) << 32 | static_cast<std::uint32_t>(a))->used = 1;
  };
  s.holes.clear();
  for (const auto& e : s.edges) {
    const auto u = static_cast<std::int32_t>(e.key >> 32), v = static_cast<std::int32_t>(e.key & 0xffffffffu);
    if (find(e.key)->used) continue;
    // breadth-first from v back to u over unused boundary edges, not using u-v itself
    s.nodes.assign(1, {v, -1, 0});
    std::int32_t found = -1;
    for (std::size_t q = 0; q < s.nodes.size() && found < 0; ++q) {
      const auto node = s.nodes[q];
      if (node.depth >= max_len - 1) break;
      for (std::size_t r = first_of(node.v); r < s.half.size() && static_cast<std::int32_t>(s.half[r].key >> 32) == node.v; ++r) {
        if (s.half[r].used) continue;
        const auto w = static_cast<std::int32_t>(s.half[r].key & 0xffffffffu);
        if (node.v == v && w == u) continue;
        bool seen = false;
        for (const auto& x : s.nodes) seen = seen || x.v == w;
        if (w == u) {
          if (node.depth + 1 >= 2) {
            s.nodes.push_back({w, static_cast<std::int32_t>(q), node.depth + 1});
            found = static_cast<std::int32_t>(s.nodes.size() - 1);
            break;
          }
          continue;
        }
        if (!seen) s.nodes.push_back({w, static_cast<std::int32_t>(q), node.depth + 1});
      }
    }
    if (found < 0) continue;
    s.loop.clear();
    for (std::int32_t x = found; x >= 0; x = s.nodes[static_cast<std::size_t>(x)].parent) s.loop.push_back(s.nodes[static_cast<std::size_t>(x)].v);
    // s.loop = u, ..., v; the cycle closes with the edge v-u
    const std::size_t m = s.loop.size();
    bool hanging = false;
    for (std::size_t q = 0; q < m && !hanging; ++q) {
      const std::int32_t a = s.loop[q], b = s.loop[(q + 1) % m];
      const auto* h = find(static_cast<std::uint64_t>(a) << 32 | static_cast<std::uint32_t>(b));
      const auto* t = faces.data() + 3 * static_cast<std::size_t>(h->face);
      const std::int32_t third = t[0] != a && t[0] != b ? t[0] : (t[1] != a && t[1] != b ? t[1] : t[2]);
      hanging = std::find(s.loop.begin(), s.loop.end(), third) != s.loop.end();
    }
    if (hanging) continue;
    for (std::size_t q = 0; q < m; ++q) mark(s.loop[q], s.loop[(q + 1) % m]);
    s.holes.push_back(static_cast<std::int32_t>(m));
    s.holes.insert(s.holes.end(), s.loop.begin(), s.loop.end());
  }
  std::size_t added = 0;
  for (std::size_t h = 0; h < s.holes.size();) {
    const auto len = s.holes[h];
    s.loop.assign(s.holes.begin() + static_cast<std::ptrdiff_t>(h) + 1,
                  s.holes.begin() + static_cast<std::ptrdiff_t>(h) + 1 + len);
    h += static_cast<std::size_t>(len) + 1;
    if (s.size[uidx(find_root(s.parent, s.loop[0]))] < 4 * len) continue;
    const std::size_t mark_out = out.size();
    bool ok = true;
    while (ok && s.loop.size() > 3) {
      const std::size_t m = s.loop.size();
      std::size_t best = m;
      Scalar best_len = std::numeric_limits<Scalar>::infinity();
      for (std::size_t q = 0; q < m; ++q) {
        const auto a = s.loop[(q + m - 1) % m], b = s.loop[(q + 1) % m];
        const Scalar d = (P.col(a) - P.col(b)).squaredNorm();
        if (d < best_len && !in_use(a, b)) {  // a new edge only: no edge used three times
          best_len = d;
          best = q;
        }
      }
      if (best == m) {
        ok = false;
        break;
      }
      out.push_back(s.loop[(best + m - 1) % m]);
      out.push_back(s.loop[best]);
      out.push_back(s.loop[(best + 1) % m]);
      s.loop.erase(s.loop.begin() + static_cast<std::ptrdiff_t>(best));
    }
    if (!ok) {
      out.resize(mark_out);
      continue;
    }
    out.insert(out.end(), s.loop.begin(), s.loop.end());
    added += (out.size() - mark_out) / 3;
  }
  return added;
}

}  // namespace tec::detail
