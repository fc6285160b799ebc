#pragma once
// Private: a team of persistent worker threads for a short, repeated two-phase job over a
// fixed number of blocks (the spectral heat step: phase 1 projects each row block, phase 2
// writes each row block after every phase-1 block is done). Created once; `run` neither
// creates threads nor allocates nor throws.
//
// Protocol (one `run` = one generation g):
// - The caller publishes the job, resets the two block counters to (g, 0) and bumps the
//   generation; it then works on the job itself (participant 0), so it never waits for a
//   worker to wake up: a worker that is asleep, or whose core is taken by another process,
//   simply takes no block.
// - Blocks are claimed with a compare-and-swap on a counter tagged with g, the caller from
//   the first block up, the workers from the last one down: with two threads each keeps the
//   same blocks step after step (as long as both keep pace), so its share of the data stays
//   in its own core's cache between the two passes and from step to step (measured on the
//   Fig. 5 bunny, 2996 points, nK = 100, double Φ of 2.4 MB over two 2 MB L2s: 57 µs per
//   step with one shared end, 32-34 µs with two ends). A worker that
//   wakes late (after the step, or during a later one) fails the tag check and touches
//   nothing else (it reads the job only while it holds a claimed block). A participant's phase-2 block waits until all phase-1 blocks are done;
//   before its first phase-2 block it calls `prepare` (its own combined coefficients).
// - `run` returns when every block of the last phase is done: no worker then holds a block
//   of this generation, so nothing the job points to is read or written afterwards.
// - Which participant computes a block never changes the block's arithmetic, so results do
//   not depend on the number of threads or on the timing (the job must keep it that way).
// - An idle worker spins (with the CPU's pause hint) for `spin` after its last job, then
//   sleeps on the generation (C++20 atomic wait: a futex on Linux), so a team that is not
//   used costs no CPU. The destructor sets the quit flag, wakes the workers and joins them.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

namespace tec::detail {

inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield" ::: "memory");
#endif
}

/// A two-phase job over `blocks` blocks. `phase2` may be null (one phase only). All
/// callbacks must not throw.
struct TwoPhaseJob {
  void* context = nullptr;
  std::int64_t blocks = 0;
  void (*phase1)(void* context, std::int64_t block) noexcept = nullptr;
  void (*prepare)(void* context, int participant) noexcept = nullptr;
  void (*phase2)(void* context, std::int64_t block, int participant) noexcept = nullptr;
};

/// Runs `job` on the calling thread alone (the reference order: the same block arithmetic).
inline void run_inline(const TwoPhaseJob& job) noexcept {
  for (std::int64_t b = 0; b < job.blocks; ++b) job.phase1(job.context, b);
  if (!job.phase2) return;
  job.prepare(job.context, 0);
  for (std::int64_t b = 0; b < job.blocks; ++b) job.phase2(job.context, b, 0);
}

class WorkerTeam {
 public:
  /// `threads` ≥ 2 participants (threads − 1 workers plus the caller of run). `spin`: how
  /// long an idle worker keeps spinning before it sleeps. Throws std::system_error if a
  /// thread cannot be started.
  WorkerTeam(int threads, std::chrono::nanoseconds spin) : size_(threads < 2 ? 2 : threads), spin_(spin) {
    workers_.reserve(static_cast<std::size_t>(size_ - 1));
    try {
      for (int t = 1; t < size_; ++t) workers_.emplace_back([this, t] { worker_loop(t); });
    } catch (...) {
      shutdown();
      throw;
    }
  }
  WorkerTeam(const WorkerTeam&) = delete;
  WorkerTeam& operator=(const WorkerTeam&) = delete;
  ~WorkerTeam() { shutdown(); }

  [[nodiscard]] int size() const noexcept { return size_; }
  [[nodiscard]] std::chrono::nanoseconds spin() const noexcept { return spin_; }
  /// Blocks the workers (not the caller) computed in the last run (for tests and benchmarks:
  /// 0 means the caller did everything).
  [[nodiscard]] std::int64_t worker_blocks() const noexcept { return worker_blocks_.load(std::memory_order_relaxed); }

  /// Runs `job` with every participant that shows up; returns when all blocks are done.
  /// Not reentrant; one caller at a time.
  void run(const TwoPhaseJob& job) noexcept {
    const std::uint64_t g = (generation_.load(std::memory_order_relaxed) + 1) & 0xffffffffu;
    job_ = job;
    done1_.store(0, std::memory_order_relaxed);
    done2_.store(0, std::memory_order_relaxed);
    worker_blocks_.store(0, std::memory_order_relaxed);
    const auto blocks = static_cast<std::uint64_t>(job.blocks) & 0xffffu;  // ≤ 65535 blocks
    next1_.store(g << 32 | blocks, std::memory_order_release);
    next2_.store(g << 32 | (job.phase2 ? blocks : 0), std::memory_order_release);
    generation_.store(static_cast<std::uint32_t>(g), std::memory_order_seq_cst);
    if (sleepers_.load(std::memory_order_seq_cst) > 0) generation_.notify_all();
    participate(g, 0);
    std::atomic<std::int64_t>& last = job.phase2 ? done2_ : done1_;
    wait_until(last, job.blocks);
  }

 private:
  // A block index of generation g from `counter` = (generation << 32 | lo << 16 | hi), the
  // blocks [lo, hi) not yet claimed, or −1 (another generation, or none left). The caller
  // (front) takes lo, the workers take hi − 1. Only the counter is read: a participant
  // without a claim must not read job_, which run() rewrites for the next generation as
  // soon as every claimed block is done.
  static std::int64_t claim(std::atomic<std::uint64_t>& counter, std::uint64_t g, bool front) noexcept {
    std::uint64_t v = counter.load(std::memory_order_acquire);
    for (;;) {
      const std::uint64_t lo = (v >> 16) & 0xffffu, hi = v & 0xffffu;
      if ((v >> 32) != g || lo >= hi) return -1;
      const std::uint64_t next = front ? v + (std::uint64_t{1} << 16) : v - 1;
      if (counter.compare_exchange_weak(v, next, std::memory_order_acq_rel, std::memory_order_acquire))
        return static_cast<std::int64_t>(front ? lo : hi - 1);
    }
  }

  static void wait_until(const std::atomic<std::int64_t>& counter, std::int64_t value) noexcept {
    for (unsigned spins = 0; counter.load(std::memory_order_acquire) < value; ++spins) {
      if (spins < 2048) cpu_relax();
      else std::this_thread::yield();
    }
  }

  void participate(std::uint64_t g, int t) noexcept {
    const bool front = t == 0;
    for (std::int64_t b; (b = claim(next1_, g, front)) >= 0;) {
      job_.phase1(job_.context, b);
      if (t != 0) worker_blocks_.fetch_add(1, std::memory_order_relaxed);
      done1_.fetch_add(1, std::memory_order_acq_rel);
    }
    bool prepared = false;
    std::int64_t b;
    while ((b = claim(next2_, g, front)) >= 0) {
      wait_until(done1_, job_.blocks);
      if (!prepared) {
        job_.prepare(job_.context, t);
        prepared = true;
      }
      job_.phase2(job_.context, b, t);
      if (t != 0) worker_blocks_.fetch_add(1, std::memory_order_relaxed);
      done2_.fetch_add(1, std::memory_order_acq_rel);
    }
  }

  void worker_loop(int t) noexcept {
    std::uint32_t seen = 0;
    for (;;) {
      std::uint32_t g = generation_.load(std::memory_order_acquire);
      if (g == seen && !quit_.load(std::memory_order_acquire)) {
        const auto t0 = std::chrono::steady_clock::now();
        for (unsigned spins = 1;; ++spins) {
          cpu_relax();
          g = generation_.load(std::memory_order_acquire);
          if (g != seen || quit_.load(std::memory_order_acquire)) break;
          if (spins % 256 == 0 && std::chrono::steady_clock::now() - t0 >= spin_) {
            // Sleep. sleepers_ is raised before the re-check, run() stores the generation
            // before it reads sleepers_ (both seq_cst): one of the two sees the other.
            sleepers_.fetch_add(1, std::memory_order_seq_cst);
            while ((g = generation_.load(std::memory_order_seq_cst)) == seen && !quit_.load(std::memory_order_seq_cst))
              generation_.wait(seen, std::memory_order_seq_cst);
            sleepers_.fetch_sub(1, std::memory_order_seq_cst);
            break;
          }
        }
      }
      if (quit_.load(std::memory_order_acquire)) return;
      seen = g;
      participate(g, t);
    }
  }

  void shutdown() noexcept {
    quit_.store(true, std::memory_order_seq_cst);
    generation_.fetch_add(1, std::memory_order_seq_cst);
    generation_.notify_all();
    for (auto& w : workers_)
      if (w.joinable()) w.join();
    workers_.clear();
  }

  const int size_;
  const std::chrono::nanoseconds spin_;
  TwoPhaseJob job_;
  alignas(64) std::atomic<std::uint32_t> generation_{0};
  alignas(64) std::atomic<std::uint64_t> next1_{0};
  alignas(64) std::atomic<std::uint64_t> next2_{0};
  alignas(64) std::atomic<std::int64_t> done1_{0};
  alignas(64) std::atomic<std::int64_t> done2_{0};
  alignas(64) std::atomic<int> sleepers_{0};
  std::atomic<bool> quit_{false};
  std::atomic<std::int64_t> worker_blocks_{0};
  std::vector<std::thread> workers_;
};

/// A copyable owner of an optional WorkerTeam (none for 1 thread): copying starts a new team
/// of the same size (so the object holding it keeps value semantics), moving hands the team
/// over (its threads never point into the moved object: jobs are published per run).
class WorkerTeamHandle {
 public:
  WorkerTeamHandle() = default;
  WorkerTeamHandle(int threads, std::chrono::nanoseconds spin)
      : team_(threads > 1 ? std::make_unique<WorkerTeam>(threads, spin) : nullptr) {}
  WorkerTeamHandle(const WorkerTeamHandle& o)
      : team_(o.team_ ? std::make_unique<WorkerTeam>(o.team_->size(), o.team_->spin()) : nullptr) {}
  WorkerTeamHandle& operator=(const WorkerTeamHandle& o) {
    if (this != &o) team_ = o.team_ ? std::make_unique<WorkerTeam>(o.team_->size(), o.team_->spin()) : nullptr;
    return *this;
  }
  WorkerTeamHandle(WorkerTeamHandle&&) noexcept = default;
  WorkerTeamHandle& operator=(WorkerTeamHandle&&) noexcept = default;

  [[nodiscard]] int size() const noexcept { return team_ ? team_->size() : 1; }
  [[nodiscard]] WorkerTeam* get() const noexcept { return team_.get(); }

  /// Runs the job on the team, or inline without one.
  void run(const TwoPhaseJob& job) const noexcept {
    if (team_) team_->run(job);
    else run_inline(job);
  }

 private:
  std::unique_ptr<WorkerTeam> team_;
};

}  // namespace tec::detail
