#pragma once
// Private: AVX2 + FMA versions of the row-block kernels of heat_kernel.hpp, for x86-64 with
// GCC or Clang, chosen at run time (SpectralHeatOptions::kernel) so that a library compiled
// for the SSE2 baseline (no -march flags: tec sets none) still uses the 32-byte loads and
// fused multiply-adds of the machine it runs on. Each function carries its own target
// attribute; nothing here runs on a CPU without AVX2 and FMA (heat_cpu_has_avx2() is asked
// first).
//
// Same maths and the same contract as the portable kernels: a row's or a block's arithmetic
// does not depend on the thread or on the neighbouring rows, so the step stays bit-identical
// for every thread count; it differs from the portable kernels by round-off (fused
// multiply-adds, other lane grouping).
//
// Layout of the work, chosen for 2 loads + 2 FMAs per cycle:
// - project: 8 rows per sweep over k, acc_k ← fma(w7, Φ7k, … fma(w0, Φ0k, acc_k)): 8 loads
//   of Φ share one load and one store of the partial (one widening for float Φ);
// - reconstruct: 4 rows at a time with two accumulators each (8 independent FMA chains, to
//   cover the FMA latency), d loaded once per 4 rows.
// The float-storage kernels keep the portable kernels' precision split: products and short
// sums in float, every long sum in double.

#include <tec/core/types.hpp>

#include <cmath>

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
#define TEC_HEAT_AVX2_KERNELS 1
#include <immintrin.h>
#endif

namespace tec::detail {

/// Whether this CPU (and its OS) runs AVX2 and FMA code: asked once.
[[nodiscard]] inline bool heat_cpu_has_avx2() noexcept {
#ifdef TEC_HEAT_AVX2_KERNELS
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  return has;
#else
  return false;
#endif
}

#ifdef TEC_HEAT_AVX2_KERNELS
#define TEC_HEAT_AVX2 __attribute__((target("avx2,fma")))
#define TEC_HEAT_AVX2_INLINE __attribute__((target("avx2,fma"), always_inline))

TEC_HEAT_AVX2 inline double heat_hsum_avx2(__m256d v) noexcept {
  const __m128d s = _mm_add_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd(v, 1));
  return _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)));
}

/// out[r] = ((y_r0 + y_r1) + (y_r2 + y_r3)) + t_r for R = 4 rows (a transposed reduction:
/// two horizontal adds, two lane permutes, one add, one store) or R = 1 (the same sums).
template <int R>
TEC_HEAT_AVX2_INLINE inline void heat_finish_rows_avx2(const __m256d* y, const double* t, double* out) noexcept {
  static_assert(R == 4 || R == 1);
  if constexpr (R == 4) {
    const __m256d h01 = _mm256_hadd_pd(y[0], y[1]), h23 = _mm256_hadd_pd(y[2], y[3]);  // [y0₀₁ y1₀₁ y0₂₃ y1₂₃]
    const __m256d lo = _mm256_permute2f128_pd(h01, h23, 0x20), hi = _mm256_permute2f128_pd(h01, h23, 0x31);
    _mm256_storeu_pd(out, _mm256_add_pd(_mm256_add_pd(lo, hi), _mm256_loadu_pd(t)));
  } else {
    const __m256d h = _mm256_hadd_pd(y[0], y[0]);  // [y₀₁ y₀₁ y₂₃ y₂₃]
    out[0] = (_mm256_cvtsd_f64(h) + _mm_cvtsd_f64(_mm256_extractf128_pd(h, 1))) + t[0];
  }
}

/// p[0..nK) += Σ_{r<R} (M_i u_i) Φ_i for the R rows i = first + r: one load and store of p
/// per 4 k for R rows of Φ, acc ← fma(w_{R-1}, Φ, … fma(w_0, Φ, acc)).
template <int R>
TEC_HEAT_AVX2_INLINE inline void heat_axpy_rows_avx2(const double* phi, Index nK, Index first, const double* mass,
                                                     const double* u, double* p) noexcept {
  double w[R];
  __m256d v[R];
  const double* f[R];
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
    w[r] = mass[first + r] * u[first + r];
    v[r] = _mm256_set1_pd(w[r]);
    f[r] = phi + (first + r) * nK;
  }
  const Index kv = nK / 4 * 4;
  Index k = 0;
  for (; k < kv; k += 4) {
    __m256d acc = _mm256_loadu_pd(p + k);
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) acc = _mm256_fmadd_pd(v[r], _mm256_loadu_pd(f[r] + k), acc);
    _mm256_storeu_pd(p + k, acc);
  }
  for (; k < nK; ++k) {
    double t = p[k];
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) t = std::fma(w[r], f[r][k], t);
    p[k] = t;
  }
}

/// p[0..nK) += Σ_{i∈[r0,r1)} (M_i u_i) Φ_i, double Φ: 8-row groups from r0, then at most one
/// 4-row group, then single rows (a range cut at multiples of 8 from r0 gets the same
/// arithmetic as the whole range).
TEC_HEAT_AVX2_INLINE inline void heat_accumulate_rows_avx2(const double* phi, Index nK, Index r0, Index r1,
                                                           const double* mass, const double* u, double* p) noexcept {
  Index i = r0;
  for (; i + 8 <= r1; i += 8) heat_axpy_rows_avx2<8>(phi, nK, i, mass, u, p);
  if (i + 4 <= r1) {
    heat_axpy_rows_avx2<4>(phi, nK, i, mass, u, p);
    i += 4;
  }
  for (; i < r1; ++i) heat_axpy_rows_avx2<1>(phi, nK, i, mass, u, p);
}

/// p[0..nK) = Σ_{i∈[r0,r1)} (M_i u_i) Φ_i, double Φ.
TEC_HEAT_AVX2 inline void heat_project_rows_avx2(const double* phi, Index nK, Index r0, Index r1, const double* mass,
                                                 const double* u, double* p) noexcept {
  for (Index k = 0; k < nK; ++k) p[k] = 0.0;
  heat_accumulate_rows_avx2(phi, nK, r0, r1, mass, u, p);
}

/// u[first + r] = Φ_{first+r} · d for r < R (R = 4 or 1; the same arithmetic per row).
template <int R>
TEC_HEAT_AVX2_INLINE inline void heat_dot_rows_avx2(const double* phi, Index nK, Index first, const double* d,
                                             double* u) noexcept {
  const double* f[R];
  __m256d a[R], b[R];
#pragma GCC unroll 4
  for (int r = 0; r < R; ++r) {
    f[r] = phi + (first + r) * nK;
    a[r] = _mm256_setzero_pd();
    b[r] = _mm256_setzero_pd();
  }
  const Index k8 = nK / 8 * 8, k4 = nK / 4 * 4;
  Index k = 0;
  for (; k < k8; k += 8) {
    const __m256d da = _mm256_loadu_pd(d + k), db = _mm256_loadu_pd(d + k + 4);
#pragma GCC unroll 4
    for (int r = 0; r < R; ++r) {
      a[r] = _mm256_fmadd_pd(_mm256_loadu_pd(f[r] + k), da, a[r]);
      b[r] = _mm256_fmadd_pd(_mm256_loadu_pd(f[r] + k + 4), db, b[r]);
    }
  }
  if (k < k4) {
    const __m256d da = _mm256_loadu_pd(d + k);
#pragma GCC unroll 4
    for (int r = 0; r < R; ++r) a[r] = _mm256_fmadd_pd(_mm256_loadu_pd(f[r] + k), da, a[r]);
    k += 4;
  }
  __m256d y[R];
  double t[R];
#pragma GCC unroll 4
  for (int r = 0; r < R; ++r) {
    y[r] = _mm256_add_pd(a[r], b[r]);
    t[r] = 0.0;
    for (Index j = k; j < nK; ++j) t[r] = std::fma(f[r][j], d[j], t[r]);
  }
  heat_finish_rows_avx2<R>(y, t, u + first);
}

/// u[i] = Φ_i · d for i ∈ [r0, r1), double Φ.
TEC_HEAT_AVX2 inline void heat_reconstruct_rows_avx2(const double* phi, Index nK, Index r0, Index r1, const double* d,
                                                     double* u) noexcept {
  Index i = r0;
  for (const Index i4 = r0 + (r1 - r0) / 4 * 4; i < i4; i += 4) heat_dot_rows_avx2<4>(phi, nK, i, d, u);
  for (; i < r1; ++i) heat_dot_rows_avx2<1>(phi, nK, i, d, u);
}

/// p[k] += the 8 floats of q, widened (p: 8 doubles).
TEC_HEAT_AVX2 inline void heat_add_widened_avx2(double* p, __m256 q) noexcept {
  _mm256_storeu_pd(p, _mm256_add_pd(_mm256_loadu_pd(p), _mm256_cvtps_pd(_mm256_castps256_ps128(q))));
  _mm256_storeu_pd(p + 4, _mm256_add_pd(_mm256_loadu_pd(p + 4), _mm256_cvtps_pd(_mm256_extractf128_ps(q, 1))));
}

/// Float Φ, double partial, R rows i = first + r: p += the R-row sums w_0 Φ_0k + … in float
/// (w_i = M_i u_i rounded to float; at most 8 terms), added in double.
template <int R>
TEC_HEAT_AVX2_INLINE inline void heat_axpy_rows_f32_avx2(const float* phi, Index nK, Index first, const double* mass,
                                                         const double* u, double* p) noexcept {
  float w[R];
  __m256 v[R];
  const float* f[R];
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
    w[r] = float(mass[first + r] * u[first + r]);
    v[r] = _mm256_set1_ps(w[r]);
    f[r] = phi + (first + r) * nK;
  }
  const Index k8 = nK / 8 * 8, k4 = nK / 4 * 4;
  Index k = 0;
  for (; k < k8; k += 8) {
    __m256 q = _mm256_mul_ps(v[0], _mm256_loadu_ps(f[0] + k));
#pragma GCC unroll 8
    for (int r = 1; r < R; ++r) q = _mm256_fmadd_ps(v[r], _mm256_loadu_ps(f[r] + k), q);
    heat_add_widened_avx2(p + k, q);
  }
  if (k < k4) {
    __m128 q = _mm_mul_ps(_mm256_castps256_ps128(v[0]), _mm_loadu_ps(f[0] + k));
#pragma GCC unroll 8
    for (int r = 1; r < R; ++r) q = _mm_fmadd_ps(_mm256_castps256_ps128(v[r]), _mm_loadu_ps(f[r] + k), q);
    _mm256_storeu_pd(p + k, _mm256_add_pd(_mm256_loadu_pd(p + k), _mm256_cvtps_pd(q)));
    k += 4;
  }
  for (; k < nK; ++k) {
    float t = w[0] * f[0][k];
#pragma GCC unroll 8
    for (int r = 1; r < R; ++r) t = std::fma(w[r], f[r][k], t);
    p[k] += double(t);
  }
}

/// Float Φ, double partial: p += Σ_{i∈[r0,r1)} (M_i u_i) Φ_i in groups as
/// heat_accumulate_rows_avx2.
TEC_HEAT_AVX2_INLINE inline void heat_accumulate_rows_f32_avx2(const float* phi, Index nK, Index r0, Index r1,
                                                               const double* mass, const double* u, double* p) noexcept {
  Index i = r0;
  for (; i + 8 <= r1; i += 8) heat_axpy_rows_f32_avx2<8>(phi, nK, i, mass, u, p);
  if (i + 4 <= r1) {
    heat_axpy_rows_f32_avx2<4>(phi, nK, i, mass, u, p);
    i += 4;
  }
  for (; i < r1; ++i) heat_axpy_rows_f32_avx2<1>(phi, nK, i, mass, u, p);
}

TEC_HEAT_AVX2 inline void heat_project_rows_f32_avx2(const float* phi, Index nK, Index r0, Index r1,
                                                     const double* mass, const double* u, double* p) noexcept {
  for (Index k = 0; k < nK; ++k) p[k] = 0.0;
  heat_accumulate_rows_f32_avx2(phi, nK, r0, r1, mass, u, p);
}

/// u[first + r] = Φ_{first+r} · df for r < R: float lanes over k, the lanes summed in double.
template <int R>
TEC_HEAT_AVX2_INLINE inline void heat_dot_rows_f32_avx2(const float* phi, Index nK, Index first, const float* df,
                                                 double* u) noexcept {
  const float* f[R];
  __m256 a[R], b[R];
  __m128 c[R];
#pragma GCC unroll 4
  for (int r = 0; r < R; ++r) {
    f[r] = phi + (first + r) * nK;
    a[r] = _mm256_setzero_ps();
    b[r] = _mm256_setzero_ps();
    c[r] = _mm_setzero_ps();
  }
  const Index k16 = nK / 16 * 16, k8 = nK / 8 * 8, k4 = nK / 4 * 4;
  Index k = 0;
  for (; k < k16; k += 16) {
    const __m256 da = _mm256_loadu_ps(df + k), db = _mm256_loadu_ps(df + k + 8);
#pragma GCC unroll 4
    for (int r = 0; r < R; ++r) {
      a[r] = _mm256_fmadd_ps(_mm256_loadu_ps(f[r] + k), da, a[r]);
      b[r] = _mm256_fmadd_ps(_mm256_loadu_ps(f[r] + k + 8), db, b[r]);
    }
  }
  if (k < k8) {
    const __m256 da = _mm256_loadu_ps(df + k);
#pragma GCC unroll 4
    for (int r = 0; r < R; ++r) a[r] = _mm256_fmadd_ps(_mm256_loadu_ps(f[r] + k), da, a[r]);
    k += 8;
  }
  if (k < k4) {
    const __m128 da = _mm_loadu_ps(df + k);
#pragma GCC unroll 4
    for (int r = 0; r < R; ++r) c[r] = _mm_mul_ps(_mm_loadu_ps(f[r] + k), da);
    k += 4;
  }
  __m256d y[R];
  double t[R];
#pragma GCC unroll 4
  for (int r = 0; r < R; ++r) {
    // 8 float lanes (a + b: two partials of at most nK/16 + 1 terms each), then in double:
    // the two halves, the 4-wide tail, the scalar tail and the final lane sum.
    const __m256 x = _mm256_add_ps(a[r], b[r]);
    y[r] = _mm256_add_pd(_mm256_cvtps_pd(_mm256_castps256_ps128(x)), _mm256_cvtps_pd(_mm256_extractf128_ps(x, 1)));
    if (k4 > k8) y[r] = _mm256_add_pd(y[r], _mm256_cvtps_pd(c[r]));
    t[r] = 0.0;
    for (Index j = k; j < nK; ++j) t[r] += double(f[r][j] * df[j]);
  }
  heat_finish_rows_avx2<R>(y, t, u + first);
}

/// u[i] = Φ_i · df for i ∈ [r0, r1), float Φ, double result.
TEC_HEAT_AVX2 inline void heat_reconstruct_rows_f32_avx2(const float* phi, Index nK, Index r0, Index r1, const float* df,
                                                         double* u) noexcept {
  Index i = r0;
  for (const Index i4 = r0 + (r1 - r0) / 4 * 4; i < i4; i += 4) heat_dot_rows_f32_avx2<4>(phi, nK, i, df, u);
  for (; i < r1; ++i) heat_dot_rows_f32_avx2<1>(phi, nK, i, df, u);
}

// The float-Φ kernels under the double kernels' names, so that the fused loop below is
// written once for both storages.
template <int R>
TEC_HEAT_AVX2_INLINE inline void heat_dot_rows_avx2(const float* phi, Index nK, Index first, const float* df,
                                                    double* u) noexcept {
  heat_dot_rows_f32_avx2<R>(phi, nK, first, df, u);
}
TEC_HEAT_AVX2_INLINE inline void heat_accumulate_rows_avx2(const float* phi, Index nK, Index r0, Index r1,
                                                           const double* mass, const double* u, double* p) noexcept {
  heat_accumulate_rows_f32_avx2(phi, nK, r0, r1, mass, u, p);
}

/// One block of the one-read step (heat_fused_rows in heat_kernel.hpp, with these kernels
/// inlined): u_i = Φ_i · d + s_i, then p = Σ (M_i u_i) Φ_i, 8 rows at a time while they are
/// in L1. S = double or float (then d is rounded to float, as in
/// heat_reconstruct_rows_f32_avx2). Bit-identical to the reconstruct kernel + s, then the
/// project kernel of the same storage.
template <class S>
TEC_HEAT_AVX2 inline void heat_fused_rows_avx2(const S* phi, Index nK, Index r0, Index r1, const S* d, const double* s,
                                               const double* mass, double* u, double* p) noexcept {
  for (Index k = 0; k < nK; ++k) p[k] = 0.0;
  Index i = r0;
  // 8-row groups (dots, source, then the group's projection while its rows are in L1); the
  // remainder (< 8 rows) as one range, so the projection groups match heat_accumulate_rows.
  for (; i + 8 <= r1; i += 8) {
    heat_dot_rows_avx2<4>(phi, nK, i, d, u);
    heat_dot_rows_avx2<4>(phi, nK, i + 4, d, u);
    if (s)
      for (Index j = i; j < i + 8; ++j) u[j] += s[j];
    heat_accumulate_rows_avx2(phi, nK, i, i + 8, mass, u, p);
  }
  for (Index j = i; j < r1; ++j) {
    heat_dot_rows_avx2<1>(phi, nK, j, d, u);
    if (s) u[j] += s[j];
  }
  heat_accumulate_rows_avx2(phi, nK, i, r1, mass, u, p);
}

#undef TEC_HEAT_AVX2
#undef TEC_HEAT_AVX2_INLINE
#endif  // TEC_HEAT_AVX2_KERNELS

}  // namespace tec::detail
