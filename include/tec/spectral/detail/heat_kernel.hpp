#pragma once
// Private: the row-block kernels of the spectral heat step u⁺ = Φ (e ⊙ (Φᵀ M u)) for a
// row-major Φ (nP × nK, row i = point i's nK coefficients) stored as S (the integrator's
// Scalar or float), accumulated in T (the integrator's Scalar).
//
// Determinism: the rows are cut into a fixed number of blocks that depends only on nP (not
// on the thread count); each block's partial projection Σ_{i∈block} (M_i u_i) Φ_i is
// computed by the same code whichever thread runs it, and the partials are summed in block
// order. So the result is bit-identical for every thread count, run after run.
//
// With g++/clang the loops use 16-byte vector extensions (explicit SIMD at any -O level):
// pass 1 is an axpy over k of 4 rows at a time, pass 2 dot products of 2 rows at a time
// with two vector accumulators per row, reduced in a fixed order. Other compilers or scalar
// types get plain loops (the same maths, other rounding).

#include <tec/core/types.hpp>

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <type_traits>

namespace tec::detail {

/// Rows per block: a multiple of 8 (cache lines of float and double rows stay whole at any
/// nK that is a multiple of 16), about nP / kHeatBlocks.
inline constexpr Index kHeatBlocks = 8;

/// First row of block b of `blocks` over nP rows (b = blocks gives nP).
[[nodiscard]] inline Index heat_block_begin(Index nP, Index blocks, Index b) noexcept {
  if (b >= blocks) return nP;
  const Index per = ((nP + blocks - 1) / blocks + 7) / 8 * 8;
  return std::min(nP, b * per);
}

/// Number of blocks for nP rows: kHeatBlocks, fewer for tiny clouds (at least 1 row each).
[[nodiscard]] inline Index heat_block_count(Index nP) noexcept {
  return std::max<Index>(1, std::min<Index>(kHeatBlocks, nP / 8));
}

#if defined(__GNUC__)
#define TEC_HEAT_VECTOR_KERNELS 1
#endif

/// Whether the explicit-SIMD path applies: GCC/Clang vector extensions (16-byte vectors,
/// the x86-64 SSE2 / AArch64 NEON baseline, so no target flags are needed), S and T float or
/// double. Otherwise plain loops.
template <class S, class T>
inline constexpr bool heat_simd =
#ifdef TEC_HEAT_VECTOR_KERNELS
    (std::is_same_v<T, double> || std::is_same_v<T, float>) && (std::is_same_v<S, double> || std::is_same_v<S, float>) &&
    sizeof(S) <= sizeof(T);
#else
    false;
#endif

#ifdef TEC_HEAT_VECTOR_KERNELS
template <class T>
struct HeatVec {
  static constexpr int lanes = 16 / sizeof(T);
  typedef T type __attribute__((vector_size(16)));
};
template <class S, int L>
struct HeatLoad {
  typedef S type __attribute__((vector_size(L * sizeof(S))));
};
#endif

/// p[0..nK) += Σ_{i∈[r0,r1)} (M_i u_i) Φ_i, rows in groups of 4 from r0, then single rows
/// (so a range cut at multiples of 4 from r0 gets the same arithmetic as the whole range).
template <class S, class T>
void heat_accumulate_rows(const S* phi, Index nK, Index r0, Index r1, const T* mass, const T* u, T* p) noexcept {
  Index i = r0;
#ifdef TEC_HEAT_VECTOR_KERNELS
  if constexpr (heat_simd<S, T>) {
    using V = typename HeatVec<T>::type;
    constexpr int L = HeatVec<T>::lanes;
    using R = typename HeatLoad<S, L>::type;
    const Index kv = nK / L * L;
    for (const Index i4 = r0 + (r1 - r0) / 4 * 4; i < i4; i += 4) {
      const T w0 = mass[i] * u[i], w1 = mass[i + 1] * u[i + 1], w2 = mass[i + 2] * u[i + 2], w3 = mass[i + 3] * u[i + 3];
      const S* f0 = phi + i * nK;
      const S* f1 = f0 + nK;
      const S* f2 = f1 + nK;
      const S* f3 = f2 + nK;
      Index k = 0;
      for (; k < kv; k += L) {
        R x0, x1, x2, x3;
        std::memcpy(&x0, f0 + k, sizeof(R));
        std::memcpy(&x1, f1 + k, sizeof(R));
        std::memcpy(&x2, f2 + k, sizeof(R));
        std::memcpy(&x3, f3 + k, sizeof(R));
        V acc;
        std::memcpy(&acc, p + k, sizeof(V));
        acc += (w0 * __builtin_convertvector(x0, V) + w1 * __builtin_convertvector(x1, V)) +
               (w2 * __builtin_convertvector(x2, V) + w3 * __builtin_convertvector(x3, V));
        std::memcpy(p + k, &acc, sizeof(V));
      }
      for (; k < nK; ++k) p[k] += (w0 * T(f0[k]) + w1 * T(f1[k])) + (w2 * T(f2[k]) + w3 * T(f3[k]));
    }
  }
#endif
  for (const Index i4 = r0 + (r1 - r0) / 4 * 4; i < i4; i += 4) {
    const T w0 = mass[i] * u[i], w1 = mass[i + 1] * u[i + 1], w2 = mass[i + 2] * u[i + 2], w3 = mass[i + 3] * u[i + 3];
    const S* f0 = phi + i * nK;
    const S* f1 = f0 + nK;
    const S* f2 = f1 + nK;
    const S* f3 = f2 + nK;
    for (Index k = 0; k < nK; ++k)
      p[k] += (w0 * T(f0[k]) + w1 * T(f1[k])) + (w2 * T(f2[k]) + w3 * T(f3[k]));
  }
  for (; i < r1; ++i) {
    const T w = mass[i] * u[i];
    const S* f = phi + i * nK;
    for (Index k = 0; k < nK; ++k) p[k] += w * T(f[k]);
  }
}

/// p[0..nK) = Σ_{i∈[r0,r1)} (M_i u_i) Φ_i  (one block's partial projection).
template <class S, class T>
void heat_project_rows(const S* phi, Index nK, Index r0, Index r1, const T* mass, const T* u, T* p) noexcept {
  for (Index k = 0; k < nK; ++k) p[k] = T(0);
  heat_accumulate_rows(phi, nK, r0, r1, mass, u, p);
}

/// u[i] = Φ_i · d for i ∈ [r0, r1). SIMD path: two rows at a time (d read once per pair),
/// two vector accumulators per row, lanes and accumulators reduced in a fixed order, then
/// the scalar tail; every row gets the same arithmetic whichever pair it is in.
template <class S, class T>
void heat_reconstruct_rows(const S* phi, Index nK, Index r0, Index r1, const T* d, T* u) noexcept {
#ifdef TEC_HEAT_VECTOR_KERNELS
  if constexpr (heat_simd<S, T>) {
    using V = typename HeatVec<T>::type;
    constexpr int L = HeatVec<T>::lanes;
    using R = typename HeatLoad<S, L>::type;
    const Index k2 = nK / (2 * L) * (2 * L);
    auto finish = [](const V& a, const V& b) {
      const V c = a + b;
      T s = T(0);
      for (int j = 0; j < L; ++j) s += c[j];
      return s;
    };
    Index i = r0;
    auto rows = [&](Index first, int count) {
      const S* f0 = phi + first * nK;
      const S* f1 = count == 2 ? f0 + nK : f0;
      V a0{}, b0{}, a1{}, b1{};
      for (Index k = 0; k < k2; k += 2 * L) {
        V da, db;
        std::memcpy(&da, d + k, sizeof(V));
        std::memcpy(&db, d + k + L, sizeof(V));
        R x0, y0, x1, y1;
        std::memcpy(&x0, f0 + k, sizeof(R));
        std::memcpy(&y0, f0 + k + L, sizeof(R));
        std::memcpy(&x1, f1 + k, sizeof(R));
        std::memcpy(&y1, f1 + k + L, sizeof(R));
        a0 += __builtin_convertvector(x0, V) * da;
        b0 += __builtin_convertvector(y0, V) * db;
        a1 += __builtin_convertvector(x1, V) * da;
        b1 += __builtin_convertvector(y1, V) * db;
      }
      T t0 = T(0), t1 = T(0);
      for (Index k = k2; k < nK; ++k) {
        t0 += T(f0[k]) * d[k];
        t1 += T(f1[k]) * d[k];
      }
      u[first] = finish(a0, b0) + t0;
      if (count == 2) u[first + 1] = finish(a1, b1) + t1;
    };
    for (const Index i2 = r0 + (r1 - r0) / 2 * 2; i < i2; i += 2) rows(i, 2);
    if (i < r1) rows(i, 1);
    return;
  }
#endif
  for (Index i = r0; i < r1; ++i) {
    const S* f = phi + i * nK;
    T s = T(0);
    for (Index k = 0; k < nK; ++k) s += T(f[k]) * d[k];
    u[i] = s;
  }
}

/// Float storage, double result (PhiStorage::float32): the products and the short sums run
/// in float (4 lanes), everything that accumulates over many terms in double. Pass 1: the
/// 4-row sums w0 Φ_i0 + … + w3 Φ_i3 in float (w_i = M_i u_i rounded to float), added to the
/// double partial; pass 2: Φ_i · d in float lanes over k (df = d rounded to float), the
/// lanes summed in double. Converting every float to double instead costs more than the
/// bytes it saves (cvtps2pd throughput) on SSE2.
/// (p += the rows' terms; heat_project_rows_f32 zeroes p first.)
inline void heat_accumulate_rows_f32(const float* phi, Index nK, Index r0, Index r1, const double* mass,
                                     const double* u, double* p) noexcept {
#ifdef TEC_HEAT_VECTOR_KERNELS
  typedef float F4 __attribute__((vector_size(16)));
  typedef float F2 __attribute__((vector_size(8)));
  typedef double D2 __attribute__((vector_size(16)));
  const Index kv = nK / 4 * 4;
  Index i = r0;
  for (const Index i4 = r0 + (r1 - r0) / 4 * 4; i < i4; i += 4) {
    const float w0 = float(mass[i] * u[i]), w1 = float(mass[i + 1] * u[i + 1]), w2 = float(mass[i + 2] * u[i + 2]),
                w3 = float(mass[i + 3] * u[i + 3]);
    const float* f0 = phi + i * nK;
    const float* f1 = f0 + nK;
    const float* f2 = f1 + nK;
    const float* f3 = f2 + nK;
    Index k = 0;
    for (; k < kv; k += 4) {
      F4 x0, x1, x2, x3;
      std::memcpy(&x0, f0 + k, 16);
      std::memcpy(&x1, f1 + k, 16);
      std::memcpy(&x2, f2 + k, 16);
      std::memcpy(&x3, f3 + k, 16);
      const F4 q = (w0 * x0 + w1 * x1) + (w2 * x2 + w3 * x3);
      const F2 lo = {q[0], q[1]}, hi = {q[2], q[3]};
      D2 a, b;
      std::memcpy(&a, p + k, 16);
      std::memcpy(&b, p + k + 2, 16);
      a += __builtin_convertvector(lo, D2);
      b += __builtin_convertvector(hi, D2);
      std::memcpy(p + k, &a, 16);
      std::memcpy(p + k + 2, &b, 16);
    }
    for (; k < nK; ++k) p[k] += double((w0 * f0[k] + w1 * f1[k]) + (w2 * f2[k] + w3 * f3[k]));
  }
  for (; i < r1; ++i) {
    const float w = float(mass[i] * u[i]);
    const float* f = phi + i * nK;
    for (Index k = 0; k < nK; ++k) p[k] += double(w * f[k]);
  }
#else
  heat_accumulate_rows(phi, nK, r0, r1, mass, u, p);
#endif
}

inline void heat_project_rows_f32(const float* phi, Index nK, Index r0, Index r1, const double* mass, const double* u,
                                  double* p) noexcept {
  for (Index k = 0; k < nK; ++k) p[k] = 0.0;
  heat_accumulate_rows_f32(phi, nK, r0, r1, mass, u, p);
}

/// u[i] = Φ_i · df for i ∈ [r0, r1) (float storage, float lanes, double lane sum).
inline void heat_reconstruct_rows_f32(const float* phi, Index nK, Index r0, Index r1, const float* df,
                                      double* u) noexcept {
#ifdef TEC_HEAT_VECTOR_KERNELS
  typedef float F4 __attribute__((vector_size(16)));
  const Index k8 = nK / 8 * 8;
  auto finish = [](const F4& a, const F4& b) {
    return (double(a[0]) + double(b[0]) + double(a[1]) + double(b[1])) +
           (double(a[2]) + double(b[2]) + double(a[3]) + double(b[3]));
  };
  auto rows = [&](Index first, int count) {
    const float* f0 = phi + first * nK;
    const float* f1 = count == 2 ? f0 + nK : f0;
    F4 a0{}, b0{}, a1{}, b1{};
    for (Index k = 0; k < k8; k += 8) {
      F4 da, db, x0, y0, x1, y1;
      std::memcpy(&da, df + k, 16);
      std::memcpy(&db, df + k + 4, 16);
      std::memcpy(&x0, f0 + k, 16);
      std::memcpy(&y0, f0 + k + 4, 16);
      std::memcpy(&x1, f1 + k, 16);
      std::memcpy(&y1, f1 + k + 4, 16);
      a0 += x0 * da;
      b0 += y0 * db;
      a1 += x1 * da;
      b1 += y1 * db;
    }
    double t0 = 0, t1 = 0;
    for (Index k = k8; k < nK; ++k) {
      t0 += double(f0[k] * df[k]);
      t1 += double(f1[k] * df[k]);
    }
    u[first] = finish(a0, b0) + t0;
    if (count == 2) u[first + 1] = finish(a1, b1) + t1;
  };
  Index i = r0;
  for (const Index i2 = r0 + (r1 - r0) / 2 * 2; i < i2; i += 2) rows(i, 2);
  if (i < r1) rows(i, 1);
#else
  for (Index i = r0; i < r1; ++i) {
    const float* f = phi + i * nK;
    double s = 0;
    for (Index k = 0; k < nK; ++k) s += double(f[k] * df[k]);
    u[i] = s;
  }
#endif
}

/// One block of the one-read step (SpectralHeatField): for the rows [r0, r1), in groups of
/// 4 from r0 and then single rows, u_i = Φ_i · d + s_i (s may be null) while those rows of
/// Φ are in L1, then p = Σ (M_i u_i) Φ_i over the block. `dot(r0, r1)` and `accumulate(r0,
/// r1)` are the two-pass step's row kernels; since both give every row / 4-row group the
/// same arithmetic whatever range they are called on, u and p are bit-identical to pass 2
/// of one step followed by pass 1 of the next.
template <class T, class Dot, class Accumulate>
void heat_fused_rows(Index nK, Index r0, Index r1, const T* s, T* u, T* p, Dot&& dot, Accumulate&& accumulate) noexcept {
  for (Index k = 0; k < nK; ++k) p[k] = T(0);
  auto rows = [&](Index a, Index b) {
    dot(a, b);
    if (s)
      for (Index i = a; i < b; ++i) u[i] += s[i];
    accumulate(a, b);
  };
  Index i = r0;
  for (const Index i4 = r0 + (r1 - r0) / 4 * 4; i < i4; i += 4) rows(i, i + 4);
  for (; i < r1; ++i) rows(i, i + 1);
}

/// a = Σ_b partials[b] (block order fixed), nK entries; partials is blocks × nK.
template <class T>
void heat_sum(const T* partials, Index blocks, Index nK, T* a) noexcept {
  for (Index k = 0; k < nK; ++k) a[k] = partials[k];
  for (Index b = 1; b < blocks; ++b) {
    const T* p = partials + b * nK;
    for (Index k = 0; k < nK; ++k) a[k] += p[k];
  }
}

}  // namespace tec::detail
