#include "core/pass_pool.hpp"

#include <sched.h>

#include <cstdlib>
#include <string>

namespace fsi::coupler {

static bool second_cpu_allowed() {
  if (const char* t = std::getenv("OMP_NUM_THREADS"); t && std::atoi(t) == 1) return false;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(0, sizeof set, &set) != 0) return false;
  return CPU_COUNT(&set) >= 2;
}

PassPool::PassPool() : parallel_(second_cpu_allowed()) {}

PassPool::~PassPool() {
  if (!worker_.joinable()) return;
  stop_ = true;
  go_.fetch_add(1, std::memory_order_release);
  go_.notify_one();
  worker_.join();
}

void PassPool::start(void (*fn)(void*), void* ctx) {
  if (!worker_.joinable()) worker_ = std::thread([this] { loop(); });  // the first large pass
  fn_ = fn, ctx_ = ctx;
  go_.fetch_add(1, std::memory_order_release);  // publishes fn_, ctx_
  go_.notify_one();
}

void PassPool::finish() {
  const unsigned want = go_.load(std::memory_order_relaxed);
  for (unsigned d = done_.load(std::memory_order_acquire); d != want; d = done_.load(std::memory_order_acquire))
    done_.wait(d, std::memory_order_acquire);
}

void PassPool::loop() {
  unsigned seen = 0;
  for (;;) {
    go_.wait(seen, std::memory_order_acquire);
    seen = go_.load(std::memory_order_acquire);
    if (stop_) return;
    fn_(ctx_);
    done_.store(seen, std::memory_order_release);
    done_.notify_one();
  }
}

}  // namespace fsi::coupler
