// libFuzzer harness: untrusted bytes into a running fsi::coupler::Coupler (session.hpp) as the
// fluid's Hello (first input byte even) or as its output of window 0 (odd). The coupler must
// end with a failure that names a culprit (the fluid, or the stranger name its Hello claims), never crash. Slow (a tcp session per
// input): scripts/fuzz.sh runs it for a fixed time. Corpus: tests/fuzz/corpus/coupler/.
#include <cstdio>
#include <cstdlib>

#include "session.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const int mode = data[0] & 1;
  auto r = fsi::fuzz::run_session(mode, std::span<const std::byte>(reinterpret_cast<const std::byte*>(data + 1), size - 1));
  if (r.failed && r.culprit.empty()) {
    std::fprintf(stderr, "coupler failure without a participant culprit: '%s': %s\n", r.culprit.c_str(), r.error.c_str());
    std::abort();
  }
  if (!r.failed) {
    std::fprintf(stderr, "the coupler finished a run whose structure never answered\n");
    std::abort();
  }
  return 0;
}
