// A second thread for the coupler's large conversion passes (docs/bench-transport.md).
//
// At 10^6 interface points a fused conversion pass (16 MB in, 16 MB out) is bound by one core's
// memory bandwidth, about 1 ms; two cores do it 1.6x faster on these machines. In the serial
// schemes the other core is idle while the coupler converts (both participants wait for it), so
// from kMinPoints points on the coupler gives half of a pass, or one of two passes, to a worker
// thread. The worker sleeps on a futex (std::atomic::wait) between passes: it never spins, so a
// 2-core machine running three processes loses nothing to it. Without a second CPU (the process's
// affinity) or with OMP_NUM_THREADS=1 (as `[launch] threads = 1` sets) everything runs on the
// caller. No allocation per pass.
#pragma once
#include <atomic>
#include <cstddef>
#include <thread>

namespace fsi::coupler {

class PassPool {
 public:
  static constexpr std::size_t kMinPoints = std::size_t(1) << 17;

  PassPool();
  ~PassPool();
  PassPool(const PassPool&) = delete;
  PassPool& operator=(const PassPool&) = delete;

  // Whether run2 runs its two tasks at the same time (a second CPU is allowed and not disabled).
  bool parallel() const { return parallel_; }

  // Runs a() on the worker and b() on the caller, returning when both are done; a() then b() on
  // the caller when !parallel() or the passes cover fewer than kMinPoints points (a wake-up of the
  // worker would cost more than it saves). Neither may throw.
  template <class A, class B>
  void run2(A& a, B& b, std::size_t points = kMinPoints) {
    if (!parallel_ || points < kMinPoints) {
      a();
      b();
      return;
    }
    start([](void* p) { (*static_cast<A*>(p))(); }, &a);
    b();
    finish();
  }

 private:
  void start(void (*fn)(void*), void* ctx);
  void finish();
  void loop();

  bool parallel_ = false;
  std::thread worker_;
  void (*fn_)(void*) = nullptr;
  void* ctx_ = nullptr;
  std::atomic<unsigned> go_{0}, done_{0};
  bool stop_ = false;
};

}  // namespace fsi::coupler
