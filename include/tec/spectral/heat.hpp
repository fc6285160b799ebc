#pragma once
/// \file
/// Heat integrators on a cloud: one diffusion step u ← H u of length δt for
/// M ∂u/∂t = −L u (diffusivity 1, so δt has units length²). Two models of the
/// `HeatIntegrator` concept (<tec/spectral/concepts.hpp>) and the coefficient-state form.
///
/// - `SpectralHeatIntegrator` (spectral acceleration, paper Eq. 19):
///   u ← Φ diag(e^{−λ_k δt}) Φᵀ M u, with δt = α h² (Eq. 21, `diffusion_time_step`).
///   Two passes over Φ per step (a = Φᵀ(M u), then u = Φ(e ⊙ a)): O(nP·nK), memory-bound.
///   `SpectralHeatOptions` adds persistent worker threads (opt-in; results bit-identical
///   for every thread count) and a float copy of Φ (half the bytes, ~1e-7 relative error).
///   It is the exact heat flow e^{−δt M⁻¹L} applied to the M-orthogonal projection Πu of u
///   onto span Φ: H u = e^{−δt M⁻¹L} Π u.
///   Mass: 1ᵀ M H u = Σ_k (1ᵀMφ_k) e^{−λ_k δt} a_k; when φ_0 is constant (connected cloud,
///   L·1 = 0) 1ᵀMφ_k = 0 for k ≥ 1 and the mass is kept up to the factor e^{−λ_0 δt} and
///   the orthonormality error, i.e. to round-off. Maximum principle: since e^{−δt M⁻¹L}
///   is positive when L's off-diagonals are ≤ 0, min Πu ≤ H u ≤ max Πu, hence
///   min u − ‖u − Πu‖_∞ ≤ H u ≤ max u + ‖u − Πu‖_∞ (exact for u ∈ span Φ).
/// - `ImplicitHeatIntegrator` (exact baseline of Figs. 4-5): (M + δt L) u⁺ = M u, one sparse
///   Cholesky factorisation (SimplicialLLT, AMD ordering) at construction, two triangular
///   solves per step. Mass: 1ᵀMu⁺ = 1ᵀMu exactly in exact arithmetic (L·1 = 0), to
///   round-off here. Maximum principle: if L's off-diagonals are ≤ 0, M + δt L is an
///   M-matrix, so min u ≤ u⁺ ≤ max u (to round-off).
/// - `SpectralHeatState` (coefficient state, docs/exploration.md, "The coefficient-state step"): the
///   exploration's loop is `u ← H u; u ← u + s_t` (one diffusion step per tick, then the new
///   source). Writing u_t = Φ c_t + r_t with r_t the sparse source added since the last step,
///   H u_t = Φ e ⊙ (c_t + Φᵀ M r_t), so a step is
///       c ← e ⊙ (c + Φᵀ M r),  r ← 0,
///   which reads Φ only at the rows where r ≠ 0, and u_i = Φ_i c + r_i is evaluated at the
///   points one needs (nK work each). It equals the two-pass loop up to Φᵀ M Φ = I (to
///   round-off: the eigenbasis is re-orthonormalised). The full u is built on demand.
///   A source that is added again after every step and changes at few points per tick (the
///   exploration's s = max(p̂ − ĉ, 0)², which only changes under the agents' footprints) is
///   kept as a persistent source S with its coefficients b = Φᵀ M S updated per changed
///   point (`set_source`, O(nK)): u = Φ c + r + S, and a step is c ← e ⊙ (c + Φᵀ M r + b).
/// - `SpectralHeatField` (the whole field, one read of Φ per step): the loop u ← H u + s_t
///   with u needed at every point; a step writes u_{t+1} and accumulates the next step's
///   projection in the same sweep over Φ. Bit-identical to the integrator's two-pass step
///   followed by u += s, at half the bytes.
///
/// Kernels: `SpectralHeatOptions::kernel` picks AVX2 + FMA at run time where the CPU has it
/// (x86-64, GCC/Clang), otherwise the portable 16-byte kernels (docs/benchmarks.md, Fig. 5).
///
/// Per-step code allocates nothing and throws nothing (workspaces are allocated at
/// construction; checked with EIGEN_RUNTIME_NO_MALLOC in tests). An integrator keeps a
/// reference to its eigenbasis / matrices' data: they must outlive it.
///
/// \code
/// tec::Eigenbasis<double> basis = tec::compute_eigenbasis(L, M, 100);
/// const double dt = tec::diffusion_time_step(10.0, h);          // α = 10, Eq. 21
/// tec::SpectralHeatIntegrator<double> heat(basis, dt);
/// heat.step(u);                                                  // two-pass, Eq. 19
/// tec::SpectralHeatIntegrator<double> fast(basis, dt, {.threads = 2,  // + 1 worker thread
///                                                      .phi_storage = tec::PhiStorage::float32});
/// fast.step(u);                                                  // same maths, 2 cores
/// tec::SpectralHeatState<double> state(heat);
/// state.assign(p_hat);                                           // u_0
/// for (int tick = 0; tick < 500; ++tick) {
///   state.step();                                                // u ← H u (+ S again)
///   for (Index i : footprint) state.set_source(i, s_new[i]);     // S changed under the agent
///   state.evaluate(neighbours, u_nb);                            // u at the nN neighbours
/// }
/// \endcode

#include <tec/core/error.hpp>
#include <tec/core/types.hpp>
#include <tec/spectral/concepts.hpp>
#include <tec/spectral/detail/heat_kernel.hpp>
#include <tec/spectral/detail/heat_kernel_avx2.hpp>
#include <tec/spectral/detail/sparse_factor.hpp>
#include <tec/spectral/detail/worker_team.hpp>
#include <tec/spectral/eigenbasis.hpp>

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <span>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

namespace tec {

/// δt = α h² (Eq. 21): α the dimensionless diffusion coefficient (paper: 1..100,
/// recommended 10), h the mean point spacing. Throws InvalidArgument unless both are
/// positive and finite. The scalar is h's (α converts): `diffusion_time_step(10.0, h)` with a
/// float h is a float δt.
template <RealScalar Scalar>
[[nodiscard]] Scalar diffusion_time_step(std::type_identity_t<Scalar> alpha, Scalar h) {
  if (!(alpha > Scalar(0)) || !std::isfinite(static_cast<double>(alpha)))
    throw InvalidArgument("diffusion_time_step: alpha = " + std::to_string(double(alpha)) +
                          " must be positive and finite");
  if (!(h > Scalar(0)) || !std::isfinite(static_cast<double>(h)))
    throw InvalidArgument("diffusion_time_step: spacing h = " + std::to_string(double(h)) +
                          " must be positive and finite");
  return alpha * h * h;
}

namespace detail {
template <class Scalar>
void check_time_step(Scalar dt, const char* who) {
  if (!(dt > Scalar(0)) || !std::isfinite(static_cast<double>(dt)))
    throw InvalidArgument(std::string(who) + ": time step " + std::to_string(double(dt)) +
                          " must be positive and finite");
}
}  // namespace detail

/// Where the spectral step reads Φ from: the eigenbasis itself (`scalar`), or, for Scalar =
/// double, a copy rounded to float (`float32`: half the bytes per step, nP·nK·4 bytes more
/// memory; for other scalars `float32` is ignored). With `float32` the products and the
/// short sums (4 rows in pass 1, the k-lanes of a row in pass 2) run in float and every
/// long sum in double: the step's result differs from the double step by a few 1e-7 of
/// max|u| (relative rounding 2⁻²⁴ ≈ 6e-8 of Φ, w = Mu and the coefficients; measured in
/// tests/spectral/heat_threads_test.cpp), far below the truncation error of nK modes. The
/// copy is M-orthonormal only to ~1e-7, so the mass 1ᵀMu also changes by ~1e-7
/// (relative) per step instead of ~1e-15, which adds up over many steps: use `scalar`
/// where mass must be kept to round-off.
enum class PhiStorage { scalar, float32 };

/// Which SIMD kernels the spectral step runs (Scalar = double; a float integrator always
/// runs the portable ones). `portable`: 16-byte vectors, the x86-64 SSE2 / AArch64 NEON
/// baseline, whatever the compile flags (tec sets no -march). `avx2`: 32-byte loads and
/// fused multiply-adds, x86-64 with GCC or Clang, chosen at run time, so a binary built for
/// the baseline still uses them where the CPU has them (measured: 2-3x fewer cycles per
/// step where Φ sits in cache, docs/benchmarks.md). `automatic` (default): avx2 where the
/// CPU runs it, else portable. Both give the same maths; they differ by round-off, and
/// each is bit-identical over thread counts. Pick `portable` for results that are
/// bit-identical across machines built by the same compiler.
enum class HeatKernel { automatic, portable, avx2 };

/// Construction options of SpectralHeatIntegrator.
///
/// Threads: `threads = 1` (default) runs the step on the calling thread only. `threads = n
/// ≥ 2` starts n − 1 persistent worker threads at construction (never per step). Φ's rows
/// are cut into (at most) 8 fixed blocks; pass 1: the threads claim blocks and each writes
/// its blocks' partial projections Σ_i (M_i u_i) Φ_i; once all are done, each thread sums
/// the partials itself (block order) and scales by e^{−λδt}; pass 2: the threads claim
/// blocks and write their rows of u⁺. The caller works too and never waits for a worker
/// to wake: a sleeping or descheduled worker just takes fewer blocks (none at worst: the
/// step then costs the 1-thread time plus the hand-over, a few atomic operations). Only a
/// worker preempted while it holds a block makes the caller wait for that block. More
/// threads than blocks are not started (`threads()` tells how many run). On an
/// oversubscribed machine the spinning worker competes with the caller for the cores and
/// the 2-thread median step was measured slower than the 1-thread one (docs/benchmarks.md,
/// Fig. 5): use threads = 1 where the cores are not free.
/// `threads = 0` chooses automatically: 2 threads if the machine has at least 2 hardware
/// threads and Φ has at least `auto_threshold_entries` entries (nP·nK; default 200 000,
/// about 1.6 MB of double Φ; a guess, not tuned: this threshold was never measured on a
/// quiet machine), else 1.
/// The default is 1 because a second thread takes a second core whenever steps run back to
/// back (the worker spins for `spin` after each step, then sleeps): a 1 kHz robot loop or
/// a caller that already runs one integrator per core should not pay that silently.
///
/// Determinism: the result does not depend on the thread count or on which thread ran which
/// block (bit-identical for threads = 1, 2, …, run after run): a block's arithmetic is the
/// same on every thread and the partials are summed in block order.
struct SpectralHeatOptions {
  int threads = 1;
  PhiStorage phi_storage = PhiStorage::scalar;
  /// SIMD kernels (see HeatKernel); `avx2` on a CPU without AVX2 + FMA is an error.
  HeatKernel kernel = HeatKernel::automatic;
  /// How long an idle worker spins after a step before it sleeps (futex). Steps that come
  /// closer together than this find the worker awake (no wake-up latency).
  std::chrono::microseconds spin{200};
  /// threads = 0: use 2 threads from this many entries of Φ (nP·nK) on.
  Index auto_threshold_entries = 200000;
};

template <RealScalar Scalar_>
class SpectralHeatField;

/// Spectral acceleration (Eq. 19): u ← Φ diag(e^{−λδt}) Φᵀ M u. Model of HeatIntegrator.
///
/// Copying an integrator copies its decay factors and buffers (and its float copy of Φ) and
/// starts a new worker team of the same size; the eigenbasis stays shared (referenced).
/// `step` and `project` are not reentrant (one caller at a time per integrator object);
/// `reconstruct` is const and runs on the calling thread only.
template <RealScalar Scalar_>
class SpectralHeatIntegrator {
 public:
  using Scalar = Scalar_;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Basis = Eigenbasis<Scalar>;
  using FloatMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  /// Keeps a reference to `basis` (it must outlive the integrator). Throws InvalidArgument
  /// for an empty basis, a time step that is not positive and finite, or threads < 0.
  SpectralHeatIntegrator(const Basis& basis, Scalar time_step) : SpectralHeatIntegrator(basis, time_step, {}) {}

  /// As above, with threads and Φ storage chosen by `options` (see SpectralHeatOptions).
  /// Throws std::system_error if a worker thread cannot be started.
  SpectralHeatIntegrator(const Basis& basis, Scalar time_step, const SpectralHeatOptions& options);

  /// A temporary eigenbasis would dangle (the integrator keeps a reference): does not compile.
  SpectralHeatIntegrator(const Basis&& basis, Scalar time_step) = delete;
  SpectralHeatIntegrator(const Basis&& basis, Scalar time_step, const SpectralHeatOptions& options) = delete;

  [[nodiscard]] Index size() const noexcept { return basis_->n_points(); }
  [[nodiscard]] Index n_eigen() const noexcept { return basis_->n_eigen(); }
  [[nodiscard]] Scalar time_step() const noexcept { return dt_; }
  /// e^{−λ_k δt}, k = 0..nK−1.
  [[nodiscard]] const Vector& decay() const noexcept { return decay_; }
  /// Φᵀ M 1 (nK): the mass of each mode, 1ᵀMu = (ΦᵀM1)·a for u = Φa.
  [[nodiscard]] const Vector& mode_mass() const noexcept { return mass_phi_; }
  [[nodiscard]] const Basis& basis() const noexcept { return *basis_; }
  /// Threads the step runs on (1 = the calling thread only).
  [[nodiscard]] int threads() const noexcept { return team_.size(); }
  /// The Φ storage the step reads (float32 only if requested and Scalar is not float).
  [[nodiscard]] PhiStorage phi_storage() const noexcept { return use_float_ ? PhiStorage::float32 : PhiStorage::scalar; }
  /// The kernels the step runs: portable or avx2 (never automatic).
  [[nodiscard]] HeatKernel kernel() const noexcept { return use_avx2_ ? HeatKernel::avx2 : HeatKernel::portable; }
  /// Bytes of Φ one step reads at least (two passes): 2 · nP · nK · sizeof(storage).
  [[nodiscard]] double step_bytes() const noexcept {
    return 2.0 * double(size()) * double(n_eigen()) * double(use_float_ ? sizeof(float) : sizeof(Scalar));
  }

  /// u ← Φ diag(e^{−λδt}) Φᵀ M u, in place (two passes over Φ, on threads() threads). No
  /// allocation, no thread creation.
  void step(Eigen::Ref<Vector> u) noexcept;

  /// a = Φᵀ M u (nK spectral coefficients; the step's pass 1, same rounding). No allocation.
  void project(const Eigen::Ref<const Vector>& u, Eigen::Ref<Vector> a) noexcept;

  /// u = Φ a (calling thread only; reads the Φ storage the step uses). No allocation.
  void reconstruct(const Eigen::Ref<const Vector>& a, Eigen::Ref<Vector> u) const noexcept;

  /// Blocks of the last step or projection computed by worker threads (0 with threads() = 1,
  /// or when the workers were asleep or descheduled and the caller did everything).
  [[nodiscard]] Index last_worker_blocks() const noexcept {
    return team_.get() ? static_cast<Index>(team_.get()->worker_blocks()) : 0;
  }
  /// Number of fixed row blocks (the unit of work and of the summation order).
  [[nodiscard]] Index blocks() const noexcept { return blocks_; }

 private:
  friend class SpectralHeatField<Scalar>;

  // The step as a two-phase block job (detail/worker_team.hpp): phase 1 = one block's
  // partial projection; prepare = the participant's own d = e ⊙ Σ_b partials (block order);
  // phase 2 = one block's rows of u⁺. The same arithmetic whichever thread runs a block.
  [[nodiscard]] detail::TwoPhaseJob job(bool two_phases) noexcept;

  template <class S>
  static constexpr bool kF32 = std::is_same_v<S, float> && std::is_same_v<Scalar, double>;

  template <class S>
  [[nodiscard]] const S* phi_data() const noexcept {
    if constexpr (kF32<S>) return phi_float_.data();
    else return basis_->phi().data();
  }

  template <class S>
  static void phase1(void* self, std::int64_t b) noexcept {
    auto& h = *static_cast<SpectralHeatIntegrator*>(self);
    const Index nP = h.size(), nK = h.n_eigen();
    const Index r0 = detail::heat_block_begin(nP, h.blocks_, b), r1 = detail::heat_block_begin(nP, h.blocks_, b + 1);
    Scalar* p = h.partials_.data() + b * nK;
    const Scalar* mass = h.basis_->mass().data();
#ifdef TEC_HEAT_AVX2_KERNELS
    if constexpr (std::is_same_v<Scalar, double>)
      if (h.use_avx2_) {
        if constexpr (kF32<S>) detail::heat_project_rows_f32_avx2(h.template phi_data<S>(), nK, r0, r1, mass, h.u_, p);
        else detail::heat_project_rows_avx2(h.template phi_data<S>(), nK, r0, r1, mass, h.u_, p);
        return;
      }
#endif
    if constexpr (kF32<S>) detail::heat_project_rows_f32(h.template phi_data<S>(), nK, r0, r1, mass, h.u_, p);
    else detail::heat_project_rows(h.template phi_data<S>(), nK, r0, r1, mass, h.u_, p);
  }

  template <class S>
  static void prepare(void* self, int t) noexcept {
    auto& h = *static_cast<SpectralHeatIntegrator*>(self);
    const Index nK = h.n_eigen();
    Scalar* d = h.combined_.data() + t * nK;
    detail::heat_sum(h.partials_.data(), h.blocks_, nK, d);
    for (Index k = 0; k < nK; ++k) d[k] *= h.decay_[k];
    if constexpr (kF32<S>) {
      float* df = h.combined_float_.data() + t * nK;
      for (Index k = 0; k < nK; ++k) df[k] = static_cast<float>(d[k]);
    }
  }

  template <class S>
  static void phase2(void* self, std::int64_t b, int t) noexcept {
    auto& h = *static_cast<SpectralHeatIntegrator*>(self);
    const Index nP = h.size(), nK = h.n_eigen();
    const Index r0 = detail::heat_block_begin(nP, h.blocks_, b), r1 = detail::heat_block_begin(nP, h.blocks_, b + 1);
#ifdef TEC_HEAT_AVX2_KERNELS
    if constexpr (std::is_same_v<Scalar, double>)
      if (h.use_avx2_) {
        if constexpr (kF32<S>)
          detail::heat_reconstruct_rows_f32_avx2(h.template phi_data<S>(), nK, r0, r1, h.combined_float_.data() + t * nK, h.u_);
        else
          detail::heat_reconstruct_rows_avx2(h.template phi_data<S>(), nK, r0, r1, h.combined_.data() + t * nK, h.u_);
        return;
      }
#endif
    if constexpr (kF32<S>)
      detail::heat_reconstruct_rows_f32(h.template phi_data<S>(), nK, r0, r1, h.combined_float_.data() + t * nK, h.u_);
    else
      detail::heat_reconstruct_rows(h.template phi_data<S>(), nK, r0, r1, h.combined_.data() + t * nK, h.u_);
  }

  const Basis* basis_;
  Scalar dt_;
  Vector decay_, mass_phi_;
  Index blocks_ = 1;
  bool use_float_ = false;
  bool use_avx2_ = false;
  FloatMatrix phi_float_;
  Vector partials_, combined_;
  Eigen::VectorXf combined_float_;
  Scalar* u_ = nullptr;
  detail::WorkerTeamHandle team_;  // last: destroyed (workers joined) before the buffers
};

// The heavy members, defined outside the class (not implicitly inline): with tec::compiled
// linked, `extern template class` in <tec/compiled/> then keeps them out of the user's
// translation unit (docs/build-time.md). Header-only, they instantiate as before.
template <RealScalar Scalar_>
SpectralHeatIntegrator<Scalar_>::SpectralHeatIntegrator(const Basis& basis, Scalar time_step, const SpectralHeatOptions& options)
    : basis_(&basis), dt_(time_step) {
  detail::check_time_step(time_step, "SpectralHeatIntegrator");
  if (basis.n_eigen() < 1 || basis.n_points() < 1)
    throw InvalidArgument("SpectralHeatIntegrator: the eigenbasis is empty");
  if (options.threads < 0)
    throw InvalidArgument("SpectralHeatIntegrator: threads = " + std::to_string(options.threads) +
                          " (0 = automatic, 1 = calling thread only, n = n threads)");
  const Index nP = basis.n_points(), nK = basis.n_eigen();
  decay_ = (-basis.eigenvalues().array() * time_step).exp().matrix();
  mass_phi_ = basis.phi().transpose() * basis.mass();
  blocks_ = detail::heat_block_count(nP);
  int threads = options.threads;
  if (threads == 0)
    threads = (std::thread::hardware_concurrency() >= 2 && nP * nK >= options.auto_threshold_entries) ? 2 : 1;
  threads = static_cast<int>(std::min<Index>(threads, blocks_));
  if constexpr (std::is_same_v<Scalar, double>) {
    if (options.kernel == HeatKernel::avx2 && !detail::heat_cpu_has_avx2())
      throw InvalidArgument("SpectralHeatIntegrator: kernel = avx2 was asked for, but this CPU (or build) has no "
                            "AVX2 + FMA; use HeatKernel::automatic or portable");
    use_avx2_ = options.kernel != HeatKernel::portable && detail::heat_cpu_has_avx2();
    use_float_ = options.phi_storage == PhiStorage::float32;
    if (use_float_) {
      phi_float_ = basis.phi().template cast<float>();
      combined_float_.resize(static_cast<Index>(threads) * nK);
    }
  }
  partials_.resize(blocks_ * nK);
  combined_.resize(static_cast<Index>(threads) * nK);
  team_ = detail::WorkerTeamHandle(threads, std::chrono::duration_cast<std::chrono::nanoseconds>(options.spin));
}

template <RealScalar Scalar_>
void SpectralHeatIntegrator<Scalar_>::step(Eigen::Ref<Vector> u) noexcept {
  eigen_assert(u.size() == size());
  u_ = u.data();
  team_.run(job(true));
}

template <RealScalar Scalar_>
void SpectralHeatIntegrator<Scalar_>::project(const Eigen::Ref<const Vector>& u, Eigen::Ref<Vector> a) noexcept {
  eigen_assert(u.size() == size() && a.size() == n_eigen());
  u_ = const_cast<Scalar*>(u.data());  // read only: the job has no second phase
  team_.run(job(false));
  detail::heat_sum(partials_.data(), blocks_, n_eigen(), a.data());
}

template <RealScalar Scalar_>
void SpectralHeatIntegrator<Scalar_>::reconstruct(const Eigen::Ref<const Vector>& a, Eigen::Ref<Vector> u) const noexcept {
  eigen_assert(u.size() == size() && a.size() == n_eigen());
  if constexpr (std::is_same_v<Scalar, double>) {
    if (use_float_) {
      detail::heat_reconstruct_rows(phi_float_.data(), n_eigen(), 0, size(), a.data(), u.data());
      return;
    }
#ifdef TEC_HEAT_AVX2_KERNELS
    if (use_avx2_) {
      detail::heat_reconstruct_rows_avx2(basis_->phi().data(), n_eigen(), 0, size(), a.data(), u.data());
      return;
    }
#endif
  }
  detail::heat_reconstruct_rows(basis_->phi().data(), n_eigen(), 0, size(), a.data(), u.data());
}

template <RealScalar Scalar_>
detail::TwoPhaseJob SpectralHeatIntegrator<Scalar_>::job(bool two_phases) noexcept {
  detail::TwoPhaseJob j;
  j.context = this;
  j.blocks = blocks_;
  if constexpr (std::is_same_v<Scalar, double>)
    if (use_float_) {
      j.phase1 = &phase1<float>;
      j.prepare = &prepare<float>;
      j.phase2 = two_phases ? &phase2<float> : nullptr;
      return j;
    }
  j.phase1 = &phase1<Scalar>;
  j.prepare = &prepare<Scalar>;
  j.phase2 = two_phases ? &phase2<Scalar> : nullptr;
  return j;
}

/// Exact implicit Euler: (M + δt L) u⁺ = M u, sparse Cholesky factored once. Model of
/// HeatIntegrator; the baseline of Figs. 4-5.
template <RealScalar Scalar_>
class ImplicitHeatIntegrator {
 public:
  using Scalar = Scalar_;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Sparse = Eigen::SparseMatrix<Scalar>;

  /// Factorises M + δt L. L: nP × nP symmetric PSD, M: nP positive. Throws InvalidArgument
  /// for mismatched sizes, a non-positive mass or time step; NumericalError if the
  /// factorisation fails (L not PSD, NaN/Inf).
  ImplicitHeatIntegrator(const Sparse& L, const Vector& M, Scalar time_step) : mass_(M), dt_(time_step) {
    detail::check_time_step(time_step, "ImplicitHeatIntegrator");
    if (L.rows() != L.cols() || L.rows() != M.size())
      throw InvalidArgument("ImplicitHeatIntegrator: L is " + std::to_string(L.rows()) + "x" +
                            std::to_string(L.cols()) + ", M has " + std::to_string(M.size()) + " entries");
    for (Index i = 0; i < M.size(); ++i)
      if (!(M[i] > Scalar(0)) || !std::isfinite(static_cast<double>(M[i])))
        throw InvalidArgument("ImplicitHeatIntegrator: mass M[" + std::to_string(i) + "] is not positive and finite");
    Sparse A = time_step * L;
    Sparse D(M.size(), M.size());
    D.reserve(Eigen::VectorXi::Constant(M.size(), 1));
    for (Index i = 0; i < M.size(); ++i) D.insert(i, i) = M[i];
    A += D;
    llt_.compute(A);
    if (llt_.info() != Eigen::Success)
      throw NumericalError("ImplicitHeatIntegrator: the Cholesky factorisation of M + dt L failed (L must be "
                           "symmetric positive semi-definite and finite)");
    w_.resize(M.size());
    work_.resize(M.size());
  }

  /// From a Laplacian bundle with members `L` and `M` (e.g. `tec::LaplacianMatrices`).
  template <class Matrices>
    requires requires(const Matrices& m) {
      { m.L } -> std::convertible_to<const Sparse&>;
      { m.M } -> std::convertible_to<const Vector&>;
    }
  ImplicitHeatIntegrator(const Matrices& matrices, Scalar time_step)
      : ImplicitHeatIntegrator(matrices.L, matrices.M, time_step) {}

  [[nodiscard]] Index size() const noexcept { return mass_.size(); }
  [[nodiscard]] Scalar time_step() const noexcept { return dt_; }
  /// Non-zeros of the Cholesky factor (memory and per-step work).
  [[nodiscard]] Index factor_nonzeros() const { return llt_.matrixL().nestedExpression().nonZeros(); }

  /// u ← (M + δt L)⁻¹ M u, in place. No allocation.
  void step(Eigen::Ref<Vector> u) noexcept {
    eigen_assert(u.size() == size());
    w_.array() = mass_.array() * u.array();
    detail::factor_solve(llt_, work_.data(), w_.data(), u.data(), size());
  }

 private:
  Vector mass_;
  Scalar dt_;
  Eigen::SimplicialLLT<Sparse, Eigen::Lower, Eigen::AMDOrdering<typename Sparse::StorageIndex>> llt_;
  Vector w_, work_;
};

/// The coefficient-state form of the spectral loop `u ← H u; u ← u + s` (see the file
/// comment): u = Φ c + r with c the smooth coefficients and r the sparse source added since
/// the last step. Per tick it reads Φ only at the source's rows and at the points evaluated.
///
/// State: u = Φ c + r + S, with r the one-shot source added since the last step
/// (`add_source`, consumed by `step`) and S the persistent source (`set_source`, re-added
/// after every step; b = Φ^T M S kept up to date). One tick of the loop
/// `u ← H u; u ← u + s_t` is `step()` followed by `set_source(i, s_t[i])` at the points where
/// s changed (or `add_source` of the whole s_t if it is not tracked).
///
/// Invariants: `r` is zero outside the recorded support; the support has no duplicates.
/// Not thread-safe for writes; const members may run concurrently.
template <RealScalar Scalar_>
class SpectralHeatState {
 public:
  using Scalar = Scalar_;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Integrator = SpectralHeatIntegrator<Scalar>;

  /// u = 0. Keeps a reference to `integrator` (its decay factors and eigenbasis).
  explicit SpectralHeatState(const Integrator& integrator)
      : heat_(&integrator),
        c_(Vector::Zero(integrator.n_eigen())),
        r_(Vector::Zero(integrator.size())),
        source_(Vector::Zero(integrator.size())),
        b_(Vector::Zero(integrator.n_eigen())),
        in_support_(static_cast<std::size_t>(integrator.size()), 0) {
    support_.reserve(static_cast<std::size_t>(integrator.size()));
  }
  /// A temporary integrator would dangle: does not compile.
  explicit SpectralHeatState(const Integrator&& integrator) = delete;

  /// Points the state at `integrator`, which must have the same basis and decay factors as
  /// the one it was built with (a copy or a moved-to integrator). For a class that owns both
  /// an integrator and a state, to keep its copy/move correct. O(1).
  void rebind(const Integrator& integrator) noexcept { heat_ = &integrator; }
  void rebind(const Integrator&& integrator) = delete;

  [[nodiscard]] Index size() const noexcept { return heat_->size(); }
  [[nodiscard]] Index n_eigen() const noexcept { return heat_->n_eigen(); }
  [[nodiscard]] Scalar time_step() const noexcept { return heat_->time_step(); }

  /// u ← u0 exactly (c = 0, r = u0, S = 0; the next step projects it). No allocation.
  void assign(const Eigen::Ref<const Vector>& u0) noexcept {
    eigen_assert(u0.size() == size());
    clear_residual();
    clear_source();
    c_.setZero();
    for (Index i = 0; i < u0.size(); ++i)
      if (u0[i] != Scalar(0)) add_source(i, u0[i]);
  }

  /// u ← Φ a (a smooth field given by its coefficients; S = 0). No allocation.
  void assign_coefficients(const Eigen::Ref<const Vector>& a) noexcept {
    eigen_assert(a.size() == n_eigen());
    clear_residual();
    clear_source();
    c_ = a;
  }

  /// u ← u + Φ β: adds a smooth field given by its nK coefficients now (c ← c + β; r and
  /// S are unchanged). O(nK). No allocation. E.g. a field known in the basis (a previous
  /// state's `coefficients`, a target's projection) added to the potential without a pass
  /// over Φ.
  void add_coefficients(const Eigen::Ref<const Vector>& beta) noexcept {
    eigen_assert(beta.size() == n_eigen());
    c_ += beta;
  }

  /// One diffusion step u ← H u, then the persistent source is added again:
  /// c ← e ⊙ (c + Φᵀ M r + b), r ← 0. O(nK · (1 + |support|)). No allocation.
  void step() noexcept {
    c_ += b_;
    const auto& phi = heat_->basis().phi();
    const auto& mass = heat_->basis().mass();
    for (const Index i : support_) {
      c_.noalias() += (mass[i] * r_[i]) * phi.row(i).transpose();
      r_[i] = Scalar(0);
      in_support_[static_cast<std::size_t>(i)] = 0;
    }
    support_.clear();
    c_.array() *= heat_->decay().array();
  }

  /// u_i ← u_i + value (the source term s of the loop). O(1). No allocation.
  void add_source(Index i, Scalar value) noexcept {
    eigen_assert(i >= 0 && i < size());
    auto& flag = in_support_[static_cast<std::size_t>(i)];
    if (!flag) {
      flag = 1;
      support_.push_back(i);  // capacity nP reserved: never reallocates
    }
    r_[i] += value;
  }

  /// Sets the persistent source at point i: u_i changes by value − S_i now, and S is added
  /// again after every step. O(nK) (b ← b + M_i (value − S_i) Φ_iᵀ). No allocation.
  void set_source(Index i, Scalar value) noexcept {
    eigen_assert(i >= 0 && i < size());
    const Scalar delta = value - source_[i];
    if (delta == Scalar(0)) return;
    b_.noalias() += (heat_->basis().mass()[i] * delta) * heat_->basis().phi().row(i).transpose();
    source_[i] = value;
  }

  /// The persistent source S_i.
  [[nodiscard]] Scalar source(Index i) const noexcept { return source_[i]; }

  /// S ← 0 (u loses S now). O(nP). No allocation.
  void clear_source() noexcept {
    source_.setZero();
    b_.setZero();
  }

  /// u ← u + s for a dense source s (only its non-zeros are recorded). No allocation.
  void add_source(const Eigen::Ref<const Vector>& s) noexcept {
    eigen_assert(s.size() == size());
    for (Index i = 0; i < s.size(); ++i)
      if (s[i] != Scalar(0)) add_source(i, s[i]);
  }

  /// u_i = Φ_i c + r_i + S_i. O(nK).
  [[nodiscard]] Scalar value(Index i) const noexcept {
    eigen_assert(i >= 0 && i < size());
    return heat_->basis().phi().row(i).dot(c_) + (r_[i] + source_[i]);
  }

  /// out_j = u at points[j]. O(nK · |points|). No allocation.
  void evaluate(std::span<const Index> points, Eigen::Ref<Vector> out) const noexcept {
    eigen_assert(out.size() == static_cast<Index>(points.size()));
    const auto& phi = heat_->basis().phi();
    for (std::size_t j = 0; j < points.size(); ++j) {
      const Index i = points[j];
      out[static_cast<Index>(j)] = phi.row(i).dot(c_) + (r_[i] + source_[i]);
    }
  }

  /// The full field u = Φ c + r + S (one pass over Φ). No allocation.
  void field(Eigen::Ref<Vector> u) const noexcept {
    eigen_assert(u.size() == size());
    u.noalias() = heat_->basis().phi() * c_;
    u += source_;
    for (const Index i : support_) u[i] += r_[i];
  }

  /// The spectral coefficients of u, a = Φᵀ M u = c + Φᵀ M r + b. O(nK · |support|).
  void coefficients(Eigen::Ref<Vector> a) const noexcept {
    eigen_assert(a.size() == n_eigen());
    a = c_ + b_;
    const auto& phi = heat_->basis().phi();
    const auto& mass = heat_->basis().mass();
    for (const Index i : support_) a.noalias() += (mass[i] * r_[i]) * phi.row(i).transpose();
  }

  /// Total heat 1ᵀ M u = (Φᵀ M 1)·c + Σ M_i r_i + Σ M_i S_i. O(nP).
  [[nodiscard]] Scalar total_mass() const noexcept {
    Scalar m = heat_->mode_mass().dot(c_) + heat_->basis().mass().dot(source_);
    for (const Index i : support_) m += heat_->basis().mass()[i] * r_[i];
    return m;
  }

  /// c: the smooth part's coefficients.
  [[nodiscard]] const Vector& smooth_coefficients() const noexcept { return c_; }
  /// Points holding a source added since the last step (the rows the next step reads).
  [[nodiscard]] std::span<const Index> source_support() const noexcept { return support_; }

 private:
  void clear_residual() noexcept {
    for (const Index i : support_) {
      r_[i] = Scalar(0);
      in_support_[static_cast<std::size_t>(i)] = 0;
    }
    support_.clear();
  }

  const Integrator* heat_;
  Vector c_, r_, source_, b_;
  std::vector<Index> support_;
  std::vector<std::uint8_t> in_support_;
};

/// The full field u of the loop u ← H u + s_t, stepped with ONE read of Φ per step instead
/// of the two-pass step's two. The step writes u_{t+1,i} = Φ_i·d_t + s_i row by row and, while
/// those rows of Φ are still in L1, accumulates the next step's projection Φᵀ M u_{t+1}; so
/// step t+1 starts with its coefficients known. Pass 2 of one step and pass 1 of the next
/// are one sweep, with the same row kernels in the same order: the fields are bit-identical
/// to `integrator.step(u); u += s;` (tested), at half the bytes per step.
///
/// It owns u (read-only from outside): a change of u behind its back would make the
/// accumulated projection stale, so the only ways in are `assign` and the source of `step`.
/// Use it where the whole field is needed every tick with a source that is dense or not
/// tracked (many agents, plots, a gradient everywhere); where u is needed at a few points
/// and the source changes at a few, SpectralHeatState reads only those rows.
/// It runs on the integrator's threads, kernels and Φ storage; the integrator (and its
/// eigenbasis) must outlive it, and no other step or projection may run on that integrator
/// concurrently. Per-step code allocates nothing and throws nothing.
///
/// \code
/// tec::SpectralHeatField<double> heat_field(integrator);
/// heat_field.assign(u0);                          // one projection pass
/// for (int t = 0; t < steps; ++t) {
///   compute_source(heat_field.field(), s);        // e.g. agents move on ∇u, coverage, s_t
///   heat_field.step(s);                           // u ← H u + s: one read of Φ
/// }
/// \endcode
template <RealScalar Scalar_>
class SpectralHeatField {
 public:
  using Scalar = Scalar_;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Integrator = SpectralHeatIntegrator<Scalar>;

  /// u = 0. Keeps a reference to `integrator` (it runs the steps on its worker team).
  explicit SpectralHeatField(Integrator& integrator)
      : heat_(&integrator),
        u_(Vector::Zero(integrator.size())),
        a_(Vector::Zero(integrator.n_eigen())),
        d_(Vector::Zero(integrator.n_eigen())),
        partials_(Vector::Zero(integrator.blocks() * integrator.n_eigen())) {
    if (integrator.use_float_) df_ = Eigen::VectorXf::Zero(integrator.n_eigen());
  }

  [[nodiscard]] Index size() const noexcept { return heat_->size(); }
  [[nodiscard]] Index n_eigen() const noexcept { return heat_->n_eigen(); }

  /// u ← u0 (one projection pass over Φ for the first step's coefficients). No allocation.
  void assign(const Eigen::Ref<const Vector>& u0) noexcept {
    eigen_assert(u0.size() == size());
    u_ = u0;
    heat_->project(u_, a_);
    prepare();
  }

  /// u ← H u (Eq. 19): one read of Φ. No allocation.
  void step() noexcept { run(nullptr); }

  /// u ← H u + s: the diffusion step, then the source added pointwise; one read of Φ.
  /// No allocation.
  void step(const Eigen::Ref<const Vector>& s) noexcept {
    eigen_assert(s.size() == size());
    run(s.data());
  }

  /// The current field u.
  [[nodiscard]] const Vector& field() const noexcept { return u_; }
  /// Φᵀ M u of the current field (accumulated by the last step: no pass over Φ).
  [[nodiscard]] const Vector& coefficients() const noexcept { return a_; }
  /// 1ᵀ M u. O(nP).
  [[nodiscard]] Scalar total_mass() const noexcept { return heat_->basis().mass().dot(u_); }
  /// Bytes of Φ one step reads: nP · nK · sizeof(storage) (half of Integrator::step_bytes).
  [[nodiscard]] double step_bytes() const noexcept { return 0.5 * heat_->step_bytes(); }

 private:
  // d = e ⊙ Σ_b partials (block order), as the integrator's `prepare`, into a_ and d_.
  void prepare() noexcept {
    const Index nK = n_eigen();
    for (Index k = 0; k < nK; ++k) d_[k] = a_[k] * heat_->decay_[k];
    if (df_.size())
      for (Index k = 0; k < nK; ++k) df_[k] = static_cast<float>(d_[k]);
  }

  void run(const Scalar* s) noexcept {
    s_ = s;
    detail::TwoPhaseJob j;
    j.context = this;
    j.blocks = heat_->blocks_;
    j.phase1 = df_.size() ? &block<float> : &block<Scalar>;
    heat_->team_.run(j);
    detail::heat_sum(partials_.data(), heat_->blocks_, n_eigen(), a_.data());
    prepare();
  }

  template <class S>
  static void block(void* self, std::int64_t b) noexcept {
    auto& f = *static_cast<SpectralHeatField*>(self);
    const Integrator& h = *f.heat_;
    const Index nP = h.size(), nK = h.n_eigen();
    const Index r0 = detail::heat_block_begin(nP, h.blocks_, b), r1 = detail::heat_block_begin(nP, h.blocks_, b + 1);
    const S* phi = h.template phi_data<S>();
    const Scalar* mass = h.basis_->mass().data();
    Scalar* u = f.u_.data();
    Scalar* p = f.partials_.data() + b * nK;
    constexpr bool f32 = Integrator::template kF32<S>;
#ifdef TEC_HEAT_AVX2_KERNELS
    if constexpr (std::is_same_v<Scalar, double>)
      if (h.use_avx2_) {
        if constexpr (f32) detail::heat_fused_rows_avx2(phi, nK, r0, r1, f.df_.data(), f.s_, mass, u, p);
        else detail::heat_fused_rows_avx2(phi, nK, r0, r1, f.d_.data(), f.s_, mass, u, p);
        return;
      }
#endif
    if constexpr (f32)
      detail::heat_fused_rows(
          nK, r0, r1, f.s_, u, p,
          [&](Index a, Index e) { detail::heat_reconstruct_rows_f32(phi, nK, a, e, f.df_.data(), u); },
          [&](Index a, Index e) { detail::heat_accumulate_rows_f32(phi, nK, a, e, mass, u, p); });
    else
      detail::heat_fused_rows(
          nK, r0, r1, f.s_, u, p, [&](Index a, Index e) { detail::heat_reconstruct_rows(phi, nK, a, e, f.d_.data(), u); },
          [&](Index a, Index e) { detail::heat_accumulate_rows(phi, nK, a, e, mass, u, p); });
  }

  Integrator* heat_;
  Vector u_, a_, d_, partials_;
  Eigen::VectorXf df_;
  const Scalar* s_ = nullptr;
};

static_assert(HeatIntegrator<SpectralHeatIntegrator<double>>);
static_assert(HeatIntegrator<SpectralHeatIntegrator<float>>);
static_assert(HeatIntegrator<ImplicitHeatIntegrator<double>>);
static_assert(HeatIntegrator<ImplicitHeatIntegrator<float>>);

using SpectralHeatIntegratord = SpectralHeatIntegrator<double>;
using SpectralHeatIntegratorf = SpectralHeatIntegrator<float>;
using ImplicitHeatIntegratord = ImplicitHeatIntegrator<double>;
using ImplicitHeatIntegratorf = ImplicitHeatIntegrator<float>;
using SpectralHeatStated = SpectralHeatState<double>;
using SpectralHeatStatef = SpectralHeatState<float>;
using SpectralHeatFieldd = SpectralHeatField<double>;
using SpectralHeatFieldf = SpectralHeatField<float>;

}  // namespace tec
