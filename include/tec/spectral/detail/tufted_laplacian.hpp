#pragma once
// Private: triangle soup -> (L, M) through mollification, the tufted cover and intrinsic
// Delaunay flips (Sharp & Crane 2020; step 4 of the point-cloud pipeline in laplacian.hpp).
// Flat arrays only (compat mode: upstream_cover_and_flips keeps upstream's halfedge ids and
// next pointers, then writes the same layout): a cover face cf has the three halfedges 3cf, 3cf+1, 3cf+2 (halfedge
// 3cf+c runs from corner c to corner c+1 mod 3), `twin` pairs them, lengths live on
// halfedges (equal on both twins). No general mesh structure, no hash maps.

#include <tec/core/error.hpp>
#include <tec/core/types.hpp>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <string>
#include <thread>
#include <vector>

namespace tec::detail {

/// A signed index (int32 vertex / halfedge ids, Eigen's Index) as a std::vector subscript:
/// the explicit conversion -Wsign-conversion asks for. Callers pass non-negative values.
constexpr std::size_t uidx(std::int64_t i) noexcept { return static_cast<std::size_t>(i); }

/// Every buffer of the soup -> matrices stage, kept between calls so repeated builds do not
/// page-fault fresh memory in.
template <class Scalar>
struct TuftedWorkspace {
  std::vector<std::int32_t> bucket;      // counting sort of soup halfedges by their lower vertex
  std::vector<std::uint64_t> records;    // (upper vertex << 32 | soup halfedge), sorted per bucket
  std::vector<std::int32_t> edge_of;     // soup halfedge -> unique edge
  std::vector<Scalar> edge_length;       // unique edge -> 3-D length
  std::vector<std::int32_t> run;         // scratch: one edge's incident soup halfedges
  std::vector<Scalar> run_angle;
  std::vector<std::int32_t> order;
  std::vector<std::int32_t> vertex;      // cover face corners (3 per cover face)
  std::vector<std::int32_t> twin;        // cover halfedge twins
  std::vector<Scalar> length;            // cover halfedge lengths
  std::vector<Scalar> cot;               // per cover halfedge: cot of the opposite corner
  std::vector<Scalar> face_area;
  std::vector<std::uint8_t> queued;
  std::vector<std::int32_t> queue;
  std::vector<std::int32_t> row_count;   // assembly
  std::vector<std::int32_t> row_start;
  std::vector<std::int32_t> entry_col;
  std::vector<Scalar> entry_val;
  std::vector<std::int32_t> contrib_u, contrib_v;
  std::vector<Scalar> contrib_w;
  std::vector<std::uint8_t> has_face;
  // compat (upstream's cover and flip order, see upstream_cover_and_flips)
  std::vector<std::int32_t> up_edge_of_tec, up_first, up_run, up_he_edge, up_next, up_tail, up_face, up_twin,
      up_edge_he, up_face_he, up_cycle, up_sorted, up_slot;
  std::vector<Scalar> up_len, up_key;
  std::vector<std::uint8_t> up_orient, up_in_queue;
};

/// Result counters, for tests and benchmarks.
struct TuftedStats {
  Index unique_edges = 0;
  Index flips = 0;
  double epsilon = 0;  // mollification added to every edge length
};

/// Runs body(begin, end, thread) over [0, n) split into `threads` contiguous chunks.
template <class F>
void parallel_chunks(Index n, Index threads, F&& body) {
  if (threads <= 1 || n < 2048) {
    body(Index(0), n, Index(0));
    return;
  }
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(threads));
  for (Index t = 1; t < threads; ++t)
    pool.emplace_back([&, t] {
      try {
        body(n * t / threads, n * (t + 1) / threads, t);
      } catch (...) {
        errors[static_cast<std::size_t>(t)] = std::current_exception();
      }
    });
  try {
    body(Index(0), n / threads, Index(0));
  } catch (...) {
    errors[0] = std::current_exception();
  }
  for (auto& th : pool) th.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

template <class Scalar>
inline Scalar heron_area(Scalar a, Scalar b, Scalar c) {
  using std::sqrt;
  const Scalar s16 = (a + b + c) * (-a + b + c) * (a - b + c) * (a + b - c);
  return s16 > Scalar(0) ? Scalar(0.25) * sqrt(s16) : Scalar(0);
}

/// cot of the corner opposite the edge of length `opp`, in the triangle (opp, b, c).
template <class Scalar>
inline Scalar cot_opposite(Scalar opp, Scalar b, Scalar c, Scalar area) {
  return (b * b + c * c - opp * opp) / (Scalar(4) * area);
}

inline std::int32_t next_in_face(std::int32_t h) { return (h % 3 == 2) ? h - 2 : h + 1; }

/// Unique undirected edges of a soup: fills ws.bucket (per lower vertex), ws.records
/// (upper << 32 | soup halfedge, sorted within each bucket) and ws.edge_of (soup halfedge ->
/// edge id, ids in (lower, upper) order). Returns the number of unique edges.
template <class Scalar>
std::size_t unique_edges(const std::vector<std::int32_t>& faces, Index n, TuftedWorkspace<Scalar>& ws,
                         Index threads = 1) {
  const std::size_t nh = faces.size();
  ws.bucket.assign(static_cast<std::size_t>(n) + 1, 0);
  for (std::size_t h = 0; h < nh; ++h) {
    const auto a = faces[h], b = faces[uidx(next_in_face(static_cast<std::int32_t>(h)))];
    ++ws.bucket[static_cast<std::size_t>(std::min(a, b)) + 1];
  }
  for (Index v = 0; v < n; ++v) ws.bucket[uidx(v + 1)] += ws.bucket[uidx(v)];
  ws.records.resize(nh);
  ws.row_count.assign(static_cast<std::size_t>(n), 0);  // used as fill cursor here
  for (std::size_t h = 0; h < nh; ++h) {
    const auto a = faces[h], b = faces[uidx(next_in_face(static_cast<std::int32_t>(h)))];
    const auto lo = std::min(a, b), hi = std::max(a, b);
    const auto slot = ws.bucket[uidx(lo)] + ws.row_count[uidx(lo)]++;
    ws.records[uidx(slot)] = (static_cast<std::uint64_t>(hi) << 32) | static_cast<std::uint64_t>(h);
  }
  parallel_chunks(n, threads, [&](Index begin, Index end, Index) {
    for (Index v = begin; v < end; ++v) {
      auto* b = ws.records.data() + ws.bucket[uidx(v)];
      auto* e = ws.records.data() + ws.bucket[uidx(v + 1)];
      for (auto* p = b + 1; p < e; ++p) {  // insertion sort: buckets are small
        const auto key = *p;
        auto* q = p;
        for (; q > b && *(q - 1) > key; --q) *q = *(q - 1);
        *q = key;
      }
    }
  });
  ws.edge_of.resize(nh);
  std::int32_t e = 0;
  for (Index v = 0; v < n; ++v) {
    for (auto r = ws.bucket[uidx(v)]; r < ws.bucket[uidx(v + 1)]; ++e) {
      const auto hi = static_cast<std::int32_t>(ws.records[uidx(r)] >> 32);
      for (; r < ws.bucket[uidx(v + 1)] && static_cast<std::int32_t>(ws.records[uidx(r)] >> 32) == hi; ++r)
        ws.edge_of[ws.records[uidx(r)] & 0xffffffffu] = e;
    }
  }
  return static_cast<std::size_t>(e);
}

/// compat: the tufted cover and the intrinsic Delaunay flips in upstream's exact order
/// (geometry-central's buildIntrinsicTuftedCover and flipToDelaunay as robust_laplacian calls
/// them), so that every discrete choice (which coincident copy glues to which, which of two
/// near-cocircular diagonals survives) is upstream's. What decides the result, re-derived:
/// - edge ids in order of first appearance in the soup (face order, then corners 01, 12, 20);
///   an edge's reference halfedge is its first appearance, a halfedge's "orientation" is
///   whether it runs the reference's way; the back copy of face f is face nf + f with
///   halfedges 3nf + 3f + c, reversed;
/// - around each edge, its front copies are listed first-appearance, then the others in
///   reverse order of appearance, each followed by its back copy (the sibling ring), then
///   std::sort by descending angle (atan2's order) of the opposite vertex in the basis
///   (x = unit(t × d), y = unit(d × x), t = e_x or e_y if |t·d| > 0.9, d the unit edge
///   direction) about the reference halfedge's tail; the copies are glued in that order, each
///   glue but the last moving the pair to a new edge (ids appended), the old edge's reference
///   becoming the first other halfedge along the ring;
/// - the flips: a FIFO of edge ids (all edges in id order first), an edge flipped while
///   ½(cot α + cot β) < −10⁻⁶ with cotangents from Heron's s-formula on the face's lengths
///   starting at its first halfedge, the new length from upstream's two-triangle layout, the
///   edge keeping its id and reference halfedge, its four outer edges enqueued (in the order
///   next, next-next of the reference's face, then of its twin's) unless already queued;
///   no flip at a degree-1 vertex or with a non-finite new length.
/// Writes the final triangulation in the flat layout of tufted_laplacian (ws.vertex, ws.length,
/// ws.twin) and returns the number of flips; `eps` gets the mollification.
template <class Scalar>
Index upstream_cover_and_flips(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& P, const std::vector<std::int32_t>& faces,
                               Index n, Scalar mollify_factor, TuftedWorkspace<Scalar>& ws, Scalar& eps) {
  using std::sqrt;
  using i32 = std::int32_t;
  const auto nf = static_cast<i32>(faces.size() / 3), nh = 3 * nf, nch = 2 * nh;
  const std::size_t ne_tec = ws.edge_length.size();
  // tec edge -> the start of its run of soup halfedges in ws.records (ascending halfedge ids)
  ws.up_run.resize(ne_tec);
  {
    std::size_t e = 0;
    for (Index v = 0; v < n; ++v)
      for (auto r = ws.bucket[uidx(v)]; r < ws.bucket[uidx(v + 1)]; ++e) {
        ws.up_run[e] = r;
        const auto hi = static_cast<i32>(ws.records[uidx(r)] >> 32);
        for (; r < ws.bucket[uidx(v + 1)] && static_cast<i32>(ws.records[uidx(r)] >> 32) == hi; ++r) {}
      }
  }
  auto run_end = [&](std::size_t te) { return te + 1 < ne_tec ? ws.up_run[te + 1] : static_cast<i32>(ws.records.size()); };
  // upstream edge ids: first appearance
  ws.up_edge_of_tec.assign(ne_tec, -1);
  ws.up_first.clear();
  for (i32 h = 0; h < nh; ++h) {
    auto& id = ws.up_edge_of_tec[uidx(ws.edge_of[uidx(h)])];
    if (id < 0) {
      id = static_cast<i32>(ws.up_first.size());
      ws.up_first.push_back(h);
    }
  }
  const auto ne0 = static_cast<i32>(ws.up_first.size());
  const i32 ne_total = ne0 + nh - ne0;  // each edge of m faces ends as m cover edges: Σm = nh
  ws.up_len.resize(uidx(ne_total));
  auto length3 = [&](i32 a, i32 b) {
    const Scalar dx = P(0, b) - P(0, a), dy = P(1, b) - P(1, a), dz = P(2, b) - P(2, a);
    return sqrt(dx * dx + dy * dy + dz * dz);
  };
  auto head = [&](i32 h) { return faces[uidx(next_in_face(h))]; };
  Scalar sum = 0;
  for (i32 e = 0; e < ne0; ++e) {
    const auto h = ws.up_first[uidx(e)];
    ws.up_len[uidx(e)] = length3(faces[uidx(h)], head(h));
    sum += ws.up_len[uidx(e)];
  }
  const Scalar delta = ne0 ? sum / static_cast<Scalar>(ne0) * mollify_factor : Scalar(0);
  eps = 0;
  if (mollify_factor > Scalar(0)) {
    for (i32 f = 0; f < nf; ++f)
      for (i32 c = 0; c < 3; ++c) {
        const Scalar la = ws.up_len[uidx(ws.up_edge_of_tec[uidx(ws.edge_of[uidx(3 * f + c)])])];
        const Scalar lb = ws.up_len[uidx(ws.up_edge_of_tec[uidx(ws.edge_of[uidx(3 * f + (c + 1) % 3)])])];
        const Scalar lc = ws.up_len[uidx(ws.up_edge_of_tec[uidx(ws.edge_of[uidx(3 * f + (c + 2) % 3)])])];
        eps = std::fmax(eps, lc - la - lb + delta);
      }
    for (i32 e = 0; e < ne0; ++e) ws.up_len[uidx(e)] += eps;
  }
  // the cover's halfedges: front h (soup halfedge), back nh + h (reversed)
  ws.up_next.resize(uidx(nch));
  ws.up_tail.resize(uidx(nch));
  ws.up_face.resize(uidx(nch));
  ws.up_twin.assign(uidx(nch), -1);
  ws.up_he_edge.resize(uidx(nch));
  ws.up_orient.resize(uidx(nch));
  ws.up_face_he.resize(uidx(2 * nf));
  for (i32 f = 0; f < nf; ++f) {
    ws.up_face_he[uidx(f)] = 3 * f;
    ws.up_face_he[uidx(nf + f)] = nh + 3 * f;
    for (i32 c = 0; c < 3; ++c) {
      const i32 h = 3 * f + c, b = nh + h;
      ws.up_next[uidx(h)] = 3 * f + (c + 1) % 3;
      ws.up_tail[uidx(h)] = faces[uidx(h)];
      ws.up_face[uidx(h)] = f;
      ws.up_next[uidx(b)] = nh + 3 * f + (c + 2) % 3;
      ws.up_tail[uidx(b)] = head(h);
      ws.up_face[uidx(b)] = nf + f;
      const i32 e = ws.up_edge_of_tec[uidx(ws.edge_of[uidx(h)])];
      ws.up_orient[uidx(h)] = faces[uidx(h)] == faces[uidx(ws.up_first[uidx(e)])];
      ws.up_orient[uidx(b)] = !ws.up_orient[uidx(h)];
    }
  }
  auto other = [&](i32 h) { return h < nh ? h + nh : h - nh; };
  ws.up_edge_he.resize(uidx(ne_total));
  i32 next_edge = ne0;
  for (i32 e = 0; e < ne0; ++e) {
    const i32 h1 = ws.up_first[uidx(e)];
    const auto te = uidx(ws.edge_of[uidx(h1)]);
    const i32 rb = ws.up_run[te], re = run_end(te);
    // fronts in sibling-ring order: first appearance, then the rest in reverse
    ws.up_sorted.clear();
    ws.up_sorted.push_back(h1);
    for (i32 r = re - 1; r > rb; --r) ws.up_sorted.push_back(static_cast<i32>(ws.records[uidx(r)] & 0xffffffffu));
    const auto m = ws.up_sorted.size();
    ws.up_cycle.clear();
    for (const auto h : ws.up_sorted) {
      ws.up_cycle.push_back(h);
      ws.up_cycle.push_back(other(h));
    }
    // angular keys about the reference halfedge (the sort reads them through the halfedge)
    {
      const i32 ta = faces[uidx(h1)], tb = head(h1);
      Scalar d[3] = {P(0, tb) - P(0, ta), P(1, tb) - P(1, ta), P(2, tb) - P(2, ta)};
      const Scalar rn = Scalar(1) / sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      for (auto& x : d) x *= rn;
      Scalar t[3] = {1, 0, 0};
      if (std::fabs(d[0]) > Scalar(0.9)) t[0] = 0, t[1] = 1;
      Scalar bx[3] = {t[1] * d[2] - t[2] * d[1], t[2] * d[0] - t[0] * d[2], t[0] * d[1] - t[1] * d[0]};
      const Scalar rx = Scalar(1) / sqrt(bx[0] * bx[0] + bx[1] * bx[1] + bx[2] * bx[2]);
      for (auto& x : bx) x *= rx;
      Scalar by[3] = {d[1] * bx[2] - d[2] * bx[1], d[2] * bx[0] - d[0] * bx[2], d[0] * bx[1] - d[1] * bx[0]};
      const Scalar ry = Scalar(1) / sqrt(by[0] * by[0] + by[1] * by[1] + by[2] * by[2]);
      for (auto& x : by) x *= ry;
      ws.up_key.resize(m);
      for (std::size_t k = 0; k < m; ++k) {
        const i32 h = ws.up_sorted[k];
        const i32 opp = faces[uidx(3 * (h / 3) + (h % 3 + 2) % 3)];
        Scalar o[3] = {P(0, opp) - P(0, ta), P(1, opp) - P(1, ta), P(2, opp) - P(2, ta)};
        const Scalar ro = Scalar(1) / sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
        for (auto& x : o) x *= ro;
        // atan2's order (branch cut and signed zero included) without the trigonometry
        const Scalar y = by[0] * o[0] + by[1] * o[1] + by[2] * o[2], x = bx[0] * o[0] + bx[1] * o[1] + bx[2] * o[2];
        const Scalar sxy = std::fabs(x) + std::fabs(y);
        ws.up_key[k] = !(sxy > Scalar(0)) ? Scalar(0) : std::signbit(y) ? x / sxy - Scalar(1) : Scalar(1) - x / sxy;
        ws.up_sorted[k] = static_cast<i32>(k);  // sort positions, then map back
      }
      std::sort(ws.up_sorted.begin(), ws.up_sorted.end(), [&](i32 a, i32 b) { return ws.up_key[uidx(a)] > ws.up_key[uidx(b)]; });
      for (auto& x : ws.up_sorted) x = ws.up_cycle[2 * uidx(x)];
    }
    ws.up_edge_he[uidx(e)] = h1;
    i32 curr = ws.up_sorted[0];
    if (!ws.up_orient[uidx(curr)]) curr = other(curr);
    for (std::size_t i = 0; i < m; ++i) {
      i32 nxt = ws.up_sorted[(i + 1) % m];
      if (ws.up_orient[uidx(curr)] == ws.up_orient[uidx(nxt)]) nxt = other(nxt);
      i32 id = e;
      if (ws.up_cycle.size() > 2) {
        id = next_edge++;
        // the old edge's reference: the first other halfedge along the ring from the current one
        const auto start = static_cast<std::size_t>(std::find(ws.up_cycle.begin(), ws.up_cycle.end(), ws.up_edge_he[uidx(e)]) -
                                                    ws.up_cycle.begin());
        for (std::size_t q = 0; q < ws.up_cycle.size(); ++q) {
          const i32 x = ws.up_cycle[(start + q) % ws.up_cycle.size()];
          if (x != curr && x != nxt) {
            ws.up_edge_he[uidx(e)] = x;
            break;
          }
        }
        ws.up_cycle.erase(std::remove_if(ws.up_cycle.begin(), ws.up_cycle.end(), [&](i32 x) { return x == curr || x == nxt; }),
                          ws.up_cycle.end());
        ws.up_edge_he[uidx(id)] = curr;
        ws.up_len[uidx(id)] = ws.up_len[uidx(e)];
      }
      ws.up_twin[uidx(curr)] = nxt;
      ws.up_twin[uidx(nxt)] = curr;
      ws.up_he_edge[uidx(curr)] = ws.up_he_edge[uidx(nxt)] = id;
      curr = other(nxt);
    }
  }
  // ---- flips ----
  auto len = [&](i32 h) { return ws.up_len[uidx(ws.up_he_edge[uidx(h)])]; };
  auto heron = [](Scalar a, Scalar b, Scalar c) {
    const Scalar s = (a + b + c) / Scalar(2);
    return sqrt(std::max(Scalar(0), s * (s - a) * (s - b) * (s - c)));
  };
  auto face_area = [&](i32 f) {
    const i32 h = ws.up_face_he[uidx(f)];
    const i32 hn = ws.up_next[uidx(h)];
    return heron(len(h), len(hn), len(ws.up_next[uidx(hn)]));
  };
  auto half_cot = [&](i32 h) {
    const i32 hn = ws.up_next[uidx(h)];
    const Scalar lij = len(h), ljk = len(hn), lki = len(ws.up_next[uidx(hn)]);
    return (-lij * lij + ljk * ljk + lki * lki) / (Scalar(4) * face_area(ws.up_face[uidx(h)])) / Scalar(2);
  };
  struct V2 {
    Scalar x, y;
  };
  auto layout = [](V2 a, V2 b, Scalar lbc, Scalar lca) {  // third vertex c, counter-clockwise of a->b
    const Scalar dx = b.x - a.x, dy = b.y - a.y;
    const Scalar lab = sqrt(dx * dx + dy * dy);
    const Scalar s = (lab + lbc + lca) / Scalar(2);
    const Scalar area = sqrt(std::max(Scalar(0), s * (s - lab) * (s - lbc) * (s - lca)));
    const Scalar h = Scalar(2) * area / lab;
    const Scalar w = (lab * lab - lbc * lbc + lca * lca) / (Scalar(2) * lab);
    const Scalar ux = dx / lab, uy = dy / lab;
    return V2{a.x + w * ux + h * -uy, a.y + w * uy + h * ux};
  };
  ws.up_in_queue.assign(uidx(ne_total), 1);
  ws.queue.resize(uidx(ne_total));
  for (i32 e = 0; e < ne_total; ++e) ws.queue[uidx(e)] = e;
  Index flips = 0;
  const Index max_flips = 64 * static_cast<Index>(nch) + 1000;  // safety net against cycling on NaN
  for (std::size_t qi = 0; qi < ws.queue.size() && flips < max_flips; ++qi) {
    const i32 e = ws.queue[qi];
    ws.up_in_queue[uidx(e)] = 0;
    const i32 a1 = ws.up_edge_he[uidx(e)], b1 = ws.up_twin[uidx(a1)];
    if (!(half_cot(a1) + half_cot(b1) < Scalar(-1e-6))) continue;
    const i32 a2 = ws.up_next[uidx(a1)], a3 = ws.up_next[uidx(a2)], b2 = ws.up_next[uidx(b1)], b3 = ws.up_next[uidx(b2)];
    if (a2 == b1 || b2 == a1) continue;  // a degree-1 vertex
    // new length: lay out the two triangles (upstream's construction, same arithmetic)
    const V2 p3{0, 0}, p0{len(b3), 0};
    const V2 p2 = layout(p3, p0, len(a1), len(b2));
    const V2 p1 = layout(p2, p0, len(a2), len(a3));
    const Scalar new_len = sqrt((p1.x - p3.x) * (p1.x - p3.x) + (p1.y - p3.y) * (p1.y - p3.y));
    if (!std::isfinite(new_len)) continue;
    const i32 vc = ws.up_tail[uidx(a3)], vd = ws.up_tail[uidx(b3)];
    const i32 fa = ws.up_face[uidx(a1)], fb = ws.up_face[uidx(b1)];
    ws.up_face_he[uidx(fa)] = a1;
    ws.up_face_he[uidx(fb)] = b1;
    ws.up_next[uidx(a1)] = b3;
    ws.up_next[uidx(b3)] = a2;
    ws.up_next[uidx(a2)] = a1;
    ws.up_next[uidx(b1)] = a3;
    ws.up_next[uidx(a3)] = b2;
    ws.up_next[uidx(b2)] = b1;
    ws.up_tail[uidx(a1)] = vc;
    ws.up_tail[uidx(b1)] = vd;
    ws.up_face[uidx(a3)] = fb;
    ws.up_face[uidx(b3)] = fa;
    ws.up_len[uidx(e)] = new_len;
    ++flips;
    for (const i32 h : {b3, a2, a3, b2}) {
      const i32 x = ws.up_he_edge[uidx(h)];
      if (!ws.up_in_queue[uidx(x)]) {
        ws.up_in_queue[uidx(x)] = 1;
        ws.queue.push_back(x);
      }
    }
  }
  // ---- the flat layout for assembly: face f's halfedges from its first one ----
  ws.vertex.resize(uidx(3 * 2 * nf));
  ws.length.resize(uidx(3 * 2 * nf));
  ws.twin.resize(uidx(3 * 2 * nf));
  ws.up_slot.resize(uidx(nch));
  for (i32 f = 0; f < 2 * nf; ++f) {
    i32 h = ws.up_face_he[uidx(f)];
    for (i32 c = 0; c < 3; ++c, h = ws.up_next[uidx(h)]) {
      ws.up_slot[uidx(h)] = 3 * f + c;
      ws.vertex[uidx(3 * f + c)] = ws.up_tail[uidx(h)];
      ws.length[uidx(3 * f + c)] = len(h);
    }
  }
  for (i32 h = 0; h < nch; ++h) ws.twin[uidx(ws.up_slot[uidx(h)])] = ws.up_slot[uidx(ws.up_twin[uidx(h)])];
  return flips;
}

/// Builds L (weak, PSD, zero row sums) and the lumped mass M from a triangle soup over the
/// points `P` (3 x n). `faces` holds 3 vertex indices per face, none repeated within a face.
/// `scale` multiplies every contribution (the cover's 1/2 is applied here on top of it).
/// `upstream_order`: the cover and the flips as upstream builds them (upstream_cover_and_flips:
/// compat mode); otherwise tec's own flat-array cover and flip queue.
template <class Scalar>
void tufted_laplacian(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& P, const std::vector<std::int32_t>& faces,
                      Scalar mollify_factor, Scalar scale, bool upstream_order, TuftedWorkspace<Scalar>& ws,
                      Eigen::SparseMatrix<Scalar>& L, Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& M,
                      Index& degenerate_points, TuftedStats* stats = nullptr, Index threads = 1) {
  using std::abs;
  using std::isfinite;
  using std::sqrt;
  const Index n = P.cols();
  const std::size_t nf = faces.size() / 3;
  if (n >= std::numeric_limits<std::int32_t>::max() || 6 * nf >= static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    throw InvalidArgument("laplacian: " + std::to_string(n) + " points / " + std::to_string(nf) +
                          " triangles exceed the 32-bit index range");

  // ---- 1. unique edges: counting sort of soup halfedges by lower vertex, then by upper ----
  unique_edges(faces, n, ws, threads);
  ws.edge_length.clear();
  Scalar length_sum = 0;
  for (Index v = 0; v < n; ++v) {
    for (auto r = ws.bucket[uidx(v)]; r < ws.bucket[uidx(v + 1)];) {
      const auto hi = static_cast<std::int32_t>(ws.records[uidx(r)] >> 32);
      const Scalar l = (P.col(hi) - P.col(v)).norm();
      ws.edge_length.push_back(l);
      length_sum += l;
      for (; r < ws.bucket[uidx(v + 1)] && static_cast<std::int32_t>(ws.records[uidx(r)] >> 32) == hi; ++r) {}
    }
  }
  const std::size_t ne = ws.edge_length.size();

  const std::size_t nc = 2 * nf;  // cover faces
  const auto nch = static_cast<std::int32_t>(3 * nc);
  Scalar eps = 0;
  Index flips = 0;
  if (upstream_order) {
    flips = upstream_cover_and_flips(P, faces, n, mollify_factor, ws, eps);
  } else {
  // ---- 2. mollification: the smallest uniform length increase giving strict triangles ----
  const Scalar delta = ne ? mollify_factor * length_sum / static_cast<Scalar>(ne) : Scalar(0);
  for (std::size_t f = 0; f < nf; ++f) {
    const Scalar l0 = ws.edge_length[uidx(ws.edge_of[3 * f])], l1 = ws.edge_length[uidx(ws.edge_of[3 * f + 1])],
                 l2 = ws.edge_length[uidx(ws.edge_of[3 * f + 2])];
    eps = std::max({eps, l0 - l1 - l2 + delta, l1 - l2 - l0 + delta, l2 - l0 - l1 + delta});
  }

  // ---- 3. tufted cover: front copy 2f, reversed back copy 2f+1, glued around each edge ----
  ws.vertex.resize(3 * nc);
  ws.length.resize(3 * nc);
  ws.twin.resize(3 * nc);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto v0 = faces[3 * f], v1 = faces[3 * f + 1], v2 = faces[3 * f + 2];
    const Scalar l0 = ws.edge_length[uidx(ws.edge_of[3 * f])] + eps, l1 = ws.edge_length[uidx(ws.edge_of[3 * f + 1])] + eps,
                 l2 = ws.edge_length[uidx(ws.edge_of[3 * f + 2])] + eps;
    auto* V = ws.vertex.data() + 6 * f;
    auto* Ln = ws.length.data() + 6 * f;
    V[0] = v0; V[1] = v1; V[2] = v2;  // front: halfedges v0v1, v1v2, v2v0
    Ln[0] = l0; Ln[1] = l1; Ln[2] = l2;
    V[3] = v0; V[4] = v2; V[5] = v1;  // back: halfedges v0v2, v2v1, v1v0 (soup corners 2, 1, 0)
    Ln[3] = l2; Ln[4] = l1; Ln[5] = l0;
  }
  // The cover halfedge of soup halfedge h=3f+c running lo->hi ("ab") and hi->lo ("ba").
  auto front = [](std::int32_t h) { return 6 * (h / 3) + h % 3; };
  auto back = [](std::int32_t h) { return 6 * (h / 3) + 3 + (2 - h % 3); };
  for (Index v = 0; v < n; ++v) {
    for (auto r = ws.bucket[uidx(v)]; r < ws.bucket[uidx(v + 1)];) {
      const auto hi = static_cast<std::int32_t>(ws.records[uidx(r)] >> 32);
      ws.run.clear();
      for (; r < ws.bucket[uidx(v + 1)] && static_cast<std::int32_t>(ws.records[uidx(r)] >> 32) == hi; ++r)
        ws.run.push_back(static_cast<std::int32_t>(ws.records[uidx(r)] & 0xffffffffu));
      const std::size_t m = ws.run.size();
      if (m >= 3) {
        // Order the incident faces by the angle of their opposite vertex about v->hi, descending.
        const Vector3<Scalar> a = P.col(v);
        Vector3<Scalar> d = P.col(hi) - a;
        const Scalar dn = d.norm();
        if (dn > Scalar(0)) d /= dn;
        Vector3<Scalar> u = Vector3<Scalar>::Zero();
        ws.run_angle.resize(m);
        for (std::size_t k = 0; k < m && u.squaredNorm() == Scalar(0); ++k) {
          const auto h = ws.run[k];
          const Vector3<Scalar> w = P.col(faces[uidx(3 * (h / 3) + (h % 3 + 2) % 3)]) - a;
          u = w - w.dot(d) * d;
        }
        const Scalar un = u.norm();
        if (un > Scalar(0)) u /= un;
        const Vector3<Scalar> w = d.cross(u);
        for (std::size_t k = 0; k < m; ++k) {
          const auto h = ws.run[k];
          const Vector3<Scalar> x = P.col(faces[uidx(3 * (h / 3) + (h % 3 + 2) % 3)]) - a;
          // a monotone pseudo-angle (same order as atan2, no trigonometry; exactly
          // coincident faces get exactly equal keys)
          Scalar key = Scalar(0);
          if (un > Scalar(0)) {
            const Scalar py = x.dot(w), px = x.dot(u), s1 = abs(px) + abs(py);
            key = s1 > Scalar(0) ? (py >= Scalar(0) ? Scalar(1) - px / s1 : px / s1 - Scalar(1)) : Scalar(0);
          }
          ws.run_angle[k] = key;
        }
        ws.order.resize(m);
        for (std::size_t k = 0; k < m; ++k) {  // stable insertion sort, descending angle
          const auto x = static_cast<std::int32_t>(k);
          std::size_t q = k;
          for (; q > 0 && ws.run_angle[uidx(ws.order[q - 1])] < ws.run_angle[uidx(x)]; --q) ws.order[q] = ws.order[q - 1];
          ws.order[q] = x;
        }
        for (std::size_t k = 0; k < m; ++k) ws.order[k] = ws.run[uidx(ws.order[k])];
        std::copy(ws.order.begin(), ws.order.end(), ws.run.begin());
      }
      for (std::size_t k = 0; k < m; ++k) {
        const auto h0 = ws.run[k], h1 = ws.run[(k + 1) % m];
        const bool fwd0 = faces[uidx(h0)] == v, fwd1 = faces[uidx(h1)] == v;
        const auto ba0 = fwd0 ? back(h0) : front(h0);
        const auto ab1 = fwd1 ? front(h1) : back(h1);
        ws.twin[uidx(ba0)] = ab1;
        ws.twin[uidx(ab1)] = ba0;
      }
    }
  }

  // ---- 4. intrinsic Delaunay flips ----
  ws.queued.assign(static_cast<std::size_t>(nch), 0);
  ws.queue.clear();
  for (std::int32_t h = 0; h < nch; ++h)
    if (h < ws.twin[uidx(h)]) {
      ws.queued[uidx(h)] = 1;
      ws.queue.push_back(h);
    }
  auto push = [&](std::int32_t h) {
    if (ws.queued[uidx(h)] || ws.queued[uidx(ws.twin[uidx(h)])]) return;
    ws.queued[uidx(h)] = 1;
    ws.queue.push_back(h);
  };
  const Index max_flips = 64 * static_cast<Index>(nch) + 1000;  // safety net against cycling on NaN
  for (std::size_t qi = 0; qi < ws.queue.size() && flips < max_flips; ++qi) {
    const auto h = ws.queue[qi];
    if (!ws.queued[uidx(h)]) continue;
    const auto t = ws.twin[uidx(h)];
    ws.queued[uidx(h)] = ws.queued[uidx(t)] = 0;
    const auto A = h / 3, B = t / 3;
    if (A == B) continue;  // an edge folded onto itself (a degree-1 endpoint): not flippable
    const auto hn = next_in_face(h), hp = next_in_face(hn), tn = next_in_face(t), tp = next_in_face(tn);
    const Scalar lij = ws.length[uidx(h)], ljk = ws.length[uidx(hn)], lki = ws.length[uidx(hp)], lil = ws.length[uidx(tn)],
                 llj = ws.length[uidx(tp)];
    const Scalar areaA = heron_area(lij, ljk, lki), areaB = heron_area(lij, lil, llj);
    const Scalar w = Scalar(0.5) * (cot_opposite(lij, ljk, lki, areaA) + cot_opposite(lij, lil, llj, areaB));
    if (!(w < Scalar(-1e-6))) continue;
    // lay the two triangles flat: i = (0,0), j = (lij,0), k above, l below
    const Scalar xk = (lij * lij + lki * lki - ljk * ljk) / (2 * lij);
    const Scalar yk = sqrt(std::max(Scalar(0), lki * lki - xk * xk));
    const Scalar xl = (lij * lij + lil * lil - llj * llj) / (2 * lij);
    const Scalar yl = -sqrt(std::max(Scalar(0), lil * lil - xl * xl));
    const Scalar lkl = sqrt((xk - xl) * (xk - xl) + (yk - yl) * (yk - yl));
    if (!isfinite(lkl) || !(lkl > Scalar(0))) continue;
    const auto vi = ws.vertex[uidx(h)], vj = ws.vertex[uidx(t)], vk = ws.vertex[uidx(hp)], vl = ws.vertex[uidx(tp)];
    // old halfedge -> new slot; A' = (k, l, j), B' = (l, k, i)
    const std::int32_t old_h[4] = {hn, hp, tn, tp};
    const std::int32_t new_h[4] = {3 * A + 2, 3 * B + 1, 3 * B + 2, 3 * A + 1};
    const Scalar old_len[4] = {ljk, lki, lil, llj};
    std::int32_t old_twin[4];
    for (int q = 0; q < 4; ++q) old_twin[q] = ws.twin[uidx(old_h[q])];
    auto remap = [&](std::int32_t x) {
      for (int q = 0; q < 4; ++q)
        if (old_h[q] == x) return new_h[q];
      return x;
    };
    ws.vertex[uidx(3 * A)] = vk; ws.vertex[uidx(3 * A + 1)] = vl; ws.vertex[uidx(3 * A + 2)] = vj;
    ws.vertex[uidx(3 * B)] = vl; ws.vertex[uidx(3 * B + 1)] = vk; ws.vertex[uidx(3 * B + 2)] = vi;
    ws.length[uidx(3 * A)] = ws.length[uidx(3 * B)] = lkl;
    ws.twin[uidx(3 * A)] = 3 * B;
    ws.twin[uidx(3 * B)] = 3 * A;
    for (int q = 0; q < 4; ++q) {
      const auto nt = remap(old_twin[q]);
      ws.length[uidx(new_h[q])] = old_len[q];
      ws.twin[uidx(new_h[q])] = nt;
      ws.twin[uidx(nt)] = new_h[q];
    }
    for (int c = 0; c < 3; ++c) ws.queued[uidx(3 * A + c)] = ws.queued[uidx(3 * B + c)] = 0;
    for (int q = 0; q < 4; ++q) push(new_h[q]);
    ++flips;
  }
  }  // accurate / mesh path

  // ---- 5. assembly: cotan weights and barycentric mass, CSR built directly ----
  const Scalar half_scale = Scalar(0.5) * scale;
  M.setZero(n);
  ws.has_face.assign(static_cast<std::size_t>(n), 0);
  ws.cot.resize(3 * nc);
  ws.face_area.resize(nc);
  parallel_chunks(static_cast<Index>(nc), threads, [&](Index begin, Index end, Index) {
    for (auto cf = static_cast<std::size_t>(begin); cf < static_cast<std::size_t>(end); ++cf) {
      const auto* Ln = ws.length.data() + 3 * cf;
      Scalar* ct = ws.cot.data() + 3 * cf;
      const Scalar area = heron_area(Ln[0], Ln[1], Ln[2]);
      if (!(area > Scalar(0)) || !isfinite(area)) {
        ct[0] = ct[1] = ct[2] = Scalar(0);
        ws.face_area[cf] = Scalar(0);
        continue;
      }
      ws.face_area[cf] = area;
      for (int c = 0; c < 3; ++c)  // halfedge c (V[c] -> V[c+1]) is opposite corner c+2
        ct[c] = cot_opposite(Ln[c], Ln[(c + 1) % 3], Ln[(c + 2) % 3], area);
    }
  });
  for (std::size_t cf = 0; cf < nc; ++cf) {
    const auto* V = ws.vertex.data() + 3 * cf;
    for (int c = 0; c < 3; ++c) ws.has_face[uidx(V[c])] = 1;
    const Scalar third = half_scale * ws.face_area[cf] / Scalar(3);
    for (int c = 0; c < 3; ++c) M[V[c]] += third;
  }
  // one contribution per cover edge (twin pair): w = ½(cot α + cot β)
  ws.contrib_u.resize(3 * nc / 2 + 1);
  ws.contrib_v.resize(3 * nc / 2 + 1);
  ws.contrib_w.resize(3 * nc / 2 + 1);
  std::size_t ncontrib = 0;
  ws.row_count.assign(static_cast<std::size_t>(n), 0);
  for (std::int32_t h = 0; h < nch; ++h) {
    const auto t = ws.twin[uidx(h)];
    if (t < h) continue;
    const auto u = ws.vertex[uidx(h)], v = ws.vertex[uidx(t)];
    if (u == v) continue;  // self-loops cancel
    ws.contrib_u[ncontrib] = u;
    ws.contrib_v[ncontrib] = v;
    ws.contrib_w[ncontrib] = half_scale * Scalar(0.5) * (ws.cot[uidx(h)] + ws.cot[uidx(t)]);
    ++ncontrib;
    ++ws.row_count[uidx(u)];
    ++ws.row_count[uidx(v)];
  }
  ws.row_start.resize(static_cast<std::size_t>(n) + 1);
  ws.row_start[0] = 0;
  for (Index v = 0; v < n; ++v) ws.row_start[uidx(v + 1)] = ws.row_start[uidx(v)] + ws.row_count[uidx(v)];
  ws.entry_col.resize(2 * ncontrib);
  ws.entry_val.resize(2 * ncontrib);
  std::fill(ws.row_count.begin(), ws.row_count.end(), 0);
  for (std::size_t c = 0; c < ncontrib; ++c) {  // same contribution order in both rows: exact symmetry
    const auto u = ws.contrib_u[c], v = ws.contrib_v[c];
    const auto pu = ws.row_start[uidx(u)] + ws.row_count[uidx(u)]++, pv = ws.row_start[uidx(v)] + ws.row_count[uidx(v)]++;
    ws.entry_col[uidx(pu)] = v;
    ws.entry_val[uidx(pu)] = ws.contrib_w[c];
    ws.entry_col[uidx(pv)] = u;
    ws.entry_val[uidx(pv)] = ws.contrib_w[c];
  }
  // per row: stable sort by column, merge duplicates in place (rows are independent)
  parallel_chunks(n, threads, [&](Index begin, Index end, Index) {
    for (Index v = begin; v < end; ++v) {
      auto* col = ws.entry_col.data() + ws.row_start[uidx(v)];
      auto* val = ws.entry_val.data() + ws.row_start[uidx(v)];
      const std::int32_t cnt = ws.row_start[uidx(v + 1)] - ws.row_start[uidx(v)];
      for (std::int32_t p = 1; p < cnt; ++p) {
        const auto c = col[p];
        const Scalar x = val[p];
        std::int32_t q = p;
        for (; q > 0 && col[q - 1] > c; --q) {
          col[q] = col[q - 1];
          val[q] = val[q - 1];
        }
        col[q] = c;
        val[q] = x;
      }
      std::int32_t out = 0;
      for (std::int32_t p = 0; p < cnt;) {
        const auto c = col[p];
        Scalar s = 0;
        for (; p < cnt && col[p] == c; ++p) s += val[p];
        col[out] = c;
        val[out] = s;
        ++out;
      }
      ws.row_count[uidx(v)] = out;
    }
  });
  std::size_t nnz = static_cast<std::size_t>(n);
  for (Index v = 0; v < n; ++v) nnz += static_cast<std::size_t>(ws.row_count[uidx(v)]);
  Scalar min_mass = std::numeric_limits<Scalar>::infinity();
  for (Index v = 0; v < n; ++v)
    if (M[v] > Scalar(0)) min_mass = std::min(min_mass, M[v]);
  degenerate_points = 0;
  L.resize(n, n);
  L.resizeNonZeros(static_cast<Index>(nnz));
  auto* outer = L.outerIndexPtr();
  auto* inner = L.innerIndexPtr();
  auto* value = L.valuePtr();
  using StorageIndex = typename Eigen::SparseMatrix<Scalar>::StorageIndex;
  StorageIndex pos = 0;
  for (Index v = 0; v < n; ++v) {
    outer[v] = pos;
    const auto* col = ws.entry_col.data() + ws.row_start[uidx(v)];
    const auto* val = ws.entry_val.data() + ws.row_start[uidx(v)];
    const std::int32_t cnt = ws.row_count[uidx(v)];
    Scalar diag = 0;
    for (std::int32_t p = 0; p < cnt; ++p) diag += val[p];
    const bool degenerate = !ws.has_face[uidx(v)];
    if (degenerate) {
      ++degenerate_points;
      diag = Scalar(1);
      M[v] = Scalar(1e-3) * (isfinite(min_mass) ? min_mass : Scalar(1));
    }
    bool placed = false;
    for (std::int32_t p = 0; p < cnt; ++p) {
      if (!placed && col[p] > v) {
        inner[pos] = static_cast<StorageIndex>(v);
        value[pos++] = diag;
        placed = true;
      }
      inner[pos] = static_cast<StorageIndex>(col[p]);
      value[pos++] = -val[p];
    }
    if (!placed) {
      inner[pos] = static_cast<StorageIndex>(v);
      value[pos++] = diag;
    }
  }
  outer[n] = pos;
  if (stats) {
    stats->unique_edges = static_cast<Index>(ne);
    stats->flips = flips;
    stats->epsilon = static_cast<double>(eps);
  }
}

}  // namespace tec::detail
